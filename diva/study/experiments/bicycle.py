"""The bicycle table: the paper's recipe, this project's variant, the paper's model-free
DIVA and this project's model-free variant, on the MuJoCo bicycle and on Randløv's
equations; every run one stored row."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from diva.study import stored_fields
from diva.study.experiments.base import Context, Experiment, Protocol
from diva.study.runs.jobs import config_hash

SWEEP = "bicycle"  # the store's sweep name of the table's rows
BORN = 2  # the table's first rows: after the ranker's choice (`diva.study.GENERATIONS`)
PAGE = "reproduce_bicycle.md"


@dataclasses.dataclass(frozen=True)
class BicycleJob:
    """One bicycle run of the table: a row (model, recipe, method), a seed, a step limit.
    Quacks like `diva.study.runs.jobs.Job` for the store (`friction` is 0: no hill car)."""

    model: str
    recipe: str  # "paper" (BicycleConfig()), "diva" (default_variant(model)) or
    #              "model-free" (model_free_variant(model))
    method: str  # "diva" or "diva-mf"
    seed: int
    steps: int = 30000
    friction: float = 0.0

    def bicycle_config(self):
        """The `BicycleConfig` of the row."""
        from diva.study.bicycle import recipe_config

        return dataclasses.replace(recipe_config(self.recipe, self.model),
                                   method=self.method, steps=self.steps)

    def config(self) -> dict:
        """The full configuration of the run, without its seed."""
        params = stored_fields(self.bicycle_config(), BORN)
        params["features"] = list(params["features"] or []) or None
        return {"task": "bicycle/balance", "recipe": self.recipe, **params}

    def config_hash(self) -> str:
        """The store's key, with the seed (as `Job.config_hash`)."""
        return config_hash(self.config())

    def command(self, runs: int) -> str:
        """The `diva bicycle` command that runs the row."""
        from diva.study.bicycle import command_line

        return command_line(self.bicycle_config(), self.recipe, runs)

    def run(self) -> dict:
        """Runs it; returns its metrics (JSON-ready)."""
        from diva.study.bicycle import run_once

        start = time.perf_counter()
        metrics = run_once(self.bicycle_config(), self.seed)
        metrics["wall_s"] = time.perf_counter() - start
        return metrics


ROWS = tuple((model, recipe, method) for model in ("mujoco", "randlov")
             for recipe, method in (("paper", "diva"), ("diva", "diva"),
                                    ("paper", "diva-mf"), ("model-free", "diva-mf")))


def bicycle_jobs(protocol: Protocol) -> list[BicycleJob]:
    """Every run of the bicycle table, seeds 0 .. runs - 1 per row."""
    return [BicycleJob(model, recipe, method, seed, protocol.bicycle_steps)
            for model, recipe, method in ROWS for seed in range(protocol.bicycle_runs)]


def bicycle_table(rows: list[dict], jobs: list[BicycleJob], runs: int) -> str:
    """The bicycle table (markdown) from the stored `rows` of `jobs`."""
    lines = ["| row | command | balanced | median steps | label truthfulness |\n",
             "|---|---|---|---|---|\n"]
    for model, recipe, method in ROWS:
        mine = [(job, row) for job, row in zip(jobs, rows, strict=True)
                if (job.model, job.recipe, job.method) == (model, recipe, method)]
        found = [row for _, row in mine]
        steps = [r["steps"] for r in found]
        truth = np.mean([r["metrics"]["label_truthfulness"] for r in found])
        name = {"paper": "the paper's recipe", "diva": "this project's variant",
                "model-free": "this project's model-free variant"}[recipe]
        name += ", model-free" if method == "diva-mf" and recipe == "paper" else ""
        lines.append(f"| {model}, {name} | `{mine[0][0].command(runs)}` | "
                     f"{sum(r['success'] for r in found)}/{len(found)} | "
                     f"{np.median(steps):g} | {truth:.2f} |\n")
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
            + bicycle_table(context.rows(jobs, SWEEP), jobs, protocol.bicycle_runs))


def _parts(context: Context):
    jobs = bicycle_jobs(context.protocol)
    return [("bicycle", lambda: context.run(jobs, SWEEP)),
            ("bicycle page", lambda: context.write(PAGE, render(context)))]


EXPERIMENT = Experiment(
    "bicycle", "bicycle", "Do the paper's recipes and this project's variants balance the "
    "bicycle for 30,000 steps, model-based and model-free, on both models?", (PAGE,),
    _parts, bicycle_jobs)
