"""Evaluation episodes of one greedy policy advanced together (in lockstep).

`evaluate_lockstep` runs what ``evaluate(env, GreedyPolicy(env, utility, hold=hold),
...)`` runs — the same episodes, bit for bit (tests/test_lockstep.py) — but at each
control step the look-ahead leaves of every live episode go through one `mujoco.rollout`
call (`diva.simulator.LeafRollout`) and one utility call, so a decision's fixed cost
(the rollout's setup, NumPy's per-call overhead) is paid once per step of the batch, not
once per episode. The episodes run on copies of `env`; `env` itself is not stepped.
"""

import copy
from collections.abc import Callable

import numpy as np
from tqdm.auto import tqdm

from diva.actions import action_table, as_environment
from diva.checks import check_int
from diva.evaluation import (
    EpisodeLog,
    begin_episode,
    checked_starts,
    evaluate,
    start_of,
    success_hook,
)
from diva.lookahead import GreedyPolicy, as_utility, check_lookahead
from diva.simulator import LeafRollout, MuJoCoSimulator

# Episodes advanced together: the batch's copies of the environment stay small in memory,
# and past a few dozen episodes the fixed cost per decision is already shared thin.
LOCKSTEP_BATCH = 64


def copy_environment(env):
    """A deep copy of a dm_control environment that steps as `env` does."""
    twin = copy.deepcopy(env)
    # dm_control's Physics unpickles with the legacy step whatever it was built with
    # (its __setstate__ rebuilds from the data alone); ours step with a plain mj_step.
    twin.physics.legacy_step = env.physics.legacy_step
    return twin


def grouped_scorer(utility) -> Callable[[np.ndarray, int], np.ndarray]:
    """``(leaves, size) -> values``: the utility of each `size` consecutive leaves as
    one call on those leaves alone would give it — in one call where the utility has
    `grouped_decision_function` (the rankers), else one call per group."""
    grouped = getattr(utility, "grouped_decision_function", None)
    if grouped is not None:
        return grouped
    score = as_utility(utility)

    def per_group(leaves: np.ndarray, size: int) -> np.ndarray:
        return np.concatenate([np.asarray(score(leaves[i:i + size]), dtype=float)
                               for i in range(0, len(leaves), size)])

    return per_group


def evaluate_policy(env, policy, episodes: int = 1, seed: int = 0, record: bool = False,
                    progress: bool = False, starts=None) -> list[dict]:
    """`diva.evaluate` of `policy`, its episodes in lockstep where `policy` is a depth-1
    `GreedyPolicy` with batched leaves planning on `env`'s own physics (the same
    results either way)."""
    env = as_environment(env)
    lookahead = getattr(policy, "lookahead", None)
    if (isinstance(policy, GreedyPolicy) and lookahead.depth == 1 and lookahead.batched
            and policy.simulator.physics is env.physics):
        return evaluate_lockstep(env, policy.utility, episodes=episodes, seed=seed,
                                 hold=lookahead.hold, record=record, progress=progress,
                                 starts=starts)
    return evaluate(env, policy, episodes=episodes, seed=seed, record=record,
                    progress=progress, starts=starts)


def evaluate_lockstep(env, utility, episodes: int = 1, seed: int = 0, hold: int = 1,
                      record: bool = False, progress: bool = False,
                      starts=None) -> list[dict]:
    """`diva.evaluate` of the depth-1 greedy policy ``argmax_a U(tr(s, a))`` (each action
    held `hold` control steps) with the episodes in lockstep; the same results, episode
    for episode.

    Args:
      env: a dm_control `Environment` with a discrete action table; where its simulator
        cannot batch leaves (`MuJoCoSimulator.batched`), the episodes run one at a time.
      utility: batch utility or fitted ranker.
      episodes, seed, record, progress, starts: as `diva.evaluate`.
      hold: control steps each look-ahead action is held.

    Returns:
      `diva.evaluate`'s list of episode dicts.
    """
    env = as_environment(env)
    episodes = check_int("episodes", episodes)
    starts = checked_starts(starts, episodes)
    simulator = MuJoCoSimulator.from_env(env)
    check_lookahead(simulator.n_actions, 1, hold)
    if not simulator.batched:
        return evaluate(env, GreedyPolicy(env, utility, hold=hold), episodes=episodes,
                        seed=seed, record=record, progress=progress, starts=starts)
    score = grouped_scorer(utility)
    results = []
    with tqdm(total=episodes, desc="episodes", disable=not progress, leave=False) as bar:
        for first in range(0, episodes, LOCKSTEP_BATCH):
            count = min(LOCKSTEP_BATCH, episodes - first)
            results += _batch(env, score, [first + i for i in range(count)], int(seed),
                              int(hold), record, starts, bar)
    return results


def _batch(env, score, indices: list[int], seed: int, hold: int, record: bool, starts,
           bar) -> list[dict]:
    """Episodes `indices` (seeds ``seed + i``) in lockstep on copies of `env`."""
    copies = [copy_environment(env) for _ in indices]
    simulators = [MuJoCoSimulator.from_env(c) for c in copies]
    _, controls = action_table(env)
    n = len(controls)
    leaves = LeafRollout(simulators[0], hold, capacity=len(copies))
    time_steps, logs = [], []
    for c, i in zip(copies, indices, strict=True):
        time_steps.append(begin_episode(c, start_of(starts, i), seed + i))
        logs.append(EpisodeLog(c, success_hook(c), record))
    live = [k for k, step in enumerate(time_steps) if not step.last()]
    bar.update(len(copies) - len(live))
    while live:
        values = score(leaves([simulators[k] for k in live]), n)
        # np.argmax per row: the first best action, as `LookAhead.best_action` picks it
        actions = values.reshape(len(live), n).argmax(axis=1).tolist()
        for k, action in zip(live, actions, strict=True):
            time_steps[k] = copies[k].step(controls[action])
            logs[k].add(action, time_steps[k])
        going = [k for k in live if not time_steps[k].last()]
        bar.update(len(live) - len(going))
        live = going
    return [log.result(seed + i, step)
            for log, i, step in zip(logs, indices, time_steps, strict=True)]
