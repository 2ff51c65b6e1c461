import numpy as np
import pytest
from helpers import kendall_tau, monotone_sequences
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

import diva
from diva.fast_ranking import FastRankSVM


def test_orders_a_held_out_monotone_sequence():
    ranker = FastRankSVM(gamma=2.0, C=10.0, n_pairs=1000, n_components=100)
    ranker.fit(monotone_sequences(np.random.default_rng(0)))
    (held_out,) = monotone_sequences(np.random.default_rng(1), n=1, length=60)
    assert kendall_tau(ranker.decision_function(held_out), held_out[:, 0]) > 0.9


def test_matches_the_exact_ranker_on_a_small_problem():
    sequences = monotone_sequences(np.random.default_rng(2), n=6, length=50)
    exact = diva.RankSVM(gamma=2.0, C=10.0, n_pairs=1500).fit(sequences)
    fast = FastRankSVM(gamma=2.0, C=10.0, n_pairs=1500, n_components=200).fit(sequences)
    probe = np.concatenate(monotone_sequences(np.random.default_rng(3), n=2, length=50))
    assert kendall_tau(fast.decision_function(probe), exact.decision_function(probe)) > 0.95


def test_is_a_drop_in_for_rank_svm():
    sequences = monotone_sequences(np.random.default_rng(4))
    a = FastRankSVM(n_pairs=300, n_components=50, random_state=1).fit(sequences)
    b = clone(a).fit(sequences)
    probe = np.random.default_rng(5).uniform(size=(7, 2))
    np.testing.assert_array_equal(a.decision_function(probe), b.decision_function(probe))
    assert a.decision_function(probe[0]) == pytest.approx(a.decision_function(probe)[0])
    with pytest.raises(NotFittedError):
        FastRankSVM().decision_function(probe)
    # More constraints than the exact ranker's limit are fine.
    assert FastRankSVM(constraints="all", n_components=50).fit(
        [np.linspace(0, 1, 300)[::-1, None]]).n_constraints_ == 300 * 299 // 2


def test_fast_ranker_drives_the_bicycle_variant():
    from diva.study.bicycle import default_variant, run_once

    result = run_once(default_variant(model="randlov", ranker="fast", steps=500), seed=0)
    assert result["success"]


def test_fast_ranker_saves_loads_and_exposes_a_kernel_expansion(tmp_path):
    rng = np.random.default_rng(3)
    sequences = [np.cumsum(rng.normal(size=(30, 2)), axis=0) for _ in range(4)]
    fast = FastRankSVM(gamma=np.float32(2.0), n_components=40, n_pairs=np.int64(300))
    fast.fit(sequences)
    probe = rng.normal(size=(25, 2)) * 3
    fast.save(tmp_path / "fast.npz")
    loaded = FastRankSVM.load(tmp_path / "fast.npz")
    np.testing.assert_array_equal(loaded.decision_function(probe), fast.decision_function(probe))
    # The expansion over the landmarks is the same utility.
    z = fast.scaled_states(probe)
    sq = ((z[:, None, :] - fast.support_vectors_[None]) ** 2).sum(axis=2)
    np.testing.assert_allclose(np.exp(-2.0 * sq) @ fast.dual_coef_,
                               fast.decision_function(probe), rtol=1e-8, atol=1e-10)
    assert len(fast.dual_coef_) == 40


def test_decisions_are_the_nystroem_maps_bits_for_every_batch_shape():
    rng = np.random.default_rng(4)
    ranker = FastRankSVM(gamma=3.0, n_components=80).fit(monotone_sequences(rng))
    d = ranker.n_features_in_
    for n in (1, 2, 5, 10, 61, 300):
        states = rng.normal(size=(n, d))
        reference = ranker.feature_map_.transform(ranker._scaled(states)) @ ranker.coef_
        np.testing.assert_array_equal(ranker.decision_function(states), reference)
