"""Rank policy iteration: the constraints it reads from runs, its accounting, its effect."""

import numpy as np
import pytest

from diva.errors import InvalidInputError
from diva.iteration import (
    Iterate,
    Run,
    best_iterate,
    improvement_pairs,
    merit_bounds,
    rank_iteration,
    stopped,
)


def _line_run(n, offset=0.0, event=True):
    """A run whose state's first coordinate is its step index (plus `offset`)."""
    t = np.arange(n + 1, dtype=float)
    return Run(np.stack([t + offset, np.sin(t / 10)], axis=1), event)


def _pairs(runs, kind, **kwargs):
    settings = {"local_pairs": 400, "global_pairs": 400, "margin": 2, "max_states": None}
    settings.update(kwargs)
    return improvement_pairs(runs, kind, np.random.default_rng(0), **settings)


def test_a_successful_run_orders_its_later_states_above_its_earlier_ones():
    better, worse, stats = _pairs([_line_run(40)], "goal", kappa=0.2)
    assert stats["local_pairs"] > 0 and stats["global_pairs"] > 0
    assert len(better) == stats["local_pairs"] + stats["global_pairs"]
    # Later (larger step index) is better, by more than the margin.
    assert np.all(better[:, 0] > worse[:, 0] + 2)


def test_a_fall_orders_its_earlier_states_above_its_later_ones():
    better, worse, _ = _pairs([_line_run(40)], "fall", kappa=0.2)
    assert len(better) and np.all(better[:, 0] < worse[:, 0] - 2)


def test_a_run_cut_by_its_limit_gives_only_bounds():
    # Goal task: a cut run's states are worse than a reached state with clearly fewer
    # steps to go, never better than anything (its cost is only bounded from below).
    reached, cut = _line_run(10), _line_run(30, offset=100.0, event=False)
    better, worse, _ = _pairs([reached, cut], "goal", local_pairs=0, global_pairs=2000)
    assert np.all(better[:, 0] < 100)  # no cut state is ever the better one
    assert np.any(worse[:, 0] >= 100)  # but cut states are ranked below reached ones
    low, high = merit_bounds(cut, "goal")[1:]
    assert np.all(np.isneginf(low)) and np.all(high == -(30 - np.arange(31)) - 1)
    # Fall task: a run that lasted is at least as good as its steps left, no upper bound.
    low, high = merit_bounds(cut, "fall")[1:]
    assert np.all(low == 30 - np.arange(31)) and np.all(np.isposinf(high))


def test_pairs_across_runs_need_a_margin():
    a, b = _line_run(20), _line_run(20, offset=0.3)  # same steps to go, state by state
    better = _pairs([a, b], "goal", margin=0, global_pairs=0, kappa=0.02)[0]
    assert len(better) == 0  # states at equal steps to go are never ordered
    assert len(_pairs([a, b], "goal", margin=0, global_pairs=0, kappa=0.2)[0]) > 0


def test_max_states_keeps_both_ends():
    states, low, _ = merit_bounds(_line_run(999), "goal", max_states=11)
    assert len(states) == 11 and states[0, 0] == 0 and states[-1, 0] == 999
    assert low[-1] == 0 and low[0] == -999


def test_bad_settings_are_refused():
    with pytest.raises(InvalidInputError, match="kind"):
        merit_bounds(_line_run(3), "reward")
    with pytest.raises(InvalidInputError, match="margin"):
        _pairs([_line_run(3)], "goal", margin=-1)
    with pytest.raises(InvalidInputError, match="run"):
        _pairs([], "goal")


def test_the_loop_counts_every_transition_and_stops_when_held_out_steps_do_not_improve():
    held_out_steps = iter([50, 40, 45, 30])  # iterate 2 is worse: stop there, keep 1
    fits = []

    def rollouts(utility, k):
        return [_line_run(10 * k), _line_run(5)]

    def holdout(utility):
        return [_line_run(next(held_out_steps))]

    def fit(better, worse):
        fits.append(len(better))
        return f"U{len(fits)}"

    mss = (np.zeros((3, 2)), np.ones((3, 2)))
    history = rank_iteration("U0", mss, rollouts=rollouts, holdout=holdout, fit=fit,
                             kind="goal", iterations=5, transitions=999)
    assert [h.iteration for h in history] == [0, 1, 2]
    assert [h.holdout_score for h in history] == [-50, -40, -45]
    # The MSS, then each held-out run and each iteration's runs, cumulatively.
    assert [h.transitions for h in history] == [999 + 50, 1049 + 15 + 40, 1104 + 25 + 45]
    assert best_iterate(history).utility == "U1"
    assert history[1].stats["mss_pairs"] == 3 and fits[0] == history[1].stats[
        "local_pairs"] + history[1].stats["global_pairs"] + 3


def test_the_stopping_rule_picks_the_same_iterate_without_the_early_stop():
    scores = [-50, -40, -45, -30]
    history = [Iterate(k, f"U{k}", s, 0, {}) for k, s in enumerate(scores)]
    assert [h.iteration for h in stopped(history)] == [0, 1, 2]
    assert best_iterate(history).iteration == 1  # not 3: the rule had stopped at 2


def test_one_iteration_on_a_tiny_budget_does_not_lose_steps_on_fixed_seeds():
    from diva.study.hill_car import HillCarConfig, hill_car_run

    plain, _ = hill_car_run(HillCarConfig(friction=0.01, seed=3, episodes=4))
    result, artifacts = hill_car_run(HillCarConfig(friction=0.01, seed=3, episodes=4,
                                                   iterations=1, iteration_runs=4,
                                                   holdout=2))
    steps = [e["steps"] for e in result["episodes"]]
    assert all(e["success"] for e in result["episodes"])
    assert np.mean(steps) <= np.mean([e["steps"] for e in plain["episodes"]])
    history = artifacts.history
    assert [h["iteration"] for h in result["iterations"]] == [0, 1]
    # Transitions: the 999-step MSS plus every greedy and held-out run.
    assert result["transitions"] == history[-1].transitions > 999 + 4 + 2
    assert result["selected_iteration"] == best_iterate(history).iteration


def test_bicycle_iteration_counts_its_runs():
    from diva.study.bicycle import default_variant, run_once

    config = default_variant("randlov", steps=200, iterations=1, iteration_runs=2,
                             holdout=1, iteration_steps=50)
    result = run_once(config, seed=5)
    iterations = result["iterations"]
    assert [h["iteration"] for h in iterations] == [0, 1]
    mss = sum((len_ - 1) * config.stride for len_ in [config.length] * config.mss)
    assert mss < iterations[0]["transitions"] <= mss + 50
    assert result["transitions"] == iterations[-1]["transitions"]
    assert result["transitions"] <= mss + 4 * 50


def test_at_most_max_pool_states_are_ranked(monkeypatch):
    import diva.iteration as iteration

    monkeypatch.setattr(iteration, "MAX_POOL_STATES", 50)
    better, _, stats = _pairs([_line_run(200), _line_run(200, offset=0.5)], "goal",
                              kappa=0.2)
    assert stats["states"] == 50 and len(better) > 0
