"""Estimators that turn warped points into lights with power (numpy reference; the native
sampler implements the same contracts and is tested against these).

``paper`` (Havran et al., Section 3): every light carries luminous irradiance total/N (W/m²),
coloured by the pixel it lands in (rgb / luminance of that pixel), and stands for the solid angle
1 / (N · p(ω)) of an equal-power share, p(ω) the warp's density per sr at the light.

``cell`` (beyond the paper): every map pixel belongs to the light whose direction is nearest on
the sphere (a spherical Voronoi cell; largest dot product, lowest index on ties); the light then
moves to its cell's luminous energy centroid and carries the cell's exact RGB power Σ rgb·Ω
(W/m²) and solid angle Σ Ω (sr). Starting from the warped points, ``iterations`` more rounds of
assign → centroid (power-weighted Lloyd steps) make the cells compact on the sphere, which is
what keeps the error of a point light small (docs/sampling.md). Cells partition the map, so the
total power is exact for any N.
"""
import numpy as np

from ..envmap import LUMINANCE_REC709, pixel_solid_angles, theta_span
from ..lights import Lights

ESTIMATORS = ("paper", "cell")
ESTIMATOR_CODES = {"paper": 0, "cell": 1}
DEFAULT_CELL_ITERATIONS = 4
FULL_SOLID_ANGLE = {"latlong": 4.0 * np.pi, "polar_hemi": 2.0 * np.pi}


def check_estimator(estimator):
    if estimator not in ESTIMATORS:
        raise ValueError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
    return ESTIMATOR_CODES[estimator]


def check_iterations(iterations):
    if int(iterations) != iterations or not 0 <= iterations <= 64:
        raise ValueError(f"cell iterations must be an integer in 0 … 64, got {iterations!r}")
    return int(iterations)


def pixel_directions_at(layout, width, height, flat):
    """Unit directions (K, 3) of the pixel centres at flat indices ``flat`` (row · W + column),
    the same numbers as pixel_centre_directions(...)[flat] without building the whole field."""
    r, c = np.divmod(np.asarray(flat, np.int64), int(width))
    t = (r + 0.5) / height * theta_span(layout)
    phi = 2.0 * np.pi * (0.5 - (c + 0.5) / width)
    st = np.sin(t)
    return np.stack([st * np.cos(phi), st * np.sin(phi), np.cos(t)], axis=-1)


def pixel_centre_directions(layout, width, height):
    """Unit direction of every pixel centre, (H·W, 3), computed as the native sampler does."""
    t = (np.arange(height) + 0.5) / height * theta_span(layout)
    phi = 2.0 * np.pi * (0.5 - (np.arange(width) + 0.5) / width)
    st, ct = np.sin(t)[:, None], np.cos(t)[:, None]
    d = np.stack([st * np.cos(phi)[None, :], st * np.sin(phi)[None, :],
                  np.broadcast_to(ct, (height, width))], axis=-1)
    return d.reshape(-1, 3)


def paper(pdf, ref, points, ids):
    """Equal-power lights from a PixelPdf, a warp.WarpReference of the same frame and points."""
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
        from .hds_warp import sample_pdf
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
