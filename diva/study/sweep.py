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

import dataclasses
import hashlib
import json
import math
import platform
import sqlite3
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from diva.checks import check_int
from diva.errors import InvalidInputError
from diva.study import METHODS as DIVA_METHODS

METHODS = (*DIVA_METHODS, "sarsa")
DEFAULT_DB = "diva-sweeps.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    config_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    sweep TEXT NOT NULL,
    method TEXT NOT NULL,
    friction REAL NOT NULL,
    config TEXT NOT NULL,
    metrics TEXT NOT NULL,
    steps INTEGER NOT NULL,
    success INTEGER NOT NULL,
    wall_s REAL NOT NULL,
    versions TEXT NOT NULL,
    finished_at TEXT NOT NULL,
    PRIMARY KEY (config_hash, seed)
)
"""


@dataclasses.dataclass(frozen=True)
class Job:
    """One run of a sweep."""

    method: str
    friction: float
    seed: int
    sarsa_episodes: int = 100

    def config(self) -> dict:
        """The full configuration of the run, without its seed."""
        from diva.baselines import SarsaConfig
        from diva.study.hill_car import HillCarConfig

        if self.method == "sarsa":
            params = dataclasses.asdict(SarsaConfig(episodes=self.sarsa_episodes))
        else:
            params = dataclasses.asdict(HillCarConfig(friction=self.friction,
                                                      method=self.method, episodes=1))
            params.pop("seed")
        return {"task": "hill_car/reach_top", "method": self.method,
                "friction": self.friction, **params}

    def config_hash(self) -> str:
        text = json.dumps(self.config(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def parse_frictions(spec: str) -> list[float]:
    """``"a:b:step"`` (b included) or ``"f1,f2,..."`` -> frictions in [0, 0.05]."""
    try:
        if ":" in spec:
            start, stop, step = (float(x) for x in spec.split(":"))
            if not step > 0 or stop < start:
                raise ValueError  # caught below
            count = math.floor((stop - start) / step + 1e-9) + 1
            values = [round(start + k * step, 10) for k in range(count)]
        else:
            values = [float(x) for x in spec.split(",") if x.strip()]
    except ValueError:
        raise InvalidInputError(
            f"frictions must be 'start:stop:step' or a comma list, got {spec!r}") from None
    if not values or any(not (0.0 <= v <= 0.05) for v in values):
        raise InvalidInputError(f"frictions must be in [0, 0.05], got {spec!r} -> {values}")
    return values


def parse_methods(spec: str) -> list[str]:
    methods = [m.strip() for m in spec.split(",") if m.strip()]
    bad = [m for m in methods if m not in METHODS]
    if not methods or bad:
        raise InvalidInputError(f"methods must be a comma list of {METHODS}, got {spec!r}")
    return methods


def friction_jobs(frictions: Iterable[float], methods: Iterable[str], runs: int,
                  sarsa_episodes: int = 100) -> list[Job]:
    runs = check_int("runs", runs)
    if sarsa_episodes < 1:
        raise InvalidInputError(f"sarsa episodes must be >= 1, got {sarsa_episodes}")
    return [Job(method, friction, seed, sarsa_episodes)
            for friction in frictions for method in methods for seed in range(runs)]


def run_job(job: Job) -> dict:
    """Runs one job; returns its metrics (JSON-ready)."""
    from diva import tasks
    from diva.baselines import SarsaConfig, SarsaLambda
    from diva.evaluation import evaluate
    from diva.study.hill_car import HillCarConfig, run_hill_car

    start = time.perf_counter()
    if job.method == "sarsa":
        env = tasks.load("hill_car", "reach_top", {"friction": job.friction})
        learner = SarsaLambda(env, SarsaConfig(episodes=job.sarsa_episodes), seed=job.seed)
        learner.train()
        learned = time.perf_counter()
        (episode,) = evaluate(env, learner.policy, episodes=1, seed=job.seed)
        metrics = {"steps": episode["steps"], "success": episode["success"],
                   "transitions": learner.transitions,
                   "learning_curve": learner.learning_curve}
    else:
        config = HillCarConfig(friction=job.friction, method=job.method, episodes=1,
                               seed=job.seed)
        result = run_hill_car(config)
        learned = start + result["timings"]["learn_s"]
        (episode,) = result["episodes"]
        metrics = {"steps": episode["steps"], "success": episode["success"],
                   "transitions": config.mss_length - 1 + (
                       config.transitions if job.method == "diva-mf" else 0)}
    end = time.perf_counter()
    metrics.update(learn_s=learned - start, evaluate_s=end - learned, wall_s=end - start)
    return metrics


def _versions() -> dict:
    import dm_control
    import mujoco
    import sklearn

    import diva

    return {"diva": diva.__version__, "mujoco": mujoco.__version__,
            "dm_control": getattr(dm_control, "__version__", "unknown"),
            "scikit-learn": sklearn.__version__, "numpy": np.__version__,
            "python": platform.python_version()}


class ResultStore:
    """The SQLite file of finished runs."""

    def __init__(self, path: str | Path = DEFAULT_DB):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.connection = sqlite3.connect(self.path, timeout=60.0)
        self.connection.execute("PRAGMA journal_mode=WAL")
        self.connection.execute("PRAGMA busy_timeout=60000")
        with self.connection:
            self.connection.execute(_SCHEMA)

    def close(self) -> None:
        self.connection.close()

    def finished(self) -> set[tuple[str, int]]:
        rows = self.connection.execute("SELECT config_hash, seed FROM runs")
        return {(h, s) for h, s in rows}

    def add(self, sweep: str, job: Job, metrics: dict, versions: dict) -> None:
        """Writes one finished run atomically (ignored if that run is already stored)."""
        with self.connection:  # one transaction: the row is there whole or not at all
            self.connection.execute(
                "INSERT OR IGNORE INTO runs VALUES (?,?,?,?,?,?,?,?,?,?,?,datetime('now'))",
                (job.config_hash(), job.seed, sweep, job.method, job.friction,
                 json.dumps(job.config(), sort_keys=True), json.dumps(metrics),
                 int(metrics["steps"]), int(bool(metrics["success"])),
                 float(metrics["wall_s"]), json.dumps(versions)))

    def rows(self, sweep: str | None = None) -> list[dict]:
        query = "SELECT method, friction, seed, steps, success, metrics, config FROM runs"
        args: tuple = ()
        if sweep is not None:
            query += " WHERE sweep = ?"
            args = (sweep,)
        return [{"method": m, "friction": f, "seed": s, "steps": st, "success": bool(ok),
                 "metrics": json.loads(js), "config": json.loads(cfg)}
                for m, f, s, st, ok, js, cfg in self.connection.execute(query, args)]


def _local(jobs: list[Job], n_jobs: int) -> Iterator[tuple[Job, dict]]:
    from joblib import Parallel, delayed

    def run(job):
        return job, run_job(job)

    yield from Parallel(n_jobs=n_jobs, return_as="generator_unordered")(
        delayed(run)(job) for job in jobs)


def _ray(jobs: list[Job], address: str | None, n_jobs: int) -> Iterator[tuple[Job, dict]]:
    try:
        import ray
    except ImportError:
        raise InvalidInputError(
            "--backend ray needs Ray: pip install 'diva-rl[cluster]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=None if n_jobs < 1 else n_jobs, include_dashboard=False,
                     log_to_driver=False)
    remote = ray.remote(run_job)
    try:
        pending = {remote.remote(job): job for job in jobs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), ray.get(ref)
    finally:
        if started_here:
            ray.shutdown()


def run_sweep(jobs: list[Job], db: str | Path = DEFAULT_DB, sweep: str = "friction",
              backend: str = "local", address: str | None = None, n_jobs: int = -1,
              progress: bool = False) -> dict:
    """Runs the jobs not yet in `db` and stores each as it finishes. Returns counts."""
    if backend not in ("local", "ray"):
        raise InvalidInputError(f"backend must be 'local' or 'ray', got {backend!r}")
    store = ResultStore(db)
    try:
        done = store.finished()
        todo = [job for job in jobs if (job.config_hash(), job.seed) not in done]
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
