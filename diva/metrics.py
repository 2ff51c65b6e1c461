"""Rank agreement between two scorings of the same states."""

import numpy as np

from diva.checks import check_choice


def kendall_tau(a, b, variant: str = "b") -> float:
    """Kendall's τ between score vectors `a` and `b`.

    ``"a"``: the mean of ``sign(a_i - a_j) sign(b_i - b_j)`` over all pairs (a tie counts
    as 0); ``"b"``: the tie-corrected τ-b (`scipy.stats.kendalltau`'s default). They agree
    when neither vector has ties.
    """
    check_choice("variant", variant, ("a", "b"))
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if variant == "b":
        from scipy.stats import kendalltau

        return float(kendalltau(a, b).statistic)
    i, j = np.triu_indices(len(a), k=1)
    return float(np.mean(np.sign(a[i] - a[j]) * np.sign(b[i] - b[j])))
