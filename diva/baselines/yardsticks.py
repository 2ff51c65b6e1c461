"""Yardsticks for DIVA on the same physics, actions and starts: the random policy, doing
nothing (the neutral action) and the *reward planner*.

The reward planner is DIVA's own greedy look-ahead (`diva.GreedyPolicy`, the same depth,
hold and simulator) with its leaves scored by the task's reward instead of the utility:
``argmax_a r(tr(s, a))``, the reward evaluated at each leaf state with the controls at
zero (the look-ahead passes states, not the actions that led to them). DIVA's return
divided by the reward planner's says how much the utility loses against the reward it
never sees, with the planner held fixed.
"""

import numpy as np

from diva.actions import action_table
from diva.hooks import hook
from diva.lookahead import GreedyPolicy
from diva.mss import neutral_action


class RewardUtility:
    """``decision_function(states) -> rewards``: the task's reward at each state vector,
    with the controls at zero, evaluated on a private copy of the physics (the caller's is
    never touched)."""

    def __init__(self, env):
        self._task = env.task
        self._set_state = hook(env.task, "set_state", needed_for="the reward planner")
        # Its own model too: set_state may write per-episode model entries (the generic
        # adapter's episode parameters).
        self._physics = env.physics.copy(share_model=False)

    def decision_function(self, states) -> np.ndarray:
        """The reward at each row of `states` ``(n, d)``."""
        physics, values = self._physics, []
        for state in np.asarray(states, dtype=float):
            with physics.reset_context():
                self._set_state(physics, state)
                physics.data.ctrl[:] = 0.0
            values.append(float(self._task.get_reward(physics)))
        return np.array(values)


def reward_planner(env, depth: int = 1, hold: int = 1) -> GreedyPolicy:
    """The greedy look-ahead of `env` scoring its leaves by the task's reward."""
    return GreedyPolicy(env, RewardUtility(env), depth=depth, hold=hold)


class NeutralPolicy:
    """``policy(time_step) -> action index``: always the neutral action (the all-zero
    control, or the action named "neutral") — doing nothing."""

    def __init__(self, env):
        self.action = neutral_action(*action_table(env))

    def __call__(self, time_step=None) -> int:
        del time_step
        return self.action


class RandomPolicy:
    """``policy(time_step) -> action index``, uniform over the action table, seeded."""

    def __init__(self, env, seed: int = 0):
        self.n_actions = len(action_table(env)[0])
        self._rng = np.random.default_rng(seed)

    def __call__(self, time_step=None) -> int:
        del time_step
        return int(self._rng.integers(self.n_actions))
