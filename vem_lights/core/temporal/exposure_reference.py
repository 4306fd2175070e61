"""Numpy reference of the exposure's C histogram (native/src/vem_loghist.c, vem_log_histogram;
the tests' oracle, and exposure.log_quantiles' path without the C read): each pixel's weight in
absolute bins of 1/BINS_PER_STOP stop of its float32 Rec.709 luminance.

Bin of L: 0 below 2^MIN_EXP (zero, subnormal), else 1 + BINS_PER_STOP·(e − MIN_EXP) + k for
L = 2^e (1 + m/2^23), k = floor(BINS_PER_STOP · log2(1 + m/2^23)) found exactly from the
mantissa bits (the first mantissa of each k, THRESHOLDS), so both paths put every pixel in the
same bin and add the same doubles in the same (row-major) order.
"""
import numpy as np

from ..envmap import LUMINANCE_REC709

BINS_PER_STOP = 64
MIN_EXP = -126
BINS = 1 + 254 * BINS_PER_STOP        # vem.h VEM_LOG_HIST_BINS
THRESHOLDS = np.ceil(2.0 ** 23 * (2.0 ** (np.arange(BINS_PER_STOP + 1) / BINS_PER_STOP) - 1.0)).astype(np.int64)


def luminance32(rgb):
    """(H·W,) float32 Rec.709 luminance of an (H, W, 3) float32 map, rounded as the C does it:
    (r·wr + g·wg) + b·wb in float32, no fused multiply-add."""
    v = np.asarray(rgb, np.float32).reshape(-1, 3)
    w = LUMINANCE_REC709.astype(np.float32)
    return (v[:, 0] * w[0] + v[:, 1] * w[1]) + v[:, 2] * w[2]


def log_bins(lum):
    """(P,) int64 absolute bin of each float32 luminance (module doc)."""
    u = np.ascontiguousarray(lum, np.float32).view(np.uint32).astype(np.int64)
    m = u & 0x7FFFFF
    k = np.searchsorted(THRESHOLDS, m, side="right") - 1
    return np.where(u < 0x00800000, 0, 1 + BINS_PER_STOP * ((u >> 23) - 1) + k)


def log_histogram(rgb, weight):
    """(hist (BINS,) float64, top float): weight (H·W,) float64 per pixel summed per bin of its
    luminance, and the largest luminance (0 for a black map)."""
    lum = luminance32(rgb)
    top = float(lum.max()) if lum.size else 0.0
    return np.bincount(log_bins(lum), weight, BINS), top
