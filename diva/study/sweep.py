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
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from diva.checks import check_int
from diva.errors import InvalidInputError
from diva.study import MAX_JOBS, MAX_RUNS, parallel
from diva.study import METHODS as DIVA_METHODS
from diva.study.store import DEFAULT_DB, ResultStore

METHODS = (*DIVA_METHODS, "diva-iter", "sarsa")
ITERATIONS = 3  # diva-iter: at most this many rank policy iterations (docs/rank_iteration.md)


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
    """A comma list of methods (diva, diva-mf, diva-iter, sarsa) -> the list, each once
    (a repeat names the same runs, as a repeated friction does); raises on unknown ones."""
    methods = [m.strip() for m in spec.split(",") if m.strip()]
    bad = [m for m in methods if m not in METHODS]
    if not methods or bad:
        raise InvalidInputError(f"methods must be a comma list of {METHODS}, got {spec!r}")
    return list(dict.fromkeys(methods))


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


def _local(jobs: list[Job], n_jobs: int) -> Iterator[tuple[Job, dict]]:
    from joblib import delayed

    def run(job):
        return job, job.run()

    yield from parallel((delayed(run)(job) for job in jobs), n_jobs, ordered=False)


_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])


def check_reachable(address: str, timeout: float = 5.0) -> None:
    """Raises `InvalidInputError` unless `address` is ``host:port`` or ``ray://host:port``
    and a gRPC server (Ray's GCS or its client server) answers there within `timeout`
    seconds: Ray itself retries a silent or foreign server for minutes. The check opens an
    HTTP/2 connection and waits for the server's SETTINGS frame, as every gRPC server sends
    one first."""
    target = address.removeprefix("ray://")
    host, sep, port = target.rpartition(":")
    host = host.removeprefix("[").removesuffix("]")  # [::1]:6379
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InvalidInputError(f"--address must be host:port or ray://host:port (the Ray "
                                f"head's GCS or client port), got {address!r}")
    where = f"--address {address}"
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as connection:
            connection.sendall(_HTTP2_PREFACE)
            frame = connection.recv(9)
    except TimeoutError:
        raise InvalidInputError(f"{where}: the server there does not answer as a Ray (gRPC) "
                                f"server within {timeout:g} s") from None
    except OSError as error:
        raise InvalidInputError(f"{where}: no Ray cluster answers there "
                                f"({error.strerror or error})") from None
    if len(frame) < 9 or frame[3] != 4:  # an HTTP/2 frame header of type SETTINGS
        raise InvalidInputError(f"{where}: the server there is not a Ray (gRPC) server")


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


# Ray serves its gRPC ports on every interface unless its node address is loopback, and it
# takes loopback only where its "clusters" switch is off (the default on macOS and
# Windows). A local instance serves this machine alone, so nothing of it should listen
# beyond: the switch is turned off while it starts (its processes inherit it).
_RAY_CLUSTER_SWITCH = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _init_local_ray(ray, n_jobs: int) -> None:
    """Starts a local Ray instance listening on loopback only, without its dashboard."""
    from ray._private import ray_constants

    previous = os.environ.get(_RAY_CLUSTER_SWITCH), ray_constants.ENABLE_RAY_CLUSTER
    os.environ[_RAY_CLUSTER_SWITCH] = "0"
    ray_constants.ENABLE_RAY_CLUSTER = False  # read when the node address is chosen
    try:
        ray.init(num_cpus=None if n_jobs < 1 else n_jobs, include_dashboard=False,
                 log_to_driver=False)
    finally:
        if previous[0] is None:
            os.environ.pop(_RAY_CLUSTER_SWITCH)
        else:
            os.environ[_RAY_CLUSTER_SWITCH] = previous[0]
        ray_constants.ENABLE_RAY_CLUSTER = previous[1]
    node = ray.util.get_node_ip_address()
    if node not in ("127.0.0.1", "::1"):
        ray.shutdown()
        raise InvalidInputError(f"the local Ray instance chose the node address {node}, "
                                "not loopback; refusing to run on it")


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
            _init_local_ray(ray, n_jobs)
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
              progress: bool = False, echo=None) -> dict:
    """Runs the jobs not yet in `db` and stores each as it finishes. Returns counts.
    `echo(line)`, if given, hears the start line, once the inputs have been checked."""
    if backend not in ("local", "ray"):
        raise InvalidInputError(f"backend must be 'local' or 'ray', got {backend!r}")
    if backend == "ray" and address:
        check_reachable(address)  # before the store or any job: Ray would retry for minutes
    store = ResultStore(db)
    try:
        done = store.finished()
        todo = [job for job in jobs if (job.config_hash(), job.seed) not in done]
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
