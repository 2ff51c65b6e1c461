"""The paper's results in one command (`diva reproduce`): every experiment of the registry
(`diva.study.experiments`), or one (``--experiment NAME``), through the store.

Experiments, in order: Fig. 1 (the hill car's utility, values and decision maps at
friction 0.01), the friction sweep of Fig. 2 (DIVA, model-free DIVA, DIVA with rank
iteration, SARSA(λ)) with its figure and tables and the oracle's optimality ratios, the
bicycle table (the paper's recipe, this project's variant, the paper's model-free DIVA
and this project's model-free variant on both models), and the documentation's index.
Every sweep and bicycle run is one row of the resumable SQLite store (`ResultStore`), so a
rerun computes only what is missing and the pages are regenerated from the stored rows;
results are bit-identical by seed, whichever run wrote them.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from diva.checks import check_output_folder
from diva.study.runs.backends import check_reachable
from diva.study.runs.jobs import METHODS
from diva.study.runs.store import ResultStore, check_existing_store


def reproduce(out="docs", db=None, quick: bool = False, n_jobs: int = -1,
              backend: str = "local", address: str | None = None,
              progress: bool = False, echo: Callable[[str], None] | None = None,
              experiment: str | Sequence[str] | None = None) -> dict:
    """Runs every experiment of the registry (`diva.study.experiments.EXPERIMENTS`), or
    only `experiment` (a name, or several, run in the order given), into `out` (the store:
    `db`, default ``out/results.sqlite``); returns the wall time of each part and the
    files written. The summary page (``reproduce.md``) is written by a run of them all."""
    from diva.study.experiments import EXPERIMENTS, FULL, QUICK, Context, find

    if isinstance(experiment, str):
        experiment = [experiment]
    chosen = (list(EXPERIMENTS.values()) if experiment is None
              else [find(name) for name in dict.fromkeys(experiment)])
    protocol = QUICK if quick else FULL
    out = check_output_folder("--out", out)  # the text itself: '' is no folder, Path('') is
    if backend == "ray" and address:
        check_reachable(address)  # before Fig. 1: run_sweep would check it only then
    db = out / "results.sqlite" if db is None else db
    check_existing_store(db)  # every stored row, before Fig. 1 or a run is written
    store = ResultStore(db)  # before any work
    store.close()
    db = store.path
    (out / "figures").mkdir(parents=True, exist_ok=True)
    echo = echo or (lambda line: None)
    context = Context(protocol, out, db, _command(quick, out, db), backend, address, n_jobs,
                      progress)
    timings, files = {}, {}
    for chosen_experiment in chosen:
        for name, work in chosen_experiment.parts(context):
            echo(f"reproduce: {name} ...")
            start = time.perf_counter()
            files[name] = work()
            timings[name] = time.perf_counter() - start
            echo(f"reproduce: {name} done in {timings[name]:.0f} s")
    if experiment is None:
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


def _summary(protocol, timings: dict, files: dict, quick: bool, out: Path,
             db: Path) -> str:
    from diva.study.experiments import EXPERIMENTS
    from diva.study.experiments.bicycle import ROWS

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
        "Written, by experiment (each page's question in `index.md`): "
        + "; ".join(f"{e.name}: " + ", ".join(f"`{page}`" for page in e.pages)
                    for e in EXPERIMENTS.values())
        + ". Protocol: "
        f"{len(protocol.frictions)} frictions x {len(METHODS)} methods x {protocol.runs} "
        f"runs, SARSA(λ) trained {protocol.sarsa_episodes} episodes"
        + "".join(f"; SARSA(λ) with {episodes} episodes at {', '.join(f'{f:g}' for f in fr)}"
                  f" ({runs} runs)" for episodes, fr, runs in protocol.sarsa_budgets)
        + f"; oracle grid "
        f"{protocol.oracle_grid[0]} x {protocol.oracle_grid[1]}; the bicycle "
        f"{len(ROWS)} rows x {protocol.bicycle_runs} runs of up to "
        f"{protocol.bicycle_steps:,} steps; D-REX beside DIVA: `drex.md`'s tables.\n")
