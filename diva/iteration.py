"""Rank policy iteration: better utilities from the greedy policy's own runs, no reward.

Plain DIVA ranks one kind of evidence, the MSS: bad behaviour gets worse as it goes on.
Iteration ``k -> k + 1`` adds a second kind, read from the runs of the greedy policy
``pi_k = argmax_a U_k(tr(s, a))`` from fresh seeded starts, with nothing but the task's
own event — the goal reached or the fall — and the step count:

- a run that reaches the goal at step ``T`` puts ``T - t`` steps to go on its state
  ``s_t``: its later states are better (the reverse of an MSS);
- a run that falls at step ``T`` puts ``T - t`` steps to the fall on ``s_t``: its later
  states are worse (an MSS);
- a run cut by its step limit bounds the count: more than ``T - t`` steps to the goal, at
  least ``T - t`` steps to the fall.

Every state so gets an interval of *steps-based merit* ``h`` (``-steps to the goal`` or
``steps to the fall``; higher is better), and ``a ≻ b`` is a constraint when
``low(a) > high(b) + margin`` — a state clearly closer to the goal (further from the fall)
than another, in the same run or across runs. Pairs are drawn among states close to each
other (within ``kappa`` of the diameter: they fix U's slope across the runs, which is what
the greedy choice among the look-ahead's neighbouring leaves reads) and among all states
(the global order), and ranked together with pairs of the original MSS. For a rank-exact
``U_{k+1}`` the greedy step is exactly policy iteration's improvement step (deterministic
dynamics, one step per decision); here it is approximate. No reward and no shaping enter:
the step count and the event are what the paper's evaluation already reads.

The loop stops when the greedy policy's score on a fixed held-out set of starts stops
improving and keeps the best utility; every transition it ran is counted.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial import cKDTree
from tqdm.auto import tqdm

from diva.checks import check_choice, check_int, check_kappa, check_real
from diva.errors import InvalidInputError
from diva.ranking import sequence_pairs

EVENTS = ("goal", "fall")
MAX_ITERATIONS = 100  # rank policy iterations per run
MAX_ITERATION_RUNS = 1000  # greedy (and held-out) runs per iteration
MAX_POOL_STATES = 20_000  # states ranked per iteration (their close pairs: ~10^6 at most)


@dataclasses.dataclass
class Run:
    """One run of a policy: ``states`` ``(steps + 1, d)`` (the start included) and whether
    it ended by the task's `event` at its last step (False: cut by a step limit)."""

    states: np.ndarray
    event: bool

    @property
    def steps(self) -> int:
        """Control steps run."""
        return len(self.states) - 1


