"""The documented search for a bicycle DIVA variant that balances (docs/bicycle_search.md).

    python benchmarks/bicycle_search.py --stage N [--runs R] [--steps S] >> docs/bicycle_search.md

Each stage is a list of settings changed from the paper's recipe (`BicycleConfig()`); every
setting is run `--runs` times (seeds 0..R-1, each run learns its own utility) for at most
`--steps` control steps. Prints one markdown table per stage ("wall s": the row's wall time
over all cores).
"""

import argparse
import dataclasses
import sys
import time

from diva.study.bicycle import BicycleConfig, run_many

# Runs to the fall, every 10th state; at most 2,500 sampled pairs (5,000 with the mirror)
# keep the exact ranker's memory bounded.
FALL = {"until": "fall", "length": 1000, "stride": 10, "constraints": "sampled",
        "n_pairs": 2500}

STAGES = {
    # 1: the paper's data with each prior alone and together, both models.
    1: [dict(model=m, **change) for m in ("randlov", "mujoco") for change in (
        {}, {"mirror": True}, {"gamma": 40.0}, {"mirror": True, "gamma": 40.0},
        FALL, {**FALL, "mirror": True}, {**FALL, "mss": 5, "mirror": True})],
    # 2: MuJoCo, sequences to the fall (random or `nothing`), longer look-ahead horizons.
    2: [dict(model="mujoco", **FALL, mirror=True, behaviour=behaviour, depth=depth,
             hold=hold, gamma=gamma)
        for behaviour in ("random", "nothing") for depth, hold in ((2, 1), (1, 5), (2, 3))
        for gamma in (3.0, 10.0)],
    # 3: MuJoCo, depth 1 with each action held 5 steps (where a hand-made tilt utility
    # balances): more and denser falls, kernel width and cost.
    3: [dict(model="mujoco", until="fall", length=1000, mirror=True, depth=1, hold=5,
             constraints="sampled", n_pairs=2500, mss=mss, stride=stride, gamma=gamma, C=c)
        for mss in (20, 60) for stride in (5, 10) for gamma in (3.0, 30.0) for c in (1.0, 100.0)],
    # 4: MuJoCo, falls from near upright under `nothing` (the bicycle's own fall, no random
    # torque shaking the handlebar), denser states.
    4: [dict(model="mujoco", until="fall", length=1000, stride=5, mss=40, mirror=True,
             behaviour="nothing", start_angle=0.02, start_rate=0.1, constraints="sampled",
             n_pairs=2500, depth=depth, hold=hold, gamma=gamma, C=100.0)
        for depth, hold in ((1, 5), (2, 3)) for gamma in (3.0, 10.0, 30.0)],
    # 5: MuJoCo, the variant that balances Randløv's model (states every 10th step), with
    # and without the mirror, other spacings, and longer look-ahead horizons.
    5: [dict(model="mujoco", stride=10), dict(model="mujoco", stride=10, mirror=True),
        dict(model="mujoco", stride=20, mirror=True),
        dict(model="mujoco", stride=10, mirror=True, length=10),
        dict(model="mujoco", stride=10, mirror=True, depth=1, hold=5),
        dict(model="mujoco", stride=10, mirror=True, depth=2, hold=5),
        dict(model="mujoco", stride=10, mirror=True, depth=1, hold=5, mss=100),
        dict(model="mujoco", stride=10, mirror=True, depth=1, hold=10, mss=100, gamma=3.0)],
    # 6: MuJoCo, the one setting of stage 5 in which a run lasted its 1,000 steps, longer.
    6: [dict(model="mujoco", stride=10, mirror=True, depth=2, hold=5)],
    # 7: MuJoCo, the best of stage 3 (falls every 10th state, mirror, C 100, depth 1 with
    # each action held 5 steps) at the full 30,000 steps, and two neighbours.
    7: [dict(model="mujoco", until="fall", length=1000, stride=10, mirror=True,
             constraints="sampled", n_pairs=2500, depth=1, hold=5, C=100.0, gamma=gamma,
             mss=mss)
        for gamma, mss in ((30.0, 20), (10.0, 20), (30.0, 60))],
}


def describe(config: BicycleConfig) -> str:
    base = BicycleConfig(model=config.model)
    changes = {k: v for k, v in dataclasses.asdict(config).items()
               if k not in ("model", "steps") and v != getattr(base, k)}
    return ", ".join(f"{k}={v}" for k, v in changes.items()) or "paper's recipe"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stage", type=int, choices=sorted(STAGES), required=True)
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--jobs", type=int, default=-1)
    args = parser.parse_args()
    out = sys.stdout.write
    out(f"\n## Stage {args.stage}: {args.runs} runs each, up to {args.steps} steps\n\n"
        f"`python benchmarks/bicycle_search.py --stage {args.stage} --runs {args.runs} "
        f"--steps {args.steps}`\n\n"
        "| model | setting | balanced | median steps | label truthfulness | MSS states | "
        "wall s |\n|---|---|---|---|---|---|---|\n")
    for changes in STAGES[args.stage]:
        config = BicycleConfig(**{**changes, "steps": args.steps})
        start = time.perf_counter()
        result = run_many(config, args.runs, seed=0, n_jobs=args.jobs)
        wall = time.perf_counter() - start
        s = result["summary"]
        states = result["episodes"][0]["mss_states"]
        out(f"| {config.model} | {describe(config)} | {s['balanced']}/{args.runs} | "
            f"{s['median_steps']:g} | {s['label_truthfulness']:.2f} | {states} | "
            f"{wall:.0f} |\n")
        sys.stdout.flush()
        print(f"{config.model} {describe(config)}: {s['balanced']}/{args.runs} "
              f"({wall:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
