"""Model-free DIVA: a state-action utility (Qutility) ranked from transitions and a utility.

1. Transitions ``(s, a, s')`` from a behaviour — by default uniformly random actions from
   uniformly random states (the natural reading of the paper) — or, where actions act
   late, ``(s, a, s', a', s'')`` with a random second action ``a'``.
2. Pairs of transitions drawn uniformly among those whose states are close,
   ``||s1 - s2|| < kappa * diameter`` (after the utility's own state scaling; the diameter
   is that of the sampled states).
3. Each pair is ordered by the utility gain: ``(s1, a1) ≻ (s2, a2)`` when
   ``U(s1') - U(s1) > U(s2') - U(s2)`` (late variant: ``U(s1'') - U(s1) > ...``).
   The paper's mountain-car paragraph prints this gain with the opposite sign; its bicycle
   paragraph and its intuition ("(s1, a1) ≻ (s2, a2) if U(s1') ≻ U(s2')") agree with the
   sign used here, which is the one under which a better action earns the higher rank.
4. A RankSVM on state-action inputs gives ``Q_U(s, a)``; the policy is
   ``argmax_a Q_U(s, a)`` and needs no simulator at decision time.

Encoding: the input of ``(s, a)`` is the state concatenated with the action's one-hot
vector times `action_scale`, in one Gaussian kernel, so
``k((s, a), (t, b)) = k_s(s, t) * exp(-gamma * 2 * action_scale^2 * [a != b])``: a small
`action_scale` shares information between actions, a large one gives one utility per action.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError

from diva.actions import action_table, as_environment, state_vector
from diva.checks import check_int, check_kappa
from diva.errors import InvalidInputError
from diva.lookahead import as_utility
from diva.mss import set_start
from diva.simulator import MuJoCoSimulator, preserved
from diva.types import ArrayLike, Environment, UtilityLike


@dataclasses.dataclass
class Transitions:
    """Sampled transitions: ``states`` (n, d), ``actions`` (n,), ``next_states`` (n, d);
    late variant also ``second_actions`` (n,) and ``final_states`` (n, d)."""

    states: np.ndarray
    actions: np.ndarray
    next_states: np.ndarray
    second_actions: np.ndarray | None = None
    final_states: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.states)

    @property
    def outcomes(self) -> np.ndarray:
        """The states whose utility gain ranks the pair: s'' if recorded, else s'."""
        return self.next_states if self.final_states is None else self.final_states


def sample_transitions(env, n: int, start="random", late: bool = False,
                       seed: int | np.random.Generator | None = 0,
                       simulator: MuJoCoSimulator | None = None) -> Transitions:
    """`n` transitions of uniformly random actions from `start` states (``"random"``: the
    task's `random_state`; or a callable ``rng -> state``) on `env`'s physics, through
    the task (its action noise applies; `simulator`, if given, must be built with
    ``through_task=True``). The physics is restored afterwards."""
    env = as_environment(env)
    sim = MuJoCoSimulator.from_env(env, through_task=True) if simulator is None else simulator
    with preserved(sim):
        return transitions_from_simulator(sim, lambda rng: set_start(env, start, rng), n,
                                          late=late, seed=seed)


def transitions_from_simulator(sim, reset, n: int, late: bool = False, step=None,
                               seed: int | np.random.Generator | None = 0) -> Transitions:
    """`n` transitions on any `Simulator`: ``reset(rng)`` sets a start state, then uniformly
    random actions are applied with ``step(action)`` (default ``sim.step``)."""
    n = check_int("n", n)
    rng = np.random.default_rng(seed)  # passes a Generator through
    step = sim.step if step is None else step
    columns: dict[str, list] = {k: [] for k in ("s", "a", "s1", "a1", "s2")}
    for _ in range(n):
        reset(rng)
        columns["s"].append(sim.state_vector())
        action = int(rng.integers(sim.n_actions))
        step(action)
        columns["a"].append(action)
        columns["s1"].append(sim.state_vector())
        if late:
            second = int(rng.integers(sim.n_actions))
            step(second)
            columns["a1"].append(second)
            columns["s2"].append(sim.state_vector())
    return Transitions(np.array(columns["s"]), np.array(columns["a"]), np.array(columns["s1"]),
                       np.array(columns["a1"]) if late else None,
                       np.array(columns["s2"]) if late else None)


