"""Why the paper's bicycle recipe fails: label truthfulness and look-ahead visibility.

1. Label truthfulness: in MSS of the paper's recipe, the fraction of within-sequence
   pairs (earlier, later) in which |tilt| grew, against the spacing of the states.
2. Look-ahead visibility: from states of a balanced trajectory (near upright), the spread
   of tilt and tilt rate across the 5 first actions after the look-ahead horizon.
3. The look-ahead with a hand-made utility `-|ω + ω̇/2.15| - 0.01|θ|` (not DIVA: a check
   that the look-ahead itself can balance): steps balanced against depth/hold.
4. On MuJoCo at depth 1, hold 5 (where the hand-made utility balances): the first actions
   chosen by a learned utility (the 4-D variant's, run seed 0) against the hand-made
   utility's, over the near-upright states of section 2.

The four sections share one environment, in this order: one stored row.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.experiments.rows import row_job
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-visibility"
PAGE = "bicycle_visibility.md"
STRIDES = (1, 2, 5, 10, 20)
HORIZONS = ((1, 1), (2, 1), (1, 5), (2, 3), (2, 5))
HAND_LOOKAHEADS = ((1, 1), (2, 1), (1, 5), (2, 3), (1, 10))


@dataclasses.dataclass(frozen=True)
class Visibility:
    """The row's key: MSS seeds per spacing, near-upright states, the hand-made utility's
    runs and their length (s)."""

    truth_seeds: int
    states: int
    hand_runs: int
    hand_seconds: float
    trajectory_seconds: float | None = None  # the near-upright run's (None: the task's)


FULL, QUICK = Visibility(10, 50, 3, 20.0), Visibility(1, 3, 1, 0.2, 1.0)


def hand(states):
    """The hand-made utility ``-|ω + ω̇/2.15| - 0.01|θ|``."""
    return -np.abs(states[:, 1] + states[:, 3] / 2.15) - 0.01 * np.abs(states[:, 0])


def _spread(sim, states, set_state, depth_hold):
    import diva

    depth, hold = depth_hold
    lookahead = diva.LookAhead(sim, hand, depth=depth, hold=hold)
    tilt, rate = [], []
    for state in states:
        set_state(state)
        leaves = lookahead.leaf_states().reshape(sim.n_actions, -1, 4)
        first = leaves[:, 0]  # the first action followed by action 0 (nothing)
        tilt.append(np.ptp(first[:, 1]))
        rate.append(np.ptp(first[:, 3]))
    return float(np.median(tilt)), float(np.median(rate))


def visibility_run(seed: int, truth_seeds: int, states: int, hand_runs: int,
                   hand_seconds: float, trajectory_seconds: float | None = None) -> dict:
    """The page's four sections (see the module's doc), as data."""
    import diva
    from diva import tasks
    from diva.study.bicycle import BicycleConfig, label_truthfulness, sample_sequences
    from diva.tasks.randlov import RandlovBicycle

    env = tasks.load("bicycle", "balance", {"random": seed} | (
        {} if trajectory_seconds is None else {"time_limit": trajectory_seconds}))
    truth = [[float(np.mean([label_truthfulness(sample_sequences(
        BicycleConfig(model=model, stride=stride), np.random.default_rng(s), env))
        for s in range(truth_seeds)])) for model in ("randlov", "mujoco")]
        for stride in STRIDES]
    # A near-upright trajectory: the hand-made utility, depth 1 hold 5, on MuJoCo.
    (episode,) = diva.evaluate(env, diva.GreedyPolicy(env, hand, depth=1, hold=5),
                               episodes=1, seed=seed, record=True)
    upright = episode["states"][::20][:states]
    mj_sim = diva.MuJoCoSimulator.from_env(env)
    bike = RandlovBicycle(noise=0.0)

    def set_mujoco(state):
        env.task.set_state(env.physics, state)

    def set_randlov(state):
        bike.state[:] = state

    spreads = [[*_spread(mj_sim, upright, set_mujoco, h), *_spread(bike, upright, set_randlov, h)]
               for h in HORIZONS]
    balanced = []
    for depth, hold in HAND_LOOKAHEADS:
        steps = []
        for k in range(hand_runs):
            run_env = tasks.load("bicycle", "balance", {"random": k, "time_limit": hand_seconds})
            (result,) = diva.evaluate(run_env, diva.GreedyPolicy(run_env, hand, depth=depth,
                                                                 hold=hold),
                                      episodes=1, seed=k)
            steps.append(int(result["steps"]))
        balanced.append(steps)
    config = BicycleConfig(model="mujoco", stride=10, mirror=True)  # the 4-D variant
    ranker = diva.RankSVM(gamma=config.gamma, C=config.C, constraints=config.constraints,
                          symmetry=RandlovBicycle.symmetry)
    ranker.fit(sample_sequences(config, np.random.default_rng(seed), env))
    by_hand = diva.LookAhead(mj_sim, hand, depth=1, hold=5)
    learned = diva.LookAhead(mj_sim, ranker, depth=1, hold=5)
    names = diva.action_table(env)[0]
    table = np.zeros((len(names), len(names)), dtype=int)
    for state in upright:
        set_mujoco(state)
        table[by_hand.best_action(), learned.best_action()] += 1
    return {"steps": 0, "success": True, "truth": truth, "spreads": spreads,
            "balanced": balanced, "actions": list(names), "choices": table.tolist()}


def _key(protocol: Protocol) -> Visibility:
    return FULL if protocol.name == "full" else QUICK


def jobs(protocol: Protocol) -> list[StoredJob]:
    """The page's one stored row."""
    return [row_job("bicycle/visibility", f"{__name__}:visibility_run", _key(protocol), 0)]


