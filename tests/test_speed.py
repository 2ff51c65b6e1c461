"""The speed paths give the plain paths' results bit for bit (fixed seeds)."""

import dataclasses
import math

import numpy as np
import pytest

import diva
from diva import tasks
from diva.baselines import SarsaConfig, SarsaLambda
from diva.baselines.tiles import TileCoder


def _moved(env, action: int, steps: int):
    _, controls = diva.action_table(env)
    env.reset()
    for _ in range(steps):
        env.step(controls[action])


@pytest.mark.parametrize(("domain", "task", "hold"),
                         [("hill_car", "reach_top", 1), ("hill_car", "reach_top", 4),
                          ("bicycle", "balance", 5),
                          ("cartpole", "balance", 3)])  # a suite task, through its adapter
def test_batched_leaves_equal_the_walk(domain, task, hold):
    env = tasks.load(domain, task, {"random": 3})
    _moved(env, 1, 20)
    sim = diva.MuJoCoSimulator.from_env(env)
    batched = diva.LookAhead(sim, lambda s: s[:, 0], depth=1, hold=hold)
    walk = diva.LookAhead(sim, lambda s: s[:, 0], depth=1, hold=hold, batched=False)
    assert batched.batched and not walk.batched
    before = sim.new_buffer()
    sim.save(before)
    fast = batched.leaf_states().copy()
    after = sim.new_buffer()
    sim.save(after)
    np.testing.assert_array_equal(after, before)  # the root state is untouched
    np.testing.assert_array_equal(fast, walk.leaf_states())


def test_batched_leaves_without_a_state_vector_hook_read_qpos_qvel():
    env = tasks.load("hill_car", "reach_top", {"random": 0})
    _moved(env, 2, 10)
    _, controls = diva.action_table(env)
    sim = diva.MuJoCoSimulator(env.physics, controls, 15)  # no task: (qpos, qvel)
    leaves = diva.LookAhead(sim, lambda s: s[:, 0], hold=2).leaf_states().copy()
    walk = diva.LookAhead(sim, lambda s: s[:, 0], hold=2, batched=False).leaf_states()
    np.testing.assert_array_equal(leaves, walk)


def test_planning_through_the_task_or_deeper_keeps_the_walk():
    env = tasks.load("bicycle", "balance", {"random": 0})
    env.reset()
    noisy = diva.MuJoCoSimulator.from_env(env, through_task=True)
    assert not diva.LookAhead(noisy, lambda s: s[:, 0]).batched
    nominal = diva.MuJoCoSimulator.from_env(env)
    assert not diva.LookAhead(nominal, lambda s: s[:, 0], depth=2).batched


def test_batched_leaves_raise_on_divergence():
    env = tasks.load("hill_car", "reach_top", {"random": 0})
    env.reset()
    env.physics.data.qvel[0] = 1e300  # MuJoCo resets such a state while stepping
    sim = diva.MuJoCoSimulator.from_env(env)
    with pytest.raises(diva.PhysicsDivergenceError):
        diva.LookAhead(sim, lambda s: s[:, 0]).leaf_states()


def test_bicycle_state_vectors_equal_state_vector():
    env = tasks.load("bicycle", "balance", {"random": 1})
    _moved(env, 3, 60)
    physics, task = env.physics, env.task
    rows = [(physics.data.qpos.copy(), physics.data.qvel.copy(), task.state_vector(physics))]
    for _ in range(5):
        env.step(diva.action_table(env)[1][1])
        rows.append((physics.data.qpos.copy(), physics.data.qvel.copy(),
                     task.state_vector(physics)))
    qpos, qvel, expected = (np.array(column) for column in zip(*rows, strict=True))
    np.testing.assert_array_equal(task.state_vectors(physics, qpos, qvel), expected)


def test_greedy_episodes_agree_with_and_without_batching():
    from diva.study.bicycle import default_variant, learn

    # A short episode from a lean (the policy has to work): every decision compared.
    config = dataclasses.replace(default_variant("mujoco"), mss=10, n_pairs=300, steps=150,
                                 initial_tilt=math.radians(3.0))
    learned = learn(config, 0)
    env = learned.task.env
    runs = []
    for batched in (True, False):
        policy = diva.GreedyPolicy(env, learned.utility, depth=config.depth,
                                   hold=config.hold, batched=batched)
        (episode,) = diva.evaluate(env, policy, seed=4, record=True)
        runs.append(episode)
    np.testing.assert_array_equal(runs[0]["states"], runs[1]["states"])
    np.testing.assert_array_equal(runs[0]["actions"], runs[1]["actions"])


def test_sarsa_with_the_tile_cache_learns_the_same_weights():
    learned = []
    for cache in (True, False):
        env = tasks.load("hill_car", "reach_top", {"friction": 0.01})
        learner = SarsaLambda(env, SarsaConfig(episodes=3), seed=5)
        coder = learner.coder
        learner.coder = TileCoder(coder.low, coder.high, coder.n_tilings, coder.tiles,
                                  coder.size, cache=cache)
        learner.train()
        learned.append(learner)
    np.testing.assert_array_equal(learned[0].weights, learned[1].weights)
    assert learned[0].learning_curve == learned[1].learning_curve


