import numpy as np
import pytest

import diva
from diva import tasks
from diva.baselines import SarsaConfig, SarsaLambda, TileCoder


def test_tile_coder_one_tile_per_tiling_and_coverage():
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], n_tilings=8, tiles=8, size=4096)
    points = np.random.default_rng(0).uniform(size=(2000, 2))
    indices = np.array([coder.indices(p) for p in points])
    assert indices.shape == (2000, 8)
    # Each tiling owns its own tiles, and a tiling's tiles are at most (8 + 1)^2.
    for k in range(8):
        assert len(set(indices[:, k])) <= 81
        assert set(indices[:, k]).isdisjoint(indices[:, (k + 1) % 8])
    assert np.all(indices < 4096) and coder.collisions == 0


def test_tile_coder_generalises_locally_and_clips_at_the_boundary():
    coder = TileCoder([-1.2, -2.1], [0.6, 2.1], n_tilings=8, tiles=8)
    a = set(coder.indices([-0.5, 0.0]))
    near = set(coder.indices([-0.5 + 0.01, 0.0]))
    far = set(coder.indices([0.4, 1.5]))
    assert len(a & near) >= 6 and not a & far
    # Outside the box counts as the boundary; the top edge is still a valid tile.
    np.testing.assert_array_equal(coder.indices([5.0, 9.0]), coder.indices([0.6, 2.1]))
    assert coder.cells([0.6, 2.1]).max() <= 8
    # Different actions never share tiles.
    assert not a & set(coder.indices([-0.5, 0.0], extra=1))


def test_tile_coder_hashes_when_the_table_is_full():
    coder = TileCoder([0.0], [1.0], n_tilings=4, tiles=50, size=16)
    for x in np.linspace(0, 1, 200):
        assert np.all(coder.indices([x]) < 16)
    assert coder.collisions > 0
    with pytest.raises(ValueError):
        TileCoder([1.0], [0.0])


def test_sarsa_learns_the_hill_car_on_a_fixed_seed():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.0})
    learner = SarsaLambda(env, SarsaConfig(episodes=15), seed=0).train()
    curve = learner.learning_curve
    assert len(curve) == 15 and learner.transitions == sum(curve)
    assert curve[0] == 1000  # the first episode wanders to the time limit
    assert np.mean(curve[-5:]) < 400  # it has learned to swing up
    (episode,) = diva.evaluate(env, learner.policy, episodes=1, seed=3)
    assert episode["success"]


def test_sarsa_is_deterministic_and_exposes_its_values():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    a = SarsaLambda(env, SarsaConfig(episodes=3), seed=1).train()
    b = SarsaLambda(env, SarsaConfig(episodes=3), seed=1).train()
    assert a.learning_curve == b.learning_curve
    np.testing.assert_array_equal(a.weights, b.weights)
    grid = a.value_grid(np.linspace(-1.2, 0.5, 5), np.linspace(-2, 2, 4))
    assert grid.shape == (4, 5) and np.all(grid <= 0.0)


def test_sarsa_raw_steps_learn_what_the_environment_step_does():
    learned = []
    for raw in (True, False):
        env = tasks.load("hill_car", "reach_top", {"friction": 0.02})
        learned.append(SarsaLambda(env, SarsaConfig(episodes=6), seed=4).train(raw=raw))
    assert learned[0].learning_curve == learned[1].learning_curve
    np.testing.assert_array_equal(learned[0].weights, learned[1].weights)
    assert learned[0].rng.random() == learned[1].rng.random()  # the same draws, too


def test_sarsa_learns_what_it_learned_before_the_speed_changes():
    # Recorded from the implementation before raw steps, the batched q-values and the
    # tie draw without rng.choice (commit c5ba55f): the stored sweep's SARSA rows rest
    # on these numbers staying put.
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    learner = SarsaLambda(env, SarsaConfig(episodes=8), seed=3).train()
    assert learner.learning_curve == [1000] * 7 + [558]
    assert float(learner.weights.sum()) == -11080.641380966501
    assert np.count_nonzero(learner.weights) == 1105


def test_sarsa_tie_draw_is_the_draw_rng_choice_makes():
    env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
    learner = SarsaLambda(env, SarsaConfig(episodes=1), seed=9)
    reference = np.random.default_rng(9)
    state = np.array([-0.5, 0.0])
    picks = set()
    for ties in ([0.0, 0.0, 0.0], [0.0, -1.0, 0.0], [-1.0, 0.0, -1.0]):
        learner.weights[learner.action_features(state)] = np.array(ties)[:, None] / 8
        for _ in range(50):
            best = np.flatnonzero(learner.q_values(state) == max(ties))
            expected = int(reference.choice(best))
            assert learner.act(state) == expected
            picks.add(expected)
    assert picks == {0, 1, 2}
