"""Global photographic tone reproduction (Reinhard et al. 2002, eq. 1–4) with the paper's
temporal extension (Sec. 5.1): the world luminance L̄_w and the key a are smoothed over time.

  L̄_w = exp(mean(log(δ + L_w)))                 log-average luminance of the frame
  a    = 0.18 · 4^((2 log₂L̄_w − log₂L_min − log₂L_max) / (log₂L_max − log₂L_min))
                                                  key estimate (Reinhard 2002, JGT "Parameter
                                                  estimation for photographic tone reproduction")
  L    = a / L̄_w · L_w,   L_d = L (1 + L / L_white²) / (1 + L)   (L_white = 0: L_d = L / (1 + L))
  rgb_d = rgb · L_d / L_w
Smoothing: x_t = x_{t−1} + (x − x_{t−1})(1 − e^{−Δt/τ}) on log L̄_w and on a.
``apply`` mirrors ``shaders/tonemap_frag.glsl``.
"""
import math

import numpy as np

from ..envmap import LUMINANCE_REC709

LUM = LUMINANCE_REC709
DELTA = 1e-6


def frame_statistics(hdr, mask=None):
    """(log-average, min, max) luminance (W/(m²·sr)) over the pixels of mask (H, W) bool, or
    without one those with alpha > 0 of an (H, W, 4) image (all pixels if none), from the 1st
    to 99th percentile for min/max (robust to fireflies). The engine passes the geometry's
    pixels: a world behind it (a sun in the map) must not set the exposure of the set."""
    hdr = np.asarray(hdr, dtype=np.float64)
    lum = hdr[..., :3] @ LUM
    if mask is not None:
        sel = np.asarray(mask, bool)
    else:
        sel = hdr[..., 3] > 0 if hdr.shape[-1] == 4 else np.ones(lum.shape, bool)
    v = lum[sel] if sel.any() else lum.ravel()
    v = np.clip(v[np.isfinite(v)], 0, None)
    if v.size == 0:
        return 1.0, 1.0, 1.0
    lavg = float(np.exp(np.mean(np.log(DELTA + v))))
    lo, hi = np.percentile(v, [1, 99])
    return lavg, float(max(lo, DELTA)), float(max(hi, DELTA))


def estimate_key(lavg, lmin, lmax):
    """Reinhard's automatic key, clamped to [0.045, 0.72]."""
    l2min, l2max, l2avg = math.log2(lmin + DELTA), math.log2(lmax + DELTA), math.log2(lavg + DELTA)
    if l2max - l2min < 1e-6:
        return 0.18
    return float(np.clip(0.18 * 4.0 ** ((2 * l2avg - l2min - l2max) / (l2max - l2min)), 0.045, 0.72))


def apply(hdr, lavg, key, white=0.0):
    """Tone-mapped (…, 4) image, linear display values in [0, 1]; alpha kept."""
    hdr = np.asarray(hdr, dtype=np.float64)
    lw = hdr[..., :3] @ LUM
    l = key / max(lavg, DELTA) * lw
    ld = l * (1 + l / (white * white)) / (1 + l) if white > 0 else l / (1 + l)
    out = hdr.copy()
    ratio = np.where(lw > 0, ld / np.maximum(lw, 1e-30), 0.0)
    out[..., :3] = np.clip(hdr[..., :3] * ratio[..., None], 0.0, 1.0)
    return out


class TemporalTonemap:
    """Smoothed (L̄_w, a) across frames. ``update(hdr, dt)`` returns (lavg, key) to apply;
    the first frame (or reset()) takes the frame's values unsmoothed. key_override > 0 fixes a."""

    def __init__(self, tau=0.5, key_override=0.0):
        self.tau, self.key_override = float(tau), float(key_override)
        self.log_lavg = None
        self.key = None

    def reset(self):
        self.log_lavg = self.key = None

    def update(self, hdr, dt, mask=None):
        lavg, lmin, lmax = frame_statistics(hdr, mask)
        key = self.key_override if self.key_override > 0 else estimate_key(lavg, lmin, lmax)
        if self.log_lavg is None or self.tau <= 0:
            self.log_lavg, self.key = math.log(lavg), key
        else:
            g = 1.0 - math.exp(-max(float(dt), 0.0) / self.tau)
            self.log_lavg += (math.log(lavg) - self.log_lavg) * g
            self.key += (key - self.key) * g
        return math.exp(self.log_lavg), self.key
