"""D-REX, Disturbance-based Reward Extrapolation (Brown, Goo and Niekum, CoRL 2019): a
reward learned from demonstrations ranked by the noise injected into a clone of them.

DIVA's mirror image. DIVA needs no demonstrator and ranks the states *within* one bad run
by time; D-REX needs a demonstrator and ranks whole runs by their noise:

1. roll out a demonstrator (`demonstrations`);
2. clone a policy from its (state, action) pairs (`ClonedPolicy`, k nearest neighbours
   on min-max scaled states) — or query the demonstrator itself (the named variant);
3. roll that policy out at each noise level ε of a schedule (`NoisyPolicy`: with
   probability ε a uniformly random action), K rollouts per level;
4. draw snippet pairs (`snippet_pairs`): two rollouts of different ε, equal-length
   snippets, the less noisy one starting no earlier (T-REX's rule: it is the one further
   along), ranked less noisy first;
5. learn a state reward r(s) by T-REX's loss (`TrexReward`): the Bradley-Terry
   probability that the better snippet's summed reward is the larger,
   ``P = exp(R_b) / (exp(R_b) + exp(R_w))``, maximised.

The reward is a utility-like object (``decision_function``): planned at the plan's end
like DIVA's U, or summed along it like the task's reward (`RewardPlanner` of
`diva.baselines.yardsticks` with ``reward=``, the sampling planner's ``objective="sum"``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit

from diva.actions import action_table, as_environment, state_vector
from diva.checks import check_int, check_real
from diva.errors import InvalidInputError
from diva.fast_ranking import FastRankSVM
from diva.types import ArrayLike

NOISE_SCHEDULE = (0.02, 0.25, 0.5, 0.75, 1.0)  # the paper's ε (with probability ε: random)


class NoisyPolicy:
    """``policy(time_step)``: `policy`'s action, or with probability `epsilon` a uniformly
    random one (an action index of the table; a control vector within the action spec's
    bounds for a ``continuous`` policy), drawn from (`seed`, episode seed)."""

    def __init__(self, env, policy, epsilon: float, seed: int = 0):
        self.env = as_environment(env)
        self.policy = policy
        self.epsilon = check_real("epsilon", epsilon, 0.0, 1.0)
        self.continuous = bool(getattr(policy, "continuous", False))
        self.n_actions = len(action_table(self.env)[0])
        spec = self.env.action_spec()
        self._low = np.broadcast_to(np.asarray(spec.minimum, dtype=float), spec.shape)
        self._high = np.broadcast_to(np.asarray(spec.maximum, dtype=float), spec.shape)
        self.seed = int(seed)
        self._rng = np.random.default_rng(self.seed)

    def reset(self, episode_seed: int) -> None:
        """Starts an episode: the draws from (`seed`, `episode_seed`); the policy's own
        reset, if it has one."""
        self._rng = np.random.default_rng([self.seed, int(episode_seed)])
        reset = getattr(self.policy, "reset", None)
        if callable(reset):
            reset(int(episode_seed))

    def __call__(self, time_step=None):
        # The policy decides every step (a planner keeps its warm start); the coin then
        # picks its action or a random one.
        action = self.policy(time_step)
        if self._rng.random() >= self.epsilon:
            return action
        if self.continuous:
            return self._rng.uniform(self._low, self._high)
        return int(self._rng.integers(self.n_actions))


class ClonedPolicy:
    """Behavioural cloning: ``policy(time_step)`` is the action of the `k` nearest
    demonstration states (min-max scaled, Euclidean): the most frequent action index
    among them (ties: the lowest index), or their mean control vector for continuous
    demonstrations (float actions ``(n, nu)``)."""

    def __init__(self, env, states: ArrayLike, actions: ArrayLike, k: int = 5):
        self.env = as_environment(env)
        states = np.asarray(states, dtype=float)
        actions = np.asarray(actions)
        if states.ndim != 2 or len(states) != len(actions) or len(states) == 0:
            raise InvalidInputError(f"demonstrations need (n, d) states and n actions, got "
                                    f"{states.shape} and {actions.shape}")
        self.continuous = actions.ndim == 2
        lo, hi = states.min(axis=0), states.max(axis=0)
        self._offset, self._factor = lo, 1.0 / np.where(hi > lo, hi - lo, 1.0)
        self._points = (states - lo) * self._factor
        self._actions = actions.astype(float if self.continuous else int)
        self.k = min(check_int("k", k), len(states))
        self._n_actions = len(action_table(self.env)[0])

    def act(self, state: ArrayLike):
        """The cloned action at `state` (a state vector)."""
        x = (np.asarray(state, dtype=float) - self._offset) * self._factor
        distances = ((self._points - x) ** 2).sum(axis=1)
        nearest = np.argpartition(distances, self.k - 1)[: self.k]
        if self.continuous:
            return self._actions[nearest].mean(axis=0)
        return int(np.argmax(np.bincount(self._actions[nearest], minlength=self._n_actions)))

    def __call__(self, time_step=None):
        del time_step  # read from the physics, as the demonstrator's states were
        return self.act(state_vector(self.env))


def snippet_pairs(lengths, levels, n_pairs: int, length: int,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """`n_pairs` ranked snippet pairs from rollouts of `lengths` states at noise `levels`.

    Each pair takes two rollouts of different noise, snippets of `length` states (at most
    the shorter rollout's), the noisier one's start ``t_w`` uniform where both fit and the
    less noisy one's ``t_b >= t_w`` (it starts no earlier). Returns ``(better, worse)``,
    ``(n_pairs, L)`` indices into the rollouts' states concatenated in order."""
    lengths = np.asarray(lengths, dtype=int)
    levels = np.asarray(levels, dtype=float)
    n_pairs, length = check_int("n_pairs", n_pairs), check_int("length", length, 1)
    if len(lengths) != len(levels) or len(set(levels.tolist())) < 2:
        raise InvalidInputError("snippet pairs need rollouts at two noise levels at least")
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    better, worse = np.empty((n_pairs, length), int), np.empty((n_pairs, length), int)
    steps = np.arange(length)
    for p in range(n_pairs):
        while True:
            i, j = rng.choice(len(lengths), 2, replace=False)
            if levels[i] != levels[j]:
                break
        b, w = (i, j) if levels[i] < levels[j] else (j, i)
        size = min(length, lengths[b], lengths[w])
        t_w = int(rng.integers(min(lengths[b], lengths[w]) - size + 1))
        t_b = int(rng.integers(t_w, lengths[b] - size + 1))
        # A snippet shorter than `length` (a short rollout) repeats its last state: the
        # summed rewards still compare snippets of one length.
        better[p] = offsets[b] + t_b + np.minimum(steps, size - 1)
        worse[p] = offsets[w] + t_w + np.minimum(steps, size - 1)
    return better, worse


class TrexReward(FastRankSVM):
    """A state reward ``r(s) = phi(s) . coef_`` learned by T-REX's loss on ranked snippets.

    The Nyström feature map, the min-max scaling, the mirror, `decision_function` and
    saving are the project's linear-time ranker's (`FastRankSVM`); the loss is not its
    squared hinge on state pairs but T-REX's Bradley-Terry log-loss on summed snippet
    rewards, ``1/2 ||v||^2 + C sum_p log(1 + exp(-(R_b - R_w)))`` with
    ``R = sum_t phi(s_t) . v``, solved by L-BFGS (`fit_snippets`)."""

    def fit_snippets(self, states: ArrayLike, better: ArrayLike,
                     worse: ArrayLike) -> TrexReward:
        """Fits r so that each snippet ``states[better[p]]`` out-sums ``states[worse[p]]``.

        Args:
          states: ``(n, d)`` the rollouts' states.
          better, worse: ``(p, L)`` indices of each pair's snippets into `states`.
        """
        self._check_params()
        x = np.asarray(states, dtype=float)
        better, worse = np.asarray(better, dtype=int), np.asarray(worse, dtype=int)
        if x.ndim != 2 or not np.all(np.isfinite(x)):
            raise InvalidInputError(f"states must be a finite (n, d) array, got {x.shape}")
        if better.ndim != 2 or better.shape != worse.shape or len(better) == 0:
            raise InvalidInputError(f"better and worse must be non-empty (p, L) index arrays "
                                    f"of one shape, got {better.shape} and {worse.shape}")
        if min(better.min(), worse.min()) < 0 or max(better.max(), worse.max()) >= len(x):
            raise InvalidInputError("snippet indices must lie within the states")
        n = len(x)
        if self.symmetry is not None:  # each pair mirrored as a pair of its own
            x = np.concatenate([x, x * np.asarray(self.symmetry, dtype=float)])
            better, worse = np.concatenate([better, better + n]), np.concatenate([worse,
                                                                                  worse + n])
        lo, hi = x.min(axis=0), x.max(axis=0)
        self.scale_offset_, self.scale_factor_ = lo, 1.0 / np.where(hi > lo, hi - lo, 1.0)
        self.n_constraints_ = len(better)
        self.n_features_in_ = x.shape[1]
        used, inverse = np.unique(np.concatenate([better.ravel(), worse.ravel()]),
                                  return_inverse=True)
        phi = self._fit_map(self._scaled(x[used]))
        b = inverse[:better.size].reshape(better.shape)
        w = inverse[better.size:].reshape(worse.shape)
        count, width, c = len(used), better.shape[1], float(self.C)

        def objective(v):
            u = phi @ v
            margin = u[b].sum(axis=1) - u[w].sum(axis=1)
            value = 0.5 * v @ v + c * np.logaddexp(0.0, -margin).sum()
            slope = np.repeat(-c * expit(-margin), width)  # d loss / d margin, per state
            g = (np.bincount(b.ravel(), slope, minlength=count)
                 - np.bincount(w.ravel(), slope, minlength=count))
            return value, v + phi.T @ g

        result = minimize(objective, np.zeros(phi.shape[1]), jac=True, method="L-BFGS-B",
                          options={"maxiter": int(self.max_iter), "gtol": 1e-6})
        self.coef_ = result.x
        self.n_iter_ = int(result.nit)
        self._expand()
        return self

    def fit(self, sequences, y=None):
        raise NotImplementedError("a TrexReward is fitted to ranked snippets: fit_snippets")

    def snippet_accuracy(self, states: ArrayLike, better: ArrayLike,
                         worse: ArrayLike) -> float:
        """The fraction of snippet pairs whose better snippet the reward sums higher."""
        r = self.decision_function(np.asarray(states, dtype=float))
        return float(np.mean(r[np.asarray(better)].sum(1) > r[np.asarray(worse)].sum(1)))


@dataclasses.dataclass
class Drex:
    """What `learn_reward` learned from.

    Attributes:
      reward: the fitted `TrexReward` (on the selected components).
      utility: `reward` on full state vectors (a `FeatureUtility` where components are
        selected): what the planners score.
      demonstrations: the demonstrator's episodes (``states``, ``actions``).
      rollouts: the noisy rollouts' episodes, level by level.
      levels: each rollout's noise ε.
      better, worse: the snippet pairs ranked, indices into the rollouts' states.
      transitions: control steps run: the demonstrations' and the rollouts'.
      features: indices of the state components the reward sees (None: all).
    """

    reward: TrexReward
    utility: object
    demonstrations: list[dict]
    rollouts: list[dict]
    levels: list[float]
    better: np.ndarray
    worse: np.ndarray
    transitions: int
    features: np.ndarray | None = None

    def record(self) -> dict:
        """The JSON-ready summary: data sizes, each level's mean steps and return, and
        the fraction of training pairs the reward orders right."""
        states = np.concatenate([e["states"] for e in self.rollouts])
        by_level = {}
        for level, episode in zip(self.levels, self.rollouts, strict=True):
            by_level.setdefault(level, []).append(episode)
        return {"demonstrations": len(self.demonstrations), "rollouts": len(self.rollouts),
                "transitions": self.transitions, "pairs": len(self.better),
                "train_accuracy": self.reward.snippet_accuracy(
                    states if self.features is None else states[:, self.features],
                    self.better, self.worse),
                "demonstrator_return": float(np.mean([e["return"]
                                                      for e in self.demonstrations])),
                "levels": [{"epsilon": level,
                            "mean_steps": float(np.mean([e["steps"] for e in episodes])),
                            "mean_return": float(np.mean([e["return"] for e in episodes]))}
                           for level, episodes in by_level.items()]}


def learn_reward(env, demonstrator, *, rollout=None, noise=NOISE_SCHEDULE,
                 demonstrations: int = 5, rollouts: int = 5, snippet: int = 50,
                 pairs: int = 2000, gamma: float = 1.0, C: float = 10.0,
                 n_components: int = 300, clone: bool = True,
                 features: ArrayLike | None = None, symmetry=None, seed: int = 0) -> Drex:
    """D-REX on `env` (see the module doc): `demonstrations` episodes of `demonstrator`,
    its clone (or, ``clone=False``, the demonstrator itself) rolled out `rollouts` times
    at each ε of `noise`, `pairs` snippet pairs of `snippet` states, and the T-REX reward.

    Args:
      env: the dm_control environment the policies act in.
      demonstrator: ``policy(time_step)`` on `env` (an action index, or a control vector
        for a ``continuous`` one).
      rollout: ``(policy, count, seed) -> episodes`` with ``states`` and ``actions``
        (default: ``diva.evaluate(env, policy, count, seed, record=True)``, the task's
        own starts).
      features: indices of the state components the reward sees (None: all).
      symmetry: signs of the task's reflection on those components (None: no mirror).
      seed: seed of everything; the demonstrations and each level's rollouts run on
        episode seeds of their own drawn from it.
    """
    from diva.evaluation import evaluate
    from diva.features import FeatureUtility

    env = as_environment(env)
    if rollout is None:
        def rollout(policy, count, episode_seed):
            return evaluate(env, policy, episodes=count, seed=episode_seed, record=True)
    noise = [check_real("noise level", e, 0.0, 1.0) for e in noise]
    rng = np.random.default_rng([int(seed), 3])
    seeds = rng.integers(2**30, size=1 + len(noise))
    demos = rollout(demonstrator, check_int("demonstrations", demonstrations), int(seeds[0]))
    base = demonstrator
    if clone:
        base = ClonedPolicy(env, np.concatenate([e["states"][:-1] for e in demos]),
                            np.concatenate([e["actions"] for e in demos]))
    episodes, levels = [], []
    for k, epsilon in enumerate(noise):
        noisy = NoisyPolicy(env, base, epsilon, seed=int(seeds[1 + k]))
        done = rollout(noisy, check_int("rollouts", rollouts), int(seeds[1 + k]))
        episodes += done
        levels += [epsilon] * len(done)
    selected = None if features is None else np.asarray(features, dtype=int)
    states = [e["states"] if selected is None else e["states"][:, selected] for e in episodes]
    better, worse = snippet_pairs([len(s) for s in states], levels, pairs, snippet, rng)
    reward = TrexReward(gamma=gamma, C=C, n_components=n_components, random_state=int(seed),
                        symmetry=symmetry).fit_snippets(np.concatenate(states), better, worse)
    utility = reward if selected is None else FeatureUtility(reward, selected)
    transitions = sum(int(e["steps"]) for e in demos + episodes)
    return Drex(reward, utility, demos, episodes, levels, better, worse, transitions,
                selected)
