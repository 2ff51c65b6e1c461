"""SARSA(λ) with tile coding on a discrete-action dm_control task (Sutton & Barto 2018,
§12.7, the mountain-car learner).

Linear action values ``q(s, a) = sum_i w[i]`` over the `n_tilings` active tiles of
``(s, a)``; ε-greedy with ε = 0 and optimistic zero initial weights (rewards are -1 per
step, so untried actions look best); replacing traces; ``α = 0.5 / n_tilings``, λ = 0.9,
no discounting. Training runs a budget of episodes from the task's own starts and records
the learning curve (steps per episode) and the transitions consumed.
"""

import dataclasses

import numpy as np

from diva.actions import action_table, state_vector
from diva.baselines.tiles import TileCoder
from diva.errors import InvalidInputError


@dataclasses.dataclass
class SarsaConfig:
    """The book's mountain-car setting."""

    episodes: int = 100  # training budget (Sutton's own mountain-car program: 100)
    n_tilings: int = 8
    tiles: int = 8  # per dimension, over the task's state bounds
    alpha: float = 0.5  # divided by n_tilings
    lam: float = 0.9
    gamma: float = 1.0
    epsilon: float = 0.0
    size: int = 4096  # tile-index table


class SarsaLambda:
    """SARSA(λ) on `env` (needs ``task.state_bounds()`` for the tile coder).

    Attributes after `train`: ``weights`` (size x 1), ``learning_curve`` (steps per
    training episode), ``transitions`` (environment steps consumed).
    """

    def __init__(self, env, config: SarsaConfig | None = None, seed: int = 0):
        self.env = env
        self.config = config or SarsaConfig()
        if self.config.episodes < 1:
            raise InvalidInputError(f"episodes must be >= 1, got {self.config.episodes}")
        low, high = env.task.state_bounds()
        self.names, self.controls = action_table(env)
        self.coder = TileCoder(low, high, self.config.n_tilings, self.config.tiles,
                               self.config.size)
        self.weights = np.zeros(self.config.size)
        self.rng = np.random.default_rng(seed)
        self.seed = seed
        self.learning_curve: list[int] = []
        self.transitions = 0

    def features(self, state, action: int, cells: np.ndarray | None = None) -> np.ndarray:
        """Active tile indices of (state, action) (`cells`: the state's tile cells, if
        already computed)."""
        return self.coder.indices(state, extra=action, cells=cells)

    def q_values(self, state, cells: np.ndarray | None = None) -> np.ndarray:
        """q(s, a) for every action."""
        if cells is None:
            cells = self.coder.cells(state)  # one grid look-up for all the actions
        return np.array([self.weights[self.features(state, a, cells)].sum()
                         for a in range(len(self.controls))])

    def act(self, state, cells: np.ndarray | None = None) -> int:
        """ε-greedy action (ties broken at random, from the learner's seeded RNG)."""
        if self.config.epsilon > 0 and self.rng.random() < self.config.epsilon:
            return int(self.rng.integers(len(self.controls)))
        q = self.q_values(state, cells)
        best = np.flatnonzero(q == q.max())
        return int(self.rng.choice(best))

    def train(self, progress=None) -> "SarsaLambda":
        """Runs the episode budget; episode i starts from the task's reset with seed
        ``seed * 100_003 + i``."""
        c = self.config
        alpha = c.alpha / c.n_tilings
        for episode in range(c.episodes):
            self.env.task.random.seed((self.seed * 100_003 + episode) % 2**32)
            time_step = self.env.reset()
            state = state_vector(self.env)
            cells = self.coder.cells(state)  # once per state, for every feature look-up
            action = self.act(state, cells)
            traces = np.zeros_like(self.weights)
            steps = 0
            while not time_step.last():
                active = self.features(state, action, cells)
                time_step = self.env.step(self.controls[action])
                steps += 1
                delta = float(time_step.reward) - self.weights[active].sum()
                traces *= c.gamma * c.lam
                traces[active] = 1.0  # replacing traces
                if time_step.last() and time_step.discount == 0.0:  # terminal: no bootstrap
                    self.weights += alpha * delta * traces
                    break
                state = state_vector(self.env)
                cells = self.coder.cells(state)
                next_action = self.act(state, cells)
                delta += c.gamma * self.weights[self.features(state, next_action, cells)].sum()
                self.weights += alpha * delta * traces
                action = next_action
            self.learning_curve.append(steps)
            self.transitions += steps
            if progress is not None:
                progress(episode, steps)
        return self

    def policy(self, time_step=None) -> int:
        """The greedy policy of the learned q (for `diva.evaluate`)."""
        del time_step
        q = self.q_values(state_vector(self.env))
        return int(np.argmax(q))

    def value_grid(self, positions, speeds) -> np.ndarray:
        """max_a q(s, a) on the (speed, position) grid, shape (len(speeds), len(positions))."""
        return np.array([[self.q_values((x, v)).max() for x in positions] for v in speeds])
