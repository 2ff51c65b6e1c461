"""Plain helpers shared by the ranking tests."""

import numpy as np


def kendall_tau(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    i, j = np.triu_indices(len(a), k=1)
    return float(np.mean(np.sign(a[i] - a[j]) * np.sign(b[i] - b[j])))


def monotone_sequences(rng, n=4, length=40):
    """States on a 2-D curve whose value (the first coordinate) decreases."""
    sequences = []
    for _ in range(n):
        t = np.sort(rng.uniform(0, 1, length))[::-1]
        sequences.append(np.stack([t, np.sin(3 * t) + 0.05 * rng.normal(size=length)], 1))
    return sequences
