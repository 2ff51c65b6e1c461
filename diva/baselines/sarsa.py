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
from diva.hooks import hook
from diva.stepping import RawSteps, raw_steppable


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
        self._buffer = np.empty(self.config.size)
        self.rng = np.random.default_rng(seed)
        self.seed = seed
        self.learning_curve: list[int] = []
        self._action_features: dict[bytes, np.ndarray] = {}
        self.transitions = 0

    def features(self, state, action: int, cells: np.ndarray | None = None) -> np.ndarray:
        """Active tile indices of (state, action) (`cells`: the state's tile cells, if
        already computed)."""
        return self.coder.indices(state, extra=action, cells=cells)

    def action_features(self, state, cells: np.ndarray | None = None) -> np.ndarray:
        """``(n_actions, n_tilings)`` active tile indices of (state, a) for every action,
        hashed in action order (as `q_values` always hashed them); cached per cells. The
        result must not be modified."""
        if cells is None:
            cells = self.coder.cells(state)
        key = cells.tobytes()
        out = self._action_features.get(key)
        if out is None:
            out = self._action_features[key] = np.array(
                [self.features(state, a, cells) for a in range(len(self.controls))])
        return out

    def q_values(self, state, cells: np.ndarray | None = None) -> np.ndarray:
        """q(s, a) for every action."""
        # One gather and one row sum: the same bits as a sum per action (8 terms each).
        return self.weights[self.action_features(state, cells)].sum(axis=1)

    def act(self, state, cells: np.ndarray | None = None) -> int:
        """ε-greedy action (ties broken at random, from the learner's seeded RNG)."""
        return int(self._act(state, cells)[0])

    def _act(self, state, cells):
        """(ε-greedy action, its active tiles, its q before any update)."""
        if self.config.epsilon > 0 and self.rng.random() < self.config.epsilon:
            action = int(self.rng.integers(len(self.controls)))
            active = self.features(state, action, cells)
            return action, active, self.weights[active].sum()
        indices = self.action_features(state, cells)
        q = self.weights[indices].sum(axis=1).tolist()
        top = max(q)
        best = [a for a, value in enumerate(q) if value == top]
        # `rng.choice(best)`'s draw without its overhead: it draws integers(len(best)),
        # and nothing for one candidate (tests/test_sarsa.py checks the stream).
        action = best[0] if len(best) == 1 else best[int(self.rng.integers(len(best)))]
        return action, indices[action], q[action]

    def train(self, progress=None, raw: bool = True) -> "SarsaLambda":
        """Runs the episode budget; episode i starts from the task's reset with seed
        ``seed * 100_003 + i``. `raw`: step through `diva.stepping.RawSteps` where the
        task allows (the same transitions bit for bit, without dm_control's per-step
        Python); False: through ``env.step``, the reference it is tested against."""
        c = self.config
        alpha = c.alpha / c.n_tilings
        decay = c.gamma * c.lam
        stepper = RawSteps(self.env) if raw and raw_steppable(self.env) else None
        reset = self.env.reset if stepper is None else stepper.reset
        own_state = hook(self.env.task, "state_vector")  # looked up once, not per step
        physics = self.env.physics

        def read_state():
            if own_state is None:
                return state_vector(self.env)
            return np.asarray(own_state(physics), dtype=float)

        for episode in range(c.episodes):
            self.env.task.random.seed((self.seed * 100_003 + episode) % 2**32)
            reset()
            state = read_state()
            cells = self.coder.cells(state)  # once per state, for every feature look-up
            action, active, _ = self._act(state, cells)
            traces = np.zeros_like(self.weights)
            steps = 0
            while True:
                if stepper is None:
                    time_step = self.env.step(self.controls[action])
                    reward, discount = float(time_step.reward), time_step.discount
                    last = time_step.last()
                else:
                    reward, discount = stepper.step(action)
                    reward, last = float(reward), discount is not None
                steps += 1
                delta = reward - self.weights[active].sum()
                traces *= decay
                traces[active] = 1.0  # replacing traces
                if last and discount == 0.0:  # terminal: no bootstrap
                    self._add_traces(alpha * delta, traces)
                    break
                state = read_state()
                cells = self.coder.cells(state)
                # The next action's q, summed before the weights change: the same bits as
                # summing its tiles again here.
                action, active, q_next = self._act(state, cells)
                delta += c.gamma * q_next
                self._add_traces(alpha * delta, traces)
                if last:  # the time limit: bootstrapped, as every step before it
                    break
            self.learning_curve.append(steps)
            self.transitions += steps
            if progress is not None:
                progress(episode, steps)
        return self

    def _add_traces(self, step: float, traces: np.ndarray) -> None:
        """``weights += step * traces`` through one preallocated buffer (the same bits;
        the temporaries cost as much as the arithmetic at 4,096 weights)."""
        np.multiply(traces, step, out=self._buffer)
        self.weights += self._buffer

    def policy(self, time_step=None) -> int:
        """The greedy policy of the learned q (for `diva.evaluate`)."""
        del time_step
        q = self.q_values(state_vector(self.env))
        return int(np.argmax(q))

    def value_grid(self, positions, speeds) -> np.ndarray:
        """max_a q(s, a) on the (speed, position) grid, shape (len(speeds), len(positions))."""
        return np.array([[self.q_values((x, v)).max() for x in positions] for v in speeds])
