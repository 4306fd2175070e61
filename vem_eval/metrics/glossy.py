"""Glossy reflection through a normalised Phong lobe: exact integral over the map vs lights.

G(r) = ∫ L(ω) f(r·ω) dω with f(c) = (s + 1)/(2π) · max(0, c)^s (∫ f dω over the hemisphere = 1),
so a constant map L gives G = L for every r. Lights give Σ_i rgb_i f(r·d_i). Reflection
directions r: the same Fibonacci set as the irradiance normals. Lobe: Phong, CACM 1975;
normalisation as in Lafortune & Willems 1994.
"""
import numpy as np

from .error import relative_rms
from .normals import fibonacci_sphere
from .pixel_moments import MapQuadrature


def phong_lobe(cos, exponent):
    """Normalised Phong lobe value (1/sr) for cosines to the lobe axis."""
    return (exponent + 1.0) / (2.0 * np.pi) * np.clip(cos, 0.0, None) ** exponent


def glossy_exact(rgb, exponent=32.0, dirs=None, layout="latlong", subdivide=2, chunk=65536):
    """Exact lobe-filtered radiance (M, 3) W/(m²·sr) for reflection directions (M, 3)."""
    q = rgb if isinstance(rgb, MapQuadrature) else MapQuadrature(rgb, layout, subdivide)
    r = fibonacci_sphere(256) if dirs is None else np.asarray(dirs, dtype=np.float64)
    out = np.zeros((r.shape[0], 3))
    for s in range(0, len(q.dirs), chunk):
        f = phong_lobe(r @ q.dirs[s:s + chunk].T, exponent)       # cell-centre quadrature
        out += f @ (q.rad[s:s + chunk] * q.omega[s:s + chunk, None])
    return out


def glossy_lights(lights, exponent=32.0, dirs=None):
    """Lobe-filtered radiance (M, 3) of directional lights."""
    r = fibonacci_sphere(256) if dirs is None else np.asarray(dirs, dtype=np.float64)
    return phong_lobe(r @ np.asarray(lights.directions, dtype=np.float64).T, exponent) @ lights.rgb


def glossy_error(lights, rgb=None, exponent=32.0, dirs=None, layout="latlong", exact=None):
    """Relative RMS error of the lobe-filtered radiance over the reflection directions."""
    if exact is None:
        if rgb is None:
            raise ValueError("glossy_error needs the map (rgb) or a precomputed exact field")
        exact = glossy_exact(rgb, exponent, dirs, layout)
    return relative_rms(glossy_lights(lights, exponent, dirs), exact)
