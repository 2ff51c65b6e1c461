import numpy as np

import diva
from diva import tasks
from diva.study.hill_car import HillCarConfig, run_hill_car


def test_learned_greedy_policy_reaches_the_goal_at_friction_001(utility_01):
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    episodes = diva.evaluate(env, diva.GreedyPolicy(env, utility_01), episodes=3, seed=0)
    assert all(e["success"] for e in episodes)
    assert all(e["steps"] < 400 for e in episodes)


def test_a_policy_that_only_pushes_forward_fails(utility_01):
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01, "time_limit": 9.0})
    (episode,) = diva.evaluate(env, lambda ts: 2, episodes=1, seed=0)
    assert not episode["success"] and episode["steps"] == 300


def test_same_seed_same_trajectory_and_utility():
    def run():
        env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
        sequences = diva.murphy_sequences(env, length=400)
        ranker = diva.RankSVM(gamma=1.0, n_pairs=500, random_state=3).fit(sequences)
        (episode,) = diva.evaluate(env, diva.GreedyPolicy(env, ranker), episodes=1, seed=11,
                                   record=True)
        return ranker.decision_function(sequences[0]), episode

    (u1, e1), (u2, e2) = run(), run()
    np.testing.assert_array_equal(u1, u2)
    np.testing.assert_array_equal(e1["states"], e2["states"])
    np.testing.assert_array_equal(e1["actions"], e2["actions"])
    assert e1["seed"] == 11 and len(e1["states"]) == e1["steps"] + 1


def test_run_hill_car_result_shape():
    result = run_hill_car(HillCarConfig(friction=0.01, mss_length=300, n_pairs=300,
                                        episodes=2, seed=1))
    assert set(result) >= {"config", "episodes", "summary"}
    assert [e["seed"] for e in result["episodes"]] == [1, 2]
    assert 0.0 <= result["summary"]["success_rate"] <= 1.0
    for episode in result["episodes"]:
        assert isinstance(episode["steps"], int) and isinstance(episode["success"], bool)
