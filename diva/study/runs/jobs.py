"""The store's jobs, each one independent run keyed by its configuration.

Every job is a `StoredJob`: a function's run keyed in the store by the hash of its
configuration (`config_hash`) and its seed. The friction sweep's (the paper's Fig. 2) is
``(method, friction, seed)`` (`sweep_job`): learn (DIVA: a utility from the one MSS,
sampled pairs seeded by `seed`; model-free DIVA: plus a Qutility; SARSA: a training budget
of episodes) and evaluate one episode from the valley start seeded by `seed`. The
experiments' rows are built in `diva.study.experiments.rows`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from collections.abc import Iterable

from diva.checks import check_int
from diva.errors import InvalidInputError
from diva.study import DIVA_METHODS, MAX_JOBS, MAX_RUNS, stored_fields

# The friction sweep's methods (the paper's Fig. 2): DIVA both ways, rank iteration, SARSA.
METHODS = (*DIVA_METHODS, "diva-iter", "sarsa")
# The generation (`diva.study.GENERATIONS`) of each hill-car method's first stored rows:
# the friction sweep's predate every entry; diva-iter's came after the ranker's choice.
HILL_CAR_BORN = {"diva": 0, "diva-mf": 0, "diva-iter": 2}
ITERATIONS = 3  # diva-iter: at most this many rank policy iterations (docs/rank_iteration.md)


def config_hash(config: dict) -> str:
    """The first 16 hex digits of the SHA-256 of a run's configuration (sorted JSON)."""
    text = json.dumps(config, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclasses.dataclass(frozen=True)
class StoredJob:
    """Any stored run: ``function(seed=seed, **params)`` keyed by ``{"task": task,
    **params}`` and the seed (the first `labels` params name the row in the key without
    being passed on). `function` (``"module:name"``, imported in the worker) returns
    the run's metrics, JSON-ready, with ``steps`` and ``success`` (the store's columns);
    its path is not in the key, so the function may move. Every job of the store and the
    backends is one: the friction sweep's (`sweep_job`), the experiments' (their rows)."""

    task: str
    function: str
    params: tuple[tuple[str, object], ...]
    seed: int = 0
    labels: int = 0  # the first `labels` params are in the key only, not passed on
    # The store's ``method`` and ``friction`` columns (not in the key: derived from it);
    # None: the task, and 0 (no hill car).
    columns: tuple[str, float] | None = None

    @property
    def method(self) -> str:
        """The store's ``method`` column: the sweep's method, or the task."""
        return self.task if self.columns is None else self.columns[0]

    @property
    def friction(self) -> float:
        """The store's ``friction`` column: the hill car's friction, or 0."""
        return 0.0 if self.columns is None else self.columns[1]

    def config(self) -> dict:
        """The full configuration of the run, without its seed."""
        return {"task": self.task, **dict(self.params)}

    def config_hash(self) -> str:
        """The store's key, with the seed: `config_hash` of `config`."""
        return config_hash(self.config())

    def run(self) -> dict:
        """Runs it; returns its metrics with the run's wall time."""
        import importlib

        module, name = self.function.split(":")
        start = time.perf_counter()
        metrics = getattr(importlib.import_module(module), name)(
            seed=self.seed, **dict(self.params[self.labels:]))
        return {**metrics, "wall_s": time.perf_counter() - start}


def leaf_changes(a, b, prefix: str = "") -> list[tuple[str, object, object]]:
    """The leaves (dict keys and list positions, dotted) where JSON values `a` and `b`
    differ, with both values."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [change for k in sorted(a.keys() | b.keys())
                for change in leaf_changes(a.get(k), b.get(k), f"{prefix}{k}.")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [change for i, (x, y) in enumerate(zip(a, b, strict=True))
                for change in leaf_changes(x, y, f"{prefix}{i}.")]
    return [] if a == b else [(prefix.rstrip("."), a, b)]


def run_results(metrics: dict) -> dict:
    """A run's results: every metric but the timings (those ending in ``_s``)."""
    return {k: v for k, v in metrics.items() if not k.endswith("_s")}


def result_changes(stored: dict, fresh: dict) -> list[tuple[str, object, object]]:
    """Where a rerun's metrics differ from its stored row's (`leaf_changes`, as
    ``(dotted name, stored, fresh)``): every metric but the timings, over the metrics the
    row holds (one a run reports since its row was stored is no difference). `fresh` as
    the store holds it, JSON."""
    stored = run_results(stored)
    return leaf_changes(stored, {k: v for k, v in run_results(fresh).items() if k in stored})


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
                  sarsa_episodes: int = 100) -> list[StoredJob]:
    """Every (friction, method, seed) job, seeds 0 .. runs - 1; the total is bounded
    (`MAX_JOBS`) before any job is built."""
    runs = check_int("runs", runs, 1, MAX_RUNS)
    sarsa_episodes = check_int("sarsa episodes", sarsa_episodes, 1, MAX_RUNS)
    frictions, methods = list(frictions), list(methods)
    total = len(frictions) * len(methods) * runs
    if total > MAX_JOBS:
        raise InvalidInputError(f"{len(frictions)} frictions x {len(methods)} methods x {runs} "
                                f"runs is {total:,} jobs, more than the {MAX_JOBS:,} allowed")
    return [sweep_job(method, friction, seed, sarsa_episodes)
            for friction in frictions for method in methods for seed in range(runs)]


