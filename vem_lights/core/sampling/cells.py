"""The tracked estimator's kernel in C (vem_cells_*, native/src/vem_tracked.c) behind the
contract of its numpy reference (cells_reference.py, with estimator_tracked.py's Lloyd step):
``assign`` is ``soft_assign`` (or the hard argmax), ``step`` is ``iterations`` × ``_relax`` followed by the final assignment's
``cell_sums`` (rgb W/m², solid angle sr) and ``_spread`` (W/m²).

One ``NativeCells`` holds the field of one map shape (pixel directions, angular sizes, solid
angles, passed in so every layout gives the numpy numbers) and room for ``max_lights``; it
grows (reallocates) only when more lights arrive. One thread at a time per instance.
"""
import numpy as np

from .. import native


class NativeCells:
    def __init__(self, width, height, pix, size, omega, max_lights=64):
        self._mod = native.load()
        self.width, self.height = int(width), int(height)
        self._field = (np.ascontiguousarray(pix, np.float64), np.ascontiguousarray(size, np.float64),
                       np.ascontiguousarray(omega, np.float64))
        self._cap = 0
        self._ctx = None
        self.reserve(max_lights)

    def reserve(self, m):
        """Room for m lights (reallocates only when m exceeds the current capacity)."""
        m = int(m)
        if m <= self._cap:
            return
        cap = max(m, 2 * self._cap)
        self._ctx = self._mod.cells_new(self.width, self.height, *self._field, cap)
        self._cap = cap

    def assign(self, dirs, soft=True):
        """(first, second, weight_first) per pixel, as estimator_tracked.soft_assign."""
        d = np.ascontiguousarray(dirs, np.float64)
        self.reserve(len(d))
        n = self.width * self.height
        first, second, wt = np.empty(n, np.int32), np.empty(n, np.int32), np.empty(n)
        self._mod.cells_assign(self._ctx, d, bool(soft), first, second, wt)
        return first.astype(np.int64), second.astype(np.int64), wt

    def step(self, rgb_w, dirs, iterations=1, soft=True):
        """(dirs (m, 3), rgb (m, 3) W/m², solid angle (m,) sr, spread (m,) W/m²) after
        ``iterations`` Lloyd steps from dirs; rgb_w (P, 3) is each pixel's rgb·Ω (W/m²)."""
        d = np.ascontiguousarray(dirs, np.float64)
        self.reserve(len(d))
        m = len(d)
        out, rgb, solid, spread = np.empty((m, 3)), np.empty((m, 3)), np.empty(m), np.empty(m)
        self._mod.cells_step(self._ctx, np.ascontiguousarray(rgb_w, np.float64), d, int(iterations),
                             bool(soft), out, rgb, solid, spread)
        return out, rgb, solid, spread

    def step_map(self, rgb, mask, dirs, iterations=1, soft=True):
        """``step`` on the (H, W, 3) float32 radiance map itself: rgb·Ω, and zero where mask
        ((H, W) bool, or None) is set, are computed in C (no per-pixel float64 array here)."""
        d = np.ascontiguousarray(dirs, np.float64)
        self.reserve(len(d))
        m = len(d)
        out, rgb_o, solid, spread = np.empty((m, 3)), np.empty((m, 3)), np.empty(m), np.empty(m)
        msk = None if mask is None else np.ascontiguousarray(mask, np.bool_)
        self._mod.cells_step_map(self._ctx, np.ascontiguousarray(rgb, np.float32), msk, d,
                                 int(iterations), bool(soft), out, rgb_o, solid, spread)
        return out, rgb_o, solid, spread

    def step_frame(self, sums, dirs, iterations=1, soft=True, same_frame=False):
        """``step`` on a block level: sums (P, 6) per field pixel, Σ rgb·Ω (W/m²) then the first
        moment Σ L·Ω·d (W/m²), as map_blocks.NativeBlocks.sums holds them; the moments, not
        luminance × field direction, make the centroids and spread. same_frame: sums is the
        previous call's array, unchanged (a second step on the same frame), whose read is reused."""
        d = np.ascontiguousarray(dirs, np.float64)
        self.reserve(len(d))
        m = len(d)
        out, rgb_o, solid, spread = np.empty((m, 3)), np.empty((m, 3)), np.empty(m), np.empty(m)
        self._mod.cells_step_frame(self._ctx, sums, d, int(iterations), bool(soft), out, rgb_o, solid, spread,
                                   bool(same_frame))
        return out, rgb_o, solid, spread

    def step_shared(self, rgb, held, dirs, iterations=1, soft=True, same_frame=False):
        """``step_map`` on the map the cells share with compact sources: held ((H, W) float64 in
        [0, 1], or None) is the share of each pixel the sources hold, and the cells see
        float32(rgb · (1 − held)) — numpy's cell map, bit for bit, made in C. same_frame: rgb
        and held are the previous call's (a second step on the same frame), whose read is reused."""
        d = np.ascontiguousarray(dirs, np.float64)
        self.reserve(len(d))
        m = len(d)
        out, rgb_o, solid, spread = np.empty((m, 3)), np.empty((m, 3)), np.empty(m), np.empty(m)
        hd = None if held is None else np.ascontiguousarray(held, np.float64)
        self._mod.cells_step_shared(self._ctx, np.ascontiguousarray(rgb, np.float32), hd, d, int(iterations),
                                    bool(soft), bool(same_frame), out, rgb_o, solid, spread)
        return out, rgb_o, solid, spread
