"""The standard inversion (marginal over rows, conditional per row), as PBRT and Cycles do.

The baseline the warp of Havran et al. is compared against. Numpy reference: maps points of
[0, 1)² to directions with density proportional to the pixel weights (luminance × solid
angle), uniform in solid angle inside the chosen pixel.
"""
import numpy as np

from ..envmap import pixel_solid_angles, theta_span


def build_cdfs(weights, layout="latlong"):
    """Marginal CDF over rows (H+1,) and conditional CDFs per row (H, W+1), both from 0 to 1.
    A zero row falls back to uniform columns and a zero map to rows by solid angle, so every
    point maps somewhere and a black frame is sampled uniformly on the sphere."""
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
    if not marg[-1] > 0:
        # An all-black map: rows by solid angle, so the warp is uniform on the sphere.
        np.cumsum(pixel_solid_angles(layout, wd, h) * wd, out=marg[1:])
    marg /= marg[-1]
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
    marg, cond = build_cdfs(weights, layout)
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


def invert(weights, dirs, layout="latlong"):
    """Inverse of ``sample``: directions (N, 3) → points (N, 2) of [0, 1]² (exact where the
    pixel has weight; a weightless pixel has no preimage and gets its bin's lower edge)."""
    marg, cond = build_cdfs(weights, layout)
    h, w = np.asarray(weights).shape
    d = np.asarray(dirs, dtype=np.float64).reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    span = theta_span(layout)
    theta = np.arccos(np.clip(d[:, 2], -1.0, 1.0))
    row = np.clip((theta / span * h).astype(np.int64), 0, h - 1)
    z0 = np.cos(span * row / h)
    z1 = np.cos(span * (row + 1) / h)
    fy = np.clip((d[:, 2] - z0) / (z1 - z0), 0.0, 1.0)
    u = np.mod(0.5 - np.arctan2(d[:, 1], d[:, 0]) / (2.0 * np.pi), 1.0)
    col = np.minimum((u * w).astype(np.int64), w - 1)
    fx = u * w - col
    py = marg[row] + fy * (marg[row + 1] - marg[row])
    px = cond[row, col] + fx * (cond[row, col + 1] - cond[row, col])
    return np.stack([px, py], axis=1)


def pixel_probabilities(weights, layout="latlong"):
    """Exact probability (H, W) of each pixel under the standard inversion: the map's own pmf
    (by solid angle for an all-black map)."""
    marg, cond = build_cdfs(weights, layout)
    return np.diff(marg)[:, None] * np.diff(cond, axis=1)
