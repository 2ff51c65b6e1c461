"""Ranking SVM with a Gaussian kernel: the utility U that orders every MSS.

Each constraint says state ``a`` is better than state ``b``: ``U(a) > U(b)``. With
``U(x) = <w, phi(x)>`` for the Gaussian feature map ``phi`` this is a linear SVM on
``phi(a) - phi(b)`` without a bias (Herbrich et al. 2000; Joachims 2002), solved exactly
here as `sklearn.svm.SVC` on the precomputed pair kernel

    K((a, b), (c, d)) = k(a, c) - k(a, d) - k(b, c) + k(b, d).

Every pair is fed twice, as ``(a, b) -> +1`` and ``(b, a) -> -1``: the problem is then
symmetric under ``bias -> -bias``, so libsvm's bias comes out 0 (checked in `fit`) and the
solution is the bias-free ranking SVM. Each copy gets ``C / 2`` so that `C` is the cost of
one violated constraint. The utility is expanded over the distinct support states,
``U(x) = sum_j w_j k(x, z_j)``, so scoring costs one kernel row per support state.
"""

from __future__ import annotations

import json
import numbers
from collections.abc import Sequence

import numpy as np
from scipy.sparse import issparse
from sklearn.base import BaseEstimator
from sklearn.exceptions import NotFittedError
from sklearn.svm import SVC

from diva.checks import check_choice, check_int, check_real
from diva.errors import InvalidInputError, InvalidInputTypeError
from diva.saved import (
    SavedUtilityError,
    check_count,
    check_positive,
    check_shapes,
    read_npz,
    read_params,
)
from diva.types import ArrayLike, PathLike

CONSTRAINTS = ("sampled", "consecutive", "all")
# The libsvm problem holds every constraint twice (see above): a (2p)^2 float64 Gram
# matrix, built with two temporaries of that size. 6,000 constraints (symmetry copies
# included) = 1.2 GB each, about 3.5 GB at the peak.
MAX_EXACT_CONSTRAINTS = 6_000
# Any ranker: two int64 indices per constraint (160 MB at this bound) before the solver.
MAX_CONSTRAINTS = 10_000_000
# Kernel entries of one decision_function block (512 MB): larger batches go in slices, so
# the block stays bounded (a batch below it takes the one-block path unchanged; slices
# agree with it to ~1e-11, not bit for bit, so the bound sits above every batch the
# studies score: 12,000 support states x 5,000 states is 6e7).
_KERNEL_CHUNK = 2**26
_SCORE_BLOCK = 1024  # rows of the pair comparison matrix `score` holds at once
_GRAM_ROWS = 16  # rows of the pair kernel `_pair_gram` builds at once (~1 MB at 6,000 pairs)
# libsvm's row cache (MB). On a precomputed gram a row it does not hold is a gather from the
# gram, cheaper than faulting in a large cache anew at every fit; the results do not depend
# on it (the cache holds the rows' values, not a different arithmetic).
_SVM_CACHE_MB = 100


