"""A ranking SVM linear in the number of constraints: Nyström features + a primal solver.

The Gaussian kernel is approximated by an explicit Nyström map ``phi`` on `n_components`
landmark states (Williams & Seeger 2001; `sklearn.kernel_approximation.Nystroem`), and the
ranking SVM is solved in the primal with the squared hinge loss (Chapelle & Keerthi 2010):

    min_v  1/2 ||v||^2 + C sum_(a, b) max(0, 1 - v . (phi(a) - phi(b)))^2,

with L-BFGS. The pair differences are never formed: with ``u = Phi v`` over the n distinct
states, the margins are ``u[a] - u[b]`` and the gradient is
``v - 2 C Phi^T (bincount(a, r) - bincount(b, r))``, so one evaluation costs
O(n * n_components + pairs) — linear in the number of constraints, which may reach 10^6
and more. A drop-in for `RankSVM`: the same constraints, scaling and symmetry options, the
same `decision_function`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
from scipy.optimize import minimize
from sklearn.exceptions import NotFittedError
from sklearn.kernel_approximation import Nystroem

from diva.checks import check_choice, check_int
from diva.errors import InvalidInputError
from diva.ranking import RankSVM
from diva.saved import SavedUtilityError, check_count, check_shapes, read_npz, read_params
from diva.types import ArrayLike, PathLike


class FastRankSVM(RankSVM):
    """Approximate Gaussian ranking SVM, linear in the number of constraints.

    Args (beyond `RankSVM`'s):
      n_components: Nyström landmarks (the rank of the kernel approximation).
      max_iter: L-BFGS iterations.

    Attributes:
      feature_map_: the fitted `Nystroem` map on scaled states.
      coef_: ``(n_components,)`` primal weights; ``U(x) = phi(x) . coef_``.
      support_vectors_, dual_coef_: the same utility as a kernel expansion, as `RankSVM`
        has it: ``U(x) = sum_j dual_coef_[j] k(x, support_vectors_[j])`` over the
        landmarks (equal to ``phi(x) . coef_`` up to rounding; `decision_function` uses
        the latter).
      n_iter_: L-BFGS iterations used.
    """

    def __init__(self, gamma: float = 5.0, C: float = 10.0, constraints: str = "sampled",
                 n_pairs: int = 2000, scale: str | None = "minmax", random_state: int = 0,
                 symmetry: Sequence[float] | None = None, n_components: int = 300,
                 max_iter: int = 500):
        super().__init__(gamma=gamma, C=C, constraints=constraints, n_pairs=n_pairs,
                         scale=scale, random_state=random_state, symmetry=symmetry)
        self.n_components = n_components
        self.max_iter = max_iter

    def _solve(self, z: np.ndarray, better: np.ndarray, worse: np.ndarray, n: int) -> None:
        used, inverse = np.unique(np.concatenate([better, worse]), return_inverse=True)
        points = z[used]
        b, w = inverse[: len(better)], inverse[len(better):]
        phi = self._fit_map(points)
        count = len(points)
        c = float(self.C)

        def objective(v):
            u = phi @ v
            slack = np.maximum(0.0, 1.0 - (u[b] - u[w]))
            value = 0.5 * v @ v + c * slack @ slack
            r = np.bincount(b, slack, minlength=count) - np.bincount(w, slack, minlength=count)
            return value, v - 2.0 * c * (phi.T @ r)

        result = minimize(objective, np.zeros(phi.shape[1]), jac=True, method="L-BFGS-B",
                          options={"maxiter": int(self.max_iter), "gtol": 1e-6})
        self.coef_ = result.x
        self.n_iter_ = int(result.nit)
        self._expand()

    def _fit_map(self, points: np.ndarray) -> np.ndarray:
        """Fits the feature map on the constrained (scaled) states; returns their
        features."""
        components = min(int(self.n_components), len(points))
        self.feature_map_ = Nystroem(gamma=self.gamma_, n_components=components,
                                     random_state=self.random_state).fit(points)
        return self.feature_map_.transform(points)

    def _expand(self) -> None:
        c = self.feature_map_.components_
        # The landmarks' squared norms, as `_features` summed them on every call.
        self._component_norms = np.einsum("ij,ij->i", c, c)[None, :]
        self.support_vectors_ = self.feature_map_.components_
        self.dual_coef_ = self.feature_map_.normalization_.T @ self.coef_

    def decision_function(self, states: ArrayLike) -> np.ndarray:
        """The utility U of each row of `states` ``(n, d)`` (or of one state ``(d,)``)."""
        x = self._checked_states(states, "coef_")
        if x.ndim == 1:
            return self._scores(x[None, :])[0]
        return self._scores(x)

    def _scores(self, x: np.ndarray) -> np.ndarray:
        return self._features(self._scaled(x)) @ self.coef_

    def grouped_decision_function(self, states: ArrayLike, size: int) -> np.ndarray:
        """U of each `size` consecutive rows of `states` ``(n, d)`` as `decision_function`
        gives them on their own (one call per group: the lockstep episodes' leaves,
        `diva.lockstep`; the exact ranker's kernel-expansion path does not apply here)."""
        x = self._checked_states(states, "coef_")
        size = check_int("size", size)
        if x.ndim != 2 or len(x) % size:
            raise InvalidInputError(f"states must be (n, d) with n a multiple of {size}, "
                                    f"got {x.shape}")
        return np.concatenate([self.decision_function(x[i:i + size])
                               for i in range(0, len(x), size)])

    def _features(self, z: np.ndarray) -> np.ndarray:
        """``feature_map_.transform(z)`` by the same NumPy operations in the same order
        (sklearn's squared Euclidean distances, ``exp(-gamma d)``, the normalisation), so
        the same bits (tested), without its per-call input validation: a decision over a
        few rows costs microseconds instead of about a millisecond."""
        m = self.feature_map_
        c = m.components_
        distances = -2 * (z @ c.T)
        distances += np.einsum("ij,ij->i", z, z)[:, None]
        distances += self._component_norms
        np.maximum(distances, 0, out=distances)
        distances *= -m.gamma
        np.exp(distances, out=distances)
        return distances @ m.normalization_.T

    def save(self, path: PathLike) -> None:
        """Writes the fitted utility to an ``.npz`` file (the Nyström map's landmarks and
        normalisation, the weights, the scaling; parameters as JSON inside)."""
        if not hasattr(self, "coef_"):
            raise NotFittedError("cannot save an unfitted FastRankSVM")
        m = self.feature_map_
        np.savez(path, params=np.array(json.dumps(self._json_params())),
                 components=m.components_, normalization=m.normalization_,
                 component_indices=m.component_indices_, coef=self.coef_,
                 scale_offset=self.scale_offset_, scale_factor=self.scale_factor_,
                 n_constraints=self.n_constraints_, n_iter=self.n_iter_)

    @classmethod
    def load(cls, path) -> FastRankSVM:
        """Reads a utility written by `save` (``allow_pickle=False``); its
        `decision_function` equals the saved one's exactly. A malformed file raises
        `diva.saved.SavedUtilityError` (shapes, dtypes, finiteness, sizes checked)."""
        data = read_npz(path, {"params": (0, "U"), "components": (2, "f"),
                               "normalization": (2, "f"), "component_indices": (1, "i"),
                               "coef": (1, "f"), "scale_offset": (1, "f"),
                               "scale_factor": (1, "f"), "n_constraints": (0, "i"),
                               "n_iter": (0, "i")}, "FastRankSVM")
        ranker = read_params(data["params"], cls, "FastRankSVM")
        components = data["components"]
        k, d = components.shape
        check_shapes("FastRankSVM", normalization=(data["normalization"].shape, (k, k)),
                     component_indices=(data["component_indices"].shape, (k,)),
                     coef=(data["coef"].shape, (k,)),
                     scale_offset=(data["scale_offset"].shape, (d,)),
                     scale_factor=(data["scale_factor"].shape, (d,)))
        ranker._check_loaded("FastRankSVM", k, d, data)
        if np.any(data["component_indices"] < 0):
            raise SavedUtilityError("FastRankSVM: component_indices holds negative indices")
        check_count("FastRankSVM", "n_iter", data["n_iter"], 0, 2**31 - 1)
        m = Nystroem(gamma=float(ranker.gamma), n_components=k,
                     random_state=ranker.random_state)
        m.components_ = components
        m.normalization_ = data["normalization"]
        m.component_indices_ = data["component_indices"]
        m.n_features_in_ = d
        m._n_features_out = k
        ranker.feature_map_ = m
        ranker.coef_ = data["coef"]
        ranker.scale_offset_ = data["scale_offset"]
        ranker.scale_factor_ = data["scale_factor"]
        ranker.n_constraints_ = int(data["n_constraints"])
        ranker.n_iter_ = int(data["n_iter"])
        ranker.gamma_ = float(ranker.gamma)
        ranker.n_features_in_ = d
        with np.errstate(all="ignore"):  # an overflow here is refused just below
            ranker._expand()
        ranker._check_scores(path)
        return ranker


class QuadraticRankSVM(FastRankSVM):
    """A ranking SVM on the explicit degree-2 monomials of the scaled input,
    ``phi(z) = (1, z_i, z_i z_j for i <= j)``, solved in the primal as `FastRankSVM` (the
    same loss and solver, this map instead of the Nyström one; `gamma` and `n_components`
    unused).

    On a `Qutility`'s input (state, one-hot action) it is
    ``Q(s, a) = c_a + l_a . s + s' M s``: the form that a quadratic utility's gain takes
    under linear dynamics, whose differences between actions — all that the greedy
    choice reads — are linear in the state. Serves the Qutility (``q_ranker``); it is not
    saved (the Qutility is refit with its run).

    Attributes: `coef_`, the weights of the monomials; `n_iter_`, L-BFGS iterations."""

    def _fit_map(self, points: np.ndarray) -> np.ndarray:
        self.monomials_ = np.triu_indices(points.shape[1])
        return self._features(points)

    def _features(self, z: np.ndarray) -> np.ndarray:
        i, j = self.monomials_
        d = z.shape[1]
        # (1, z, z_i z_j) written into one array: np.hstack's values, without its
        # temporaries (this runs on every decision of a model-free episode).
        out = np.empty((len(z), 1 + d + len(i)))
        out[:, 0] = 1.0
        out[:, 1:1 + d] = z
        np.multiply(z[:, i], z[:, j], out=out[:, 1 + d:])
        return out

    def _expand(self) -> None:
        pass  # no kernel expansion: the utility is the weighted monomials

    def save(self, path: PathLike) -> None:
        raise NotImplementedError("a QuadraticRankSVM is not saved: it serves the "
                                  "Qutility, which is refit with its run")

    @classmethod
    def load(cls, path) -> QuadraticRankSVM:
        raise NotImplementedError("a QuadraticRankSVM is not saved, so none is loaded")


RANKERS = ("exact", "fast")
Q_RANKERS = (*RANKERS, "quadratic")  # the Qutility's rankers


def make_ranker(kind: str, **params) -> RankSVM:
    """An unfitted ranker: ``"exact"`` (`RankSVM`), ``"fast"`` (`FastRankSVM`) or, for the
    Qutility, ``"quadratic"`` (`QuadraticRankSVM`), with the shared parameters `params`
    (gamma, C, constraints, n_pairs, random_state, ...)."""
    check_choice("ranker", kind, Q_RANKERS)
    return {"exact": RankSVM, "fast": FastRankSVM,
            "quadratic": QuadraticRankSVM}[kind](**params)
