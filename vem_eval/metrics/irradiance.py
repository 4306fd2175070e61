"""Unshadowed irradiance on M normals: the exact integral over the map against the lights.

E(n) = ∫ L(ω) max(0, n·ω) dω (W/m² per RGB channel), exact per pixel through the pixel's vector
solid angle (pixel_moments); lights give Σ_i rgb_i max(0, n·d_i).
"""
import numpy as np

from .error import relative_rms
from .normals import fibonacci_sphere
from .pixel_moments import MapQuadrature


def _quad(rgb_or_quad, layout, subdivide):
    if isinstance(rgb_or_quad, MapQuadrature):
        return rgb_or_quad
    return MapQuadrature(rgb_or_quad, layout, subdivide)


def irradiance_exact(rgb, normals=None, layout="latlong", subdivide=2, chunk=65536):
    """Exact irradiance (M, 3) W/m² of an (H, W, 3) radiance map (or a MapQuadrature) on unit
    normals (M, 3) (default: 256 Fibonacci normals). Chunked over map cells to bound memory."""
    q = _quad(rgb, layout, subdivide)
    n = fibonacci_sphere(256) if normals is None else np.asarray(normals, dtype=np.float64)
    out = np.zeros((n.shape[0], 3))
    for s in range(0, len(q.vec), chunk):
        cos = np.clip(n @ q.vec[s:s + chunk].T, 0.0, None)   # (M, K) ∫ max(0, n·ω) dω per cell
        out += cos @ q.rad[s:s + chunk]
    return out


def irradiance_lights(lights, normals=None):
    """Irradiance (M, 3) W/m² of directional lights (core.lights.Lights) on unit normals."""
    n = fibonacci_sphere(256) if normals is None else np.asarray(normals, dtype=np.float64)
    return np.clip(n @ np.asarray(lights.directions, dtype=np.float64).T, 0.0, None) @ lights.rgb


def irradiance_error(lights, rgb=None, normals=None, layout="latlong", exact=None, subdivide=2):
    """Relative RMS irradiance error of the lights over the normals (metrics.relative_rms).
    Pass ``exact`` (from irradiance_exact with the same normals) to reuse it across light sets."""
    if exact is None:
        if rgb is None:
            raise ValueError("irradiance_error needs the map (rgb) or a precomputed exact field")
        exact = irradiance_exact(rgb, normals, layout, subdivide)
    return relative_rms(irradiance_lights(lights, normals), exact)
