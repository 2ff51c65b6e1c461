"""The bicycle results: the paper's recipe and the default variant on both models (100
runs each), the data the default variant needs on Randløv's model and its spacing and
mirror one at a time (20 runs each), every run a stored row (the bicycle table's rows
where a config is one of them); the data figure from those rows, and one trajectory of
the MuJoCo default computed afresh."""

from __future__ import annotations

import dataclasses

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import (
    HEADER,
    RUN_S,
    block,
    head,
    stored_metrics,
    table_line,
)

SWEEP = "bicycle-results"
PAGE = "bicycle_results.md"
DATA_FIGURE = "figures/bicycle_data.png"
TRAJECTORY_FIGURE = "figures/bicycle_trajectory.png"
SEED = 0  # every row's first seed: the bicycle table's, so its rows are shared
DATA = ((1, 3), (1, 5), (5, 3), (5, 5), (20, 3), (20, 5))  # (MSS, states) on Randløv's
SPACING = ({"stride": 1}, {"stride": 5}, {"stride": 20}, {"mirror": False})


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    runs: int  # per row of the first table
    data_runs: int  # per row of the data and spacing tables
    steps: int
    rows: tuple[int, int, int]  # the first rows of each table
    trajectory_steps: int


FULL = Sizes(100, 20, 30000, (4, len(DATA), len(SPACING)), 1000)
QUICK = Sizes(1, 1, 200, (1, 2, 1), 100)


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def tables(size: Sizes) -> list[tuple[str, int, list[tuple[str, object]]]]:
    """(title, runs per row, [(recipe, config)]) of each table."""
    from diva.study.bicycle import BicycleConfig, default_variant

    def randlov(**change):
        return "diva", default_variant("randlov", steps=size.steps, **change)

    first = []
    for model in ("randlov", "mujoco"):
        first.append(("paper", BicycleConfig(model=model, steps=size.steps)))
        # Randløv's default variant on both models (the MuJoCo default, which adds more
        # priors, has its own page: bicycle_default.md).
        first.append(("diva" if model == "randlov" else "paper", dataclasses.replace(
            default_variant("randlov", steps=size.steps), model=model)))
    runs, data_runs = size.runs, size.data_runs
    found = [
        (f"The paper's recipe and the default variant ({runs} runs each)", runs, first),
        (f"Data needed by the default variant on Randløv's model ({data_runs} runs each; "
         "states every 10th step unless said)", data_runs,
         [randlov(mss=mss, length=length) for mss, length in DATA]),
        (f"Spacing and mirror, one at a time (Randløv's model, {data_runs} runs each)",
         data_runs, [randlov(**change) for change in SPACING])]
    return [(title, runs, rows[:n]) for (title, runs, rows), n in zip(found, size.rows,
                                                                        strict=True)]


def jobs(protocol: Protocol) -> list:
    """Every stored row of the page."""
    return [job for _, runs, rows in tables(sizes(protocol)) for _, config in rows
            for job in block(config, SEED, runs, shared=True)]


def render(context: Context) -> str:
    """The page from the stored rows."""
    text = [head(context, "results", EXPERIMENT.name),
            "Every run learns its own utility from fresh MSS (its seed) and balances from "
            "upright; each row is the named `diva bicycle` command (its runs the bicycle "
            "table's where the config is one of its rows). Label truthfulness: the fraction "
            f"of within-MSS pairs (earlier, later) in which |tilt| grew; {RUN_S}. The data "
            f"table is drawn in `{DATA_FIGURE}`.\n"]
    for title, runs, rows in tables(sizes(context.protocol)):
        text.append(f"\n## {title}\n\n" + HEADER)
        text += [table_line("", config, recipe, SEED, runs,
                            stored_metrics(context, config, SEED, runs, SWEEP, shared=True))
                 for recipe, config in rows]
    return "".join(text)


def data_figure(context: Context) -> list[str]:
    """`DATA_FIGURE`: the data table's balanced fraction against the MSS, per length."""
    from diva.viz import figures

    _, runs, rows = tables(sizes(context.protocol))[1]
    points = []
    for _, config in rows:
        found = stored_metrics(context, config, SEED, runs, SWEEP, shared=True)
        points.append({"mss": config.mss, "length": config.length,
                       "balanced_fraction": sum(r["success"] for r in found) / len(found)})
    return [str(figures.bicycle_data(points, context.out / DATA_FIGURE))]


def trajectory_figure(context: Context) -> list[str]:
    """`TRAJECTORY_FIGURE`: the first steps of run seed 0 of the MuJoCo default from upright
    (learned and run afresh)."""
    import dataclasses

    from diva.evaluation import evaluate
    from diva.lookahead import GreedyPolicy
    from diva.study.bicycle import default_variant, learn, make_env
    from diva.viz import figures

    steps = sizes(context.protocol).trajectory_steps
    config = default_variant("mujoco")
    learned = learn(config, seed=0)
    # The balance episode of run seed 0, cut at `steps` by its environment's time limit.
    env = make_env(dataclasses.replace(config, steps=steps), seed=0)
    policy = GreedyPolicy(env, learned.utility, depth=config.depth, hold=config.hold)
    (episode,) = evaluate(env, policy, seed=0, record=True)
    states = episode["states"][:steps + 1]
    dt = learned.task.env.control_timestep()
    return [str(figures.bicycle_trajectory(
        states, dt, context.out / TRAJECTORY_FIGURE, "MuJoCo bicycle, default DIVA variant "
        f"(run seed 0), the first {steps * dt:g} s"))]


_parts = stored_parts("bicycle results", "bicycle results page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)},
                      (("bicycle data figure", data_figure),
                       ("bicycle trajectory figure", trajectory_figure)))
QUESTION = ("How often do the paper's recipe and the default variant balance on both "
            "models, and how much data does the default need?")
EXPERIMENT = Experiment(
    "bicycle-results", "bicycle", QUESTION, (PAGE, DATA_FIGURE, TRAJECTORY_FIGURE), _parts, jobs,
    (QUESTION, "How much data does the default variant need "
     "on Randløv's model?", "What does a balance run of the MuJoCo default look like?"))
