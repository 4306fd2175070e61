"""An energy-preserving block level of a map, built in the one read of the frame, for the
tracked cells: the level's geometry and NativeBlocks, the wrapper of native/src/vem_blocks.c
(its numpy reference is map_blocks_reference.py).

Why: a cell of the tracked estimator covers 4π/N sr, and its centroid, power and soft border
are sums over its pixels; at 1024×512 and N = 64 that is 8,000 pixels a cell, so the nearest-
light search per pixel cost 90 % of a frame. A block of f × f pixels enters the cells as one
pixel of the level carrying the block's exact Σ rgb·Ω and its first moment Σ L·Ω·d (so a cell's
power is exact where whole blocks fall in it, and its centroid is the pixels' centroid), placed
at the block's solid-angle centroid with the block's Ω. Compact sources are found and taken out
at full resolution (their blocks are summed again without their pixels), so a sun's energy
never leaks into the blocks.

Level: the largest power-of-two f that leaves at least ``pixels_per_light`` level pixels per
light (block_factor); f = 1 is the full-resolution field.
"""
import numpy as np

from ..envmap import pixel_solid_angles
from .estimators import pixel_centre_directions

# Level pixels per cell light that kept the stability figures within 2 % of every pixel
# (docs/temporal.md, "One read and a block level").
DEFAULT_PIXELS_PER_LIGHT = 1024
# Block side of the one read when the cells run on every pixel (it only finds the sources then).
SCAN_FACTOR = 8
LAYOUTS = ("latlong", "polar_hemi")


def block_factor(width, height, n, pixels_per_light=DEFAULT_PIXELS_PER_LIGHT):
    """Largest power of two f with ⌈W/f⌉·⌈H/f⌉ ≥ pixels_per_light · n (1 when even f = 2
    leaves fewer); pixels_per_light ≤ 0 gives 1 (full resolution)."""
    if pixels_per_light <= 0:
        return 1
    need = float(pixels_per_light) * max(int(n), 1)
    f = 1
    while -(-width // (2 * f)) * -(-height // (2 * f)) >= need and 2 * f <= min(width, height):
        f *= 2
    return f


def _block_reduce(a, f):
    """(H, W, k) → (⌈H/f⌉, ⌈W/f⌉, k) sums over f × f blocks (edge blocks cut)."""
    h, w = a.shape[:2]
    a = np.add.reduceat(a, np.arange(0, h, f), axis=0)
    return np.add.reduceat(a, np.arange(0, w, f), axis=1)


def block_field(layout, width, height, f):
    """(pix (B, 3) unit solid-angle centroids of the blocks, size (B,) rad = √Ω, omega (B,) sr),
    B = ⌈W/f⌉·⌈H/f⌉ row-major: the field the cells run on."""
    pix = pixel_centre_directions(layout, width, height).reshape(height, width, 3)
    om = np.broadcast_to(pixel_solid_angles(layout, width, height)[:, None, None], (height, width, 1))
    s = _block_reduce(np.concatenate([pix * om, om], axis=2), f).reshape(-1, 4)
    d = s[:, :3] / np.linalg.norm(s[:, :3], axis=1, keepdims=True)
    return d, np.sqrt(s[:, 3]), s[:, 3].copy()


class NativeBlocks:
    """One map shape's C block level (vem_blocks_*): ``reduce`` reads a frame once (sums in
    ``self.sums``, the total returned), ``bright`` lists its bright pixels, ``exclude`` takes
    pixels out of the sums. Buffers are allocated here once; one thread at a time."""

    def __init__(self, layout, width, height, f):
        from .. import native
        from ..envmap import layout_code
        self._mod = native.load()
        self.layout, self.width, self.height, self.f = layout, int(width), int(height), int(f)
        self._ctx = self._mod.blocks_new(layout_code(layout), self.width, self.height, self.f)
        self.row_omega = pixel_solid_angles(layout, self.width, self.height)   # (H,) sr
        nb = -(-self.width // self.f) * -(-self.height // self.f)
        self.sums = np.empty((nb, 6))
        self._pixels = np.empty(256, np.int32)
        self._comp = np.empty(256, np.int32)
        self._rgb = None
        self._hist = None
        self._top = None       # the largest luminance when self._hist holds the last map's histogram
        self.copied = None     # where the caller's last read copied the map (estimator_tracked)

    def reduce(self, rgb, histogram=False, copy=None):
        """Total luminous irradiance (W/m²) of the (H, W, 3) float32 map; fills self.sums, and in
        the same read, with histogram, the exposure's log-luminance histogram (log_quantiles)
        and, given copy ((H, W, 3) float32, not rgb), an exact copy of the map there."""
        self._rgb = rgb
        self._top = None
        if histogram or copy is not None:
            if histogram and self._hist is None:
                self._hist = np.empty(self._mod.LOG_HIST_BINS)
            if histogram:
                self._hist.fill(0.0)
            try:
                self.total, top = self._mod.blocks_read(self._ctx, rgb, self.sums, self.row_omega,
                                                        self._hist if histogram else None, copy)
                self._top = top if histogram else None
                return self.total
            except self._mod.VemError:       # a bad pixel (named by the plain read) or a luminance
                self._top = None             # overflowing float32 (numpy's to judge)
                if copy is not None:
                    np.copyto(copy, rgb)
        self.total = self._mod.blocks_reduce(self._ctx, rgb, self.sums)
        return self.total

    def log_quantiles(self):
        """exposure.log_quantiles of the last reduced map, from the C histogram of its read (or
        of a pass of its own when the read made none); None where the C cannot measure it (too
        dark for the absolute bins, a luminance overflowing float32): the numpy path does."""
        from ..temporal.exposure import log_quantiles_of_histogram
        if self._top is None:
            if self._hist is None:
                self._hist = np.empty(self._mod.LOG_HIST_BINS)
            self._hist.fill(0.0)
            try:
                self._top = self._mod.log_histogram(self._rgb, self.row_omega, self._hist)
            except self._mod.VemError:
                return None
        return log_quantiles_of_histogram(self._hist, self._top)

    def bright(self, threshold):
        """(flat indices, component) of the last reduced map, as bright_pixels."""
        while True:
            try:
                n, _ = self._mod.blocks_bright(self._ctx, self._rgb, float(threshold), self._pixels, self._comp)
                return self._pixels[:n].astype(np.int64), self._comp[:n].astype(np.int64)
            except self._mod.VemError:
                if len(self._pixels) >= self.width * self.height:
                    raise
                k = min(4 * len(self._pixels), self.width * self.height)   # grows, then stays
                self._pixels, self._comp = np.empty(k, np.int32), np.empty(k, np.int32)

    def exclude(self, pixels):
        """Take the pixels at flat indices out of self.sums (their blocks summed again)."""
        self._mod.blocks_exclude(self._ctx, self._rgb, np.ascontiguousarray(pixels, np.int32), self.sums)
