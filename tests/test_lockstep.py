"""Episodes in lockstep (`diva.lockstep`) against the one-at-a-time path they replace."""

import numpy as np
import pytest

import diva
from diva import lockstep, tasks
from diva.features import FeatureUtility
from diva.lockstep import copy_environment, evaluate_lockstep, grouped_scorer
from diva.simulator import LeafRollout, MuJoCoSimulator


@pytest.fixture(scope="module")
def hill_car():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01, "random": 0})
    ranker = diva.RankSVM(gamma=1.0, C=10.0, n_pairs=500).fit(
        diva.murphy_sequences(env, n=1, length=400))
    return env, ranker


def _same_episodes(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert x.keys() == y.keys()
        for key in x:
            if isinstance(x[key], np.ndarray):
                np.testing.assert_array_equal(x[key], y[key])
            else:
                assert x[key] == y[key], key


@pytest.mark.parametrize("starts", [None, "random"])
def test_lockstep_episodes_equal_the_sequential_ones(hill_car, starts, monkeypatch):
    env, ranker = hill_car
    monkeypatch.setattr(lockstep, "LOCKSTEP_BATCH", 3)  # 5 episodes: batches of 3 and 2
    plain = diva.evaluate(env, diva.GreedyPolicy(env, ranker), episodes=5, seed=11,
                          record=True, starts=starts)
    together = evaluate_lockstep(env, ranker, episodes=5, seed=11, record=True,
                                 starts=starts)
    _same_episodes(plain, together)
    assert len({e["steps"] for e in plain}) > 1  # the episodes end at different steps
    assert any(e["success"] for e in plain)


def test_lockstep_with_a_plain_callable_and_a_held_look_ahead(hill_car):
    env, ranker = hill_car
    feature = FeatureUtility(ranker, [0, 1])

    def energy(states):  # a callable utility: scored group by group
        return 0.5 * states[:, 1] ** 2 + 0.0025 * np.sin(3 * states[:, 0])

    for utility in (feature, energy):
        plain = diva.evaluate(env, diva.GreedyPolicy(env, utility, hold=2), episodes=3,
                              seed=4, record=True)
        _same_episodes(plain, evaluate_lockstep(env, utility, episodes=3, seed=4, hold=2,
                                                record=True))


@pytest.mark.parametrize("domain, task", [("hill_car", "reach_top"), ("bicycle", "balance")])
def test_leaf_rollout_of_several_simulators_equals_each_ones_held_leaves(domain, task):
    envs = [tasks.load(domain, task) for _ in range(4)]
    rng = np.random.default_rng(3)
    simulators = []
    for env in envs:
        env.reset()
        env.task.set_state(env.physics, env.task.random_state(rng))
        simulators.append(MuJoCoSimulator.from_env(env))
    together = LeafRollout(simulators[0], hold=3, capacity=4)
    for count in (4, 2):  # the live episodes shrink: a prefix of the arrays
        leaves = together(simulators[:count])
        alone = np.concatenate([s.held_leaves(3) for s in simulators[:count]])
        np.testing.assert_array_equal(leaves, alone)
        assert len({row.tobytes() for row in leaves}) == len(leaves)  # all states differ
    with pytest.raises(diva.InvalidInputError):
        together(simulators + simulators[:1])


@pytest.mark.parametrize("d, size", [(2, 3), (5, 1), (5, 7)])
def test_grouped_utility_is_each_groups_own_utility(d, size):
    rng = np.random.default_rng(d)
    ranker = diva.RankSVM(gamma=0.5, C=1.0, n_pairs=300).fit(
        [np.cumsum(rng.normal(size=(40, d)), axis=0) for _ in range(3)])
    states = rng.normal(size=(size * 11, d))
    alone = np.concatenate([ranker.decision_function(states[i:i + size])
                            for i in range(0, len(states), size)])
    np.testing.assert_array_equal(grouped_scorer(ranker)(states, size), alone)
    with pytest.raises(diva.InvalidInputError):
        ranker.grouped_decision_function(states[:size + 1], size) if size > 1 else \
            ranker.grouped_decision_function(states, 0)


def test_environment_copies_step_as_the_original():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    twin = copy_environment(env)
    assert twin.physics.legacy_step is env.physics.legacy_step is False
    for e in (env, twin):
        e.task.random.seed(2)
        e.reset()
    for _ in range(30):
        a, b = env.step([1.0]), twin.step([1.0])
        assert a.observation == b.observation and a.reward == b.reward
