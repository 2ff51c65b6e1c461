"""The one pipeline and its config sections: the presets keep their stored runs' keys, a
section reads back what the flat config holds, and a new task runs through the pipeline
with its parts only."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from diva.iteration import Run
from diva.study import pipeline
from diva.study.bicycle import BicycleConfig, default_variant
from diva.study.experiments import FULL
from diva.study.experiments.bicycle import bicycle_jobs
from diva.study.hill_car import HillCarConfig
from diva.study.runs.store import ResultStore
from diva.study.sections import Iteration, Planning, Ranking, preset, sections
from diva.study.suite import SuiteConfig

DOCS_STORE = Path(__file__).parent.parent / "docs" / "results.sqlite"


def test_every_documented_run_keeps_its_key_in_the_committed_store():
    # The store keys each run by its flat config's hash: a config restructuring that
    # changed one would make `diva reproduce` rerun (or orphan) the documented rows.
    jobs = FULL.sweep_jobs() + bicycle_jobs(FULL)
    store = ResultStore(DOCS_STORE, readonly=True)  # leaves no -wal/-shm beside it
    try:
        stored = store.finished()
    finally:
        store.close()
    missing = [job for job in jobs if (job.config_hash(), job.seed) not in stored]
    assert len(jobs) == 1290 and not missing, missing[:3]


def test_sections_read_back_the_flat_fields_with_each_presets_defaults():
    hill, suite, bike = HillCarConfig(gamma=3.0, depth=2), SuiteConfig(), default_variant("mujoco")
    assert hill.ranking == Ranking(gamma=3.0, C=10.0, n_pairs=2000, mirror=False)
    assert hill.planning == Planning(depth=2, hold=1)  # the hill car has no hold: one step
    assert not hasattr(hill, "hold") and not hasattr(hill, "event")
    assert suite.ranking.mirror and suite.planning.hold == 20
    assert suite.iteration == Iteration(iteration_steps=500)
    assert (bike.ranking.gamma, bike.ranking.n_pairs, bike.planning.hold) == (30.0, 2800, 5)
    assert BicycleConfig().ranking.constraints == "all"
    # A section field is an ordinary dataclass field: replace, asdict and the CLI see it.
    assert dataclasses.replace(bike, gamma=7.0).ranking.gamma == 7.0
    assert dataclasses.asdict(hill)["n_pairs"] == 2000


def test_a_section_field_cannot_be_declared_twice_nor_named_wrong():
    with pytest.raises(TypeError, match="no field 'gama'"):
        preset(Ranking, gama=1.0)

    with pytest.raises(TypeError, match="declared by the Ranking section"):
        @dataclasses.dataclass
        @sections(ranking=preset(Ranking))
        class Twice:
            gamma: float = 1.0


class _Line(pipeline.Task):
    """A task without dm_control: a point on a line, the goal at 0; the MSS walk away
    from it; greedy runs and episodes step ±0.1 by the utility."""

    def __init__(self, seed: int):
        self.seed = seed
        self.rng = np.random.default_rng(seed)

    def sequences(self):
        return [np.linspace(0, side * 1.0, 20)[:, None] for side in (-1, 1)]

    def _walk(self, utility, x: float, steps: int):
        states = [x]
        for _ in range(steps):
            x = max((x - 0.1, x + 0.1), key=lambda y: utility.decision_function([[y]])[0])
            states.append(x)
            if abs(x) < 0.05:
                return np.array(states)[:, None], True
        return np.array(states)[:, None], False

    def greedy_runs(self, utility, count, seed, start):
        return [Run(*self._walk(utility, np.random.default_rng(s).uniform(-1, 1), 30))
                for s in range(seed, seed + count)]

    def policy(self, utility, qutility, planning):
        return utility

    def episodes(self, policy, record, progress):
        return [{"reached": self._walk(policy, x, 30)[1]} for x in (-0.85, 0.35, 0.95)]


def test_a_new_task_runs_the_whole_pipeline_with_its_parts_only():
    out = pipeline.run(_Line(0), method="diva", ranking=Ranking(gamma=1.0, n_pairs=200),
                       planning=Planning(), iteration=Iteration(iterations=1,
                                                                iteration_runs=2, holdout=2))
    assert [e["reached"] for e in out.episodes] == [True, True, True]
    assert out.learned.history is not None and len(out.learned.history) >= 2
    assert out.transitions == out.learned.record["transitions"] >= 38
    # Same seed, same utility.
    again = pipeline.learn(_Line(0), Ranking(gamma=1.0, n_pairs=200))
    grid = np.linspace(-1, 1, 9)[:, None]
    first = pipeline.learn(_Line(0), Ranking(gamma=1.0, n_pairs=200))
    assert np.array_equal(first.utility.decision_function(grid),
                          again.utility.decision_function(grid))


def test_an_unknown_method_is_refused_not_run_as_a_yardstick():
    from diva.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="method must be one of"):
        pipeline.run(_Line(0), method="divaa", ranking=Ranking(), planning=Planning())


def test_a_field_added_later_is_kept_out_of_the_key_only_while_its_generation_is_at_default():
    from diva.study import config_field, stored_fields

    @dataclasses.dataclass
    class Config:
        a: int = config_field(1, "old")
        b: int = config_field(2, "added by generation 1", since=1)
        c: int = config_field(3, "added by generation 1 too", since=1)
        d: int = config_field(4, "added by generation 3", since=3)

    assert stored_fields(Config(), born=0) == {"a": 1}
    # One field of a generation off its default keeps the whole generation in the key.
    assert stored_fields(Config(b=5), born=0) == {"a": 1, "b": 5, "c": 3}
    # A job kind born at generation 1 always keys b and c; d still only when set.
    assert stored_fields(Config(), born=1) == {"a": 1, "b": 2, "c": 3}
    assert stored_fields(Config(d=0), born=1) == {"a": 1, "b": 2, "c": 3, "d": 0}
    with pytest.raises(TypeError, match="no generation"):
        config_field(0, "x", since=99)


def test_every_preset_returns_one_result_schema_and_the_row_it_stores():
    import json

    from diva.study.bicycle import run_once
    from diva.study.presets import PRESETS

    small = {"hill-car": {"friction": 0.01, "mss_length": 300, "n_pairs": 300, "episodes": 2},
             "bicycle": {"model": "randlov", "steps": 200, "mss": 5},
             "suite": {"domain": "pendulum", "task": "swingup", "method": "random",
                       "episodes": 2}}
    for name, one in PRESETS.items():
        result, artifacts = one.run(one.config(**small[name]), seed=3)
        assert tuple(result)[:len(pipeline.RESULT_KEYS)] == pipeline.RESULT_KEYS, name
        assert result["episodes"][0]["seed"] == 3, name
        assert (len(artifacts.episodes) == len(result["episodes"])
                == result["summary"]["episodes"]), name
        assert (result["utility"] is None) == (artifacts.ranker is None), name
        json.dumps(result)
    assert result["task"] == "pendulum/swingup" and result["transitions"] == 0
    # The bicycle's stored row is the same run: the same steps, the same utility's size.
    config = BicycleConfig(model="randlov", steps=200, mss=5)
    result, _ = PRESETS["bicycle"].run(config, seed=4)
    row = run_once(config, 4)
    assert row["steps"] == result["episodes"][0]["steps"]
    assert row["mss_states"] == result["utility"]["states"] == 25
    assert row["transitions"] == result["transitions"]
