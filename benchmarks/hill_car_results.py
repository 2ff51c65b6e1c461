"""Model-based DIVA on the hill car against friction, with the default settings.

    python benchmarks/hill_car_results.py > docs/hill_car_results.md

Each row is `diva hill-car --friction F --episodes 20 --seed 0 --json`: one utility from the
paper's MSS (1,000 states from the goal, neutral action), greedy depth-1 policy, 20
episodes from seeded valley starts (seeds 0-19).
"""

import sys

from diva.study.hill_car import HillCarConfig, run_hill_car

FRICTIONS = (0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03)


def main():
    defaults = HillCarConfig()
    out = sys.stdout.write
    out("# Model-based DIVA on the hill car\n\n")
    out("Made by `python benchmarks/hill_car_results.py > docs/hill_car_results.md`; each row "
        "is `diva hill-car --friction F --episodes 20 --seed 0 --json`. Defaults: one "
        f"{defaults.mss_length}-state MSS from the goal with the neutral action, RankSVM "
        f"gamma {defaults.gamma}, C {defaults.C}, {defaults.n_pairs} sampled earlier-later "
        "pairs, greedy depth-1 look-ahead; time limit 1,000 control steps.\n\n")
    out("| friction | reached the goal | median steps | mean steps | support states | "
        "learn s | evaluate s |\n|---|---|---|---|---|---|---|\n")
    for friction in FRICTIONS:
        result = run_hill_car(HillCarConfig(friction=friction, episodes=20, seed=0))
        s, t = result["summary"], result["timings"]
        median = "-" if s["median_steps"] is None else f"{s['median_steps']:g}"
        mean = "-" if s["mean_steps"] is None else f"{s['mean_steps']:.1f}"
        out(f"| {friction} | {round(s['success_rate'] * 20)}/20 | {median} | {mean} | "
            f"{result['utility']['support_vectors']} | {t['learn_s']:.2f} | "
            f"{t['evaluate_s']:.2f} |\n")
        print(f"friction {friction}: {s}", file=sys.stderr)


if __name__ == "__main__":
    main()
