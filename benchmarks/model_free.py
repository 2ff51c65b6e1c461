"""Model-free DIVA (the Qutility) beside model-based DIVA, and Proposition 2 checked.

    python benchmarks/model_free.py [--bicycle-runs 10] > docs/model_free.md
"""

import argparse
import sys

import numpy as np

from diva.qutility import model_based_agreement
from diva.study.bicycle import BicycleConfig, default_variant, run_many
from diva.study.hill_car import HillCarConfig, hill_car_run, run_hill_car


def hill_car_rows(out):
    out("## Hill car (20 seeds, valley starts 0-19)\n\n"
        "Each cell is `diva hill-car --friction F --episodes 20 [--method diva-mf]`: the same "
        "utility (one 1,000-state neutral MSS); model-free adds 1,000 random transitions "
        "from uniform random states, 500 pairs within κ = 10 % of the diameter.\n\n"
        "| friction | model-based: goal / median steps | model-free: goal / median steps | "
        "close pairs (of all) | Prop. 2 agreement (20 x 20 grid) |\n|---|---|---|---|---|\n")
    positions = np.linspace(-1.2, 0.49, 20)
    speeds = np.linspace(-2.0, 2.0, 20)
    grid = np.stack(np.meshgrid(positions, speeds), axis=-1).reshape(-1, 2)
    for friction in (0.0, 0.01, 0.02):
        mb = run_hill_car(HillCarConfig(friction=friction))
        mf, artifacts = hill_car_run(HillCarConfig(friction=friction, method="diva-mf"))
        agreement = model_based_agreement(artifacts.env, artifacts.policy.qutility,
                                          artifacts.ranker, grid)
        stats = mf["pair_sampling"]

        def cell(result):
            s = result["summary"]
            median = "-" if s["median_steps"] is None else f"{s['median_steps']:g}"
            return f"{round(s['success_rate'] * s['episodes'])}/{s['episodes']}, {median}"

        out(f"| {friction} | {cell(mb)} | {cell(mf)} | {stats['close_pairs']} of "
            f"{stats['candidate_pairs']} ({100 * stats['acceptance_rate']:.1f} %) | "
            f"{100 * agreement:.0f} % |\n")
        print(f"hill car {friction}: done", file=sys.stderr)


def bicycle_rows(out, runs, models=("randlov", "mujoco")):
    out(f"\n## Bicycle ({runs} runs each, up to 30,000 steps)\n\n"
        "Model-free: 5,000 late-variant transitions `(s, a, s', a', s'')` along random-control "
        "falls from the MSS start region, 5,000 pairs within κ = 1 % of the diameter, "
        "ranked by `U(s'') - U(s)`; the policy `argmax_a Q_U(s, a)` uses no simulator.\n\n"
        "| model | utility | method | balanced | median steps | close pairs |\n"
        "|---|---|---|---|---|---|\n")
    for model in models:
        for name, base in (("paper's recipe", BicycleConfig(model=model)),
                           ("Randløv's default variant", default_variant("randlov", model=model))):
            for method in ("diva", "diva-mf"):
                config = BicycleConfig(**{**base.__dict__, "method": method})
                result = run_many(config, runs, seed=0)
                s = result["summary"]
                pairs = result["episodes"][0].get("pair_sampling", {}).get("close_pairs", "-")
                out(f"| {model} | {name} | {method} | {s['balanced']}/{runs} | "
                    f"{s['median_steps']:g} | {pairs} |\n")
                print(f"bicycle {model} {name} {method}: {s['balanced']}/{runs}",
                      file=sys.stderr)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bicycle-runs", type=int, default=10)
    parser.add_argument("--models", default="randlov,mujoco", help="bicycle models")
    parser.add_argument("--no-hill-car", action="store_true")
    args = parser.parse_args()
    out = sys.stdout.write
    out("# Model-free DIVA\n\n"
        f"Made by `python benchmarks/model_free.py --bicycle-runs {args.bicycle_runs}"
        + (" --no-hill-car" if args.no_hill_car else "") + f" --models {args.models}`. "
        "Proposition 2 agreement: the fraction of states where "
        "`argmax_a Q_U(s, a)` equals the model-based `argmax_a U(tr(s, a))`.\n\n")
    if not args.no_hill_car:
        hill_car_rows(out)
    bicycle_rows(out, args.bicycle_runs, [m for m in args.models.split(",") if m])


if __name__ == "__main__":
    main()