def render(context: Context) -> str:
    """The page from the stored row."""
    key = _key(context.protocol)
    (row,) = context.rows(jobs(context.protocol), SWEEP)
    m = row["metrics"]
    names, table = m["actions"], np.array(m["choices"])
    seconds = key.hand_seconds
    return (
        "# Bicycle: label truthfulness and look-ahead visibility\n\n"
        + context.made_by(EXPERIMENT.name) + " from its stored row.\n\n"
        f"## 1. Label truthfulness of the paper's MSS (20 MSS x 5 states, {key.truth_seeds} "
        "seeds)\n\n| spacing of states | Randløv | MuJoCo |\n|---|---|---|\n"
        + "".join(f"| {stride} step(s) = {0.01 * stride:g} s | {r:.2f} | {j:.2f} |\n"
                  for stride, (r, j) in zip(STRIDES, m["truth"], strict=True))
        + "\n## 2. Look-ahead visibility: spread across the 5 first actions (median over "
        f"{key.states} near-upright states)\n\n| horizon | MuJoCo tilt spread (rad) | MuJoCo "
        "tilt-rate spread (rad/s) | Randløv tilt spread | Randløv tilt-rate spread |\n"
        "|---|---|---|---|---|\n"
        + "".join(f"| depth {d}, hold {h} ({0.01 * d * h:g} s) | {a:.5f} | {b:.4f} | "
                  f"{c:.5f} | {e:.4f} |\n"
                  for (d, h), (a, b, c, e) in zip(HORIZONS, m["spreads"], strict=True))
        + f"\n## 3. The look-ahead with a hand-made utility (MuJoCo, {key.hand_runs} seeds, "
        f"{round(seconds * 100):,} steps)\n\n| depth, hold | steps balanced per run |\n"
        "|---|---|\n"
        + "".join(f"| {d}, {h} | {', '.join(map(str, steps))} |\n"
                  for (d, h), steps in zip(HAND_LOOKAHEADS, m["balanced"], strict=True))
        + "\n## 4. First actions at depth 1, hold 5 on MuJoCo: hand-made (rows) against the "
        f"learned utility of the default variant (columns), {key.states} near-upright "
        "states\n\n| hand \\ learned | " + " | ".join(names) + " |\n|---|"
        + "---|" * len(names) + "\n"
        + "".join(f"| {name} | " + " | ".join(map(str, r)) + " |\n"
                  for name, r in zip(names, table, strict=True))
        + f"\nAgreement: {np.trace(table)} of {table.sum()}.\n")


_parts = stored_parts("bicycle visibility", "bicycle visibility page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment("bicycle-visibility", "bicycle", "Are the MSS labels true, and does "
                        "the look-ahead see their effect?", (PAGE,), _parts, jobs)
