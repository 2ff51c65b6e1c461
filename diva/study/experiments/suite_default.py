"""How the suite default was chosen: the selection screen of one setting for every task,
then per-task changes where every setting missed, on selection seeds only (the utility
learned at seed 0, episode seeds 0-2; walker and hopper 0-1, their episodes cost ten times
more), every row a stored row (`rows.suite_row`). The settings adopted per task are read
from `diva.tasks.suite.DECLARED`."""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import suite_job
from diva.study.experiments.suite_tasks import EXPENSIVE, GOALS, TASKS

SWEEP = "suite-default"
PAGE = "suite_default.md"
# The screen's starting point (the setting the walker's screen found, docs/planning.md),
# written in full so that a row keeps its meaning when the defaults move.
START = {"recipe": "goal", "mss_length": 40, "until": "length", "random_mss": 100,
         "neutral_mss": 10, "neutral_length": 0, "push_length": 0, "planner": "sampling",
         "horizon": 20, "knots": 4, "samples": 32, "gamma": 2.0}
CANDIDATES = {
    "the start": {},
    "longer sequences (100 states)": {"mss_length": 100},
    "twice the sequences": {"random_mss": 200, "neutral_mss": 20},
    "no zero-control falls": {"neutral_mss": 0},
    "horizon 40": {"horizon": 40},
    "horizon 40, single-actuator pushes of 300 states": {"horizon": 40, "push_length": 300},
}
# Per-task changes screened where every candidate above missed the task's goal, on the
# same seeds (``seed`` and ``episodes`` among the changes: other selection seeds, to see
# how a task's result moves with the utility's seed); those adopted are declared in
# `diva.tasks.suite.DECLARED`.
_NO_VELOCITY = {"features": ("shoulder", "wrist", "geom_pos[target].x", "geom_pos[target].y")}
_PENDULUM = ("pendulum", "swingup")
TASK_SCREEN = (
    (_PENDULUM, {"push_length": 300}),
    (_PENDULUM, {"push_length": 300, "samples": 64}),
    (_PENDULUM, {"push_length": 300, "knots": 8}),
    (_PENDULUM, {"push_length": 300, "horizon": 40}),
    *((_PENDULUM, {"push_length": 300, **h, "seed": seed, "episodes": 10})
      for seed in (0, 1, 2) for h in ({}, {"horizon": 40})),
    *((_PENDULUM, {"push_length": 300, "horizon": 40, "knots": 8, "seed": seed,
                   "episodes": 10}) for seed in (1, 2)),
    (_PENDULUM, {"push_length": 300, "horizon": 40, "neutral_mss": 0, "seed": 1,
                 "episodes": 10}),
    (("cartpole", "balance"), {"horizon": 40, "knots": 8}),
    (("cartpole", "balance_sparse"), {"horizon": 40, "knots": 8}),
    (("cartpole", "swingup"), {"horizon": 40, "knots": 8}),
    (("cartpole", "swingup"), {"horizon": 40, "samples": 64}),
    (("cartpole", "swingup"), {"horizon": 40, "knots": 8, "samples": 64}),
    (("cartpole", "swingup"), {"horizon": 60}),
    (("cartpole", "swingup_sparse"), {"horizon": 40, "knots": 8}),
    (("cartpole", "swingup_sparse"), {"horizon": 40, "samples": 64}),
    (("cartpole", "swingup_sparse"), {"horizon": 60}),
    (("acrobot", "swingup"), {"horizon": 80}),
    (("acrobot", "swingup"), {"horizon": 80, "samples": 64}),
    (("acrobot", "swingup"), {"horizon": 40, "knots": 8}),
    (("point_mass", "easy"), {"mss_length": 300}),
    (("point_mass", "easy"), {"mss_length": 300, "gamma": 10.0}),
    (("point_mass", "easy"), {"mss_length": 300, "gamma": 30.0}),
    (("point_mass", "easy"), {"mss_length": 300, "random_mss": 200}),
    (("point_mass", "easy"), {"mss_length": 300, "horizon": 40}),
    (("point_mass", "easy"), {"mss_length": 300, "gamma": 10.0, "horizon": 40}),
    (("reacher", "easy"), {"mss_length": 300}),
    (("reacher", "easy"), {"gamma": 10.0}),
    (("reacher", "easy"), {"random_mss": 300}),
    (("reacher", "easy"), {"horizon": 40}),
    (("reacher", "easy"), _NO_VELOCITY),
    (("reacher", "easy"), {**_NO_VELOCITY, "gamma": 10.0}),
    (("reacher", "easy"), {**_NO_VELOCITY, "gamma": 30.0}),
    (("reacher", "easy"), {**_NO_VELOCITY, "gamma": 10.0, "random_mss": 300}),
    (("reacher", "easy"), {**_NO_VELOCITY, "gamma": 10.0, "mss_length": 100}),
    (("reacher", "easy"), {**_NO_VELOCITY, "gamma": 10.0, "horizon": 40}),
    *((("reacher", "easy"), {**f, "seed": seed, "episodes": 6})
      for seed in (1, 2) for f in ({}, {**_NO_VELOCITY, "gamma": 10.0})),
    (("hopper", "stand"), {"mss_length": 300}),
)


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    tasks: tuple[tuple[str, str], ...]
    candidates: int  # the first of CANDIDATES
    screen: int  # the first of TASK_SCREEN
    episodes: int | None  # None: each row's own


