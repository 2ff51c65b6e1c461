"""The bicycle table: the paper's recipe, this project's variant, the paper's model-free
DIVA and this project's model-free variant, on the MuJoCo bicycle and on Randløv's
equations; every run one stored row."""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments import rows
from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle"  # the store's sweep name of the table's rows
BORN = 2  # the table's first rows: after the ranker's choice (`diva.study.GENERATIONS`)
PAGE = "reproduce_bicycle.md"


ROWS = tuple((model, recipe, method) for model in ("mujoco", "randlov")
             for recipe, method in (("paper", "diva"), ("diva", "diva"),
                                    ("paper", "diva-mf"), ("model-free", "diva-mf")))


def row_config(model: str, recipe: str, method: str, steps: int):
    """The `BicycleConfig` of a row: `recipe` ("paper": `BicycleConfig()`, "diva":
    `default_variant(model)`, "model-free": `model_free_variant(model)`) with `method`."""
    from diva.study.bicycle import recipe_config

    return dataclasses.replace(recipe_config(recipe, model), method=method, steps=steps)


def bicycle_job(model: str, recipe: str, method: str, seed: int,
                steps: int = 30000) -> StoredJob:
    """One run of a row, keyed by its recipe's name and its config's fields of generation
    `BORN`."""
    return rows.bicycle_job(row_config(model, recipe, method, steps), seed, BORN,
                            (("recipe", recipe),))


def table_job(config, seed: int) -> StoredJob:
    """The stored run of `config` with `seed`: the table's run where `config` is one of its
    rows (on its model, any step limit), else `rows.bicycle_job`; so a page that runs a
    table row's config shares its runs."""
    for recipe in ("paper", "diva", "model-free"):
        if config == row_config(config.model, recipe, config.method, config.steps):
            return bicycle_job(config.model, recipe, config.method, seed, config.steps)
    return rows.bicycle_job(config, seed)


def bicycle_jobs(protocol: Protocol) -> list[StoredJob]:
    """Every run of the bicycle table, seeds 0 .. runs - 1 per row."""
    return [bicycle_job(model, recipe, method, seed, protocol.bicycle_steps)
            for model, recipe, method in ROWS for seed in range(protocol.bicycle_runs)]


def row_command(model: str, recipe: str, method: str, steps: int, runs: int) -> str:
    """The `diva bicycle` command that runs a row."""
    from diva.study.bicycle import command_line

    return command_line(row_config(model, recipe, method, steps), recipe, runs)


def bicycle_table(found: list[dict], runs: int, steps: int) -> str:
    """The bicycle table (markdown) from the stored rows `found` of `bicycle_jobs`
    (`runs` per row, in the order of `ROWS`)."""
    lines = ["| row | command | balanced | median steps | label truthfulness |\n",
             "|---|---|---|---|---|\n"]
    for k, (model, recipe, method) in enumerate(ROWS):
        mine = found[k * runs:(k + 1) * runs]
        truth = np.mean([r["metrics"]["label_truthfulness"] for r in mine])
        name = {"paper": "the paper's recipe", "diva": "this project's variant",
                "model-free": "this project's model-free variant"}[recipe]
        name += ", model-free" if method == "diva-mf" and recipe == "paper" else ""
        lines.append(f"| {model}, {name} | `{row_command(model, recipe, method, steps, runs)}`"
                     f" | {sum(r['success'] for r in mine)}/{len(mine)} | "
                     f"{np.median([r['steps'] for r in mine]):g} | {truth:.2f} |\n")
    return "".join(lines)


def render(context: Context) -> str:
    """The table's page from the stored rows."""
    protocol = context.protocol
    jobs = bicycle_jobs(protocol)
    return ("# Bicycle table\n\n"
            f"Made by `{context.command}` ({protocol.name} protocol): "
            f"{protocol.bicycle_runs} runs per row (seeds 0 .. {protocol.bicycle_runs - 1}), "
            f"each learning its own utility and balancing from upright for up to "
            f"{protocol.bicycle_steps:,} control steps of 0.01 s.\n\n"
            + bicycle_table(context.rows(jobs, SWEEP), protocol.bicycle_runs,
                            protocol.bicycle_steps))


_parts = stored_parts("bicycle", "bicycle page", SWEEP, bicycle_jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment(
    "bicycle", "bicycle", "Do the paper's recipes and this project's variants balance the "
    "bicycle for 30,000 steps, model-based and model-free, on both models?", (PAGE,),
    _parts, bicycle_jobs)
