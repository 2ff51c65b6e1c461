"""The paper's results in one command (`diva reproduce`): every run through the store.

Parts, in order: Fig. 1 (the hill car's utility, values and decision maps at friction
0.01), the friction sweep of Fig. 2 (DIVA, model-free DIVA, DIVA with rank iteration,
SARSA(λ)), its figure and tables with the oracle's optimality ratios, and the bicycle
table (the paper's recipe, this project's variant, the paper's model-free DIVA and this
project's model-free variant on both models).
Every sweep and bicycle run is one row of the resumable SQLite store (`ResultStore`), so a
rerun computes only what is missing and the pages are regenerated from the stored rows;
results are bit-identical by seed, whichever run wrote them.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from diva.checks import check_output_folder
from diva.study import stored_fields
from diva.study.runs.backends import check_reachable
from diva.study.runs.jobs import METHODS, config_hash, friction_jobs, parse_frictions
from diva.study.runs.store import ResultStore, check_existing_store
from diva.study.runs.sweep import run_sweep

BICYCLE_SWEEP = "bicycle"  # the store's sweep name of the bicycle table's runs
BICYCLE_BORN = 2  # the bicycle table's first rows: after the ranker's choice (`GENERATIONS`)


@dataclasses.dataclass(frozen=True)
class Protocol:
    """How much of the paper a reproduction runs."""

    name: str
    frictions: tuple[float, ...]
    runs: int  # per friction and method
    sarsa_episodes: int
    oracle_grid: tuple[int, int]
    bicycle_runs: int  # per table row
    bicycle_steps: int
    fig1_shape: tuple[int, int]  # phase grid of Fig. 1 (speeds x positions)
    # Other SARSA(λ) training budgets in Fig. 2's table: (episodes, frictions, runs).
    sarsa_budgets: tuple[tuple[int, tuple[float, ...], int], ...] = ()

    def sweep_jobs(self) -> list:
        """Every run of the friction sweep: all methods at every friction, and the
        other SARSA budgets."""
        jobs = friction_jobs(self.frictions, METHODS, self.runs, self.sarsa_episodes)
        for episodes, frictions, runs in self.sarsa_budgets:
            jobs += friction_jobs(frictions, ["sarsa"], runs, episodes)
        return jobs


FULL = Protocol("full", tuple(parse_frictions("0:0.03:0.0025")), runs=20, sarsa_episodes=100,
                oracle_grid=(341, 281), bicycle_runs=20, bicycle_steps=30000,
                fig1_shape=(60, 90),
                sarsa_budgets=((50, (0.0, 0.01, 0.02), 20), (500, (0.0, 0.01, 0.02), 10)))
# Every table and figure of the full run, on a few runs: a smoke test of the whole chain.
QUICK = Protocol("quick", (0.0, 0.02), runs=1, sarsa_episodes=10, oracle_grid=(61, 51),
                 bicycle_runs=1, bicycle_steps=200, fig1_shape=(12, 18),
                 sarsa_budgets=((3, (0.0,), 1),))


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
        params = stored_fields(self.bicycle_config(), BICYCLE_BORN)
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


BICYCLE_ROWS = tuple((model, recipe, method) for model in ("mujoco", "randlov")
                     for recipe, method in (("paper", "diva"), ("diva", "diva"),
                                            ("paper", "diva-mf"), ("model-free", "diva-mf")))


def bicycle_jobs(protocol: Protocol) -> list[BicycleJob]:
    """Every run of the bicycle table, seeds 0 .. runs - 1 per row."""
    return [BicycleJob(model, recipe, method, seed, protocol.bicycle_steps)
            for model, recipe, method in BICYCLE_ROWS for seed in range(protocol.bicycle_runs)]


def bicycle_table(db, jobs: list[BicycleJob], runs: int) -> str:
    """The bicycle table (markdown) from the stored runs of `jobs`."""
    store = ResultStore(db, readonly=True)
    try:
        rows = store.job_rows(jobs, BICYCLE_SWEEP)
    finally:
        store.close()
    lines = ["| row | command | balanced | median steps | label truthfulness |\n",
             "|---|---|---|---|---|\n"]
    for model, recipe, method in BICYCLE_ROWS:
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


def reproduce(out="docs", db=None, quick: bool = False, n_jobs: int = -1,
              backend: str = "local", address: str | None = None,
              progress: bool = False, echo: Callable[[str], None] | None = None) -> dict:
    """Runs every part into `out` (the store: `db`, default ``out/results.sqlite``);
    returns the wall time of each part and the files written."""
    from diva.study.fig1 import hill_car_figure
    from diva.study.runs.report import write_report

    protocol = QUICK if quick else FULL
    out = check_output_folder("--out", out)  # the text itself: '' is no folder, Path('') is
    if backend == "ray" and address:
        check_reachable(address)  # before Fig. 1: run_sweep would check it only then
    db = out / "results.sqlite" if db is None else db
    check_existing_store(db)  # every stored row, before Fig. 1 or a run is written
    store = ResultStore(db)  # before any work
    store.close()
    db = store.path
    figures = out / "figures"
    echo = echo or (lambda line: None)
    sweep_jobs = protocol.sweep_jobs()
    bike_jobs = bicycle_jobs(protocol)
    timings, files = {}, {}

    def part(name, work):
        echo(f"reproduce: {name} ...")
        start = time.perf_counter()
        files[name] = work()
        timings[name] = time.perf_counter() - start
        echo(f"reproduce: {name} done in {timings[name]:.0f} s")

    part("fig1", lambda: [str(hill_car_figure(figures, shape=protocol.fig1_shape))])
    part("sweep", lambda: run_sweep(sweep_jobs, db, "friction", backend, address, n_jobs,
                                    progress))
    part("report", lambda: write_report(db, figures, oracle=True, grid=protocol.oracle_grid,
                                        jobs=sweep_jobs, command=_command(quick, out, db),
                                        progress=progress))
    part("bicycle", lambda: run_sweep(bike_jobs, db, BICYCLE_SWEEP, backend, address, n_jobs,
                                      progress))
    page = out / "reproduce_bicycle.md"
    page.write_text(
        "# Bicycle table\n\n"
        f"Made by `{_command(quick, out, db)}` ({protocol.name} protocol): "
        f"{protocol.bicycle_runs} runs per row (seeds 0 .. {protocol.bicycle_runs - 1}), "
        f"each learning its own utility and balancing from upright for up to "
        f"{protocol.bicycle_steps:,} control steps of 0.01 s.\n\n"
        + bicycle_table(db, bike_jobs, protocol.bicycle_runs))
    files["bicycle_table"] = str(page)
    summary = out / "reproduce.md"
    summary.write_text(_summary(protocol, timings, files, quick, out, db))
    files["summary"] = str(summary)
    return {"protocol": protocol.name, "wall_s": timings, "total_s": sum(timings.values()),
            "files": files, "db": str(db)}


def _command(quick: bool, out: Path, db: Path) -> str:
    command = "diva reproduce" + (" --quick" if quick else "")
    if out != Path("docs"):
        command += f" --out {out}"
    if db != out / "results.sqlite":
        command += f" --db {db}"
    return command


def _summary(protocol: Protocol, timings: dict, files: dict, quick: bool, out: Path,
             db: Path) -> str:
    def runs(name):
        done = files[name]
        return (f"{done['ran']} | {done['skipped']}" if isinstance(done, dict) and "ran" in done
                else "- | -")

    rows = "".join(f"| {name} | {seconds:.0f} | {runs(name)} |\n"
                   for name, seconds in timings.items())
    return (
        "# Reproduction\n\n"
        f"Made by `{_command(quick, out, db)}` ({protocol.name} protocol) on "
        f"{platform.machine()} with {os.cpu_count()} cores. Wall time of this invocation per "
        "part; runs already in the store are not run again, so a rerun takes only the "
        "missing runs and the pages (the from-scratch time of the full protocol: "
        "`docs/PERFORMANCE.md`).\n\n| part | wall s | runs run | runs from the store |\n"
        "|---|---|---|---|\n" + rows
        + f"| total | {sum(timings.values()):.0f} | | |\n\n"
        "Written: `figures/fig1_hill_car_f0.01.png` (Fig. 1), `figures/fig2_friction.png` and "
        "`figures/fig2_friction.md` (Fig. 2, its table and the optimality ratios against "
        "the oracle), `reproduce_bicycle.md` (the bicycle table). Protocol: "
        f"{len(protocol.frictions)} frictions x {len(METHODS)} methods x {protocol.runs} "
        f"runs, SARSA(λ) trained {protocol.sarsa_episodes} episodes"
        + "".join(f"; SARSA(λ) with {episodes} episodes at {', '.join(f'{f:g}' for f in fr)}"
                  f" ({runs} runs)" for episodes, fr, runs in protocol.sarsa_budgets)
        + f"; oracle grid "
        f"{protocol.oracle_grid[0]} x {protocol.oracle_grid[1]}; the bicycle "
        f"{len(BICYCLE_ROWS)} rows x {protocol.bicycle_runs} runs of up to "
        f"{protocol.bicycle_steps:,} steps.\n")
