"""The standard inversion (marginal over rows, conditional per row), as PBRT and Cycles do.

The baseline the warp of Havran et al. is compared against. Numpy reference: maps points of
[0, 1)² to directions with density proportional to the pixel weights (luminance × solid
angle), uniform in solid angle inside the chosen pixel.
"""
import numpy as np

from ..envmap import theta_span


def build_cdfs(weights):
    """Marginal CDF over rows (H+1,) and conditional CDFs per row (H, W+1), both from 0 to 1.
    A zero row (or a zero map) falls back to uniform, so every point maps somewhere."""
    w = np.asarray(weights, dtype=np.float64)
    h, wd = w.shape
    row_sum = w.sum(axis=1)
    cond = np.zeros((h, wd + 1))
    np.cumsum(w, axis=1, out=cond[:, 1:])
    uniform = np.linspace(0.0, 1.0, wd + 1)
    zero = row_sum <= 0
    cond[~zero] /= row_sum[~zero, None]
    cond[zero] = uniform
    marg = np.zeros(h + 1)
    np.cumsum(row_sum, out=marg[1:])
    if marg[-1] > 0:
        marg /= marg[-1]
    else:
        marg = np.linspace(0.0, 1.0, h + 1)
    return marg, cond


def _invert(cdf, u):
    """Index k with cdf[k] <= u < cdf[k+1] and the fraction of u inside that bin."""
    k = np.clip(np.searchsorted(cdf, u, side="right") - 1, 0, len(cdf) - 2)
    lo, hi = cdf[k], cdf[k + 1]
    span = hi - lo
    frac = np.where(span > 0, (u - lo) / np.where(span > 0, span, 1.0), 0.5)
    return k, np.clip(frac, 0.0, 1.0 - 1e-12)


def sample(weights, points, layout="latlong"):
    """Directions (N, 3) and their pixel (row, col) for points (N, 2) in [0, 1)²:
    points[:, 1] picks the row through the marginal, points[:, 0] the column in that row."""
    marg, cond = build_cdfs(weights)
    h, w = np.asarray(weights).shape
    pts = np.clip(np.asarray(points, dtype=np.float64), 0.0, 1.0 - 1e-12)
    row, fy = _invert(marg, pts[:, 1])
    col = np.empty(len(pts), dtype=np.int64)
    fx = np.empty(len(pts))
    for r in np.unique(row):
        m = row == r
        col[m], fx[m] = _invert(cond[r], pts[m, 0])
    span = theta_span(layout)
    # Uniform in solid angle inside the pixel: z is linear in the fraction.
    z0 = np.cos(span * row / h)
    z1 = np.cos(span * (row + 1) / h)
    z = z0 + (z1 - z0) * fy
    u = (col + fx) / w
    phi = 2.0 * np.pi * (0.5 - u)
    s = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    dirs = np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)
    return dirs, row, col
