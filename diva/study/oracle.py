"""An optimal-control oracle for the hill car: value iteration on the MuJoCo model itself.

The (position, speed) box left of the goal is gridded; from every grid state each of the 3
actions is simulated for one control step by `mujoco.rollout` (all states in one batch,
over every core), exactly as the task steps. V*(s), the minimum number of control steps to
the goal, solves ``V(s) = min_a [1 + V(s'_a)]`` with ``V = 0`` past the goal and V between
grid states interpolated bilinearly; it is iterated to a fixed point and capped at the
1,000-step time limit (a state with V = 1,000 does not reach the goal in time). The
oracle's policy, ``argmin_a [1 + V*(tr(s, a))]`` on the true model, gives the optimal
steps from a start.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import time

import mujoco
import numpy as np
import scipy.sparse
from mujoco import rollout

from diva import tasks
from diva.checks import check_int
from diva.errors import InvalidInputError
from diva.lockstep import evaluate_policy
from diva.lookahead import GreedyPolicy

TIME_LIMIT = 1000  # control steps
ORACLE_VERSION = 1  # raised whenever `solve` or `optimal_episodes` would answer otherwise


@functools.lru_cache(maxsize=1)  # fixed for the process: its model, code and MuJoCo
def model_hash() -> str:
    """What the oracle's answers depend on besides the friction and the grid, as 16 hex
    digits: the hill car's MJCF, its control step and actions, the time limit, this
    module's version and MuJoCo's (a stored answer is reused only under the same hash)."""
    from diva.tasks.hill_car import get_model_and_assets

    env = tasks.load("hill_car", "reach_top")
    text = json.dumps({"mjcf": get_model_and_assets()[0], "dt": env.control_timestep(),
                       "actions": {name: [float(c) for c in control]
                                   for name, control in env.task.actions.items()},
                       "time_limit": TIME_LIMIT, "oracle": ORACLE_VERSION,
                       "mujoco": mujoco.__version__}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclasses.dataclass
class Oracle:
    """V* on a grid: ``values[j, i]`` at ``speeds[j]``, ``positions[i]`` (steps to go)."""

    positions: np.ndarray
    speeds: np.ndarray
    values: np.ndarray
    goal: float
    iterations: int
    seconds: float

    def value(self, states) -> np.ndarray:
        """V* at arbitrary states (bilinear; 0 past the goal; clipped to the grid box)."""
        states = np.atleast_2d(np.asarray(states, dtype=float))
        index, weight = _bilinear(self.positions, self.speeds, states)
        v = (self.values.ravel()[index] * weight).sum(axis=1)
        return np.where(states[:, 0] >= self.goal, 0.0, v)

    def utility(self, states) -> np.ndarray:
        """-V*: a utility for `GreedyPolicy` (higher is better)."""
        return -self.value(states)


def _bilinear(positions, speeds, states):
    fx = (states[:, 0] - positions[0]) / (positions[1] - positions[0])
    fv = (states[:, 1] - speeds[0]) / (speeds[1] - speeds[0])
    fx = np.clip(fx, 0.0, len(positions) - 1 - 1e-9)
    fv = np.clip(fv, 0.0, len(speeds) - 1 - 1e-9)
    i, j = np.floor(fx).astype(int), np.floor(fv).astype(int)
    wx, wv = fx - i, fv - j
    nx = len(positions)
    index = np.stack([j * nx + i, j * nx + i + 1, (j + 1) * nx + i, (j + 1) * nx + i + 1], 1)
    weight = np.stack([(1 - wx) * (1 - wv), wx * (1 - wv), (1 - wx) * wv, wx * wv], 1)
    return index, weight


def _follow_matrix(index: np.ndarray, weight: np.ndarray, n: int) -> scipy.sparse.csr_matrix:
    """The bilinear interpolation of `_bilinear`'s rows as a CSR matrix on n grid values,
    each row's four terms in their order: a CSR row sums ``w_k * v_k`` from 0 in stored
    order, so ``matrix @ v`` has the bits of ``(v[index] * weight).sum(axis=1)`` at a
    seventh of its cost (tests/test_oracle.py)."""
    return scipy.sparse.csr_matrix(
        (weight.ravel(), index.ravel(), np.arange(0, index.size + 1, 4)),
        shape=(len(index), n))


MAX_CELLS = 2_000_000  # grid cells (about 400 bytes each in the iteration: 0.8 GB)
_BYTES_PER_CELL = 400


def check_grid(n_positions, n_speeds) -> tuple[int, int]:
    """The grid size, if it is at least 3 x 3 and within `MAX_CELLS` (checked before
    any allocation)."""
    n_positions = check_int("grid positions", n_positions, 3)
    n_speeds = check_int("grid speeds", n_speeds, 3)
    cells = n_positions * n_speeds
    if cells > MAX_CELLS:
        raise InvalidInputError(
            f"grid {n_positions} x {n_speeds} is {cells:,} cells, about "
            f"{cells * _BYTES_PER_CELL / 2**30:.1f} GiB; at most {MAX_CELLS:,} cells allowed")
    return n_positions, n_speeds


def solve(friction: float, n_positions: int = 171, n_speeds: int = 141,
          max_iter: int = 5000, threads: int | None = None, progress: bool = False) -> Oracle:
    """Value iteration for the hill car at `friction` on an n_positions x n_speeds grid
    (with `progress`, its sweeps and their largest change on stderr)."""
    from tqdm.auto import tqdm

    n_positions, n_speeds = check_grid(n_positions, n_speeds)
    start = time.perf_counter()
    env = tasks.load("hill_car", "reach_top", {"friction": friction})
    env.reset()
    task = env.task
    low, high = task.state_bounds()
    positions = np.linspace(low[0], task.goal_position, n_positions)
    speeds = np.linspace(low[1], high[1], n_speeds)
    grid_x, grid_v = (a.ravel() for a in np.meshgrid(positions, speeds))
    next_states = _one_step(env, grid_x, grid_v, threads)  # (3, n, 2)
    n = len(grid_x)
    done = next_states[:, :, 0] >= task.goal_position  # reached the goal in this step
    index, weight = _bilinear(positions, speeds, next_states.reshape(-1, 2))
    follows = _follow_matrix(index, weight, n)
    values = np.zeros(n)
    iteration = 0
    bar = tqdm(desc=f"value iteration (friction {friction:g})", unit=" sweeps",
               disable=not progress)
    while iteration < max_iter:
        iteration += 1
        follow = (follows @ values).reshape(3, n)
        new = np.minimum(1.0 + np.where(done, 0.0, follow).min(axis=0), TIME_LIMIT)
        change = np.max(np.abs(new - values))
        values = new
        bar.update()
        if iteration % 50 == 0:
            bar.set_postfix(change=f"{change:.1e}")  # converged below 1e-9
        if change < 1e-9:
            break
    bar.close()
    return Oracle(positions, speeds, values.reshape(n_speeds, n_positions),
                  float(task.goal_position), iteration, time.perf_counter() - start)


def _one_step(env, x: np.ndarray, v: np.ndarray, threads: int | None) -> np.ndarray:
    """(position, speed) after one control step of each action from each state."""
    physics = env.physics
    model = physics.model.ptr
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(model, spec)
    # FULLPHYSICS layout for this model: time, qpos (x, z), qvel (dx, dz).
    initial = np.zeros((len(x), size))
    initial[:, 1] = x
    initial[:, 2] = physics.track_height(x)
    initial[:, 3] = v
    initial[:, 4] = physics.track_slope(x) * v
    n_sub_steps = round(env.control_timestep() / model.opt.timestep)
    data = [mujoco.MjData(model) for _ in range(threads or os.cpu_count() or 1)]
    out = np.empty((3, len(x), 2))
    for action, control in enumerate(env.task.actions.values()):
        controls = np.broadcast_to(control, (len(x), n_sub_steps, len(control))).copy()
        state, _ = rollout.rollout(model, data, initial, controls, nstep=n_sub_steps)
        out[action, :, 0] = state[:, -1, 1]
        out[action, :, 1] = state[:, -1, 3]
    return out


def optimal_episodes(oracle: Oracle, friction: float, episodes: int = 20,
                     seed: int = 0) -> list[dict]:
    """The oracle's greedy policy from the task's seeded valley starts (seeds as
    `diva.evaluate`: seed, seed + 1, ...)."""
    env = tasks.load("hill_car", "reach_top", {"friction": friction})
    goal = oracle.goal

    def utility(states):
        # Reaching the goal in the look-ahead step beats everything.
        return np.where(states[:, 0] >= goal, 1.0, oracle.utility(states))

    return evaluate_policy(env, GreedyPolicy(env, utility), episodes=episodes, seed=seed,
                           record=True)


def parse_grid(text: str) -> tuple[int, int]:
    """``"341x281"`` as (positions, speeds), checked (`check_grid`)."""
    try:
        n_positions, n_speeds = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise InvalidInputError(f"--grid must look like 341x281, got {text!r}") from None
    return check_grid(n_positions, n_speeds)


def oracle_run(friction: float, grid: tuple[int, int], episodes: int = 20, seed: int = 0,
               progress: bool = False) -> dict:
    """`diva oracle`'s result: the optimum solved on `grid`, then its greedy episodes from
    the seeded valley starts (``config``, ``episodes``, ``summary``)."""
    oracle = solve(friction, *grid, progress=progress)
    found = optimal_episodes(oracle, friction, episodes, seed)
    steps = [e["steps"] for e in found]
    return {"config": {"task": "hill_car/reach_top", "friction": friction,
                       "grid": list(grid), "seed": seed},
            "episodes": [{k: e[k] for k in ("seed", "steps", "success")} for e in found],
            "summary": {"success_rate": float(np.mean([e["success"] for e in found])),
                        "mean_steps": float(np.mean(steps)),
                        "median_steps": float(np.median(steps)),
                        "iterations": oracle.iterations, "solve_s": oracle.seconds}}
