"""The three presets behind one facade.

A preset is a config (a flat dataclass whose fields are its command's flags), a task, and
``run(config, seed=None, *, record=False, progress=False) -> (result, artifacts)``; one
recorder, `diva.viz.recording.record(path, result, artifacts)`, draws any of them. Every
result has the schema of `diva.study.pipeline.result`::

    {"task": "hill_car/reach_top" | "bicycle/balance" | "<domain>/<task>" | "<module:fn>",
     "config": {...the config's fields...},
     "episodes": [{"seed", "steps", "success", ...}],
     "summary": {"episodes", "success_rate", "median_steps", "mean_steps", ...},
     "timings": {"utility_s", "learn_s", "evaluate_s"},
     "utility": {"sequences", "states", "constraints", "support_vectors"} | None,
     "transitions": int,
     ...the method's records: "iterations", "selected_iteration", "drex", "pair_sampling"}

>>> from diva.study.presets import PRESETS
>>> hill = PRESETS["hill-car"]
>>> result, artifacts = hill.run(hill.config(friction=0.01, episodes=2), record=True)
>>> hill.record("hill.rrd", result, artifacts)  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path


@dataclasses.dataclass(frozen=True)
class Preset:
    """One study's preset: its command, config class and run.

    Attributes:
      name: the `diva` command that runs it (``hill-car``, ``bicycle``, ``suite``).
      config: the config class (every field a flag of the command).
      run: ``run(config, seed=None, *, record=False, progress=False) -> (result,
        artifacts)``: one run (`seed` replaces the config's; the bicycle's config has
        none, its default seed is 0); with `record`, the episodes keep their states.
    """

    name: str
    config: type
    run: Callable

    @staticmethod
    def record(path, result: dict, artifacts, **options) -> Path:
        """`diva.viz.recording.record`: the run's recording, written to `path`."""
        from diva.viz.recording import record

        return record(path, result, artifacts, **options)


def _presets() -> dict[str, Preset]:
    from diva.study.bicycle import BicycleConfig, bicycle_run
    from diva.study.hill_car import HillCarConfig, hill_car_run
    from diva.study.suite import SuiteConfig, suite_run

    return {p.name: p for p in (Preset("hill-car", HillCarConfig, hill_car_run),
                                Preset("bicycle", BicycleConfig, bicycle_run),
                                Preset("suite", SuiteConfig, suite_run))}


PRESETS: dict[str, Preset] = _presets()
