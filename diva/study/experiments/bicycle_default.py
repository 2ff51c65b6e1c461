"""The MuJoCo bicycle's default: how often it balances 30,000 steps from upright (and the
paper's recipe beside it, and each model's default on the other), how often it recovers
from an initial tilt (beside the discrete steering controller), and whether the two
cheaper variants — a 3-step hold, a 5 ms physics timestep — keep its counts on the same
seeds. Every run is one stored row (`rows.bicycle_job`), so the default's upright runs are
the D-REX page's DIVA runs where their configs agree."""

from __future__ import annotations

import dataclasses
import math
import statistics

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import (
    HEADER,
    RUN_S,
    block,
    command,
    count,
    head,
    median,
    run_s,
    stored_metrics,
    table_line,
)
from diva.study.experiments.rows import steering_job

SWEEP = "bicycle-default"
PAGES = ("bicycle_default.md", "bicycle_recovery.md", "bicycle_hold.md",
         "bicycle_timestep_balance.md")
UPRIGHT_SEED, TILT_SEED = 1000, 3000  # the seed blocks (the default's choice used 300-319)
# The cheaper variants, each one change to the MuJoCo default.
CHEAPER = {"hold": ("hold 3", {"hold": 3}), "timestep": ("5 ms", {"timestep": 0.005})}


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the pages a protocol runs."""

    runs: int  # the default from upright
    steps: int
    cross_runs: int  # each model's default on the other
    tilts: tuple[float, ...]  # degrees
    tilt_runs: int  # per tilt, per model; and per row of the cheaper variants


FULL = Sizes(100, 30000, 20, (2.0, 4.0, 6.0), 20)
QUICK = Sizes(1, 200, 1, (2.0,), 1)


def sizes(protocol: Protocol) -> Sizes:
    """The pages' sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def default(model: str, size: Sizes, tilt: float = 0.0, **changes):
    """The model's default from `tilt` degrees, with `changes`."""
    from diva.study.bicycle import default_variant

    return default_variant(model, steps=size.steps, initial_tilt=math.radians(tilt),
                           **changes)


def upright_rows(size: Sizes) -> list[tuple[str, object, str, int, int]]:
    """The default page's rows: (label, config, recipe, seed, runs)."""
    from diva.study.bicycle import BicycleConfig

    mujoco, randlov = default("mujoco", size), default("randlov", size)
    return [("", mujoco, "diva", UPRIGHT_SEED, size.runs),
            ("paper's recipe", BicycleConfig(model="mujoco", steps=size.steps), "paper",
             UPRIGHT_SEED, size.runs),
            ("the MuJoCo default on Randløv's equations",
             dataclasses.replace(mujoco, model="randlov"), "diva",
             UPRIGHT_SEED, size.cross_runs),
            ("Randløv's default on the MuJoCo bicycle",
             dataclasses.replace(randlov, model="mujoco", steps=size.steps), "diva",
             UPRIGHT_SEED, size.cross_runs)]


def tilt_configs(size: Sizes, **changes) -> list[tuple[float, object, int]]:
    """(tilt in degrees, MuJoCo config, seed) from upright and each tilt, with
    `changes`: upright on the default's seeds, each tilt on the recovery page's."""
    return [(0.0, default("mujoco", size, **changes), UPRIGHT_SEED)] + [
        (tilt, default("mujoco", size, tilt, **changes), TILT_SEED) for tilt in size.tilts]


def jobs(protocol: Protocol) -> list:
    """Every stored row of the four pages."""
    size = sizes(protocol)
    out = [job for _, config, _, seed, runs in upright_rows(size)
           for job in block(config, seed, runs)]
    for model in ("mujoco", "randlov"):
        for tilt in size.tilts:
            out += block(default(model, size, tilt), TILT_SEED, size.tilt_runs)
            out += [steering_job(model, math.radians(tilt), size.steps, TILT_SEED + k)
                    for k in range(size.tilt_runs)]
    for _, change in CHEAPER.values():
        out += [job for _, config, seed in tilt_configs(size, **change)
                for job in block(config, seed, size.tilt_runs)]
    return out


# -- the pages -----------------------------------------------------------------------------

def render_default(context: Context) -> str:
    """`bicycle_default.md`: the default from upright, the paper's recipe, each model's
    default on the other."""
    size = sizes(context.protocol)
    rows = upright_rows(size)
    found = [stored_metrics(context, config, seed, runs, SWEEP)
             for _, config, _, seed, runs in rows]
    lines = [table_line(*row, m) for row, m in zip(rows, found, strict=True)]
    episodes = found[0]
    fell = [(m["seed"], m["steps"]) for m in episodes if not m["success"]]
    balanced = [m["balance_s"] for m in episodes if m["success"]]
    return (head(context, "default", EXPERIMENT.name)
            + f"Runs balanced for {size.steps:,} control steps ({size.runs} runs, seeds "
            f"from {UPRIGHT_SEED}); {RUN_S}.\n\n" + HEADER + "".join(lines[:2])
            + "\nMuJoCo default, per run (median): learning "
            f"{statistics.median(m['learn_s'] for m in episodes):.1f} s, balancing "
            f"{statistics.median(balanced or [0]):.1f} s for a balanced run (wall clock of "
            f"one worker). Runs that fell (seed, steps): {fell or 'none'}.\n"
            f"\nOne variant for both models? Each model's default on the other "
            f"({size.cross_runs} runs, seeds from {UPRIGHT_SEED}; Randløv's own default "
            "balanced 100/100 in `docs/bicycle_results.md`):\n\n" + HEADER
            + "".join(lines[2:]))


