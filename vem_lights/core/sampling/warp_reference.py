"""Numpy reference of one frame's warp (native/src/vem_sampler_warp.c; the tests' oracle):
``hds`` through hds_warp_reference, ``standard`` through standard_inversion_reference, behind the
contract warp.py states."""
import numpy as np

from ..envmap import layout_code
from . import hds_warp_reference as hds_warp
from . import standard_inversion_reference as standard_inversion
from .warp import check_directions, check_points, check_warp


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