def merit_bounds(run: Run, kind: str, max_states: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The states of `run` with the bounds ``(low, high)`` of their steps-based merit
    (higher is better; ``kind`` "goal": minus the steps to the goal, "fall": the steps to
    the fall). At most `max_states` evenly spaced states are kept (both ends included)."""
    check_choice("kind", kind, EVENTS)
    states = np.asarray(run.states, dtype=float)
    t = np.arange(len(states))
    if max_states is not None and len(states) > max_states:
        t = np.unique(np.linspace(0, len(states) - 1, max_states).round().astype(int))
    left = (len(states) - 1 - t).astype(float)  # steps from s_t to the run's end
    if kind == "goal":
        # Reached: exactly `left` steps to go; cut: more than `left`.
        high = -left if run.event else -left - 1.0
        low = high if run.event else np.full(len(t), -np.inf)
    else:
        # Fell: exactly `left` steps to the fall; cut: at least `left`.
        low = left
        high = left if run.event else np.full(len(t), np.inf)
    return states[t], np.asarray(low, dtype=float), np.asarray(high, dtype=float)


def improvement_pairs(runs: Sequence[Run], kind: str, rng: np.random.Generator, *,
                      local_pairs: int = 1500, global_pairs: int = 1500, margin: float = 5,
                      kappa: float = 0.035, max_states: int | None = 300,
                      features=None) -> tuple[np.ndarray, np.ndarray, dict]:
    """Constraints ``(better, worse)`` (state arrays ``(p, d)``) read from `runs`.

    Up to `local_pairs` pairs drawn uniformly (without repetition) among the ordered pairs
    of states within ``kappa`` of the diameter of the runs' states (min-max scaled, the
    ranker's scaling), and up to `global_pairs` drawn uniformly (with repetition) among all
    ordered pairs; a pair is ordered when one state's merit is certainly more than
    `margin` steps above the other's. At most `MAX_POOL_STATES` states take part (a
    uniform subsample beyond that, so that the close pairs stay within memory).
    `features` (indices) selects the state components the pairs are taken on and
    returned in. Also returns counts: states, candidate and drawn pairs.
    """
    check_choice("kind", kind, EVENTS)
    local_pairs = check_int("local_pairs", local_pairs, 0)
    global_pairs = check_int("global_pairs", global_pairs, 0)
    margin = check_real("margin", margin, 0.0)
    kappa = check_kappa(kappa)
    parts = [merit_bounds(r, kind, max_states) for r in runs]
    if not parts:
        raise InvalidInputError("need at least one run")
    states = np.concatenate([p[0] for p in parts])
    if features is not None:
        states = states[:, np.asarray(features)]
    low = np.concatenate([p[1] for p in parts])
    high = np.concatenate([p[2] for p in parts])
    if len(states) > MAX_POOL_STATES:
        keep = np.sort(rng.choice(len(states), MAX_POOL_STATES, replace=False))
        states, low, high = states[keep], low[keep], high[keep]

    def ordered(i, j):
        """Orients candidate pairs (better first) and drops the unordered ones."""
        first = low[i] > high[j] + margin
        second = low[j] > high[i] + margin
        return np.concatenate([i[first], j[second]]), np.concatenate([j[first], i[second]])

    lo, hi = states.min(axis=0), states.max(axis=0)
    z = (states - lo) / np.where(hi > lo, hi - lo, 1.0)
    diameter = float(np.linalg.norm(z.max(axis=0) - z.min(axis=0)))
    close = cKDTree(z).query_pairs(kappa * diameter, output_type="ndarray")
    bl, wl = ordered(close[:, 0], close[:, 1]) if len(close) else (np.zeros(0, int),) * 2
    pick = rng.permutation(len(bl))[:local_pairs]
    bl, wl = bl[pick], wl[pick]
    # Global pairs: uniform candidates, the ordered ones kept (rejection sampling).
    n = len(states)
    bg, wg = np.zeros(0, int), np.zeros(0, int)
    for _ in range(20):
        if len(bg) >= global_pairs or global_pairs == 0:
            break
        i, j = rng.integers(0, n, (2, 4 * global_pairs + 16))
        b, w = ordered(i, j)
        bg, wg = np.concatenate([bg, b]), np.concatenate([wg, w])
    bg, wg = bg[:global_pairs], wg[:global_pairs]
    better = np.concatenate([states[bl], states[bg]])
    worse = np.concatenate([states[wl], states[wg]])
    stats = {"states": n, "close_pairs": len(close), "local_pairs": len(bl),
             "global_pairs": len(bg)}
    return better, worse, stats


@dataclasses.dataclass
class IterationSettings:
    """How each iteration reads the greedy policy's runs (defaults measured on the hill
    car, docs/rank_iteration.md)."""

    runs: int = 8
    holdout: int = 4
    local_pairs: int = 1500
    global_pairs: int = 1500
    mss_pairs: int = 1000
    margin: float = 5.0
    kappa: float = 0.035
    max_states: int = 300
    accumulate: bool = True

    def validate(self) -> None:
        """Raises `InvalidInputError` naming the first bad field."""
        check_int("runs", self.runs)
        check_int("holdout", self.holdout)
        for name in ("local_pairs", "global_pairs", "mss_pairs"):
            check_int(name, getattr(self, name), 0)
        check_real("margin", self.margin, 0.0)
        check_kappa(self.kappa)
        check_int("max_states", self.max_states, 2)


@dataclasses.dataclass
class Iterate:
    """One utility of the loop and how its greedy policy did.

    Attributes:
      iteration: 0 for the plain DIVA utility.
      utility: the fitted utility (what the greedy policy climbs).
      holdout_score: the held-out starts' mean merit (minus the mean steps to the goal,
        or the mean steps to the fall; cut runs count their steps).
      transitions: control steps run so far, the MSS and every held-out run included.
      stats: the pair counts of the fit that made `utility` (empty for iteration 0).
    """

    iteration: int
    utility: object
    holdout_score: float
    transitions: int
    stats: dict


def holdout_score(runs: Sequence[Run], kind: str) -> float:
    """Mean merit of the held-out runs: ``-mean steps`` for "goal", ``mean steps`` for
    "fall" (a cut run counts the steps it ran)."""
    steps = float(np.mean([r.steps for r in runs]))
    return -steps if kind == "goal" else steps


def rank_iteration(utility, mss_pairs: tuple[np.ndarray, np.ndarray], *,
                   rollouts: Callable[[object, int], list[Run]],
                   holdout: Callable[[object], list[Run]],
                   fit: Callable[[np.ndarray, np.ndarray], object],
                   kind: str, iterations: int, transitions: int = 0,
                   settings: IterationSettings | None = None,
                   rng: np.random.Generator | None = None, features=None,
                   stop: bool = True, progress: bool = False) -> list[Iterate]:
    """Rank policy iteration from `utility` (iteration 0), at most `iterations` more.

    Args:
      utility: the plain DIVA utility U_0.
      mss_pairs: ``(better, worse)`` states of the original MSS constraints (up to
        ``settings.mss_pairs`` of them are ranked again each iteration).
      rollouts: ``(utility, k) -> runs`` of the greedy policy on `utility` from the fresh
        training starts of iteration k (seeded by the caller).
      holdout: ``utility -> runs`` from the fixed held-out starts.
      fit: ``(better, worse) -> utility`` (a ranker's ``fit_pairs``; states as `features`
        selects them).
      kind: "goal" or "fall" (see `merit_bounds`).
      transitions: transitions already used (the MSS).
      features: state components the ranker sees (None: all).
      stop: stop at the first iterate that does not improve the held-out score (False:
        run all `iterations`, for studying the loop; `best_iterate` still applies the
        stopping rule, so the chosen utility is the same).

    Returns:
      The iterates, plain DIVA first. `best_iterate` picks the one to use.
    """
    check_choice("kind", kind, EVENTS)
    iterations = check_int("iterations", iterations, 0)
    settings = settings or IterationSettings()
    settings.validate()
    rng = np.random.default_rng(0) if rng is None else rng
    held = holdout(utility)
    used = int(transitions) + sum(r.steps for r in held)
    history = [Iterate(0, utility, holdout_score(held, kind), used, {})]
    mss_better, mss_worse = (np.asarray(a, dtype=float) for a in mss_pairs)
    pool: list[Run] = []
    for k in tqdm(range(1, iterations + 1), desc="iterations", disable=not progress,
                  leave=False):
        current = history[-1].utility
        runs = rollouts(current, k)
        used += sum(r.steps for r in runs)
        pool = (pool if settings.accumulate else []) + list(runs)
        better, worse, stats = improvement_pairs(
            pool, kind, rng, local_pairs=settings.local_pairs,
            global_pairs=settings.global_pairs, margin=settings.margin,
            kappa=settings.kappa, max_states=settings.max_states, features=features)
        pick = rng.permutation(len(mss_better))[:settings.mss_pairs]
        stats["mss_pairs"] = len(pick)
        better = np.concatenate([better, mss_better[pick]])
        worse = np.concatenate([worse, mss_worse[pick]])
        new = fit(better, worse)
        held = holdout(new)
        used += sum(r.steps for r in held)
        history.append(Iterate(k, new, holdout_score(held, kind), used, stats))
        if stop and _no_gain(history):
            break  # no improvement on the held-out starts: stop, keep the best
    return history


def _no_gain(history: Sequence[Iterate]) -> bool:
    return history[-1].holdout_score <= max(h.holdout_score for h in history[:-1])


def stopped(history: Sequence[Iterate]) -> list[Iterate]:
    """The iterates the stopping rule runs: up to and including the first one whose
    held-out score is no better than every earlier one's."""
    for k in range(1, len(history)):
        if _no_gain(history[: k + 1]):
            return list(history[: k + 1])
    return list(history)


