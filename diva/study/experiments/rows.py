"""The stored rows the experiments share: one run of a study config (a hill-car episode
block, one bicycle run, a suite task's episodes, the steering controller's episode), each
a `StoredJob` keyed by the run's whole config and its seed.

Every experiment builds its rows with `row_job`, so that the same config and seed is one row
of the store whichever page asked for it first (a page that needs another page's number
asks the store). `BORN` is the generation (`diva.study.GENERATIONS`) of these rows' first
keys: a field added to a study config later, declared ``since=`` a later generation, stays
out of the key while it is at its default, so the rows keep their keys.
"""

from __future__ import annotations

import dataclasses

from diva.study import stored_fields
from diva.study.runs.jobs import StoredJob

BORN = 11  # D-REX's rows (the first of these) were stored with generation 11's fields


def row_job(task: str, function: str, config, seed: int, born: int = BORN,
            label: tuple[tuple[str, object], ...] = (),
            extra: tuple[tuple[str, object], ...] = ()) -> StoredJob:
    """The stored row of ``function(seed, **extra, **config fields)`` (a function of this
    module, or ``"module:name"``), keyed by `task`, the config's stored fields as of
    generation `born` (without a ``seed`` field), the `label` fields (in the key, not
    passed on), the `extra` ones and `seed`."""
    fields = {k: v for k, v in stored_fields(config, born).items() if k != "seed"}
    where = function if ":" in function else f"{__name__}:{function}"
    return StoredJob(task, where, (*label, *extra, *fields.items()), seed, len(label))


def bicycle_job(config, seed: int, born: int = BORN,
                label: tuple[tuple[str, object], ...] = ()) -> StoredJob:
    """One `diva bicycle` run of `config` (a `BicycleConfig`) with `seed`."""
    return row_job("bicycle/balance", "bicycle_run", config, seed, born, label)


def stored_config(cls, fields: dict, **more):
    """The config `cls` of a stored row's fields (the store's JSON holds tuples as
    lists)."""
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()},
               **more)


def hill_car_row(seed: int, **fields) -> dict:
    """`diva hill-car` of the config `fields`: goals reached, median steps, transitions
    learned from, D-REX's record."""
    from diva.study.hill_car import HillCarConfig, run_hill_car

    return hill_car_metrics(run_hill_car(stored_config(HillCarConfig, fields, seed=seed)))


def hill_car_metrics(result: dict) -> dict:
    """A stored hill-car row's metrics from a `diva hill-car` result."""
    s = result["summary"]
    reached = round(s["success_rate"] * s["episodes"])
    return {"steps": int(s["median_steps"] or 0), "success": reached == s["episodes"],
            "reached": reached, "episodes": s["episodes"], "median_steps": s["median_steps"],
            "mean_steps": s["mean_steps"],
            "support_vectors": (result.get("utility") or {}).get("support_vectors"),
            "learn_s": result["timings"]["learn_s"],
            "evaluate_s": result["timings"]["evaluate_s"],
            "transitions": result["transitions"], "drex": result.get("drex")}


def bicycle_run(seed: int, **fields) -> dict:
    """One `diva bicycle` run of the config `fields` (`diva.study.bicycle.run_once`)."""
    from diva.study.bicycle import BicycleConfig, run_once

    return run_once(stored_config(BicycleConfig, fields), seed)


def suite_job(config) -> StoredJob:
    """The stored row of `diva suite` with `config` (a `SuiteConfig`, its own seed)."""
    return row_job("suite", "suite_row", config, config.seed)


def suite_row(seed: int, **fields) -> dict:
    """`diva suite` of the config `fields`: the return, goals reached and held, the median
    first step at the goal, the episodes' returns and control steps, transitions, the
    evaluation's wall clock, rank iteration's held-out scores and choice, D-REX's
    record."""
    from diva.study.suite import SuiteConfig, suite_run

    result, _ = suite_run(stored_config(SuiteConfig, fields, seed=seed))
    s = result["summary"]
    return {"steps": s["held"], "success": s["held"] == s["episodes"],
            "episodes": s["episodes"], "mean_return": s["mean_return"],
            "sd_return": s["sd_return"], "reached": s["reached"], "held": s["held"],
            "median_first_success": s["median_first_success"],
            "returns": [e["return"] for e in result["episodes"]],
            "control_steps": sum(e["steps"] for e in result["episodes"]),
            "evaluate_s": result["timings"]["evaluate_s"],
            "holdout_scores": [h["holdout_score"] for h in result.get("iterations", [])],
            "selected_iteration": result.get("selected_iteration"),
            "transitions": result.get("transitions", 0), "drex": result.get("drex")}


@dataclasses.dataclass(frozen=True)
class Steering:
    """The discrete steering controller's episode (`diva.baselines.discrete_steering`):
    the bicycle `model`, its initial tilt (rad) and the step limit."""

    model: str
    initial_tilt: float
    steps: int


def steering_job(model: str, initial_tilt: float, steps: int, seed: int) -> StoredJob:
    """The steering controller's episode from `initial_tilt` with `seed`."""
    return row_job("bicycle/steering", "steering_run", Steering(model, initial_tilt, steps), seed)


def steering_run(seed: int, model: str, initial_tilt: float, steps: int) -> dict:
    """Steps the discrete steering controller keeps the bicycle up from `initial_tilt`
    (handlebar and rates 0), the same 5 actions and noise as DIVA's runs."""
    from diva import tasks
    from diva.baselines import discrete_steering
    from diva.evaluation import evaluate
    from diva.tasks.randlov import RandlovBicycle

    state = [0.0, initial_tilt, 0.0, 0.0]
    if model == "mujoco":
        env = tasks.load("bicycle", "balance", {"random": seed, "initial_state": state,
                                                "time_limit": (steps + 0.5) * 0.01})
        (episode,) = evaluate(env, lambda _: discrete_steering(
            env.task.state_vector(env.physics)), episodes=1, seed=seed)
        held = min(episode["steps"], steps)
    else:
        bike = RandlovBicycle(seed=seed)
        bike.set_state(state)
        held = steps
        for n in range(steps):
            bike.act(discrete_steering(bike.state))
            if bike.fallen():
                held = n + 1
                break
    return {"steps": int(held), "success": held >= steps}
