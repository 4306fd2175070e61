"""One API over both warps (numpy reference): ``warp='hds'`` (Havran et al. / HDS03, the
default) or ``'standard'`` (marginal/conditional inversion, the baseline).

``WarpReference(weights, layout, warp)`` builds the tables of one frame from its pixel weights
(luminance × solid angle, W/m² per pixel); ``sample`` maps points of [0, 1)² to directions
(and the pixel each lands in), ``invert`` maps directions back to points, ``pdf`` is the density
of warped points per steradian, ``pixel_probabilities`` the exact probability of each pixel.
The native sampler (native_sampler.NativeSampler) implements the same contract.
"""
import numpy as np

from ..envmap import layout_code
from . import hds_warp, standard_inversion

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


class WarpReference:
    """Numpy reference of one frame's warp (the tests' oracle)."""

    def __init__(self, weights, layout="latlong", warp="hds"):
        check_warp(warp)
        layout_code(layout)
        self.warp, self.layout = warp, layout
        self.weights = np.asarray(weights, dtype=np.float64)
        if self.weights.ndim != 2 or 0 in self.weights.shape:
            raise ValueError(f"weights must be a non-empty (H, W) array, got {self.weights.shape}")
        self.tables = hds_warp.build(self.weights, layout) if warp == "hds" else None

    def sample(self, points):
        """Directions (N, 3) and pixel rows, cols (N,) for points (N, 2) of [0, 1]²."""
        pts = check_points(points)
        if self.warp == "hds":
            return hds_warp.sample(self.tables, pts)
        return standard_inversion.sample(self.weights, pts, self.layout)

    def invert(self, dirs):
        """Points (N, 2) of [0, 1]² that ``sample`` maps onto the directions (N, 3)."""
        d = check_directions(dirs)
        if self.warp == "hds":
            return hds_warp.invert(self.tables, d)
        return standard_inversion.invert(self.weights, d, self.layout)

    def pixel_probabilities(self):
        """Exact probability (H, W) that a uniform point lands in each pixel."""
        if self.warp == "hds":
            return hds_warp.pixel_probabilities(self.tables)
        return standard_inversion.pixel_probabilities(self.weights, self.layout)

    def pdf(self, dirs):
        """Density of warped points per steradian at the directions (N,)."""
        d = check_directions(dirs)
        if self.warp == "hds":
            return hds_warp.pdf(self.tables, d)
        from ..envmap import direction_to_uv, pixel_solid_angles
        h, w = self.weights.shape
        u, f = direction_to_uv(d / np.linalg.norm(d, axis=1, keepdims=True), self.layout)
        rows = np.clip((f * h).astype(np.int64), 0, h - 1)
        cols = np.clip((u * w).astype(np.int64), 0, w - 1)
        prob = self.pixel_probabilities()[rows, cols]
        return prob / pixel_solid_angles(self.layout, w, h)[rows]
