"""The D-REX baseline: its snippet pairs respect the noise ranking, its reward orders
less noisy rollouts above noisier ones on held-out rollouts, its loss's gradient is
right, and the planners sum it as a hand computation does."""

import itertools

import numpy as np
import pytest
from scipy.optimize import check_grad

from diva import tasks
from diva.baselines.drex import (
    ClonedPolicy,
    NoisyPolicy,
    TrexReward,
    learn_reward,
    snippet_pairs,
)
from diva.baselines.pump import EnergyPump
from diva.baselines.yardsticks import RewardPlanner
from diva.errors import InvalidInputError
from diva.evaluation import evaluate
from diva.fast_ranking import FastRankSVM
from diva.planning import SamplingPlanner
from diva.simulator import MuJoCoSimulator


def _hill_car(friction=0.01, seed=0):
    return tasks.load("hill_car", "reach_top", {"friction": friction, "random": seed})


def test_snippet_pairs_put_the_less_noisy_snippet_first_and_no_earlier():
    rng = np.random.default_rng(0)
    lengths = [30, 12, 50, 8, 40, 25]
    levels = [0.02, 0.02, 0.5, 0.5, 1.0, 1.0]
    better, worse = snippet_pairs(lengths, levels, 400, 10, rng)
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    owner = np.repeat(np.arange(len(lengths)), lengths)
    for b, w in zip(better, worse, strict=True):
        i, j = owner[b[0]], owner[w[0]]
        assert owner[b].tolist() == [i] * len(b) and owner[w].tolist() == [j] * len(w)
        assert levels[i] < levels[j]  # the less noisy rollout is the better one
        start_b, start_w = b[0] - offsets[i], w[0] - offsets[j]
        assert start_b >= start_w  # ... and its snippet starts no earlier
        size = min(10, lengths[i], lengths[j])
        assert np.array_equal(np.diff(b[:size]), np.ones(size - 1))  # consecutive states
        assert np.all(b[size:] == b[size - 1]) and np.all(w[size:] == w[size - 1])
    assert {len(set(owner[better[:, 0]])), len(set(owner[worse[:, 0]]))} >= {4}
    with pytest.raises(InvalidInputError, match="two noise levels"):
        snippet_pairs([10, 10], [0.5, 0.5], 3, 5, rng)


def test_trex_loss_gradient_matches_finite_differences():
    rng = np.random.default_rng(1)
    states = rng.normal(size=(40, 2))
    better, worse = snippet_pairs([10, 10, 10, 10], [0.0, 0.0, 1.0, 1.0], 30, 5, rng)
    reward = TrexReward(gamma=1.0, C=3.0, n_components=15, max_iter=1)
    captured = {}

    def spy(fun, x0, jac, method, options):  # the objective, as L-BFGS gets it
        captured["fun"] = fun
        from scipy.optimize import minimize

        return minimize(fun, x0, jac=jac, method=method, options=options)

    import diva.baselines.drex as drex_module

    original = drex_module.minimize
    drex_module.minimize = spy
    try:
        reward.fit_snippets(states, better, worse)
    finally:
        drex_module.minimize = original
    fun = captured["fun"]
    v = rng.normal(size=reward.coef_.shape)
    assert check_grad(lambda x: fun(x)[0], lambda x: fun(x)[1], v) < 1e-5 * (
        1 + np.linalg.norm(fun(v)[1]))


def test_learned_reward_orders_less_noisy_rollouts_above_noisier_ones_held_out():
    env = _hill_car()
    found = learn_reward(env, EnergyPump(env), demonstrations=2, rollouts=2,
                         noise=(0.02, 0.5, 1.0), snippet=20, pairs=300, seed=4)
    assert found.record()["train_accuracy"] > 0.9
    assert found.transitions == sum(e["steps"] for e in found.demonstrations + found.rollouts)
    # Held out: fresh rollouts of the same clone on other episode seeds.
    clone = ClonedPolicy(env, np.concatenate([e["states"][:-1] for e in found.demonstrations]),
                         np.concatenate([e["actions"] for e in found.demonstrations]))
    held, levels = [], []
    for k, epsilon in enumerate((0.02, 1.0)):
        done = evaluate(env, NoisyPolicy(env, clone, epsilon, seed=99 + k), episodes=3,
                        seed=10_000 + 10 * k, record=True)
        held += [e["states"] for e in done]
        levels += [epsilon] * len(done)
    better, worse = snippet_pairs([len(s) for s in held], levels, 200, 20,
                                  np.random.default_rng(5))
    assert found.reward.snippet_accuracy(np.concatenate(held), better, worse) > 0.8
    mean = [np.mean(found.utility.decision_function(s)) for s in held]
    assert min(mean[:3]) > max(mean[3:])  # every near-clean rollout above every random one


