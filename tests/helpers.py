"""Plain helpers shared by the ranking tests."""

import numpy as np

from diva.metrics import kendall_tau as _kendall_tau


def kendall_tau(a, b) -> float:
    """τ-a, as these tests were written with."""
    return _kendall_tau(a, b, variant="a")


def monotone_sequences(rng, n=4, length=40):
    """States on a 2-D curve whose value (the first coordinate) decreases."""
    sequences = []
    for _ in range(n):
        t = np.sort(rng.uniform(0, 1, length))[::-1]
        sequences.append(np.stack([t, np.sin(3 * t) + 0.05 * rng.normal(size=length)], 1))
    return sequences
