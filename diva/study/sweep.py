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
import os
import platform
import socket
import sqlite3
import time
import urllib.parse
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from diva.checks import check_int, check_output_file
from diva.errors import InvalidInputError
from diva.study import MAX_JOBS, MAX_RUNS, parallel
from diva.study import METHODS as DIVA_METHODS

METHODS = (*DIVA_METHODS, "diva-iter", "sarsa")
ITERATIONS = 3  # diva-iter: at most this many rank policy iterations (docs/rank_iteration.md)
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


def config_hash(config: dict) -> str:
    """The first 16 hex digits of the SHA-256 of a run's configuration (sorted JSON)."""
    text = json.dumps(config, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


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

        if self.method == "sarsa":
            params = dataclasses.asdict(SarsaConfig(episodes=self.sarsa_episodes))
        else:
            params = dataclasses.asdict(hill_car_config(self))
            params.pop("seed")
            if self.method != "diva-iter":
                # Configurations from before rank iteration existed keep their hashes.
                for name in ("iterations", "iteration_runs", "holdout"):
                    params.pop(name)
                # So do those from before the ranker could be chosen (exact, the only one
                # then; checked: stored runs and reruns agree).
                if params["ranker"] == "exact":
                    params.pop("ranker")
        # The job's method last: diva-iter runs HillCarConfig's method "diva".
        return {"task": "hill_car/reach_top", **params, "method": self.method,
                "friction": self.friction}

    def config_hash(self) -> str:
        """The store's key, with the seed (`config_hash` of `config`)."""
        return config_hash(self.config())

    def run(self) -> dict:
        """Runs the job (`run_job`). Any job with `method`, `friction`, `seed`, `config`,
        `config_hash` and `run` can go through `run_sweep` and the store."""
        return run_job(self)


MAX_POINTS = 10_000  # frictions of one sweep


def parse_frictions(spec: str) -> list[float]:
    """``"a:b:step"`` (b included) or ``"f1,f2,..."`` -> frictions in [0, 0.05] (``-0``
    read as 0; the number of points bounded before any list is built)."""
    bad = InvalidInputError(
        f"frictions must be 'start:stop:step' or a comma list of numbers, got {spec!r}")
    try:
        parts = [float(x) for x in spec.split(":")] if ":" in spec else None
        values = None if parts else [float(x) for x in spec.split(",") if x.strip()]
    except ValueError:
        raise bad from None
    if parts is not None:
        if len(parts) != 3 or not all(math.isfinite(x) for x in parts):
            raise bad
        start, stop, step = parts
        if not step > 0 or stop < start:
            raise InvalidInputError(f"frictions {spec!r}: need step > 0 and stop >= start")
        for value in (start, stop):
            if not 0.0 <= value <= 0.05:
                raise InvalidInputError(f"frictions must be in [0, 0.05], got {spec!r}")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > MAX_POINTS:
            raise InvalidInputError(f"frictions {spec!r} is {count:,} points, more than the "
                                    f"{MAX_POINTS:,} allowed")
        values = [round(start + k * step, 10) for k in range(count)]
    if not values or len(values) > MAX_POINTS:
        raise InvalidInputError(f"frictions must be 1 to {MAX_POINTS:,} numbers, got {spec!r}")
    if any(not (0.0 <= v <= 0.05) for v in values):
        raise InvalidInputError(f"frictions must be in [0, 0.05], got {spec!r} -> {values}")
    # -0.0 + 0.0 is 0.0: one friction, one configuration hash.
    return sorted({v + 0.0 for v in values})


def parse_methods(spec: str) -> list[str]:
    """A comma list of methods (diva, diva-mf, diva-iter, sarsa) -> the list; raises on
    unknown ones."""
    methods = [m.strip() for m in spec.split(",") if m.strip()]
    bad = [m for m in methods if m not in METHODS]
    if not methods or bad:
        raise InvalidInputError(f"methods must be a comma list of {METHODS}, got {spec!r}")
    return methods


def friction_jobs(frictions: Iterable[float], methods: Iterable[str], runs: int,
                  sarsa_episodes: int = 100) -> list[Job]:
    """Every (friction, method, seed) job, seeds 0 .. runs - 1; the total is bounded
    (`MAX_JOBS`) before any job is built."""
    runs = check_int("runs", runs, 1, MAX_RUNS)
    sarsa_episodes = check_int("sarsa episodes", sarsa_episodes, 1, MAX_RUNS)
    frictions, methods = list(frictions), list(methods)
    total = len(frictions) * len(methods) * runs
    if total > MAX_JOBS:
        raise InvalidInputError(f"{len(frictions)} frictions x {len(methods)} methods x {runs} "
                                f"runs is {total:,} jobs, more than the {MAX_JOBS:,} allowed")
    return [Job(method, friction, seed, sarsa_episodes)
            for friction in frictions for method in methods for seed in range(runs)]


def hill_car_config(job: Job):
    """The `HillCarConfig` of a DIVA job (``diva-iter``: model-based DIVA with up to
    `ITERATIONS` rank policy iterations), one evaluation episode from its seed."""
    from diva.study.hill_car import HillCarConfig

    if job.method == "diva-iter":
        return HillCarConfig(friction=job.friction, method="diva", iterations=ITERATIONS,
                             episodes=1, seed=job.seed)
    return HillCarConfig(friction=job.friction, method=job.method, episodes=1,
                         seed=job.seed)


def run_job(job: Job) -> dict:
    """Runs one job; returns its metrics (JSON-ready)."""
    from diva import tasks
    from diva.baselines import SarsaConfig, SarsaLambda
    from diva.evaluation import evaluate
    from diva.study.hill_car import run_hill_car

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
        result = run_hill_car(hill_car_config(job))
        learned = start + result["timings"]["learn_s"]
        (episode,) = result["episodes"]
        metrics = {"steps": episode["steps"], "success": episode["success"],
                   "transitions": result["transitions"]}
        if "iterations" in result:
            metrics["iterations"] = result["iterations"]
            metrics["selected_iteration"] = result["selected_iteration"]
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


APPLICATION_ID = 0x44495641  # "DIVA": PRAGMA application_id of our databases
SCHEMA_VERSION = 1  # PRAGMA user_version: the `runs` table below
_COLUMNS = ("config_hash", "seed", "sweep", "method", "friction", "config", "metrics", "steps",
            "success", "wall_s", "versions", "finished_at")
_SQLITE_MAGIC = b"SQLite format 3\x00"


def _check_database_file(path, readonly: bool) -> Path:
    """The database path, checked before any work: a file (not in memory, not a folder),
    writable where results will be written, an SQLite file if it exists, not truncated."""
    text = os.fspath(path) if isinstance(path, (str, os.PathLike)) else None
    if not text:
        raise InvalidInputError(f"--db must be a file path, got {path!r}")
    if text == ":memory:" or text.startswith("file:"):
        raise InvalidInputError(f"--db must be a file on disk, got {text!r} (an in-memory or "
                                "URI database would lose the results)")
    target = Path(text)
    if readonly:
        if not target.exists():
            raise InvalidInputError(f"no results database at {text!r}; run `diva sweep` first")
        if not target.is_file():
            raise InvalidInputError(f"--db {text!r} is not a file")
    else:
        check_output_file("--db", target)
    if target.exists():
        with open(target, "rb") as file:
            head = file.read(100)
        size = target.stat().st_size
        if head and not head.startswith(_SQLITE_MAGIC):
            raise InvalidInputError(f"--db {text!r} is not an SQLite database")
        if head:
            page_size = int.from_bytes(head[16:18], "big")
            page_size = 65536 if page_size == 1 else page_size
            pages = int.from_bytes(head[28:32], "big")
            if len(head) < 100 or size < pages * page_size:
                raise InvalidInputError(f"--db {text!r} is a truncated SQLite file ({size} "
                                        f"bytes, its header says {pages * page_size})")
    return target


class ResultStore:
    """The SQLite file of finished runs, marked as ours (``PRAGMA application_id`` and
    ``user_version``); a database of anything else is refused, never written to.

    Args:
      path: the database file (created if missing, unless `readonly`).
      readonly: open for reading only (`report`): nothing is written, and no ``-wal`` /
        ``-shm`` files are left beside a database that had none.
    """

    def __init__(self, path: str | Path = DEFAULT_DB, readonly: bool = False):
        self.path = _check_database_file(path, readonly)
        self.readonly = readonly
        try:
            self.connection = self._connect()
            self._check_ours()
        except sqlite3.DatabaseError as error:
            raise InvalidInputError(f"--db {str(self.path)!r} is not a usable SQLite database "
                                    f"({error})") from None

    def _connect(self) -> sqlite3.Connection:
        if not self.readonly:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            connection = sqlite3.connect(self.path, timeout=60.0)
            connection.execute("PRAGMA busy_timeout=60000")
            return connection
        uri = "file:" + urllib.parse.quote(str(self.path.absolute())) + "?mode=ro"
        wal = Path(f"{self.path}-wal")
        with open(self.path, "rb") as file:
            header = file.read(20)
        if len(header) == 20 and header[18] == 2 and not wal.exists():
            # A WAL-mode file with no writer: reading it as immutable creates no -wal/-shm.
            uri += "&immutable=1"
        return sqlite3.connect(uri, uri=True, timeout=60.0)

    def _check_ours(self) -> None:
        connection = self.connection
        app_id = connection.execute("PRAGMA application_id").fetchone()[0]
        version = connection.execute("PRAGMA user_version").fetchone()[0]
        tables = sorted(name for (name,) in connection.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'"))
        columns = tuple(row[1] for row in connection.execute("PRAGMA table_info(runs)"))
        where = f"--db {str(self.path)!r}"
        if app_id == APPLICATION_ID:
            if version != SCHEMA_VERSION or columns != _COLUMNS:
                raise InvalidInputError(f"{where} is a diva-rl database of schema version "
                                        f"{version}; this diva-rl reads version {SCHEMA_VERSION}")
        elif app_id != 0 or (tables and (tables != ["runs"] or columns != _COLUMNS)):
            raise InvalidInputError(
                f"{where} is not a diva-rl results database (application_id {app_id}, tables "
                f"{tables}); refusing to use it")
        if self.readonly:
            return
        # Ours, new, or written before databases were marked: mark it, and prove it can be
        # written before any run starts.
        try:
            connection.execute("PRAGMA journal_mode=WAL")
            with connection:
                connection.execute(_SCHEMA)
                connection.execute(f"PRAGMA application_id={APPLICATION_ID}")
                connection.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
        except sqlite3.OperationalError as error:
            raise InvalidInputError(f"{where} cannot be written ({error})") from None

    def close(self) -> None:
        """Closes the connection."""
        self.connection.close()

    def finished(self) -> set[tuple[str, int]]:
        """The (configuration hash, seed) keys of the stored runs."""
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

    def rows(self, sweep: str | None = None, keys: bool = False) -> list[dict]:
        """The stored runs (of one sweep, if given), with their metrics and configurations
        (and with `keys`, their ``config_hash``)."""
        query = ("SELECT method, friction, seed, steps, success, metrics, config, config_hash "
                 "FROM runs")
        args: tuple = ()
        if sweep is not None:
            query += " WHERE sweep = ?"
            args = (sweep,)
        rows = []
        for m, f, s, st, ok, js, cfg, key in self.connection.execute(query, args):
            row = {"method": m, "friction": f, "seed": s, "steps": st, "success": bool(ok),
                   "metrics": json.loads(js), "config": json.loads(cfg)}
            if keys:
                row["config_hash"] = key
            rows.append(row)
        return rows

    def job_rows(self, jobs, sweep: str) -> list[dict]:
        """The stored row of each job of `sweep`, in the jobs' order (without its key);
        raises `InvalidInputError` if any is missing."""
        stored = {(row.pop("config_hash"), row["seed"]): row
                  for row in self.rows(sweep, keys=True)}
        found = [stored.get((job.config_hash(), job.seed)) for job in jobs]
        missing = sum(row is None for row in found)
        if missing:
            raise InvalidInputError(f"the database {str(self.path)!r} lacks {missing} of the "
                                    f"{len(found)} runs of sweep {sweep!r}")
        return found


def _local(jobs: list[Job], n_jobs: int) -> Iterator[tuple[Job, dict]]:
    from joblib import delayed

    def run(job):
        return job, job.run()

    yield from parallel((delayed(run)(job) for job in jobs), n_jobs, ordered=False)


def check_reachable(address: str, timeout: float = 5.0) -> None:
    """Raises `InvalidInputError` if nothing answers at a ``host:port`` (or
    ``ray://host:port``) Ray address within `timeout` seconds (Ray itself retries for
    minutes). Other forms (``auto``) are left to Ray."""
    target = address.removeprefix("ray://")
    host, sep, port = target.rpartition(":")
    if not sep or not port.isdigit():
        return
    try:
        socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout).close()
    except OSError as error:
        raise InvalidInputError(f"--address {address}: no Ray cluster answers there "
                                f"({error.strerror or error})") from None


def _runtime_env() -> dict | None:
    """Ships this diva-rl to a cluster's workers (Ray's ``py_modules``) when it is a
    regular install, one folder holding every subpackage; an editable install maps its
    subpackages to separate folders, so the nodes then need diva-rl installed."""
    import sys

    import diva
    import diva.tasks
    import diva.viz

    root = Path(diva.__file__).parent
    if all(Path(m.__file__).parent.parent == root for m in (diva.tasks, diva.viz)):
        return {"py_modules": [str(root)]}
    print("diva: editable install: the cluster's nodes need diva-rl installed "
          "(pip install diva-rl on each)", file=sys.stderr)
    return None


def _run(job) -> dict:
    return job.run()


def _ray(jobs: list[Job], address: str | None, n_jobs: int) -> Iterator[tuple[Job, dict]]:
    try:
        import ray
    except ImportError:
        raise InvalidInputError(
            "--backend ray needs Ray: pip install 'diva-rl[cluster]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False, runtime_env=_runtime_env())
        else:
            ray.init(num_cpus=None if n_jobs < 1 else n_jobs, include_dashboard=False,
                     log_to_driver=False)
    remote = ray.remote(_run)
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
    if backend == "ray" and address:
        check_reachable(address)  # before the store or any job: Ray would retry for minutes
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