def render_recovery(context: Context) -> str:
    """`bicycle_recovery.md`: the default from each initial tilt, beside the steering
    controller on the same seeds."""
    size = sizes(context.protocol)
    lines = []
    for model in ("mujoco", "randlov"):
        for tilt in size.tilts:
            config = default(model, size, tilt)
            metrics = stored_metrics(context, config, TILT_SEED, size.tilt_runs, SWEEP)
            steering = [row["metrics"] for row in context.rows(
                [steering_job(model, math.radians(tilt), size.steps, TILT_SEED + k)
                 for k in range(size.tilt_runs)], SWEEP)]
            lines.append(f"| {model} | {tilt:g}° | {count(metrics)} | {median(metrics)} | "
                         f"{count(steering)} | "
                         f"`{command(config, 'diva', size.tilt_runs, TILT_SEED)}` |\n")
    return (head(context, "recovery", EXPERIMENT.name)
            + f"Runs balanced for {size.steps:,} steps from an initial tilt "
            f"({size.tilt_runs} runs per cell, seeds from {TILT_SEED}; handlebar and rates "
            "start at 0). The discrete steering controller "
            "(`diva.baselines.discrete_steering`) uses the same 5 actions and noise.\n\n"
            "| model | initial tilt | DIVA balanced | DIVA median steps | steering "
            "controller balanced | command |\n|---|---|---|---|---|---|\n" + "".join(lines))


def against_default(context: Context, which: str) -> tuple[str, int, int]:
    """The table of a cheaper variant (`CHEAPER[which]`) from upright and each tilt, each
    row beside the default's count on the same seeds (read from the store: the default and
    recovery pages' rows); returns the table, the rows that keep the count and the rows."""
    size = sizes(context.protocol)
    name, change = CHEAPER[which]
    lines, kept = [], 0
    for (tilt, config, seed), (_, base, _) in zip(tilt_configs(size, **change),
                                                  tilt_configs(size), strict=True):
        metrics = stored_metrics(context, config, seed, size.tilt_runs, SWEEP)
        ours = stored_metrics(context, base, seed, size.tilt_runs, SWEEP)
        kept += sum(m["success"] for m in metrics) >= sum(m["success"] for m in ours)
        page = "bicycle_default.md" if tilt == 0.0 else "bicycle_recovery.md"
        lines.append(f"| {'upright' if tilt == 0 else f'{tilt:g}°'} | {count(metrics)} | "
                     f"{median(metrics)} | {run_s(metrics)} | "
                     f"`{command(config, 'diva', size.tilt_runs, seed)}` | {count(ours)} "
                     f"(docs/{page}) |\n")
    base = "hold 5" if which == "hold" else "2 ms"
    table = (f"| start | {name} balanced | {name} median steps | run s | command | default "
             f"({base}) balanced |\n|---|---|---|---|---|---|\n" + "".join(lines))
    return table, kept, len(lines)


def _seeds(size: Sizes) -> str:
    return (f"({size.tilt_runs} runs per row, {size.steps:,} steps): upright from seed "
            f"{UPRIGHT_SEED}, each initial tilt from seed {TILT_SEED}. The default's counts "
            f"on the same seeds are its stored runs, of the page named beside them; {RUN_S}")


def render_hold(context: Context) -> str:
    """`bicycle_hold.md`: the default with each action held 3 control steps."""
    table, kept, total = against_default(context, "hold")
    return (head(context, "hold", EXPERIMENT.name)
            + "The MuJoCo default with a 3-step hold (`--hold 3`: 75 physics steps per "
            "decision instead of 125) on the default's own seed blocks "
            + _seeds(sizes(context.protocol)) + ".\n\n" + table
            + f"\nHold 3 keeps the default's count in {kept} of {total} rows"
            + ("; it is adopted only where it keeps all of them.\n" if kept < total
               else ".\n"))


def render_timestep(context: Context) -> str:
    """`bicycle_timestep_balance.md`: the whole default run at a 5 ms timestep."""
    table, kept, total = against_default(context, "timestep")
    _, hold_kept, _ = against_default(context, "hold")
    return (head(context, "timestep", EXPERIMENT.name)
            + "The MuJoCo default run entirely at a 5 ms physics timestep (`--timestep "
            "0.005`: the MSS, the look-ahead's leaves and the episode, 2 physics steps per "
            "control step instead of 5; the fidelity of 5 ms is in "
            "docs/bicycle_timestep.md, the cost per step of each timestep in "
            "docs/PERFORMANCE.md) on the default's own seed blocks "
            + _seeds(sizes(context.protocol)) + ".\n\n" + table
            + f"\nThe 5 ms timestep keeps the default's count in {kept} of {total} rows "
            f"(the 3-step hold of docs/bicycle_hold.md in {hold_kept} of {total}). It is "
            "available as `--timestep 0.005` but not the default: the default's key "
            "includes its physics, so adopting it reruns every stored MuJoCo-default row.\n")


def render_pages(context: Context) -> dict[str, str]:
    """Each page's text from the stored rows."""
    renders = (render_default, render_recovery, render_hold, render_timestep)
    return {page: render(context) for page, render in zip(PAGES, renders, strict=True)}


_parts = stored_parts("bicycle default", "bicycle default pages", SWEEP, jobs,
                      render_pages)
EXPERIMENT = Experiment(
    "bicycle-default", "bicycle", "How often does the MuJoCo default balance 30,000 steps "
    "from upright and from a tilt, and do a 3-step hold or a 5 ms timestep keep its "
    "counts?", PAGES, _parts, jobs,
    ("How often does the MuJoCo default balance 30,000 steps (100 runs)?",
     "Does the default recover from an initial lean, beside a steering controller?",
     "Does a 3-step hold balance as well as the default's 5?",
     "Does the default balance at a 5 ms physics timestep?"))
