"""Model-free DIVA (the Qutility) beside model-based DIVA on both tasks, and Proposition 2
checked on the hill car: every run a stored row (the hill-car page's model-based rows and
the bicycle table's runs where a config is one of theirs)."""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.bicycle_tables import RUN_S, block, command, count, median, run_s
from diva.study.experiments.rows import row_job

SWEEP = "model-free"
PAGE = "model_free.md"
GRID = 20  # Proposition 2's agreement on a GRID x GRID grid of hill-car states
BICYCLE_SEED = 0


@dataclasses.dataclass(frozen=True)
class Sizes:
    """How much of the page a protocol runs."""

    frictions: tuple[float, ...]
    episodes: int
    models: tuple[str, ...]
    runs: int  # per bicycle row
    steps: int


FULL = Sizes((0.0, 0.01, 0.02), 20, ("randlov", "mujoco"), 20, 30000)
QUICK = Sizes((0.02,), 2, ("randlov",), 1, 200)


def sizes(protocol: Protocol) -> Sizes:
    """The page's sizes under `protocol`."""
    return FULL if protocol.name == "full" else QUICK


def hill_car_configs(size: Sizes, method: str) -> list:
    """The `HillCarConfig` of each friction (the defaults: one 1,000-state neutral MSS,
    1,000 random transitions and 500 pairs within κ = 10 % model-free)."""
    from diva.study.hill_car import HillCarConfig

    return [HillCarConfig(friction=f, episodes=size.episodes, method=method, seed=0)
            for f in size.frictions]


def hill_car_jobs(size: Sizes) -> list[tuple]:
    """(model-based, model-free) stored rows per friction; the model-based one is the
    hill-car page's, the model-free one also measures Proposition 2's agreement."""
    return [(row_job("hill_car/reach_top", "hill_car_row", based, 0),
             row_job("hill_car/reach_top", f"{__name__}:model_free_row", free, 0,
                     label=(("agreement_grid", GRID),)))
            for based, free in zip(hill_car_configs(size, "diva"),
                                   hill_car_configs(size, "diva-mf"), strict=True)]


def model_free_row(seed: int, **fields) -> dict:
    """`diva hill-car --method diva-mf` of the config `fields`: goals reached, median steps,
    the pair sampling, and the fraction of a `GRID` x `GRID` grid of (position, speed)
    where ``argmax_a Q_U(s, a)`` is the model-based ``argmax_a U(tr(s, a))``."""
    from diva.qutility import model_based_agreement
    from diva.study.experiments.rows import hill_car_metrics, stored_config
    from diva.study.hill_car import HillCarConfig, hill_car_run

    result, artifacts = hill_car_run(stored_config(HillCarConfig, fields, seed=seed))
    grid = np.stack(np.meshgrid(np.linspace(-1.2, 0.49, GRID), np.linspace(-2.0, 2.0, GRID)),
                    axis=-1).reshape(-1, 2)
    return {**hill_car_metrics(result), "pair_sampling": result["pair_sampling"],
            "agreement": model_based_agreement(artifacts.env, artifacts.policy.qutility,
                                               artifacts.ranker, grid)}


def bicycle_rows(size: Sizes) -> list[tuple[str, str, object]]:
    """(utility's name, the recipe its command starts from, config) of each bicycle row,
    model-based and model-free."""
    from diva.study.bicycle import BicycleConfig, default_variant

    found = []
    for model in size.models:
        for name, recipe, base in (
                ("the paper's recipe", "paper", BicycleConfig(model=model)),
                ("Randløv's default variant", "diva" if model == "randlov" else "paper",
                 dataclasses.replace(default_variant("randlov"), model=model))):
            found += [(name, recipe, dataclasses.replace(base, method=method,
                                                         steps=size.steps))
                      for method in ("diva", "diva-mf")]
    return found


def jobs(protocol: Protocol) -> list:
    """Every stored row of the page."""
    size = sizes(protocol)
    return ([job for pair in hill_car_jobs(size) for job in pair]
            + [job for _, _, config in bicycle_rows(size)
               for job in block(config, BICYCLE_SEED, size.runs, shared=True)])


def _cell(metrics: dict) -> str:
    median_steps = metrics["median_steps"]
    return (f"{metrics['reached']}/{metrics['episodes']}, "
            + ("-" if median_steps is None else f"{median_steps:g}"))


def render(context: Context) -> str:
    """The page from the stored rows."""
    size = sizes(context.protocol)
    text = ["# Model-free DIVA\n\n", context.made_by(EXPERIMENT.name), " from its stored "
            "rows. Proposition 2 agreement: the fraction of states where "
            "`argmax_a Q_U(s, a)` equals the model-based `argmax_a U(tr(s, a))`.\n\n",
            f"## Hill car ({size.episodes} seeded valley starts)\n\n"
            f"Each cell is `diva hill-car --friction F --episodes {size.episodes} [--method "
            "diva-mf]`: the same utility (one 1,000-state neutral MSS); model-free adds "
            "1,000 random transitions from uniform random states, 500 pairs within κ = 10 % "
            "of the diameter. The model-based cells are `hill_car_results.md`'s rows.\n\n"
            "| friction | model-based: goal / median steps | model-free: goal / median steps "
            f"| close pairs (of all) | Prop. 2 agreement ({GRID} x {GRID} grid) |\n"
            "|---|---|---|---|---|\n"]
    found = context.rows([job for pair in hill_car_jobs(size) for job in pair], SWEEP)
    for k, friction in enumerate(size.frictions):
        based, free = found[2 * k]["metrics"], found[2 * k + 1]["metrics"]
        pairs = free["pair_sampling"]
        text.append(f"| {friction} | {_cell(based)} | {_cell(free)} | {pairs['close_pairs']} "
                    f"of {pairs['candidate_pairs']} ({100 * pairs['acceptance_rate']:.1f} %) "
                    f"| {100 * free['agreement']:.0f} % |\n")
    text.append(f"\n## Bicycle ({size.runs} runs each, up to {size.steps:,} steps)\n\n"
                "Model-free: 5,000 late-variant transitions `(s, a, s', a', s'')` along "
                "random-control falls from the MSS start region, 5,000 pairs within κ = 1 % "
                "of the diameter, ranked by `U(s'') - U(s)`; the policy `argmax_a Q_U(s, a)` "
                "uses no simulator. The runs are the bicycle table's where the config is one "
                f"of its rows; {RUN_S}.\n\n"
                "| model, utility, method: command | balanced | median steps | close pairs "
                "(first run) | run s |\n|---|---|---|---|---|\n")
    for name, recipe, config in bicycle_rows(size):
        metrics = [row["metrics"] for row in context.rows(
            block(config, BICYCLE_SEED, size.runs, shared=True), SWEEP)]
        pairs = metrics[0].get("pair_sampling", {}).get("close_pairs", "-")
        text.append(f"| {config.model}, {name}, {config.method}: "
                    f"`{command(config, recipe, size.runs, BICYCLE_SEED)}` | {count(metrics)} "
                    f"| {median(metrics)} | {pairs} | {run_s(metrics)} |\n")
    return "".join(text)


_parts = stored_parts("model-free", "model-free page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("model-free", "hill car", "Does model-free DIVA (the Qutility) match "
                        "model-based DIVA on both tasks?", (PAGE,), _parts, jobs)
