import numpy as np
import pytest
from helpers import kendall_tau, monotone_sequences
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

import diva
from diva.ranking import sequence_pairs


def test_orders_a_held_out_monotone_sequence():
    rng = np.random.default_rng(0)
    ranker = diva.RankSVM(gamma=2.0, C=10.0, n_pairs=1000).fit(monotone_sequences(rng))
    (held_out,) = monotone_sequences(np.random.default_rng(1), n=1, length=60)
    utility = ranker.decision_function(held_out)
    assert kendall_tau(utility, held_out[:, 0]) > 0.9


def test_fit_pairs_learns_the_pair_direction():
    rng = np.random.default_rng(2)
    better = rng.uniform(0.5, 1.0, size=(50, 1))
    worse = better - rng.uniform(0.1, 0.5, size=(50, 1))
    ranker = diva.RankSVM(gamma=1.0, C=100.0).fit_pairs(better, worse)
    grid = np.linspace(0.0, 1.0, 11)[:, None]
    assert np.all(np.diff(ranker.decision_function(grid)) > 0)


def test_same_seed_same_utility_and_clone():
    sequences = monotone_sequences(np.random.default_rng(3))
    a = diva.RankSVM(n_pairs=300, random_state=5).fit(sequences)
    b = clone(a).fit(sequences)
    probe = np.random.default_rng(4).uniform(size=(20, 2))
    np.testing.assert_array_equal(a.decision_function(probe), b.decision_function(probe))
    assert b.get_params() == a.get_params()
    c = diva.RankSVM(n_pairs=300, random_state=6).fit(sequences)
    assert not np.array_equal(a.decision_function(probe), c.decision_function(probe))


def test_scaling_is_part_of_the_estimator():
    sequences = monotone_sequences(np.random.default_rng(5))
    scaled = [s * np.array([1000.0, 0.001]) + 7.0 for s in sequences]
    a = diva.RankSVM(n_pairs=300).fit(sequences)
    b = diva.RankSVM(n_pairs=300).fit(scaled)
    probe = np.random.default_rng(6).uniform(size=(10, 2))
    np.testing.assert_allclose(a.decision_function(probe),
                               b.decision_function(probe * np.array([1000.0, 0.001]) + 7.0),
                               rtol=1e-6, atol=1e-8)


def test_single_state_and_batch_agree():
    ranker = diva.RankSVM(n_pairs=200).fit(monotone_sequences(np.random.default_rng(7)))
    probe = np.array([[0.3, 0.2], [0.9, -0.1]])
    np.testing.assert_allclose(ranker.decision_function(probe[1]),
                               ranker.decision_function(probe)[1])


def test_not_fitted_and_bad_input():
    with pytest.raises(NotFittedError):
        diva.RankSVM().decision_function(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="at least 2"):
        diva.RankSVM().fit([np.zeros((1, 2))])
    with pytest.raises(ValueError, match="none"):
        diva.RankSVM().fit([])
    with pytest.raises(ValueError, match="NaN"):
        diva.RankSVM().fit([np.array([[0.0, 1.0], [np.nan, 0.0]])])
    with pytest.raises(ValueError, match="gamma"):
        diva.RankSVM(gamma=-1.0).fit([np.zeros((3, 2))])
    with pytest.raises(ValueError, match="constraints"):
        diva.RankSVM(constraints="every").fit([np.zeros((3, 2))])
    with pytest.raises(ValueError, match="is more than the exact RankSVM"):
        diva.RankSVM(constraints="all").fit([np.zeros((300, 2))])


def test_save_and_load_roundtrip_without_pickle(tmp_path):
    ranker = diva.RankSVM(n_pairs=200).fit(monotone_sequences(np.random.default_rng(8)))
    ranker.save(tmp_path / "u.npz")
    loaded = diva.RankSVM.load(tmp_path / "u.npz")
    probe = np.random.default_rng(9).uniform(size=(5, 2))
    np.testing.assert_array_equal(loaded.decision_function(probe),
                                  ranker.decision_function(probe))
    assert loaded.get_params() == ranker.get_params()