def trajectory_transitions(sim, reset, n: int, late: bool = False, step=None,
                           terminated=None, max_length: int = 10_000, hold: int = 1,
                           seed: int | np.random.Generator | None = 0,
                           exact=None) -> Transitions:
    """`n` consecutive transitions along runs of uniformly random actions: each run starts
    at ``reset(rng)`` and goes on until ``terminated()`` (e.g. a fall) or `max_length`
    actions; every action ``s_t -> s_t+1`` (late: ``-> s_t+2``, the next random action)
    is one transition. Each action is applied for `hold` control steps (its outcome is
    then the state `hold` steps later). Suits tasks whose random states would rarely be
    κ-close (the bicycle).

    `exact`: a noise-free simulator on the same state as `sim` (its buffers restore
    `sim`'s states): each transition's outcome is then the one `exact` gives from the
    recorded full state (the look-ahead's nominal leaf, without the task's noise) instead
    of the observed one; the runs themselves, and every random draw, are unchanged."""
    n = check_int("n", n)
    hold = check_int("hold", hold)
    rng = np.random.default_rng(seed)
    step = sim.step if step is None else step
    states, actions = [], []
    rows: list[tuple] = []

    def saved() -> np.ndarray:
        buffer = sim.new_buffer()
        sim.save(buffer)
        return buffer

    while len(rows) < n:
        reset(rng)
        states, actions = [sim.state_vector()], []
        buffers = [saved()] if exact is not None else None
        ended = False
        for _ in range(max_length):
            action = int(rng.integers(sim.n_actions))
            for _ in range(hold):
                step(action)
                ended = terminated is not None and terminated()
                if ended:
                    break
            actions.append(action)
            states.append(sim.state_vector())
            if buffers is not None:
                buffers.append(saved())
            if ended:
                break
        horizon = 2 if late else 1
        for t in range(len(actions) - horizon + 1):
            following, final = states[t + 1], states[t + 2] if late else None
            if exact is not None:
                exact.restore(buffers[t])
                exact.step(actions[t], hold)
                following = exact.state_vector()
                if late:
                    exact.step(actions[t + 1], hold)
                    final = exact.state_vector()
            rows.append((states[t], actions[t], following,
                         actions[t + 1] if late else None, final))
    rows = rows[:n]
    return Transitions(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                       np.array([r[2] for r in rows]),
                       np.array([r[3] for r in rows]) if late else None,
                       np.array([r[4] for r in rows]) if late else None)


def branch_transitions(sim, reset, n_states: int, hold: int = 1, step=None,
                       terminated=None, seed: int | np.random.Generator | None = 0,
                       exact=None, along_falls: bool = False,
                       max_length: int = 10_000) -> Transitions:
    """Every action from each of `n_states` states: the state is saved, and each action in
    turn is applied from it for `hold` control steps with ``step(action)`` (default
    ``sim.step``; stopping early at ``terminated()``, e.g. a fall). Row
    ``k * n_actions + a`` is action `a` from state `k` (`same_state_pairs` pairs them).

    The states: each drawn by ``reset(rng)``; or, `along_falls`, those of runs of random
    actions from ``reset(rng)`` until ``terminated()`` or `max_length` actions (each run
    goes on from one uniformly drawn action's outcome, tried last).

    `exact`: a noise-free simulator on the same state as `sim` (as in
    `trajectory_transitions`): the actions are then tried with ``exact.step``, so each
    outcome is the nominal one, without the task's noise (the runs along falls go on with
    ``step``, the noise included). Needs a simulator that can be put in any state (as the
    paper's random-state transitions do); none at decision time."""
    n_states = check_int("n_states", n_states)
    hold = check_int("hold", hold)
    rng = np.random.default_rng(seed)
    step = sim.step if step is None else step
    branch = step if exact is None else exact.step
    n = sim.n_actions
    buffer = sim.new_buffer()
    states = np.empty((n_states * n, len(sim.state_vector())))
    outcomes = np.empty_like(states)

    def held(action: int, advance) -> bool:
        for _ in range(hold):
            advance(action)
            if terminated is not None and terminated():
                return True
        return False

    k = 0
    while k < n_states:
        reset(rng)
        for _ in range(max_length if along_falls else 1):
            states[k * n: (k + 1) * n] = sim.state_vector()
            sim.save(buffer)
            own = int(rng.integers(n)) if along_falls else n - 1
            for action in [a for a in range(n) if a != own] + [own]:  # own last: go on
                sim.restore(buffer)
                ended = held(action, branch)
                outcomes[k * n + action] = sim.state_vector()
            if exact is not None and along_falls:  # the run goes on with the task's noise
                sim.restore(buffer)
                ended = held(own, step)
            k += 1
            if ended or k == n_states:
                break
    return Transitions(states, np.tile(np.arange(n), n_states), outcomes)