def mss_pairs(sequences, constraints: str, n_pairs: int, rng: np.random.Generator,
              features=None) -> tuple[np.ndarray, np.ndarray]:
    """The ``(better, worse)`` states of the MSS constraints (`diva.ranking.sequence_pairs`
    on `sequences`, earlier better), on the components `features` selects."""
    states = np.concatenate(sequences)
    if features is not None:
        states = states[:, np.asarray(features)]
    better, worse = sequence_pairs([len(q) for q in sequences], constraints, n_pairs, rng)
    return states[better], states[worse]


def iteration_record(history: Sequence[Iterate]) -> dict:
    """The JSON-ready record of a loop: each iterate's held-out score, transitions and
    pair counts, the selected iteration, and the transitions the loop ran."""
    return {"iterations": [{"iteration": h.iteration, "holdout_score": h.holdout_score,
                            "transitions": h.transitions, **h.stats} for h in history],
            "selected_iteration": best_iterate(history).iteration,
            "transitions": history[-1].transitions}


def best_iterate(history: Sequence[Iterate]) -> Iterate:
    """The iterate the loop keeps: the best held-out score among the iterates the stopping
    rule runs (`stopped`), the earliest among ties."""
    return max(stopped(history), key=lambda h: (h.holdout_score, -h.iteration))