@pytest.mark.parametrize("constraints", ["consecutive", "all", "sampled"])
def test_pairs_stay_within_a_sequence_and_point_forward(constraints):
    lengths = [30, 5, 12]
    better, worse = sequence_pairs(lengths, constraints, n_pairs=100,
                                   rng=np.random.default_rng(0))
    owner = np.repeat(np.arange(len(lengths)), lengths)
    assert np.all(owner[better] == owner[worse])
    assert np.all(better < worse)
    expected = {"consecutive": sum(n - 1 for n in lengths),
                "all": sum(n * (n - 1) // 2 for n in lengths), "sampled": 100}[constraints]
    assert len(better) == expected
    assert len(set(zip(better.tolist(), worse.tolist(), strict=True))) == expected  # distinct


def test_sampled_pairs_cover_all_gaps_uniformly():
    better, worse = sequence_pairs([200], "sampled", n_pairs=5000,
                                   rng=np.random.default_rng(1))
    gaps = worse - better
    # For uniform pairs of 200 states the mean gap is (200 + 1) / 3 = 67.
    assert abs(gaps.mean() - 67.0) < 3.0


def test_set_params_after_fit_does_not_change_the_utility():
    rng = np.random.default_rng(0)
    sequences = [np.cumsum(rng.normal(size=(20, 2)), axis=0) for _ in range(3)]
    ranker = diva.RankSVM(gamma=np.float64(2.0), C=np.float32(1.0), n_pairs=np.int32(200))
    ranker.fit(sequences)
    probe = rng.normal(size=(10, 2))
    before = ranker.decision_function(probe)
    ranker.set_params(gamma=50.0)
    np.testing.assert_array_equal(ranker.decision_function(probe), before)
    assert ranker.gamma_ == 2.0
    with pytest.raises(ValueError, match="gamma"):
        diva.RankSVM(gamma=True).fit(sequences)


def test_score_is_the_pairwise_accuracy_and_kendall_tau_against_time():
    rng = np.random.default_rng(3)
    train, held_out = monotone_sequences(rng, n=4), monotone_sequences(rng, n=1)
    ranker = diva.RankSVM(gamma=1.0, n_pairs=300).fit(train)
    u = ranker.decision_function(held_out[0])
    tau = kendall_tau(-np.arange(len(u)), u)  # earlier states should score higher
    assert ranker.score(held_out) == pytest.approx((tau + 1) / 2)
    assert 0.9 < ranker.score(held_out) <= 1.0
    flat = diva.RankSVM(gamma=1.0, n_pairs=300).fit(train)
    flat.dual_coef_ = np.zeros_like(flat.dual_coef_)  # U constant: every pair a tie
    assert flat.score(held_out) == 0.5


def test_model_selection_over_a_list_of_sequences():
    from sklearn.model_selection import GridSearchCV, cross_val_score

    sequences = monotone_sequences(np.random.default_rng(4), n=6)
    search = GridSearchCV(diva.RankSVM(n_pairs=200), {"gamma": [0.01, 1.0, 10.0]}, cv=3)
    search.fit(sequences)
    means = search.cv_results_["mean_test_score"]
    assert search.best_score_ == means.max() and len(set(means)) == 3  # gamma matters
    held_out = monotone_sequences(np.random.default_rng(5), n=1)
    assert search.best_estimator_.score(held_out) > 0.95  # refitted on all six
    scores = cross_val_score(diva.FastRankSVM(n_pairs=200, n_components=20), sequences, cv=3)
    assert len(scores) == 3 and np.all(scores > 0.8)


# scikit-learn checks that cannot apply to a ranker over sequences, and why.
NOT_APPLICABLE = {
    # One state (d,) is scored as a scalar on purpose: a greedy policy scores one state.
    "check_fit2d_predict1d",
}


def _failed_checks(estimator) -> set[str]:
    from sklearn.utils import estimator_checks

    try:  # scikit-learn >= 1.6 reports every check
        results = estimator_checks.check_estimator(estimator, on_fail=None)
        return {r["check_name"] for r in results if r["status"] == "failed"}
    except TypeError:  # 1.5: generate the checks and run them
        failed = set()
        for est, check in estimator_checks.check_estimator(estimator, generate_only=True):
            try:
                check(est)
            except Exception:  # any failure of a check is its verdict
                failed.add(getattr(check, "func", check).__name__)
        return failed


@pytest.mark.filterwarnings("ignore")
@pytest.mark.parametrize("ranker", [diva.RankSVM(n_pairs=50),
                                    diva.FastRankSVM(n_pairs=50, n_components=10)],
                         ids=["exact", "fast"])
def test_scikit_learn_estimator_checks_pass_but_the_listed_ones(ranker):
    assert _failed_checks(ranker) <= NOT_APPLICABLE
