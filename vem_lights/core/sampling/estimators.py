"""Estimators that turn sample directions into lights with power (paper, Section 3).

``equal_power``: the paper's — every light carries luminous irradiance total/N (W/m²),
coloured by the pixel it lands in (rgb/luminance of that pixel), and stands for the solid
angle (1/N)/p(ω) of an equal-power share of the map.
"""
import numpy as np

from ..envmap import LUMINANCE_REC709, pixel_solid_angles
from ..lights import Lights


def equal_power(pdf, directions, rows, cols, ids, layout="latlong"):
    """Lights of equal luminous power from a PixelPdf and per-light pixel indices."""
    n = len(ids)
    rgb_px = pdf.rgb[rows, cols].astype(np.float64)
    lum_px = rgb_px @ LUMINANCE_REC709
    h, w = pdf.weights.shape
    if pdf.is_black or n == 0:
        return Lights(np.asarray(ids, dtype=np.int64), directions, np.zeros((n, 3)),
                      np.full(n, 4.0 * np.pi / max(n, 1)), black=True)
    share = pdf.total / n
    colour = np.where(lum_px[:, None] > 0, rgb_px / np.where(lum_px > 0, lum_px, 1.0)[:, None], 1.0)
    rgb = share * colour
    # p(ω) per steradian at the light: weight / (total · pixel solid angle).
    omega_px = pixel_solid_angles(layout, w, h)[rows]
    p = pdf.weights[rows, cols] / (pdf.total * omega_px)
    solid = np.where(p > 0, 1.0 / (n * np.where(p > 0, p, 1.0)), 0.0)
    return Lights(np.asarray(ids, dtype=np.int64), np.asarray(directions, dtype=np.float64), rgb, solid)
