"""Estimators that turn warped points into lights with power: their names, checks and the pixel
field they share. The numpy reference is estimators_reference.py (``paper``, ``cell``); the
native sampler implements the same contracts and is tested against it.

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

from ..envmap import theta_span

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
