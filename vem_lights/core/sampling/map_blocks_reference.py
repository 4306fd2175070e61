"""Numpy reference of the block level's C kernel (native/src/vem_blocks.c, map_blocks.NativeBlocks;
the tests' oracle, and the path without the native module): block sums and bright pixels."""
import numpy as np

from ..envmap import LUMINANCE_REC709, pixel_solid_angles
from .estimators import pixel_centre_directions
from .map_blocks import _block_reduce


def block_sums(rgb, layout, f, exclude=None):
    """(sums (B, 6): Σ r·Ω, Σ g·Ω, Σ b·Ω, Σ L·Ω·d per block (W/m²), total Σ L·Ω over the whole
    map (W/m²)) of an (H, W, 3) radiance map; pixels at flat indices ``exclude`` count as black
    in the sums (not in the total)."""
    h, w = rgb.shape[:2]
    v = rgb.astype(np.float64)
    om = pixel_solid_angles(layout, w, h)[:, None, None]
    lum = v @ LUMINANCE_REC709
    total = float((lum * om[:, :, 0]).sum())
    if exclude is not None and len(exclude):
        v = v.reshape(-1, 3).copy()
        v[np.asarray(exclude)] = 0.0
        v = v.reshape(h, w, 3)
        lum = v @ LUMINANCE_REC709
    pix = pixel_centre_directions(layout, w, h).reshape(h, w, 3)
    per = np.concatenate([v * om, (lum[:, :, None] * om) * pix], axis=2)
    return _block_reduce(per, f).reshape(-1, 6), total


def bright_pixels(rgb, threshold):
    """(flat indices (K,) row-major of pixels with luminance ≥ threshold, their component (K,)
    0 … k−1 numbered by each component's first pixel): 8-connected, joined across the seam."""
    from .sun_extraction import _seam_joined_labels
    lum = rgb.astype(np.float64) @ LUMINANCE_REC709
    bright = lum >= threshold
    if not bright.any():
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    _, lab = _seam_joined_labels(bright)
    idx = np.flatnonzero(lab)
    _, first, comp = np.unique(lab.ravel()[idx], return_index=True, return_inverse=True)
    rank = np.empty(len(first), np.int64)
    rank[np.argsort(first)] = np.arange(len(first))   # numbered by first pixel, row-major
    return idx, rank[comp]
