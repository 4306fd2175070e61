"""Sampling weight of each map pixel: luminance × exact solid angle (W/m² per pixel).

``pixel_pdf`` runs the native core; ``pixel_pdf_reference`` (pixel_pdf_reference.py) is its
numpy oracle, and the two must agree (tests/core/sampling/test_pixel_pdf.py). Both validate pixels the same
way: NaN, ±Inf or negative channels are an error naming the first bad pixel, unless ``sanitize=True``, which
sets them to zero (on a copy) and reports how many channels it changed.
"""
from dataclasses import dataclass

import numpy as np

from . import native
from .envmap import check_map, layout_code
from .errors import MapError


@dataclass
class PixelPdf:
    """weights: (H, W) float64, W/m² per pixel (unnormalised PDF); total: their sum (W/m²);
    sanitized: channels set to zero by sanitizing; rgb: the map actually used (float32)."""
    weights: np.ndarray
    total: float
    sanitized: int
    rgb: np.ndarray

    @property
    def is_black(self):
        """True when the frame carries no light: lights get zero power and this flag."""
        return not self.total > 0.0


def _sanitize_reference(rgb):
    bad = ~np.isfinite(rgb) | (rgb < 0)
    if not bad.any():
        return rgb, 0
    out = rgb.copy()
    out[bad] = 0.0
    return out, int(bad.sum())


def _first_bad(rgb):
    bad = ~np.isfinite(rgb) | (rgb < 0)
    if not bad.any():
        return None
    flat = int(np.argmax(bad.any(axis=2).ravel()))
    row, col = divmod(flat, rgb.shape[1])
    px = rgb[row, col]
    kind = "non-finite pixel (NaN or Inf)" if not np.all(np.isfinite(px)) else "negative pixel"
    return f"{kind} at pixel (row {row}, column {col})"


def validated_map(rgb, sanitize=False):
    """(map, channels changed): an (H, W, 3) float32 map checked for shape and dtype, and for
    NaN/±Inf/negative channels — an error naming the first bad pixel, or with ``sanitize``
    those channels zeroed on a copy and counted."""
    rgb = check_map(rgb)
    if sanitize:
        return _sanitize_reference(rgb)
    msg = _first_bad(rgb)
    if msg:
        raise MapError(msg)
    return rgb, 0


def pixel_pdf(rgb, layout="latlong", sanitize=False):
    """Native version of pixel_pdf_reference (same contract, same errors); the reference itself
    when the native module is missing."""
    if not native.available():
        from .pixel_pdf_reference import pixel_pdf_reference
        return pixel_pdf_reference(rgb, layout, sanitize)
    mod = native.load()
    rgb = check_map(rgb)
    if sanitize:
        rgb = rgb.copy()  # the native routine zeroes bad channels in place
    weights = np.empty(rgb.shape[:2], dtype=np.float64)
    try:
        total, changed = mod.pixel_pdf(rgb, weights, layout_code(layout), bool(sanitize))
    except mod.VemError as exc:
        raise MapError(str(exc)) from None
    return PixelPdf(weights, float(total), int(changed), rgb)
