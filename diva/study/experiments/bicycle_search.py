"""The documented search for a bicycle DIVA variant that balances: seven stages of settings
changed from the paper's recipe (`BicycleConfig()`), each row a few stored runs (seeds
0 .. R - 1, each learning its own utility) of a few thousand steps."""

from __future__ import annotations

import dataclasses

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import RUN_S, block, count, head, median, run_s

SWEEP = "bicycle-search"
PAGE = "bicycle_search.md"
# Runs to the fall, every 10th state; at most 2,500 sampled pairs (5,000 with the mirror)
# keep the exact ranker's memory bounded.
FALL = {"until": "fall", "length": 1000, "stride": 10, "constraints": "sampled",
        "n_pairs": 2500}

# (what the stage tries, runs, steps, the settings changed from the paper's recipe)
STAGES = (
    ("The paper's data with each prior alone and together, both models.", 8, 3000,
     [dict(model=m, **change) for m in ("randlov", "mujoco") for change in (
         {}, {"mirror": True}, {"gamma": 40.0}, {"mirror": True, "gamma": 40.0},
         FALL, {**FALL, "mirror": True}, {**FALL, "mss": 5, "mirror": True})]),
    ("MuJoCo, sequences to the fall (random or `nothing`), longer look-ahead horizons.",
     8, 3000,
     [dict(model="mujoco", **FALL, mirror=True, behaviour=behaviour, depth=depth,
           hold=hold, gamma=gamma)
      for behaviour in ("random", "nothing") for depth, hold in ((2, 1), (1, 5), (2, 3))
      for gamma in (3.0, 10.0)]),
    ("MuJoCo, depth 1 with each action held 5 steps (where a hand-made tilt utility "
     "balances): more and denser falls, kernel width and cost.", 4, 2000,
     [dict(model="mujoco", until="fall", length=1000, mirror=True, depth=1, hold=5,
           constraints="sampled", n_pairs=2500, mss=mss, stride=stride, gamma=gamma, C=c)
      for mss in (20, 60) for stride in (5, 10) for gamma in (3.0, 30.0)
      for c in (1.0, 100.0)]),
    ("MuJoCo, falls from near upright under `nothing` (the bicycle's own fall, no random "
     "torque shaking the handlebar), denser states.", 4, 2000,
     [dict(model="mujoco", until="fall", length=1000, stride=5, mss=40, mirror=True,
           behaviour="nothing", start_angle=0.02, start_rate=0.1, constraints="sampled",
           n_pairs=2500, depth=depth, hold=hold, gamma=gamma, C=100.0)
      for depth, hold in ((1, 5), (2, 3)) for gamma in (3.0, 10.0, 30.0)]),
    ("MuJoCo, the variant that balances Randløv's model (states every 10th step), with and "
     "without the mirror, other spacings, and longer look-ahead horizons.", 4, 1000,
     [dict(model="mujoco", stride=10), dict(model="mujoco", stride=10, mirror=True),
      dict(model="mujoco", stride=20, mirror=True),
      dict(model="mujoco", stride=10, mirror=True, length=10),
      dict(model="mujoco", stride=10, mirror=True, depth=1, hold=5),
      dict(model="mujoco", stride=10, mirror=True, depth=2, hold=5),
      dict(model="mujoco", stride=10, mirror=True, depth=1, hold=5, mss=100),
      dict(model="mujoco", stride=10, mirror=True, depth=1, hold=10, mss=100, gamma=3.0)]),
    ("MuJoCo, the one setting of stage 5 in which a run lasted its 1,000 steps, longer.",
     8, 3000, [dict(model="mujoco", stride=10, mirror=True, depth=2, hold=5)]),
    ("MuJoCo, the best of stage 3 (falls every 10th state, mirror, C 100, depth 1 with each "
     "action held 5 steps) at the full 30,000 steps, and two neighbours.", 8, 30000,
     [dict(model="mujoco", until="fall", length=1000, stride=10, mirror=True,
           constraints="sampled", n_pairs=2500, depth=1, hold=5, C=100.0, gamma=gamma,
           mss=mss)
      for gamma, mss in ((30.0, 20), (10.0, 20), (30.0, 60))]),
)


def stages(protocol: Protocol) -> list[tuple[str, int, int, list]]:
    """(what, runs, steps, configs) of each stage; the quick protocol: the first stage's
    first two settings, one run of 100 steps."""
    from diva.study.bicycle import BicycleConfig

    if protocol.name == "full":
        chosen = STAGES
    else:
        what, _, _, changes = STAGES[0]
        chosen = ((what, 1, 100, changes[:2]),)
    return [(what, runs, steps, [BicycleConfig(**change, steps=steps) for change in changes])
            for what, runs, steps, changes in chosen]


def jobs(protocol: Protocol) -> list:
    """Every stored row of the page."""
    return [job for _, runs, _, configs in stages(protocol) for config in configs
            for job in block(config, 0, runs)]


def describe(config) -> str:
    """The settings of `config` that differ from the paper's recipe on its model."""
    from diva.study.bicycle import BicycleConfig

    base = BicycleConfig(model=config.model)
    changes = {k: v for k, v in dataclasses.asdict(config).items()
               if k not in ("model", "steps") and v != getattr(base, k)}
    return ", ".join(f"{k}={v}" for k, v in changes.items()) or "paper's recipe"


def render(context: Context) -> str:
    """The page from the stored rows."""
    text = [head(context, "the documented variant search", EXPERIMENT.name),
            "Every row: its stage's runs (seeds 0 .. R - 1), each learning its own utility "
            "from fresh MSS, balanced from upright for at most the stage's steps. Settings "
            "are changes from the paper's recipe (`diva.study.bicycle.BicycleConfig()`: 20 "
            "MSS x 5 states from random states (angles ±0.05 rad, rates ±0.2 rad/s) under "
            "uniformly random control, exact RankSVM gamma 10, C 1 on all within-sequence "
            "pairs, 2-step look-ahead). Label truthfulness: the fraction of within-MSS "
            f"pairs (earlier, later) in which |tilt| grew; {RUN_S}. What the stages found "
            "is read in `bicycle.md`.\n"]
    found = iter(row["metrics"] for row in context.rows(jobs(context.protocol), SWEEP))
    for n, (what, runs, steps, configs) in enumerate(stages(context.protocol), 1):
        text.append(f"\n## Stage {n}: {runs} runs each, up to {steps:,} steps\n\n{what}\n\n"
                    "| model | setting | balanced | median steps | label truthfulness | "
                    "MSS states (first run) | run s |\n|---|---|---|---|---|---|---|\n")
        for config in configs:
            rows = [next(found) for _ in range(runs)]  # the store read once, in jobs' order
            truth = sum(r["label_truthfulness"] for r in rows) / len(rows)
            text.append(f"| {config.model} | {describe(config)} | {count(rows)} | "
                        f"{median(rows)} | {truth:.2f} | {rows[0]['mss_states']} | "
                        f"{run_s(rows)} |\n")
    return "".join(text)


_parts = stored_parts("bicycle search", "bicycle search page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-search", "bicycle", "Which variants were tried on the way "
                        "to the defaults?", (PAGE,), _parts, jobs)