def sweep_job(method: str, friction: float, seed: int, sarsa_episodes: int = 100) -> StoredJob:
    """One run of the friction sweep: `method` (diva, diva-mf, diva-iter, sarsa) at
    `friction` with `seed` (SARSA(λ) trained `sarsa_episodes` episodes), keyed by
    ``{"task": "hill_car/reach_top", **its config, "method", "friction"}``."""
    from diva.baselines import SarsaConfig

    if method == "sarsa":
        params = dataclasses.asdict(SarsaConfig(episodes=sarsa_episodes))
    else:
        params = stored_fields(hill_car_config(method, friction, seed), HILL_CAR_BORN[method])
        params.pop("seed")
    # The job's method last: diva-iter runs HillCarConfig's method "diva".
    params |= {"method": method, "friction": friction}
    return StoredJob("hill_car/reach_top", f"{__name__}:sweep_run", tuple(params.items()),
                     seed, columns=(method, friction))


def hill_car_config(method: str, friction: float, seed: int):
    """The `HillCarConfig` of a DIVA run of the sweep (``diva-iter``: model-based DIVA with
    up to `ITERATIONS` rank policy iterations), one evaluation episode from its seed."""
    from diva.study.hill_car import HillCarConfig

    if method == "diva-iter":
        return HillCarConfig(friction=friction, method="diva", iterations=ITERATIONS,
                             episodes=1, seed=seed)
    return HillCarConfig(friction=friction, method=method, episodes=1, seed=seed)


def sweep_run(seed: int, method: str, friction: float, **config) -> dict:
    """Runs one run of the sweep (a `sweep_job`'s function; `config` holds the rest of its
    key: SARSA(λ)'s ``episodes``); returns its metrics (JSON-ready)."""
    from diva import tasks
    from diva.baselines import SarsaConfig, SarsaLambda
    from diva.evaluation import evaluate
    from diva.study.hill_car import run_hill_car

    start = time.perf_counter()
    if method == "sarsa":
        env = tasks.load("hill_car", "reach_top", {"friction": friction})
        learner = SarsaLambda(env, SarsaConfig(episodes=config["episodes"]), seed=seed)
        learner.train()
        learned = time.perf_counter()
        (episode,) = evaluate(env, learner.policy, episodes=1, seed=seed)
        metrics = {"steps": episode["steps"], "success": episode["success"],
                   "transitions": learner.transitions,
                   "learning_curve": learner.learning_curve}
    else:
        result = run_hill_car(hill_car_config(method, friction, seed))
        learned = start + result["timings"]["learn_s"]
        (episode,) = result["episodes"]
        metrics = {"steps": episode["steps"], "success": episode["success"],
                   "transitions": result["transitions"]}
        if "iterations" in result:
            metrics["iterations"] = result["iterations"]
            metrics["selected_iteration"] = result["selected_iteration"]
    end = time.perf_counter()
    # The run's wall_s is `StoredJob.run`'s.
    metrics.update(learn_s=learned - start, evaluate_s=end - learned)
    return metrics