def constraint_count(lengths, constraints: str = "sampled", n_pairs: int = 2000) -> int:
    """The number of ranking constraints `sequence_pairs` makes from sequences of
    `lengths` (computed without building them)."""
    lengths = [int(n) for n in lengths]
    if constraints == "consecutive":
        return sum(n - 1 for n in lengths)
    total = sum(n * (n - 1) // 2 for n in lengths)
    return total if constraints == "all" else min(int(n_pairs), total)


def check_constraint_count(count: int, ranker: str = "exact") -> int:
    """`count`, if a ranker of kind `ranker` ("exact" or "fast") can hold that many
    constraints; raises `InvalidInputError` with the count and the limit otherwise."""
    limit = MAX_EXACT_CONSTRAINTS if ranker == "exact" else MAX_CONSTRAINTS
    if count > limit:
        raise InvalidInputError(
            f"{count:,} ranking constraints (symmetry copies included) is more than the "
            f"{'exact RankSVM' if ranker == 'exact' else 'ranker'}'s {limit:,}; use fewer or "
            "sampled pairs" + (" or the fast ranker" if ranker == "exact" else ""))
    return count


def _dense(array, what: str) -> np.ndarray:
    """`array` as a float array; sparse and complex input refused (scikit-learn's
    wording: a ranker over states needs dense real vectors)."""
    if issparse(array):
        raise InvalidInputTypeError(f"{what}: sparse input is not supported; pass dense "
                                    "(length, d) arrays")
    if np.iscomplexobj(array):
        raise InvalidInputError(f"{what}: Complex data not supported")
    return np.asarray(array, dtype=float)


def _check_sequences(sequences) -> list[np.ndarray]:
    if issparse(sequences) or (isinstance(sequences, np.ndarray) and sequences.ndim == 2):
        sequences = [sequences]
    sequences = [_dense(seq, "sequences") for seq in sequences]
    if not sequences:
        raise InvalidInputError("need at least one sequence, got none")
    dims = {seq.shape[1] if seq.ndim == 2 else None for seq in sequences}
    if None in dims or len(dims) != 1:
        raise InvalidInputError(
            f"sequences must be 2-D (length, d) arrays of one d, got shapes "
            f"{[seq.shape for seq in sequences]}")
    if dims == {0}:
        raise InvalidInputError(f"sequences have 0 feature(s) (shape={sequences[0].shape}) "
                                "while a minimum of 1 is required.")
    for i, seq in enumerate(sequences):
        if len(seq) < 2:
            raise InvalidInputError(
                f"sequence {i} has {len(seq)} state(s) (n_samples = {len(seq)}); an MSS "
                "needs at least 2")
        if not np.all(np.isfinite(seq)):
            raise InvalidInputError(f"sequence {i} holds NaN or infinite states")
    return sequences


def sequence_pairs(lengths, constraints: str = "sampled", n_pairs: int = 2000,
                   rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(better, worse)`` into the stacked states of sequences of `lengths`.

    - ``"consecutive"``: ``(t, t + 1)`` within each sequence;
    - ``"all"``: every ``(i, j)`` with ``i < j`` within a sequence;
    - ``"sampled"``: `n_pairs` distinct pairs ``i < j`` drawn uniformly from the ``"all"``
      set (fewer if that set is smaller).
    """
    check_constraint_count(constraint_count(lengths, constraints, n_pairs), "fast")
    lengths = np.asarray(lengths, dtype=int)
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    if constraints == "consecutive":
        better = np.concatenate(
            [o + np.arange(n - 1) for o, n in zip(offsets, lengths, strict=True)])
        return better, better + 1
    counts = lengths * (lengths - 1) // 2
    if constraints == "all" or (constraints == "sampled" and counts.sum() <= n_pairs):
        parts = [np.triu_indices(n, k=1) for n in lengths]
        better = np.concatenate([o + i for o, (i, _) in zip(offsets, parts, strict=True)])
        worse = np.concatenate([o + j for o, (_, j) in zip(offsets, parts, strict=True)])
        return better, worse
    if constraints != "sampled":
        raise InvalidInputError(f"constraints must be one of {CONSTRAINTS}, got {constraints!r}")
    rng = np.random.default_rng() if rng is None else rng
    # Uniform over all within-sequence pairs: a sequence in proportion to its pair count,
    # then two distinct positions in it. Repeated pairs are dropped (first draw kept) and
    # more are drawn until there are n_pairs.
    weights = counts / counts.sum()
    drawn = np.empty((0, 2), dtype=int)
    while True:
        seq = rng.choice(len(lengths), size=2 * n_pairs, p=weights)
        i = rng.integers(0, lengths[seq])
        j = rng.integers(0, lengths[seq] - 1)
        j = j + (j >= i)  # distinct from i
        new = np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1) + offsets[seq, None]
        drawn = np.concatenate([drawn, new])
        _, first = np.unique(drawn, axis=0, return_index=True)
        if len(first) >= n_pairs:
            pairs = drawn[np.sort(first)[:n_pairs]]
            break
    return pairs[:, 0], pairs[:, 1]


class RankSVM(BaseEstimator):
    """Exact Gaussian-kernel ranking SVM; `decision_function` is the learned utility.

    Args:
      gamma: Gaussian kernel width ``k(x, z) = exp(-gamma ||x - z||^2)`` on scaled states.
      C: cost of one violated ranking constraint.
      constraints: which pairs of an MSS become constraints, ``"sampled"``,
        ``"consecutive"`` or ``"all"`` (see `sequence_pairs`).
      n_pairs: number of sampled pairs (``constraints="sampled"``).
      scale: ``"minmax"`` maps each state coordinate to [0, 1] over the training states;
        ``None`` uses raw states.
      random_state: seed for the pair sampling.
      symmetry: None, or signs ``(d,)`` of a reflection ``g`` under which the value is
        invariant, ``V(g s) = V(s)`` (the bicycle declares ``s -> -s``). Every state and
        every constraint is then also fed mirrored, so the exact solution satisfies
        ``U(g s) = U(s)``; the constraint count doubles.

    Attributes:
      support_vectors_: ``(m, d)`` distinct support states (scaled).
      dual_coef_: ``(m,)`` their weights ``w_j``.
      scale_offset_, scale_factor_: the state scaling ``(x - offset) * factor``.
      n_constraints_: number of ranking constraints fitted.
    """

    def __init__(self, gamma: float = 5.0, C: float = 10.0, constraints: str = "sampled",
                 n_pairs: int = 2000, scale: str | None = "minmax", random_state: int = 0,
                 symmetry: Sequence[float] | None = None):
        self.gamma = gamma
        self.C = C
        self.constraints = constraints
        self.n_pairs = n_pairs
        self.scale = scale
        self.random_state = random_state
        self.symmetry = symmetry

    # -- fitting -------------------------------------------------------------------------
    def fit(self, sequences: Sequence[ArrayLike], y: None = None) -> RankSVM:
        """Fits U so that the states of every sequence decrease (earlier = better).

        Args:
          sequences: a list of ``(length, d)`` arrays (or one such array).
        """
        del y
        self._check_params()
        sequences = _check_sequences(sequences)
        rng = np.random.default_rng(self.random_state)
        better, worse = sequence_pairs([len(s) for s in sequences], self.constraints,
                                       self.n_pairs, rng)
        return self._fit_indexed(np.concatenate(sequences), better, worse)

    def score(self, sequences: Sequence[ArrayLike], y: None = None) -> float:
        """The fraction of the ranking constraints that `sequences` make, all of them
        (every pair ``i < j`` of states of one sequence: ``U(s_i) > U(s_j)`` wanted, not
        the fit's sample), that U orders right; a tie counts half. 1 orders every
        sequence perfectly, 0.5 is chance: on held-out MSS it is the pairwise accuracy
        that scikit-learn's model selection (``cross_val_score``, ``GridSearchCV``)
        maximises, and ``2 x score - 1`` is Kendall's τ against the time order."""
        del y
        sequences = _check_sequences(sequences)
        right, total = 0.0, 0
        for seq in sequences:
            u = self.decision_function(seq)
            for start in range(0, len(u), _SCORE_BLOCK):  # rows of the pair matrix
                rows = u[start:start + _SCORE_BLOCK, None]
                later = np.arange(len(u))[None, :] > np.arange(start, start + len(rows))[:, None]
                right += float(((rows > u[None, :]) & later).sum()
                               + 0.5 * ((rows == u[None, :]) & later).sum())
            total += len(u) * (len(u) - 1) // 2
        return right / total

    def fit_pairs(self, better: ArrayLike, worse: ArrayLike) -> RankSVM:
        """Fits U so that ``U(better[i]) > U(worse[i])`` for each row i."""
        self._check_params()
        better = np.asarray(better, dtype=float)
        worse = np.asarray(worse, dtype=float)
        if better.ndim != 2 or better.shape != worse.shape or len(better) == 0:
            raise InvalidInputError(
                f"better and worse must be non-empty (p, d) arrays of one shape, got "
                f"{better.shape} and {worse.shape}")
        if not (np.all(np.isfinite(better)) and np.all(np.isfinite(worse))):
            raise InvalidInputError("better/worse hold NaN or infinite states")
        p = len(better)
        return self._fit_indexed(np.concatenate([better, worse]), np.arange(p), p + np.arange(p))

    def _check_params(self) -> None:
        # What fit uses is stored with a trailing underscore: set_params after fit does
        # not change the fitted utility.
        self.gamma_ = check_real("gamma", self.gamma, 0.0, low_open=True)
        check_real("C", self.C, 0.0, low_open=True)
        check_choice("constraints", self.constraints, CONSTRAINTS)
        check_int("n_pairs", self.n_pairs)
        check_choice("scale", self.scale, ("minmax", None))
        if self.symmetry is not None:
            signs = self.symmetry
            if (isinstance(signs, str | bytes) or not hasattr(signs, "__len__")
                    or not all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                               and abs(v) == 1 for v in signs)):
                raise InvalidInputError(f"symmetry must be None or signs +1/-1, got "
                                        f"{signs!r}")

    def _fit_indexed(self, states: np.ndarray, better: np.ndarray, worse: np.ndarray):
        n = len(states)
        if self.symmetry is not None:
            signs = np.asarray(self.symmetry, dtype=float)
            if signs.shape != (states.shape[1],) or not np.all(np.abs(signs) == 1.0):
                raise InvalidInputError(
                    f"symmetry must be {states.shape[1]} signs (+1/-1), got {self.symmetry!r}")
            states = np.concatenate([states, states * signs])
            better = np.concatenate([better, better + n])
            worse = np.concatenate([worse, worse + n])
        if self.scale == "minmax":
            lo, hi = states.min(axis=0), states.max(axis=0)
            span = np.where(hi > lo, hi - lo, 1.0)
            self.scale_offset_, self.scale_factor_ = lo, 1.0 / span
        else:
            self.scale_offset_ = np.zeros(states.shape[1])
            self.scale_factor_ = np.ones(states.shape[1])
        self.n_constraints_ = len(better)
        self.n_features_in_ = states.shape[1]
        self._solve(self._scaled(states), better, worse, n)
        return self

    def _solve(self, z: np.ndarray, better: np.ndarray, worse: np.ndarray, n: int) -> None:
        """The exact dual solution on scaled states `z` (n original states before any
        mirroring)."""
        p = check_constraint_count(len(better), "exact")
        # Only states that appear in a constraint enter the kernel.
        used, inverse = np.unique(np.concatenate([better, worse]), return_inverse=True)
        z = z[used]
        b, w = inverse[:p], inverse[p:]
        # The kernel on distinct states only: rank iteration's pairs repeat each state
        # (8,000 rows, ~2,000 distinct), and an entry of the kernel is the same bits
        # whichever rows surround it (tests/test_speed.py).
        distinct, row = np.unique(z, axis=0, return_inverse=True)
        row = row.reshape(-1)
        gram = self._pair_gram(self._kernel(distinct, distinct), row[b], row[w])
        labels = np.concatenate([np.ones(p), -np.ones(p)])
        svc = SVC(kernel="precomputed", C=self.C / 2.0, tol=1e-4, cache_size=_SVM_CACHE_MB)
        svc.fit(gram, labels)
        scale = max(1.0, float(np.abs(svc.dual_coef_).max()))
        if abs(float(svc.intercept_[0])) > 1e-3 * scale:
            # Not expected for the mirrored problem; a large bias would mean the solver
            # stopped early and the utility is not the bias-free ranking SVM.
            raise RuntimeError(f"ranking SVM bias {svc.intercept_[0]:.3g} != 0")
        # Expand U(x) = sum_s coef_s (k(x, z_b(s)) - k(x, z_w(s))), mirrored copies flipped.
        coef = svc.dual_coef_[0]
        sample = svc.support_
        sign = np.where(sample < p, 1.0, -1.0)
        pair_index = sample % p
        weights = np.zeros(len(z))
        np.add.at(weights, b[pair_index], sign * coef)
        np.add.at(weights, w[pair_index], -sign * coef)
        if self.symmetry is not None:
            weights = self._symmetrize(weights, used, n)
        keep = weights != 0.0
        self.support_vectors_ = z[keep]
        self.dual_coef_ = weights[keep]
        self._prepare()

    @staticmethod
    def _pair_gram(k: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
        """The mirrored problem's gram ``[[P, -P], [-P, P]]`` of the pair kernel
        ``P = k[b,b] - k[b,w] - k[w,b] + k[w,w]``, built `_GRAM_ROWS` rows of P at a
        time: the same bits as whole-matrix temporaries, at a quarter to half their cost
        (a (p, p) temporary cost as much to fault in as its arithmetic; a block's stay in
        cache). The entries are gathered rows first, then columns (`np.take`): the same
        values as ``k[np.ix_(b, w)]`` at about half its cost."""
        p = len(b)
        gram = np.empty((2 * p, 2 * p))
        term = np.empty((_GRAM_ROWS, p))
        for start in range(0, p, _GRAM_ROWS):
            stop = min(p, start + _GRAM_ROWS)
            k_b, k_w, out = k[b[start:stop]], k[w[start:stop]], term[:stop - start]
            # Indices are valid; "clip" only spares take the buffered copy "raise" makes.
            pair = np.take(k_b, b, axis=1)
            pair -= np.take(k_b, w, axis=1, out=out, mode="clip")
            pair -= np.take(k_w, b, axis=1, out=out, mode="clip")
            pair += np.take(k_w, w, axis=1, out=out, mode="clip")
            gram[start:stop, :p] = pair
            np.negative(pair, out=gram[start:stop, p:])
            gram[p + start:p + stop, :p] = gram[start:stop, p:]
            gram[p + start:p + stop, p:] = pair
        return gram

    @staticmethod
    def _symmetrize(weights: np.ndarray, used: np.ndarray, n: int) -> np.ndarray:
        """Averages each support state's weight with its mirror image's. The exact optimum
        of the mirrored problem is symmetric (it is unique, and so is its mirror image);
        libsvm's stopping tolerance leaves a ~1e-5 asymmetry, which this removes."""
        full = np.zeros(2 * n)
        full[used] = weights
        mirror = np.concatenate([np.arange(n, 2 * n), np.arange(n)])
        full = 0.5 * (full + full[mirror])
        # A state whose mirror is not among the used states cannot occur: every constraint
        # was mirrored. Keep the compressed order.
        return full[used]

    # -- the utility ---------------------------------------------------------------------
    def decision_function(self, states: ArrayLike) -> np.ndarray:
        """The utility U of each row of `states` ``(n, d)`` (or of one state ``(d,)``)."""
        x = self._checked_states(states, "dual_coef_")
        if x.ndim == 1:
            return self._scores(x[None, :])[0]
        return self._scores(x)

    def _scores(self, x: np.ndarray) -> np.ndarray:
        """`decision_function` of checked float states ``(n, d)``, without the checks (the
        Qutility's per-decision path, `diva.qutility.Qutility.q_values`)."""
        rows = max(1, _KERNEL_CHUNK // len(self.dual_coef_))
        if len(x) > rows:  # a large batch in slices: the kernel block stays bounded
            chunks = (x[i:i + rows] for i in range(0, len(x), rows))
            return np.concatenate([self._utility(chunk, len(chunk)) for chunk in chunks])
        return self._utility(x, len(x))

    def grouped_decision_function(self, states: ArrayLike, size: int) -> np.ndarray:
        """U of each row of `states` ``(n, d)``, n a multiple of `size`: bit for bit what
        `decision_function` gives each `size` consecutive rows on their own (the BLAS
        products are per group, as their results depend on the batch's shape), with the
        elementwise work done once for all rows — the look-ahead leaves of episodes in
        lockstep (`diva.lockstep`)."""
        x = self._checked_states(states, "dual_coef_")
        size = check_int("size", size)
        if x.ndim != 2 or len(x) % size:
            raise InvalidInputError(f"states must be (n, d) with n a multiple of {size}, "
                                    f"got {x.shape}")
        rows = max(1, _KERNEL_CHUNK // len(self.dual_coef_))
        if size > rows:  # each group is sliced by `decision_function` itself
            return np.concatenate([self.decision_function(x[i:i + size])
                                   for i in range(0, len(x), size)])
        rows -= rows % size
        return np.concatenate([self._utility(x[i:i + rows], size)
                               for i in range(0, len(x), rows)])

    def _utility(self, x: np.ndarray, size: int) -> np.ndarray:
        """U of the rows of `x`, the products taken `size` rows at a time (`size` =
        ``len(x)``: the hot path of every look-ahead decision, few numpy calls on small
        arrays)."""
        z = x * self.scale_factor_ - self._offset_scaled
        if size == len(x):
            cross = z @ self._sv_t
        else:
            cross = np.empty((len(x), len(self.dual_coef_)))
            for i in range(0, len(x), size):
                np.matmul(z[i:i + size], self._sv_t, out=cross[i:i + size])
        sq = (z * z).sum(axis=1)[:, None] + self._sv_sq - 2.0 * cross
        np.maximum(sq, 0.0, out=sq)
        sq *= -self.gamma_
        np.exp(sq, out=sq)
        if size == len(x):
            return sq @ self.dual_coef_
        out = np.empty(len(x))
        for i in range(0, len(x), size):
            np.matmul(sq[i:i + size], self.dual_coef_, out=out[i:i + size])
        return out

    def _checked_states(self, states, fitted: str) -> np.ndarray:
        """`states` as float, one state (d,) or a batch (n, d) of the fitted width; raises
        NotFittedError before `fit` (learned attribute `fitted` missing)."""
        if not hasattr(self, fitted):
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet; call fit or fit_pairs first")
        x = _dense(states, "states")
        if x.ndim not in (1, 2) or x.shape[-1] != self.n_features_in_:
            raise InvalidInputError(
                f"X has {x.shape[-1] if x.ndim else 0} features, but {type(self).__name__} "
                f"is expecting {self.n_features_in_} features as input (states (n, "
                f"{self.n_features_in_}) or one state ({self.n_features_in_},)), got shape "
                f"{x.shape}")
        if not np.isfinite(x).all():
            raise InvalidInputError("states must be finite (a NaN or infinite component has "
                                    "no utility)")
        return x

    def _scaled(self, states: np.ndarray) -> np.ndarray:
        return (states - self.scale_offset_) * self.scale_factor_

    def scaled_states(self, states: ArrayLike) -> np.ndarray:
        """States in the ranker's scaled coordinates (where gamma and distances apply)."""
        if not hasattr(self, "scale_factor_"):
            raise NotFittedError("this RankSVM is not fitted yet")
        return self._scaled(np.asarray(states, dtype=float))

    def _kernel(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        # In place: the matrix is (states x states), tens of millions of entries in rank
        # iteration; each temporary cost as much as the arithmetic (same bits as
        # exp(-gamma * (|x|^2 + |z|^2 - 2 x.z)) computed with temporaries).
        sq = np.add((x * x).sum(axis=1)[:, None], (z * z).sum(axis=1)[None, :])
        cross = x @ z.T
        cross *= 2.0
        sq -= cross
        del cross
        np.maximum(sq, 0.0, out=sq)
        sq *= -self.gamma_
        return np.exp(sq, out=sq)

    def _prepare(self) -> None:
        """Derived arrays of the fitted utility for fast scoring."""
        self._offset_scaled = self.scale_offset_ * self.scale_factor_
        self._sv_t = np.ascontiguousarray(self.support_vectors_.T)
        self._sv_sq = (self.support_vectors_**2).sum(axis=1)

    # -- persistence (no pickle) -------------------------------------------------------
    def _check_loaded(self, what: str, m: int, d: int, data: dict) -> None:
        """What ties a saved utility together beyond shapes: at least one support state
        and one feature, positive scale factors, a constraint count a fit can make, a
        symmetry of the states' width."""
        if m < 1 or d < 1:
            raise SavedUtilityError(f"{what}: {m} support states of {d} features; a fitted "
                                    "utility has at least one of each")
        check_positive(what, "scale_factor", data["scale_factor"])
        check_count(what, "n_constraints", data["n_constraints"], 1, MAX_CONSTRAINTS)
        if self.symmetry is not None and len(self.symmetry) != d:
            raise SavedUtilityError(f"{what}: symmetry has {len(self.symmetry)} signs for "
                                    f"{d} features")

    def save(self, path: PathLike) -> None:
        """Writes the fitted utility to an ``.npz`` file (parameters as JSON inside)."""
        if not hasattr(self, "dual_coef_"):
            raise NotFittedError("cannot save an unfitted RankSVM")
        np.savez(path, params=np.array(json.dumps(self._json_params())),
                 support_vectors=self.support_vectors_, dual_coef=self.dual_coef_,
                 scale_offset=self.scale_offset_, scale_factor=self.scale_factor_,
                 n_constraints=self.n_constraints_)

    def _json_params(self) -> dict:
        """`get_params` as JSON-ready values (NumPy scalars and sequences converted)."""
        params = {}
        for key, value in self.get_params().items():
            if isinstance(value, np.generic):
                value = value.item()
            elif isinstance(value, tuple | list | np.ndarray):
                value = [float(v) for v in value]
            params[key] = value
        return params

    @classmethod
    def load(cls, path) -> RankSVM:
        """Reads a utility written by `save` (``allow_pickle=False``); a malformed file
        raises `diva.saved.SavedUtilityError` (shapes, dtypes, finiteness, sizes checked)."""
        data = read_npz(path, {"params": (0, "U"), "support_vectors": (2, "f"),
                               "dual_coef": (1, "f"), "scale_offset": (1, "f"),
                               "scale_factor": (1, "f"), "n_constraints": (0, "i")},
                        "RankSVM")
        ranker = read_params(data["params"], cls, "RankSVM")
        m, d = data["support_vectors"].shape
        check_shapes("RankSVM", dual_coef=(data["dual_coef"].shape, (m,)),
                     scale_offset=(data["scale_offset"].shape, (d,)),
                     scale_factor=(data["scale_factor"].shape, (d,)))
        ranker._check_loaded("RankSVM", m, d, data)
        ranker.support_vectors_ = data["support_vectors"]
        ranker.dual_coef_ = data["dual_coef"]
        ranker.scale_offset_ = data["scale_offset"]
        ranker.scale_factor_ = data["scale_factor"]
        ranker.n_constraints_ = int(data["n_constraints"])
        ranker.n_features_in_ = d
        with np.errstate(all="ignore"):  # an overflow here is refused just below
            ranker._prepare()
        ranker._check_scores(path)
        return ranker

    def _check_scores(self, path) -> None:
        """Raises `SavedUtilityError` if the loaded utility's score at the centre of its
        training box (the [0, 1]-scaled state 0.5) is not finite: a scale or coefficients
        that make every score NaN or infinite, though each array is finite."""
        with np.errstate(all="ignore"):
            factor = np.where(self.scale_factor_ != 0, self.scale_factor_, 1.0)
            centre = self.scale_offset_ + 0.5 / factor
            try:
                score = self.decision_function(centre[None, :])
            except InvalidInputError:
                score = np.array([np.nan])
        if not np.all(np.isfinite(score)):
            raise SavedUtilityError(f"{type(self).__name__} file {str(path)!r}: its scale and "
                                    "coefficients give no finite score (NaN or infinite)")
