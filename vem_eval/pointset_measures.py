"""Measures of a 2D point set's spread in the unit square: what scripts/make_pointset.py
optimises and reports, and what the tests check of the shipped table."""
import numpy as np


def hex_spacing(n):
    """Nearest-neighbour distance of n points in a hexagonal packing of the unit square, the
    largest minimum distance possible asymptotically: sqrt(2 / (√3 n))."""
    return np.sqrt(2.0 / (np.sqrt(3.0) * n))


def nearest_neighbour_distances(points, toroidal=False, chunk=1024):
    """Distance from each point to its nearest other point (plain or toroidal metric)."""
    p = np.asarray(points, dtype=np.float64)
    out = np.empty(len(p))
    for s in range(0, len(p), chunk):
        d = np.abs(p[s:s + chunk, None, :] - p[None, :, :])
        if toroidal:
            d = np.minimum(d, 1.0 - d)
        d2 = np.sum(d * d, axis=2)
        d2[np.arange(d2.shape[0]), np.arange(s, s + d2.shape[0])] = np.inf
        out[s:s + chunk] = np.sqrt(d2.min(axis=1))
    return out


def spread(points, toroidal=False):
    """dict: min_distance and mean_nn (both divided by hex_spacing(N), so 1 is hexagonal
    packing), and their ratio min/mean (1 for a perfectly even set)."""
    nn = nearest_neighbour_distances(points, toroidal)
    h = hex_spacing(len(points))
    return {"min_distance": float(nn.min() / h), "mean_nn": float(nn.mean() / h),
            "min_over_mean": float(nn.min() / nn.mean())}


def l2_star_discrepancy(points, chunk=1024):
    """L2-star discrepancy of points in [0, 1]² by Warnock's closed form (Warnock 1972):
    T² = 1/9 − (1/2N) Σ_i Π_k (1 − x_ik²) + (1/N²) Σ_ij Π_k (1 − max(x_ik, x_jk))."""
    x = np.asarray(points, dtype=np.float64)
    n = len(x)
    a = np.prod(1.0 - x * x, axis=1).sum() / (2.0 * n)
    b = 0.0
    for s in range(0, n, chunk):
        m = np.maximum(x[s:s + chunk, None, :], x[None, :, :])
        b += np.prod(1.0 - m, axis=2).sum()
    return float(np.sqrt(max(1.0 / 9.0 - a + b / (n * n), 0.0)))
