"""What rerun recording adds to a run.

    python benchmarks/recording_cost.py > docs/recording_cost.md
"""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rerun as rr
from page import header  # benchmarks/: the import path

from diva import tasks
from diva.study.hill_car import HillCarConfig, hill_car_run, run_hill_car
from diva.study.pipeline import Artifacts
from diva.viz.recording import PhaseGrid, decision_map, record


class _Utility:
    """A stand-in utility for the bicycle's slice of U."""

    @staticmethod
    def decision_function(states):
        return -np.abs(states).sum(axis=1)


def main():
    out = sys.stdout.write
    folder = Path(tempfile.mkdtemp())
    run_hill_car(HillCarConfig(friction=0.01, episodes=1))  # warm-up: imports, caches
    start = time.perf_counter()
    run_hill_car(HillCarConfig(friction=0.01))
    plain = time.perf_counter() - start
    start = time.perf_counter()
    result, artifacts = hill_car_run(HillCarConfig(friction=0.01), record=True)
    run = time.perf_counter() - start
    start = time.perf_counter()
    path = record(folder / "demo.rrd", result, artifacts)
    write = time.perf_counter() - start
    start = time.perf_counter()
    env_h = artifacts.env
    low, high = env_h.task.state_bounds()
    decision_map(env_h, artifacts.ranker,
                 PhaseGrid(low, [env_h.task.goal_position, high[1]], (60, 90)))
    decisions = time.perf_counter() - start

    env = tasks.load("bicycle", "balance")
    steps = 30000
    rng = np.random.default_rng(0)
    nbody = env.physics.model.nbody
    quaternions = rng.normal(size=(steps + 1, nbody, 4))
    quaternions /= np.linalg.norm(quaternions, axis=2, keepdims=True)
    poses = (rng.normal(size=(steps + 1, nbody, 3)), quaternions)
    episode = {"seed": 0, "states": rng.normal(size=(steps + 1, 4)),
               "actions": rng.integers(5, size=steps), "poses": poses}
    start = time.perf_counter()
    bike = record(folder / "bike.rrd", {"task": "bicycle/balance", "config": {}},
                  Artifacts(env, _Utility(), [], [episode], None))
    bike_write = time.perf_counter() - start

    out(header("What recording costs", "docs/recording_cost.md",
               f"rerun-sdk {rr.__version__}.")
        + "| run | without recording | with recording |\n|---|---|---|\n"
        f"| `diva demo` (hill car, 20 episodes) | {plain:.2f} s | {run:.2f} s run + "
        f"{write:.2f} s to write `{path.name}` ({path.stat().st_size / 1e3:.0f} kB), of which "
        f"{decisions:.2f} s compute the 60 x 90 decision map (5,400 look-ahead decisions) |\n"
        f"| bicycle, 30,000 steps of every body's pose + the model's geoms + 5 series + a "
        f"utility slice | - | "
        f"{bike_write:.2f} s to write ({bike.stat().st_size / 1e6:.1f} MB) |\n\n"
        "Capturing the poses during a MuJoCo episode adds one `mj_kinematics` per step "
        "(`diva.study.bicycle.body_poses`, with `diva bicycle --rrd`).\n")


if __name__ == "__main__":
    main()