FULL = Sizes(TASKS, len(CANDIDATES), len(TASK_SCREEN), None)
QUICK = Sizes(TASKS[1:2], 1, 1, 1)


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def config(size: Sizes, task, changes: dict):
    """A screen row's `SuiteConfig`: `START` with `changes` on `task`."""
    from diva.study.suite import SuiteConfig

    domain, name = task
    changes = dict(changes)
    seed = changes.pop("seed", 0)
    episodes = changes.pop("episodes", 2 if task in EXPENSIVE else 3)
    return SuiteConfig(domain=domain, task=name, seed=seed,
                       episodes=size.episodes or episodes, **{**START, **changes})


def candidate_configs(size: Sizes) -> list[tuple[str, dict, list]]:
    """(label, changes, a config per task) of each candidate."""
    return [(label, changes, [config(size, task, changes) for task in size.tasks])
            for label, changes in list(CANDIDATES.items())[:size.candidates]]


def screen_configs(size: Sizes) -> list[tuple[tuple[str, str], dict, object]]:
    """(task, changes, config) of each per-task row."""
    return [(task, changes, config(size, task, changes))
            for task, changes in TASK_SCREEN[:size.screen]]


def jobs(protocol: Protocol) -> list:
    """Every stored row of the page."""
    size = sizes(protocol)
    return ([suite_job(c) for _, _, configs in candidate_configs(size) for c in configs]
            + [suite_job(c) for _, _, c in screen_configs(size)])


def flags(config, base) -> str:
    """What turns `SuiteConfig` `base` into `config`, as `diva suite` flags
    (`diva.study.config_flags`, the one rendering of config fields as flags)."""
    from diva.study import config_flags

    return " ".join(config_flags(config, base))


def declared_lines() -> list[str]:
    """One line per declared setting and reason (`DECLARED`), naming its tasks."""
    from diva.study.suite import SuiteConfig
    from diva.tasks.suite import DECLARED

    base, groups = SuiteConfig(), {}
    for (d, t), declared in DECLARED.items():
        if declared.settings:
            key = (tuple(declared.settings.items()), declared.reason)
            groups.setdefault(key, []).append(f"`{d}/{t}`")
    return [f"- {', '.join(names)}: "
            f"`{flags(dataclasses.replace(base, **dict(settings)), base)}` — {reason}.\n"
            for (settings, reason), names in groups.items()]


def render(context: Context) -> str:
    """The page from the stored rows."""
    size = sizes(context.protocol)
    head = ("| candidate | " + " | ".join(f"{d}/{t}" for d, t in size.tasks)
            + " | tasks at goal | mean of return ÷ goal (capped at 1) |\n"
            + "|" + "---|" * (len(size.tasks) + 3) + "\n")
    lines = []
    for label, _, configs in candidate_configs(size):
        means = [row["metrics"]["mean_return"]
                 for row in context.rows([suite_job(c) for c in configs], SWEEP)]
        goals = [GOALS[t] for t in size.tasks]
        text = flags(configs[0], config(size, size.tasks[0], {}))
        lines.append(f"| {label}{': `' + text + '`' if text else ''} | "
                     + " | ".join(f"{m:.0f}" for m in means)
                     + f" | {sum(m >= g for m, g in zip(means, goals, strict=True))} | "
                     f"{np.mean([min(m / g, 1.0) for m, g in zip(means, goals, strict=True)]):.2f}"
                     " |\n")
    screen = screen_configs(size)
    found = context.rows([suite_job(c) for _, _, c in screen], SWEEP)
    rows = [f"| {d}/{t} | `{flags(c, config(size, (d, t), {}))}` | "
            f"{row['metrics']['mean_return']:.0f} | "
            + ", ".join(f"{r:.0f}" for r in row["metrics"]["returns"]) + " |\n"
            for ((d, t), _, c), row in zip(screen, found, strict=True)]
    return ("# How the suite default was chosen\n\n"
            f"{context.made_by(EXPERIMENT.name)} from its stored rows. Each candidate is one "
            "setting for every task: the screen's start (`START` in "
            "`diva.study.experiments.suite_default`: the goal recipe with 100 random "
            "sequences of 40 states and 10 zero-control falls, each run to its length, no "
            "pushes; the sampling planner, 32 plans of 20 steps, 4 knots; γ 2) with the "
            "flags shown, on selection seeds only: the utility learned at seed 0, episode "
            "seeds 0-2 (walker and hopper 0-1); mean return over those episodes. The goals "
            "are the any-task table's (`suite_tasks.md`). Nothing here is a reported "
            "result: the table runs seeds 100-109. What the screen chose, and why, is read "
            "in `suite.md`.\n\n" + head + "".join(lines)
            + "\n## Per-task changes, where every setting above missed\n\n"
            "The same seeds, the screen's start with the changes shown on one task; a row "
            "with `--seed S --episodes N` learns at selection seed S and runs episode seeds "
            "S to S+N-1 (to see how a task's result moves with the utility's seed and the "
            "starts):\n\n| task | change | mean return | episodes |\n|---|---|---|---|\n"
            + "".join(rows)
            + "\n## What is declared\n\nThe settings `diva.tasks.suite.DECLARED` adds to the "
            "default per task (read from it):\n\n" + "".join(declared_lines()))


_parts = stored_parts("suite default", "suite default page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("suite-default", "suite", "How was the suite default chosen (every "
                        "screen)?", (PAGE,), _parts, jobs)
