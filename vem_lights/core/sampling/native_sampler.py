"""The native sampler context (C, vem_sampler_*) behind the same contract as the numpy
reference (warp_reference.WarpReference + estimators_reference): build a frame's tables, warp, invert, lights.

One ``NativeSampler`` preallocates for its largest map and light count and allocates nothing
per frame; it grows (reallocates) only when a bigger map or more lights arrive. One thread at a
time per instance (the binding refuses concurrent use with a VemError → ValueError).
"""
import threading

import numpy as np

from .. import native
from ..envmap import check_map, layout_code
from ..errors import MapError
from ..lights import Lights
from . import estimators
from .warp import check_directions, check_points, check_warp


class NativeSampler:
    """A native sampler context. ``build`` must precede ``warp``/``invert``/``lights``."""

    def __init__(self, max_width=1024, max_height=512, max_lights=1024):
        self._mod = native.load()
        self._cap = (0, 0, 0)
        self._ctx = None
        self._reserve(max_width, max_height, max_lights)
        self.shape = None
        self.total = 0.0

    def _call(self, fn, *args):
        try:
            return fn(*args)
        except self._mod.VemError as exc:
            raise MapError(str(exc)) from None

    def _reserve(self, w, h, n):
        cw, ch, cn = self._cap
        if w <= cw and h <= ch and n <= cn:
            return
        cap = (max(w, cw), max(h, ch), max(n, cn))
        self._ctx = self._call(self._mod.sampler_new, *cap)
        self._cap = cap
        self.shape = None

    def build(self, rgb, layout="latlong", warp="hds", sanitize=False):
        """Tables of one (H, W, 3) float32 frame. Returns (total luminous irradiance W/m²,
        channels zeroed by sanitizing). Bad pixels raise MapError naming the first one."""
        rgb = check_map(rgb)
        code = check_warp(warp)
        if sanitize:
            rgb = rgb.copy()   # the native build zeroes bad channels in place
        h, w = rgb.shape[:2]
        self._reserve(w, h, 1)
        total, changed = self._call(self._mod.sampler_build, self._ctx, rgb, layout_code(layout), code, bool(sanitize))
        self.rgb, self.layout, self.warp, self.shape, self.total = rgb, layout, warp, (h, w), total
        return total, changed

    def _need_frame(self):
        if self.shape is None:
            raise ValueError("the native sampler has no frame: call build() first")

    def warp_points(self, points):
        """Directions (N, 3) and pixel rows, cols (N,) for points (N, 2) of [0, 1]²."""
        self._need_frame()
        pts = check_points(points)
        dirs = np.empty((len(pts), 3))
        pix = np.empty(len(pts), dtype=np.int32)
        self._call(self._mod.sampler_warp, self._ctx, pts, dirs, pix)
        rows, cols = np.divmod(pix.astype(np.int64), self.shape[1])
        return dirs, rows, cols

    def invert(self, dirs):
        """Points (N, 2) of [0, 1]² that warp_points maps onto the directions (N, 3)."""
        self._need_frame()
        d = check_directions(dirs)
        out = np.empty((len(d), 2))
        self._call(self._mod.sampler_invert, self._ctx, d, out)
        return out

    def lights(self, points, ids, estimator="cell", iterations=estimators.DEFAULT_CELL_ITERATIONS):
        """Lights (core.lights.Lights) of the frame last built, for points (N ≥ 1, 2)."""
        self._need_frame()
        code = estimators.check_estimator(estimator)
        iterations = estimators.check_iterations(iterations)
        pts = check_points(points)
        n = len(pts)
        if n < 1:
            raise ValueError("at least one point is needed")
        if n > self._cap[2]:
            h, w = self.shape
            rgb, layout, warp = self.rgb, self.layout, self.warp
            self._reserve(w, h, n)
            self.build(rgb, layout, warp)
        dirs, rgb_out, solid = np.empty((n, 3)), np.empty((n, 3)), np.empty(n)
        black = self._call(self._mod.sampler_lights, self._ctx, self.rgb, code, pts, iterations,
                           dirs, rgb_out, solid)
        return Lights(np.asarray(ids, dtype=np.int64), dirs, rgb_out, solid, black=bool(black))


_local = threading.local()


def thread_sampler():
    """This thread's NativeSampler (created on first use, grown as needed, reused per frame)."""
    s = getattr(_local, "sampler", None)
    if s is None:
        s = _local.sampler = NativeSampler()
    return s
