"""Numpy reference of the estimators (native/src/vem_sampler_lights.c; the tests' oracle):
``paper`` and ``cell`` as estimators.py describes them."""
import numpy as np

from ..envmap import LUMINANCE_REC709, pixel_solid_angles
from ..lights import Lights
from .estimators import DEFAULT_CELL_ITERATIONS, FULL_SOLID_ANGLE, check_iterations, pixel_centre_directions


def paper(pdf, ref, points, ids):
    """Equal-power lights from a PixelPdf, a warp_reference.WarpReference of the same frame and points."""
    n = len(points)
    dirs, rows, cols = ref.sample(points)
    h, w = pdf.weights.shape
    full = FULL_SOLID_ANGLE[ref.layout]
    ids = np.asarray(ids, dtype=np.int64)
    if pdf.is_black:
        return Lights(ids, dirs, np.zeros((n, 3)), np.full(n, full / n), black=True)
    rgb_px = pdf.rgb[rows, cols].astype(np.float64)
    lum_px = rgb_px @ LUMINANCE_REC709
    colour = np.where(lum_px[:, None] > 0, rgb_px / np.where(lum_px > 0, lum_px, 1.0)[:, None], 1.0)
    if ref.warp == "hds":
        from .hds_warp_reference import sample_pdf
        p = sample_pdf(ref.tables, points)
    else:
        p = ref.pixel_probabilities()[rows, cols] / pixel_solid_angles(ref.layout, w, h)[rows]
    solid = np.where(p > 0, 1.0 / (n * np.where(p > 0, p, 1.0)), 0.0)
    return Lights(ids, dirs, (pdf.total / n) * colour, solid)


def nearest_light(pixel_dirs, dirs, chunk=32768):
    """Index of the nearest light (largest dot, lowest index on ties) for each pixel direction."""
    out = np.empty(len(pixel_dirs), dtype=np.int64)
    for s in range(0, len(pixel_dirs), chunk):
        out[s:s + chunk] = np.argmax(pixel_dirs[s:s + chunk] @ dirs.T, axis=1)
    return out


def cell(pdf, ref, points, ids, iterations=DEFAULT_CELL_ITERATIONS):
    """Cell lights (see the module docstring) from a PixelPdf, a WarpReference and points."""
    iterations = check_iterations(iterations)
    n = len(points)
    dirs, _, _ = ref.sample(points)
    h, w = pdf.weights.shape
    pix = pixel_centre_directions(ref.layout, w, h)
    omega = np.repeat(pixel_solid_angles(ref.layout, w, h), w)
    rgb_w = pdf.rgb.reshape(-1, 3).astype(np.float64) * omega[:, None]   # W/m² per pixel
    lum_w = rgb_w @ LUMINANCE_REC709
    for _ in range(iterations + 1):
        lab = nearest_light(pix, dirs)
        vec = np.stack([np.bincount(lab, lum_w * pix[:, k], n) for k in range(3)], axis=1)
        norm = np.linalg.norm(vec, axis=1)
        moved = norm > 0
        dirs = dirs.copy()
        dirs[moved] = vec[moved] / norm[moved, None]
    rgb = np.stack([np.bincount(lab, rgb_w[:, k], n) for k in range(3)], axis=1)
    solid = np.bincount(lab, omega, n)
    black = pdf.is_black
    if black:
        rgb[:] = 0.0
    return Lights(np.asarray(ids, dtype=np.int64), dirs, rgb, solid, black=black)
