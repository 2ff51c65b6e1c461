"""Resumable, distributable experiment sweeps stored in SQLite (the paper's Fig. 2).

A sweep is a list of jobs ``(method, friction, seed)``. Each job is one independent run:
learn (DIVA: a utility from the one MSS, sampled pairs seeded by `seed`; model-free DIVA:
plus a Qutility; SARSA: a training budget of episodes) and evaluate one episode from the
valley start seeded by `seed`. The driver writes one row per finished run, in its own
transaction, keyed by (configuration hash, seed): re-running a sweep skips finished runs,
killing it loses none and leaves no half-written row, and two sweeps on one database only
ever insert-or-ignore the same keys (SQLite's WAL mode and a busy timeout serialise them).
"""

from __future__ import annotations

import platform
import time
from pathlib import Path

import numpy as np

from diva.errors import InvalidInputError
from diva.study.runs.backends import _local, _ray, check_reachable
from diva.study.runs.jobs import StoredJob
from diva.study.runs.store import DEFAULT_DB, ResultStore, check_existing_store


def _versions() -> dict:
    import dm_control
    import mujoco
    import sklearn

    import diva

    return {"diva": diva.__version__, "mujoco": mujoco.__version__,
            "dm_control": getattr(dm_control, "__version__", "unknown"),
            "scikit-learn": sklearn.__version__, "numpy": np.__version__,
            "python": platform.python_version()}


def run_sweep(jobs: list[StoredJob], db: str | Path = DEFAULT_DB, sweep: str = "friction",
              backend: str = "local", address: str | None = None, n_jobs: int = -1,
              progress: bool = False, echo=None) -> dict:
    """Runs the jobs not yet in `db` and stores each as it finishes. Returns counts.
    `echo(line)`, if given, hears the start line, once the inputs have been checked."""
    if backend not in ("local", "ray"):
        raise InvalidInputError(f"backend must be 'local' or 'ray', got {backend!r}")
    if backend == "ray" and address:
        check_reachable(address)  # before the store or any job: Ray would retry for minutes
    check_existing_store(db)  # every stored row, read-only, before the writer opens it
    store = ResultStore(db)
    try:
        done = store.finished()
        todo = []
        for job in jobs:  # each key once: two pages' rows may be one run
            key = (job.config_hash(), job.seed)
            if key not in done:
                done.add(key)
                todo.append(job)
        if echo is not None:
            echo(f"sweep {sweep}: {len(jobs)} runs ({len(jobs) - len(todo)} already stored) "
                 f"-> {store.path} ({backend})")
        versions = _versions()
        start = time.perf_counter()
        stream = _local(todo, n_jobs) if backend == "local" else _ray(todo, address, n_jobs)
        from tqdm.auto import tqdm

        finished = 0
        for job, metrics in tqdm(stream, total=len(todo), desc=f"sweep {sweep}",
                                 disable=not progress):
            store.add(sweep, job, metrics, versions)
            finished += 1
        return {"jobs": len(jobs), "skipped": len(jobs) - len(todo), "ran": finished,
                "wall_s": time.perf_counter() - start, "db": str(store.path)}
    finally:
        store.close()

