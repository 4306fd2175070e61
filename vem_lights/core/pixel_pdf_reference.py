"""Numpy oracle of pixel_pdf (native/src/vem_pdf.c): luminance × exact solid angle per pixel,
W/m² per pixel, with the same validation and errors."""
import numpy as np

from .envmap import LUMINANCE_REC709, layout_code, pixel_solid_angles
from .pixel_pdf import PixelPdf, validated_map


def pixel_pdf_reference(rgb, layout="latlong", sanitize=False):
    """Numpy reference. rgb: (H, W, 3) float32 radiance W/(m²·sr). Returns PixelPdf."""
    layout_code(layout)
    rgb, changed = validated_map(rgb, sanitize)
    h, w = rgb.shape[:2]
    lum = rgb.astype(np.float64) @ LUMINANCE_REC709
    weights = lum * pixel_solid_angles(layout, w, h)[:, None]
    return PixelPdf(weights, float(weights.sum()), changed, rgb)