def test_noisy_policy_is_the_policy_at_zero_noise_and_uniform_at_one():
    env = _hill_car()
    env.reset()
    pump = EnergyPump(env)
    clean = NoisyPolicy(env, pump, 0.0, seed=3)
    assert all(clean() == pump() for _ in range(50))
    noisy = NoisyPolicy(env, pump, 1.0, seed=3)
    noisy.reset(7)
    draws = [noisy() for _ in range(300)]
    assert set(draws) == {0, 1, 2}
    again = NoisyPolicy(env, pump, 1.0, seed=3)
    again.reset(7)
    assert [again() for _ in range(300)] == draws  # the same seeds, the same draws


def test_cloned_policy_takes_the_nearest_demonstrations_action():
    env = _hill_car()
    env.reset()
    states = np.array([[-1.0, 0.0], [0.0, 0.0], [0.5, 1.0]])
    clone = ClonedPolicy(env, states, np.array([0, 2, 1]), k=1)
    assert [clone.act(s) for s in ([-0.9, 0.1], [0.1, -0.1], [0.4, 0.9])] == [0, 2, 1]
    continuous = ClonedPolicy(env, states, np.array([[-1.0], [0.0], [1.0]]), k=2)
    assert continuous.act([-0.6, 0.0]) == pytest.approx([-0.5])


def _fitted_reward():
    rng = np.random.default_rng(2)
    states = rng.uniform([-1.2, -0.07], [0.6, 0.07], size=(60, 2))
    better, worse = snippet_pairs([20, 20, 20], [0.0, 0.5, 1.0], 50, 5, rng)
    return TrexReward(gamma=1.0, n_components=20).fit_snippets(states, better, worse)


def test_reward_planner_over_the_learned_reward_is_the_sum_along_a_fixed_plan():
    reward = _fitted_reward()
    env = _hill_car()
    env.reset()
    planner = RewardPlanner(env, depth=2, hold=3, reward=reward)
    values = planner.sequence_returns()
    sim = MuJoCoSimulator.from_env(env)
    root = sim.new_buffer()
    sim.save(root)
    for index, plan in enumerate(itertools.product(range(3), repeat=2)):
        sim.restore(root)
        total = 0.0
        for action in plan:
            for _ in range(3):
                sim.step(action)
                total += reward.decision_function(sim.state_vector())
        assert values[index] == pytest.approx(total, rel=1e-12, abs=1e-12)
    sim.restore(root)


def test_sampling_planner_sum_objective_sums_the_reward_of_every_control_step():
    env = tasks.load("cartpole", "swingup", task_kwargs={"random": 0})
    env.reset()

    def reward(states):
        return -np.abs(np.asarray(states)).sum(axis=1)

    planner = SamplingPlanner(env, reward, horizon=6, knots=2, samples=3, objective="sum",
                              nthread=0)
    plans = np.random.default_rng(0).uniform(-1, 1, size=(3, 2, 1))
    states = planner.rollout(plans)
    expected = [reward(planner.state_vectors(states[i])).sum() for i in range(3)]
    assert np.allclose(planner.scores(plans), expected, rtol=1e-12)


def test_fast_ranker_groups_score_as_each_group_alone():
    rng = np.random.default_rng(0)
    ranker = FastRankSVM(n_components=30).fit([rng.normal(size=(40, 2))])
    leaves = rng.normal(size=(12, 2))
    grouped = ranker.grouped_decision_function(leaves, 3)
    alone = np.concatenate([ranker.decision_function(leaves[i:i + 3]) for i in range(0, 12, 3)])
    assert np.array_equal(grouped, alone)
    with pytest.raises(InvalidInputError, match="multiple of 5"):
        ranker.grouped_decision_function(leaves, 5)


def test_hill_car_drex_and_the_fast_ranker_run_through_the_lockstep_episodes():
    from diva.study.hill_car import HillCarConfig, run_hill_car

    fast = run_hill_car(HillCarConfig(ranker="fast", mss_length=200, episodes=2))
    assert fast["summary"]["episodes"] == 2  # it crashed in the lockstep evaluation
    drex = run_hill_car(HillCarConfig(method="drex", episodes=2, drex_demos=1,
                                      drex_rollouts=1, drex_pairs=100))
    assert drex["transitions"] == drex["drex"]["transitions"] > 0
    assert [level["epsilon"] for level in drex["drex"]["levels"]] == [0.02, 0.25, 0.5, 0.75,
                                                                     1.0]
    assert drex["utility"]["constraints"] == 100
