"""The bicycle results: the paper's recipe and the default variant, on both models.

    python benchmarks/bicycle_results.py [--runs 100] [--data-runs 20] > docs/bicycle_results.md

Every run learns its own utility from fresh MSS (seed = run index) and balances from
upright for up to 30,000 control steps. Each table row is the named `diva bicycle` command.
Runs go over all cores; wall times are for this machine (printed in the header).
"""

import argparse
import dataclasses
import os
import platform
import sys

from diva.study.bicycle import BicycleConfig, command_line, default_variant, run_many


def row(config: BicycleConfig, runs: int, recipe: str = "diva") -> str:
    command = command_line(config, recipe, runs)
    result = run_many(config, runs, seed=0)
    s = result["summary"]
    print(f"{command}: {s['balanced']}/{runs} ({s['wall_s']:.0f} s)", file=sys.stderr)
    return (f"| `{command}` | {s['balanced']}/{runs} | {s['median_steps']:g} | "
            f"{s['label_truthfulness']:.2f} | {result['episodes'][0]['mss_states']} | "
            f"{s['wall_s']:.0f} |\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--data-runs", type=int, default=20)
    parser.add_argument("--models", default="randlov,mujoco",
                        help="models of the first table; the data tables run on Randløv's "
                             "only and are skipped unless it is listed")
    args = parser.parse_args()
    models = [m for m in args.models.split(",") if m]
    out = sys.stdout.write
    header = ("| command | balanced 30,000 steps | median steps | label truthfulness | "
              "MSS states (run 0) | wall s |\n|---|---|---|---|---|---|\n")
    out("# Bicycle: results\n\n")
    out(f"Made by `python benchmarks/bicycle_results.py --runs {args.runs} --data-runs "
        f"{args.data_runs} --models {args.models}` on {platform.machine()} with "
        f"{os.cpu_count()} cores. Label truthfulness: the fraction of within-MSS pairs "
        "(earlier, later) in which |tilt| grew.\n\n")
    out(f"## The paper's recipe and the default variant ({args.runs} runs each)\n\n" + header)
    for model in models:
        out(row(BicycleConfig(model=model), args.runs, recipe="paper"))
        # Randløv's default variant on both models (the MuJoCo default, which adds more
        # priors, has its own page: docs/bicycle_default.md).
        out(row(dataclasses.replace(default_variant("randlov"), model=model), args.runs,
                recipe="diva" if model == "randlov" else "paper"))

    if "randlov" not in models:
        return
    out(f"\n## Data needed by the default variant on Randløv's model ({args.data_runs} runs "
        "each; states every 10th step unless said)\n\n" + header)
    for mss in (1, 5, 20):
        for length in (3, 5):
            out(row(default_variant("randlov", mss=mss, length=length),
                    args.data_runs))
    out(f"\n## Spacing and mirror, one at a time (Randløv's model, {args.data_runs} runs "
        "each)\n\n" + header)
    for stride in (1, 5, 20):
        out(row(default_variant("randlov", stride=stride), args.data_runs))
    out(row(default_variant("randlov", mirror=False), args.data_runs))


if __name__ == "__main__":
    main()
