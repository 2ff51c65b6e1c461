"""Yardsticks for DIVA on the same physics, actions and starts: the random policy, doing
nothing (the neutral action) and the *reward planner*.

The reward planner is DIVA's own greedy look-ahead — the same simulator, action table,
depth and hold — scoring each action sequence by the task's reward summed over its
horizon instead of by U at its leaf: ``argmax_a sum_{k=1..hold} r(s_k)`` along the held
action (depth > 1: the sum over the whole sequence, best continuation per first action).
The reward is read after every control step, with the sequence's control applied, as
`env.step` computes it. DIVA's return divided by the reward planner's says how much the
utility loses against the reward it never sees, with the planner held fixed.
"""

import itertools

import numpy as np

from diva.actions import action_table
from diva.lookahead import as_utility, check_lookahead
from diva.mss import neutral_action
from diva.simulator import MuJoCoSimulator


class RewardPlanner:
    """``policy(time_step) -> action index``: the look-ahead of `GreedyPolicy` (depth,
    hold) scoring every action sequence by the task's reward summed along it; the physics
    is left as it was. With `reward` (a batch function of state vectors, or anything with
    ``decision_function``: a learned reward such as D-REX's), that reward of the state
    after each control step is summed instead of the task's."""

    def __init__(self, env, depth: int = 1, hold: int = 1, reward=None):
        self.env = env
        self.reward = None if reward is None else as_utility(reward)
        self.simulator = MuJoCoSimulator.from_env(env)
        self.depth, self.hold = check_lookahead(self.simulator.n_actions, depth, hold)
        self._sequences = list(itertools.product(range(self.simulator.n_actions),
                                                 repeat=self.depth))
        self._root = self.simulator.new_buffer()

    def sequence_returns(self) -> np.ndarray:
        """The reward summed along each action sequence (lexicographic order)."""
        sim, physics, task = self.simulator, self.env.physics, self.env.task
        sim.save(self._root)
        values = np.zeros(len(self._sequences))
        try:
            for i, sequence in enumerate(self._sequences):
                sim.restore(self._root)
                for action in sequence:
                    for _ in range(self.hold):
                        sim.step(action)
                        if self.reward is not None:
                            values[i] += float(self.reward(sim.state_vector()[None])[0])
                            continue
                        physics.forward()  # the reward reads kinematics and sensors
                        values[i] += float(task.get_reward(physics))
        finally:
            sim.restore(self._root)
        return values

    def __call__(self, time_step=None) -> int:
        del time_step  # planned from the simulator, which holds the full state
        values = self.sequence_returns().reshape(self.simulator.n_actions, -1)
        return int(np.argmax(values.max(axis=1)))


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
        self.seed = int(seed)
        self._rng = np.random.default_rng(seed)

    def reset(self, episode_seed: int) -> None:
        """Starts an episode: the draws seeded from (`seed`, `episode_seed`)."""
        self._rng = np.random.default_rng([self.seed, int(episode_seed)])

    def __call__(self, time_step=None) -> int:
        del time_step
        return int(self._rng.integers(self.n_actions))
