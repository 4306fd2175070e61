"""The warps' names and the checks every implementation shares: ``warp='hds'`` (Havran et al. /
HDS03, the default) or ``'standard'`` (marginal/conditional inversion, the baseline).

The numpy reference, ``warp_reference.WarpReference(weights, layout, warp)``, builds the tables
of one frame from its pixel weights (luminance × solid angle, W/m² per pixel); ``sample`` maps points of [0, 1)² to directions
(and the pixel each lands in), ``invert`` maps directions back to points, ``pdf`` is the density
of warped points per steradian, ``pixel_probabilities`` the exact probability of each pixel.
The native sampler (native_sampler.NativeSampler) implements the same contract.
"""
import numpy as np


WARPS = ("hds", "standard")
WARP_CODES = {"hds": 0, "standard": 1}


def check_warp(warp):
    if warp not in WARPS:
        raise ValueError(f"unknown warp {warp!r}; expected one of {WARPS}")
    return WARP_CODES[warp]


def check_points(points, name="points"):
    """(N, 2) float64 points of [0, 1]², finite; raises ValueError naming what is wrong."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} hold NaN or Inf (first at row {int(np.argmin(np.isfinite(p).all(axis=1)))})")
    if p.size and (p.min() < 0.0 or p.max() > 1.0):
        raise ValueError(f"{name} must lie in [0, 1]², got values in [{p.min():.6g}, {p.max():.6g}]")
    return np.ascontiguousarray(p)


def check_directions(dirs, name="directions"):
    """(N, 3) float64 finite, non-zero directions; raises ValueError naming what is wrong."""
    d = np.asarray(dirs, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {d.shape}")
    if not np.all(np.isfinite(d)):
        raise ValueError(f"{name} hold NaN or Inf")
    if d.size and np.any(np.all(d == 0.0, axis=1)):
        raise ValueError(f"{name} include a zero-length vector (row {int(np.argmax(np.all(d == 0.0, axis=1)))})")
    return np.ascontiguousarray(d)
