"""Exact first moments of map pixels, for integrals of radiance against cosines.

For a pixel spanning azimuth [φ_b, φ_a] and polar angle [θ0, θ1], the vector solid angle
Ω⃗ = ∫ ω dω (sr) has closed form:
  x = A (sin φ_a − sin φ_b),  y = A (cos φ_b − cos φ_a),  z = B (φ_a − φ_b),
  A = ∫ sin²θ dθ = [θ/2 − sin 2θ / 4],  B = ∫ sin θ cos θ dθ = [sin² θ / 2].
So n·Ω⃗ is the exact ∫ (n·ω) dω of a pixel wholly above the plane of n; with a clamp it is off
only in the few pixels the plane cuts, which sub-division (``subdivide``) shrinks further.
"""
import numpy as np

from vem_lights.core.envmap import check_map, layout_code, pixel_solid_angles, row_theta_edges


def _theta_integrals(t0, t1):
    a = (t1 - t0) / 2.0 - (np.sin(2.0 * t1) - np.sin(2.0 * t0)) / 4.0
    b = (np.sin(t1) ** 2 - np.sin(t0) ** 2) / 2.0
    return a, b


def vector_solid_angles(layout, width, height):
    """Ω⃗ = ∫ω dω of every pixel, shape (H, W, 3), sr, Blender world frame (envmap conventions)."""
    t = row_theta_edges(layout, height)
    a, b = _theta_integrals(t[:-1], t[1:])
    u = np.arange(width + 1) / width
    phi = 2.0 * np.pi * (0.5 - u)          # decreasing with u
    pa, pb = phi[:-1], phi[1:]             # pa > pb
    x = a[:, None] * (np.sin(pa) - np.sin(pb))[None, :]
    y = a[:, None] * (np.cos(pb) - np.cos(pa))[None, :]
    z = b[:, None] * (pa - pb)[None, :]
    return np.stack([x, y, z], axis=-1)


class MapQuadrature:
    """Radiance map as a set of quadrature cells: the map's pixels split s×s (radiance repeated).

    dirs   (K, 3) cell-centre unit directions
    vec    (K, 3) exact vector solid angle of each cell, sr
    omega  (K,)   exact solid angle of each cell, sr
    rad    (K, 3) radiance of each cell, W/(m²·sr), float64
    Only cells with non-zero radiance are kept (they alone contribute)."""

    def __init__(self, rgb, layout="latlong", subdivide=1):
        rgb = check_map(rgb)
        layout_code(layout)
        if int(subdivide) != subdivide or subdivide < 1:
            raise ValueError(f"subdivide must be a positive integer, got {subdivide!r}")
        s = int(subdivide)
        bad = ~np.isfinite(rgb) | (rgb < 0)
        if bad.any():
            r, c = np.argwhere(bad.any(axis=2))[0]
            raise ValueError(f"map has a non-finite or negative pixel at (row {r}, column {c}); "
                             "sanitize it before measuring")
        h, w = rgb.shape[:2]
        hs, ws = h * s, w * s
        rad = np.repeat(np.repeat(rgb.astype(np.float64), s, axis=0), s, axis=1).reshape(-1, 3)
        vec = vector_solid_angles(layout, ws, hs).reshape(-1, 3)
        omega = np.repeat(pixel_solid_angles(layout, ws, hs), ws)
        t = row_theta_edges(layout, hs)
        tc = 0.5 * (t[:-1] + t[1:])
        phic = 2.0 * np.pi * (0.5 - (np.arange(ws) + 0.5) / ws)
        st = np.sin(tc)[:, None]
        dirs = np.stack([st * np.cos(phic)[None, :], st * np.sin(phic)[None, :],
                         np.broadcast_to(np.cos(tc)[:, None], (hs, ws))], axis=-1).reshape(-1, 3)
        keep = rad.max(axis=1) > 0
        self.dirs, self.vec, self.omega, self.rad = dirs[keep], vec[keep], omega[keep], rad[keep]
        self.layout, self.subdivide, self.shape = layout, s, (h, w)

    def power(self):
        """Σ L Ω over the map per channel (W/m²): what a set of lights should carry in total."""
        return self.omega @ self.rad