def test_tile_cache_keeps_collision_slots():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 1, (300, 2))
    coders = [TileCoder([0, 0], [1, 1], n_tilings=4, tiles=8, size=64, cache=cache)
              for cache in (True, False)]
    for _ in range(2):  # the second pass is served from the cache
        for point in points:
            np.testing.assert_array_equal(coders[0].indices(point, 1),
                                          coders[1].indices(point, 1))


def test_in_place_kernel_and_pair_gram_equal_the_plain_formulas():
    from diva.ranking import RankSVM

    rng = np.random.default_rng(2)
    z = rng.uniform(size=(300, 3))
    ranker = RankSVM(gamma=7.0)
    ranker.gamma_ = 7.0
    sq = (z * z).sum(axis=1)[:, None] + (z * z).sum(axis=1)[None, :] - 2.0 * (z @ z.T)
    plain = np.exp(-ranker.gamma_ * np.maximum(sq, 0.0))
    k = ranker._kernel(z, z)
    np.testing.assert_array_equal(k, plain)
    b, w = rng.integers(300, size=(2, 500))
    pair = k[np.ix_(b, b)] - k[np.ix_(b, w)] - k[np.ix_(w, b)] + k[np.ix_(w, w)]
    np.testing.assert_array_equal(RankSVM._pair_gram(k, b, w),
                                  np.block([[pair, -pair], [-pair, pair]]))


@pytest.mark.parametrize("d", [2, 4])
def test_kernel_on_distinct_states_equals_the_kernel_on_every_row(d):
    # The exact ranker builds its kernel on the distinct states of the constraints (rank
    # iteration repeats each state ~4 times); the pair gram must keep its bits.
    from diva.ranking import RankSVM

    rng = np.random.default_rng(d)
    z = rng.uniform(size=(700, d))[rng.integers(700, size=2500)]
    ranker = RankSVM(gamma=7.0)
    ranker.gamma_ = 7.0
    distinct, row = np.unique(z, axis=0, return_inverse=True)
    row = row.reshape(-1)
    assert len(distinct) < len(z)
    # The two kernels are matrix products of different shapes: BLAS may round them
    # differently (OpenBLAS's AVX-512 kernels do, by ~1e-15), so they agree to rounding,
    # not in every bit. The gathered pair gram of one kernel keeps that kernel's bits.
    small, full = ranker._kernel(distinct, distinct), ranker._kernel(z, z)
    np.testing.assert_allclose(small[np.ix_(row, row)], full, rtol=1e-12, atol=1e-14)
    b, w = rng.integers(len(z), size=(2, 900))
    np.testing.assert_allclose(RankSVM._pair_gram(small, row[b], row[w]),
                               RankSVM._pair_gram(full, b, w), rtol=1e-12, atol=1e-13)
    np.testing.assert_array_equal(RankSVM._pair_gram(small, row[b], row[w]),
                                  RankSVM._pair_gram(small[np.ix_(row, row)], b, w))


@pytest.mark.parametrize("ranker", ["exact", "fast", "quadratic"])
def test_q_values_equal_the_checked_path_bit_for_bit(ranker):
    """`Qutility._raw_q` (each state scaled once, scored without the ranker's checks)
    against the plain path: every (state, action) row built by `_inputs` and passed to the
    ranker's `decision_function`."""
    from diva.qutility import Qutility, Transitions

    rng = np.random.default_rng(3)
    states = rng.normal(size=(400, 4))
    actions = rng.integers(5, size=400)
    after = states + 0.1 * rng.normal(size=(400, 4))
    q = Qutility(n_actions=5, n_pairs=300, kappa=0.3, ranker=ranker, action_scale=0.7,
                 features=(0, 1, 3)).fit(Transitions(states, actions, after),
                                        lambda x: -np.sum(np.asarray(x) ** 2, axis=-1))
    probe = rng.normal(size=(7, 4))
    plain = q.ranker_.decision_function(
        q._inputs(np.repeat(probe, 5, axis=0), np.tile(np.arange(5), 7))).reshape(7, 5)
    assert q._raw_q(probe).tobytes() == plain.tobytes()
    assert q._raw_q(probe[:1]).tobytes() == q.ranker_.decision_function(
        q._inputs(np.repeat(probe[:1], 5, axis=0), np.arange(5))).tobytes()


def test_the_svm_row_cache_size_leaves_the_fit_as_it_is(monkeypatch):
    """libsvm's row cache holds rows' values, not another arithmetic: a 1 MB cache (most
    rows recomputed from the gram) fits the same utility, bit for bit."""
    import diva.ranking

    rng = np.random.default_rng(5)
    walk = np.cumsum(rng.normal(size=(300, 3)), axis=0)
    fitted = []
    for megabytes in (diva.ranking._SVM_CACHE_MB, 1):
        monkeypatch.setattr(diva.ranking, "_SVM_CACHE_MB", megabytes)
        ranker = diva.RankSVM(gamma=1.0, C=10.0, n_pairs=1500).fit([walk])
        fitted.append((ranker.dual_coef_.tobytes(), ranker.support_vectors_.tobytes()))
    assert fitted[0] == fitted[1]