def same_state_pairs(n_states: int, n_actions: int, count: int,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """`count` index pairs ``(i, j)`` drawn uniformly without replacement among the pairs
    of one state's outcomes in `branch_transitions`' layout (all of them if fewer), in
    the layout's order: each constraint then says which action is better *there*."""
    first, second = np.triu_indices(n_actions, k=1)
    base = np.arange(n_states)[:, None] * n_actions
    i, j = (base + first).ravel(), (base + second).ravel()
    pick = np.sort(rng.choice(len(i), size=min(count, len(i)), replace=False))
    return i[pick], j[pick]


MAX_LISTED_PAIRS = 5_000_000  # close pairs listed at once (80 MB); beyond, they are drawn


def close_pairs(states: np.ndarray, n_pairs: int, kappa: float, scale=None,
                rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """`n_pairs` index pairs ``(i, j)``, ``i < j``, drawn uniformly without replacement from
    all pairs with ``||z_i - z_j|| < kappa * diameter`` (``z = scale(s)``; the diameter
    of the z set).

    All close pairs are found with a KD-tree and sampled uniformly, so the pairs carry no
    bias toward any region beyond the density of the transitions themselves (rejection
    sampling of uniform pairs gives the same distribution, but at kappa = 1 % in 4-D it
    would reject ~10^6 draws per pair). Returns ``(i, j, stats)``; `stats` counts the
    candidate pairs and the rejected (too far) ones.
    """
    n_pairs = check_int("n_pairs", n_pairs)
    kappa = check_kappa(kappa)
    z = np.asarray(states, dtype=float) if scale is None else scale(np.asarray(states, float))
    if len(z) < 2:
        raise InvalidInputError(f"need at least 2 transitions to pair, got {len(z)}")
    rng = np.random.default_rng() if rng is None else rng
    diameter = float(pdist(z).max()) if len(z) <= 6000 else _approx_diameter(z)
    radius = kappa * diameter
    tree = cKDTree(z)
    candidates = len(z) * (len(z) - 1) // 2
    within = (int(tree.count_neighbors(tree, radius)) - len(z)) // 2  # counted, not listed
    if within > MAX_LISTED_PAIRS:
        return _draw_close_pairs(z, n_pairs, radius, rng, candidates, within, diameter)
    close = tree.query_pairs(radius, p=2.0, output_type="ndarray")
    # query_pairs uses <=; the definition is strict.
    close = close[np.linalg.norm(z[close[:, 0]] - z[close[:, 1]], axis=1) < radius]
    if len(close) < n_pairs:
        raise InvalidInputError(
            f"only {len(close)} transition pairs are within kappa={kappa} of the diameter "
            f"(of {candidates}); need n_pairs={n_pairs}: raise kappa or sample more "
            "transitions")
    chosen = close[np.sort(rng.choice(len(close), size=n_pairs, replace=False))]
    stats = {"transitions": len(z), "candidate_pairs": candidates, "close_pairs": len(close),
             "rejected_pairs": candidates - len(close),
             "acceptance_rate": len(close) / candidates, "diameter": diameter,
             "radius": radius}
    return chosen[:, 0], chosen[:, 1], stats


def _draw_close_pairs(z: np.ndarray, n_pairs: int, radius: float, rng: np.random.Generator,
                      candidates: int, within: int, diameter: float):
    """`close_pairs` where the close pairs are too many to list (κ near 1): uniform pairs
    ``i < j`` drawn in batches, the close ones kept, repeats dropped, until `n_pairs` —
    the same distribution (uniform without replacement over the close pairs), and cheap
    here, since more than `MAX_LISTED_PAIRS` close pairs make the acceptance rate high."""
    if within < n_pairs:  # (only reachable with a huge n_pairs: the constraint bound)
        raise InvalidInputError(f"only {within} transition pairs are within the radius; "
                                f"need n_pairs={n_pairs}")
    chosen: dict[tuple[int, int], None] = {}
    while len(chosen) < n_pairs:
        draw = rng.integers(len(z), size=(4 * n_pairs, 2))
        draw = np.sort(draw[draw[:, 0] != draw[:, 1]], axis=1)
        draw = draw[np.linalg.norm(z[draw[:, 0]] - z[draw[:, 1]], axis=1) < radius]
        for i, j in draw.tolist():
            chosen.setdefault((i, j), None)
            if len(chosen) == n_pairs:
                break
    pairs = np.array(sorted(chosen))
    stats = {"transitions": len(z), "candidate_pairs": candidates, "close_pairs": within,
             "rejected_pairs": candidates - within, "acceptance_rate": within / candidates,
             "diameter": diameter, "radius": radius}
    return pairs[:, 0], pairs[:, 1], stats


def _approx_diameter(z: np.ndarray, rounds: int = 8) -> float:
    """The diameter by repeated farthest-point sweeps (a lower bound, exact in practice for
    compact point clouds); used above 6,000 points, where pdist would be too large."""
    index, best = 0, 0.0
    for _ in range(rounds):
        distances = np.linalg.norm(z - z[index], axis=1)
        far = int(distances.argmax())
        if distances[far] <= best:
            break
        best, index = float(distances[far]), far
    return best


def given_pairs(pairs, n: int) -> tuple[np.ndarray, np.ndarray]:
    """`pairs` ``(i, j)`` as two index arrays into `n` transitions, checked: one shape,
    at least one pair, every index in range, no transition paired with itself."""
    try:
        i, j = (np.asarray(p) for p in pairs)
    except (TypeError, ValueError):
        raise InvalidInputError("pairs must be two index arrays (i, j)") from None
    if (i.ndim != 1 or i.shape != j.shape or len(i) == 0
            or not (np.issubdtype(i.dtype, np.integer) and np.issubdtype(j.dtype, np.integer))):
        raise InvalidInputError(f"pairs must be two non-empty integer arrays of one length, "
                                f"got shapes {i.shape} and {j.shape}")
    if min(i.min(), j.min()) < 0 or max(i.max(), j.max()) >= n or np.any(i == j):
        raise InvalidInputError(f"pairs must index two different transitions of {n}")
    return i.astype(int), j.astype(int)


def order_by_gain(transitions: Transitions, utility, i: np.ndarray, j: np.ndarray):
    """Orders each pair by utility gain: returns ``(better, worse)`` transition indices
    with ``U(out_b) - U(s_b) > U(out_w) - U(s_w)``; ties are dropped."""
    u = as_utility(utility)
    gain = u(transitions.outcomes) - u(transitions.states)
    first_better = gain[i] > gain[j]
    tie = gain[i] == gain[j]
    better = np.where(first_better, i, j)[~tie]
    worse = np.where(first_better, j, i)[~tie]
    return better, worse


class Qutility(BaseEstimator):
    """State-action utility ``Q_U(s, a)`` ranked from transitions (model-free DIVA).

    The utility whose gains rank the pairs is an argument of `fit`, not of the
    constructor: it is training data (like `y`), learned beforehand from the MSS, and
    `clone` must not copy a fitted model.

    Args:
      n_actions: size of the discrete action set.
      n_pairs: number of κ-close transition pairs to rank.
      kappa: closeness, a fraction of the diameter of the sampled (scaled) states.
      gamma, C: of the ranker on ``(state, action_scale * one_hot(a))``.
      action_scale: weight of the action one-hot in the kernel (see the module docstring).
      random_state: seed of the pair sampling.
      features: None, or indices of the state components the Qutility sees.
      symmetry: None, or signs ``(d,)`` of a reflection ``g`` of the full state with
        `action_map`: then ``Q(g s, m(a)) = Q(s, a)`` exactly (every constraint is also
        fed mirrored, and `q_values` averages a state-action with its mirror image).
      action_map: the action permutation ``m`` of the reflection (a sequence, ``m[a]``).
      ranker: ``"exact"`` (`RankSVM`, at most a few thousand pairs), ``"fast"``
        (`FastRankSVM`, linear in the pairs) or ``"quadratic"`` (`QuadraticRankSVM`: as
        fast, on the degree-2 monomials of state and one-hot action, so
        ``Q(s, a) = c_a + l_a . s + s' M s``; `gamma` unused).

    Attributes:
      ranker_: the fitted ranker on state-action inputs.
      pair_stats_: draws, rejections and the κ radius of the pair sampling.
    """

    def __init__(self, n_actions: int = 3, n_pairs: int = 500, kappa: float = 0.1,
                 gamma: float = 1.0, C: float = 10.0, action_scale: float = 1.0,
                 random_state: int = 0, features: Sequence[int] | None = None,
                 symmetry: Sequence[float] | None = None,
                 action_map: Sequence[int] | None = None,
                 ranker: str = "exact"):
        self.n_actions = n_actions
        self.n_pairs = n_pairs
        self.kappa = kappa
        self.gamma = gamma
        self.C = C
        self.action_scale = action_scale
        self.random_state = random_state
        self.features = features
        self.symmetry = symmetry
        self.action_map = action_map
        self.ranker = ranker

    def _inputs(self, states: np.ndarray, actions: np.ndarray) -> np.ndarray:
        one_hot = np.zeros((len(states), self.n_actions))
        one_hot[np.arange(len(states)), actions] = self.action_scale
        scaled = (states[:, self.features_] - self.state_offset_) * self.state_factor_
        return np.concatenate([scaled, one_hot], axis=1)

    def _check_mirror(self, d: int) -> None:
        if (self.symmetry is None) != (self.action_map is None):
            raise InvalidInputError("symmetry and action_map go together (give both or neither)")
        if self.symmetry is None:
            self.signs_ = self.mirror_actions_ = None
            return
        signs = np.asarray(self.symmetry, dtype=float)
        if signs.shape != (d,) or not np.all(np.abs(signs) == 1.0):
            raise InvalidInputError(f"symmetry must be {d} signs (+1/-1), got {self.symmetry!r}")
        mapping = np.asarray(self.action_map, dtype=int)
        if sorted(mapping.tolist()) != list(range(self.n_actions)) \
                or not np.array_equal(mapping[mapping], np.arange(self.n_actions)):
            raise InvalidInputError(
                f"action_map must be an involution of range({self.n_actions}), "
                             f"got {self.action_map!r}")
        self.signs_, self.mirror_actions_ = signs, mapping

    def fit(self, transitions: Transitions, utility: UtilityLike,
            pairs: tuple[np.ndarray, np.ndarray] | None = None) -> Qutility:
        """Ranks κ-close transition pairs by the gain of `utility` (a fitted ranker, whose
        state scaling also measures closeness, or any batch utility); `pairs`: ``(i, j)``,
        the transition pairs to rank instead (index arrays, e.g. the outcomes of every
        action from one state; `n_pairs` and `kappa` are then unused)."""
        from diva.fast_ranking import make_ranker  # (fast_ranking imports this module's peers)

        check_int("n_actions", self.n_actions)
        if len(transitions) < 2:
            raise InvalidInputError(f"need at least 2 transitions, got {len(transitions)}")
        actions = np.asarray(transitions.actions)
        if actions.min() < 0 or actions.max() >= self.n_actions:
            raise InvalidInputError(f"actions must be in [0, {self.n_actions}), got "
                                    f"[{actions.min()}, {actions.max()}]")
        d = transitions.states.shape[1]
        self.features_ = (np.arange(d) if self.features is None
                          else np.asarray(self.features, dtype=int))
        self._check_mirror(d)
        rng = np.random.default_rng(self.random_state)
        scale = getattr(utility, "scaled_states", None)
        if pairs is None:
            i, j, self.pair_stats_ = close_pairs(transitions.states, self.n_pairs,
                                                 self.kappa, scale=scale, rng=rng)
        else:
            i, j = given_pairs(pairs, len(transitions))
            self.pair_stats_ = {"transitions": len(transitions), "given_pairs": len(i)}
        better, worse = order_by_gain(transitions, utility, i, j)
        self.pair_stats_["ties_dropped"] = int(len(i) - len(better))
        states, b_actions, w_actions = transitions.states, actions[better], actions[worse]
        b_states, w_states = states[better], states[worse]
        if self.signs_ is not None:  # every constraint also as its mirror image
            b_states = np.concatenate([b_states, b_states * self.signs_])
            w_states = np.concatenate([w_states, w_states * self.signs_])
            b_actions = np.concatenate([b_actions, self.mirror_actions_[b_actions]])
            w_actions = np.concatenate([w_actions, self.mirror_actions_[w_actions]])
            states = np.concatenate([states, states * self.signs_])
        # States are scaled to [0, 1] over the transitions here, not by the ranker, so that
        # the one-hot's weight `action_scale` is not scaled away. With a mirror the range
        # covers the mirrored states too, so the scaling commutes with the reflection.
        view = states[:, self.features_]
        lo, hi = view.min(axis=0), view.max(axis=0)
        self.state_offset_ = lo
        self.state_factor_ = 1.0 / np.where(hi > lo, hi - lo, 1.0)
        self.ranker_ = make_ranker(self.ranker, gamma=self.gamma, C=self.C, scale=None,
                                   random_state=self.random_state)
        self.ranker_.fit_pairs(self._inputs(b_states, b_actions),
                               self._inputs(w_states, w_actions))
        return self

    def q_values(self, states: ArrayLike) -> np.ndarray:
        """``Q_U(s, a)`` for every action: ``(n, n_actions)``."""
        if not hasattr(self, "ranker_"):
            raise NotFittedError("this Qutility is not fitted yet; call fit first")
        states = np.atleast_2d(np.asarray(states, dtype=float))
        values = self._raw_q(states)
        if self.signs_ is not None:
            # Q(s, a) and Q(g s, m(a)) averaged: exactly symmetric (float + commutes).
            values = 0.5 * (values + self._raw_q(states * self.signs_)[:, self.mirror_actions_])
        return values

    def _raw_q(self, states: np.ndarray) -> np.ndarray:
        # `_inputs` of every (state, action), each state scaled once before it is
        # repeated (elementwise: the same bits), scored without the ranker's input checks:
        # this runs once per decision of a 30,000-step episode.
        n, k = len(states), self.n_actions
        scaled = (states[:, self.features_] - self.state_offset_) * self.state_factor_
        d = scaled.shape[1]
        inputs = np.empty((n * k, d + k))
        inputs[:, :d] = np.repeat(scaled, k, axis=0)
        one_hot = inputs[:, d:]
        one_hot.fill(0.0)
        one_hot.reshape(n, k, k)[:, np.arange(k), np.arange(k)] = self.action_scale
        return self.ranker_._scores(inputs).reshape(n, k)

    def best_actions(self, states: ArrayLike) -> np.ndarray:
        """``argmax_a Q_U(s, a)`` per state (ties to the lowest index)."""
        return np.argmax(self.q_values(states), axis=1)


class QPolicy:
    """``argmax_a Q_U(s, a)`` on a dm_control environment's state vector (or on what
    ``observe(env)`` returns, the states the Qutility was fitted on): no simulator."""

    def __init__(self, env: Environment, qutility: Qutility,
                 observe: Callable | None = None):
        env = as_environment(env)
        names, _ = action_table(env)
        if len(names) != qutility.n_actions:
            raise InvalidInputError(f"the Qutility has {qutility.n_actions} actions, the task "
                                    f"{len(names)}")
        self.env = env
        self.qutility = qutility
        self.observe = state_vector if observe is None else observe

    def __call__(self, time_step=None) -> int:
        del time_step
        return int(self.qutility.best_actions(self.observe(self.env)[None, :])[0])


def model_based_agreement(env, qutility: Qutility, utility, states, *, depth: int = 1,
                          hold: int = 1, simulator=None, set_state=None) -> float:
    """Proposition 2, empirically: over `states`, the fraction where
    ``argmax_a Q_U(s, a)`` equals the look-ahead's ``argmax_a U(tr(s, a))`` (`depth` and
    `hold` as `diva.lookahead.LookAhead`'s). The look-ahead runs on `env`'s physics, each
    state set by its task; or, given `simulator` and ``set_state(state)``, on that
    simulator (Randløv's equations)."""
    from diva.lookahead import LookAhead

    if simulator is None:
        simulator = MuJoCoSimulator.from_env(env)
        set_state = lambda state: env.task.set_state(env.physics, state)  # noqa: E731
    lookahead = LookAhead(simulator, utility, depth=depth, hold=hold)
    chosen = qutility.best_actions(np.asarray(states))
    agree = 0
    with preserved(simulator):
        for state, action in zip(states, chosen, strict=True):
            set_state(state)
            agree += int(lookahead.best_action() == action)
    return agree / len(states)
