import numpy as np
import pytest

import diva
from diva import tasks
from diva.study import oracle


@pytest.fixture(scope="module")
def coarse():
    return oracle.solve(0.01, 86, 71)


def brute_force_steps(state, depth):
    """Minimum control steps to the goal over every action sequence up to `depth`."""
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    env.task.set_state(env.physics, state)
    sim = diva.MuJoCoSimulator.from_env(env)
    buffers = [sim.new_buffer() for _ in range(depth + 1)]
    sim.save(buffers[0])
    best = [np.inf]

    def search(level):
        if level >= depth or level + 1 >= best[0]:
            return
        for action in range(3):
            sim.restore(buffers[level])
            sim.step(action)
            if env.physics.track_position() >= 0.5:
                best[0] = min(best[0], level + 1)
                continue
            sim.save(buffers[level + 1])
            search(level + 1)

    search(0)
    return best[0]


def oracle_steps(solved, state, limit=50):
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01, "initial_state": state})
    goal = solved.goal
    policy = diva.GreedyPolicy(
        env, lambda s: np.where(s[:, 0] >= goal, 1.0, solved.utility(s)))
    (episode,) = diva.evaluate(env, policy, episodes=1)
    return episode["steps"]


@pytest.mark.parametrize("state", [(0.35, 1.0), (0.2, 1.4), (0.45, 0.3), (0.25, 1.2), (0.4, 0.6)])
def test_oracle_agrees_with_brute_force_search(coarse, state):
    exact = brute_force_steps(state, depth=8)
    assert np.isfinite(exact)
    assert oracle_steps(coarse, state) == exact
    # V* itself is within a step of it (interpolation on the coarse grid).
    assert abs(coarse.value(np.array(state))[0] - exact) <= 1.0


def test_oracle_values_are_sane(coarse):
    assert coarse.values.min() >= 1.0 and coarse.values.max() <= oracle.TIME_LIMIT
    assert coarse.value(np.array([0.55, 0.0]))[0] == 0.0  # past the goal
    # From the valley floor at rest it takes a swing: far more than from near the goal.
    assert coarse.value(np.array([-0.52, 0.0]))[0] > 80
    with pytest.raises(ValueError, match="grid"):
        oracle.solve(0.01, 2, 10)


def test_follow_matrix_has_the_bits_of_the_gathered_interpolation():
    # Value iteration's sparse product must give what the plain gather gave, bit for bit:
    # stored oracle answers are reused under the same model hash.
    rng = np.random.default_rng(3)
    positions, speeds = np.linspace(-1.2, 0.5, 41), np.linspace(-1.5, 1.5, 31)
    states = np.column_stack([rng.uniform(-1.3, 0.6, 5000), rng.uniform(-1.6, 1.6, 5000)])
    index, weight = oracle._bilinear(positions, speeds, states)
    values = rng.uniform(0, 1000, 41 * 31)
    follows = oracle._follow_matrix(index, weight, len(values))
    np.testing.assert_array_equal(follows @ values, (values[index] * weight).sum(axis=1))
