"""The 2D Halton sequence in bases 2 and 3 (paper, Section 3.2).

Progressive: the first N points are the same for every N, so a light's identity is its
index in this one fixed sequence.
"""
import numpy as np


def radical_inverse(base, indices):
    """Radical inverse φ_b(i) of each non-negative integer index, in [0, 1)."""
    i = np.asarray(indices, dtype=np.int64).copy()
    out = np.zeros(i.shape, dtype=np.float64)
    scale = 1.0 / base
    while np.any(i > 0):
        out += (i % base) * scale
        i //= base
        scale /= base
    return out


def halton_2d(n, start=0):
    """Points start … start+n−1 of the 2D Halton sequence (bases 2, 3), shape (n, 2) in [0, 1)²."""
    idx = np.arange(start, start + n, dtype=np.int64)
    return np.stack([radical_inverse(2, idx), radical_inverse(3, idx)], axis=1)
