"""Numpy reference of the tracked cells' C kernel (cells.py, native/src/vem_tracked.c,
vem_cells_*): the soft two-nearest assignment and the shared cell sums (the Lloyd step and the
spread that use them are estimator_tracked.TrackedCellEstimator._relax / _spread)."""
import numpy as np


def soft_assign(pix, size, dirs):
    """(first, second, weight_first) per pixel: its two nearest lights (largest dot, lowest
    index on ties) and the share of the first, ½ … 1, ramping over one pixel size (rad) from the
    bisector. With a single light every pixel is wholly its."""
    dots = pix @ dirs.T
    first = np.argmax(dots, axis=1)
    if dirs.shape[0] == 1:
        return first, first, np.ones(len(pix))
    rows = np.arange(len(pix))
    d1 = dots[rows, first]
    dots[rows, first] = -np.inf
    second = np.argmax(dots, axis=1)
    d2 = dots[rows, second]
    sep = np.linalg.norm(dirs[first] - dirs[second], axis=1)
    # sin of the angle from the bisector plane (normal (a − b)/|a − b|).
    dist = (d1 - d2) / np.where(sep > 0, sep, 1.0)
    wt = np.clip(0.5 + dist / size, 0.5, 1.0)
    wt[sep <= 0] = 1.0
    return first, second, wt


def cell_sums(first, second, wt, values, m):
    """(m, k) sums of per-pixel values (P, k) shared between the two lights by weight."""
    out = np.empty((m, values.shape[1]))
    for j in range(values.shape[1]):
        v = values[:, j]
        out[:, j] = np.bincount(first, v * wt, m) + np.bincount(second, v * (1.0 - wt), m)
    return out
