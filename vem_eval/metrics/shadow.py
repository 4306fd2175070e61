"""Irradiance on a plane shadowed by a sphere: exact visibility integral over the map vs lights.

Scene: plane z = 0 with normal +Z, a sphere of radius 1 centred 1.5 above it,
points on a regular grid over [−4, 4]² (cell centres). At a plane point p
  exact  E(p) = Σ_cells L · max(0, z·Ω⃗) · V(p, ω_cell)
  lights E(p) = Σ_i rgb_i · max(0, d_i·z) · V(p, d_i)
where V = 0 when the ray p + tω (t > 0) hits the sphere. Visibility of a map cell is taken at
its centre (``subdivide`` splits pixels for a finer quadrature of the sphere's silhouette).
"""
from dataclasses import dataclass

import numpy as np

from .error import relative_rms
from .pixel_moments import MapQuadrature


@dataclass(frozen=True)
class ShadowScene:
    radius: float = 1.0
    centre_height: float = 1.5
    half_extent: float = 4.0
    grid: int = 64

    def points(self):
        """Plane points (G², 3): centres of a grid × grid tiling of [−e, e]², z = 0."""
        e = self.half_extent
        c = -e + (np.arange(self.grid) + 0.5) * (2.0 * e / self.grid)
        x, y = np.meshgrid(c, c, indexing="xy")
        return np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)

    def visible(self, points, dirs):
        """(P, D) bool: the ray from each plane point towards each direction misses the sphere."""
        q = np.array([0.0, 0.0, self.centre_height]) - points      # point → centre, (P, 3)
        b = q @ dirs.T                                               # (P, D) projection on the ray
        c2 = np.sum(q * q, axis=1)[:, None] - self.radius ** 2       # > 0: points lie outside
        return ~((b > 0.0) & (b * b > c2))


def shadow_exact(rgb, scene=ShadowScene(), layout="latlong", subdivide=1, chunk=512):
    """Exact shadowed irradiance (P, 3) W/m² at the scene's plane points, chunked over points."""
    q = rgb if isinstance(rgb, MapQuadrature) else MapQuadrature(rgb, layout, subdivide)
    up = q.vec[:, 2] > 0.0
    dirs, weight = q.dirs[up], q.rad[up] * q.vec[up, 2:3]           # L · (z·Ω⃗), (K, 3)
    pts = scene.points()
    out = np.empty((len(pts), 3))
    for s in range(0, len(pts), chunk):
        out[s:s + chunk] = scene.visible(pts[s:s + chunk], dirs) @ weight
    return out


def shadow_lights(lights, scene=ShadowScene()):
    """Shadowed irradiance (P, 3) W/m² of directional lights at the scene's plane points."""
    d = np.asarray(lights.directions, dtype=np.float64)
    cos = np.clip(d[:, 2], 0.0, None)
    return scene.visible(scene.points(), d) @ (lights.rgb * cos[:, None])


def shadow_error(lights, rgb=None, scene=ShadowScene(), layout="latlong", exact=None):
    """Relative RMS error over the plane points (metrics.relative_rms: normalised by the RMS of
    the exact shadowed irradiance over the grid)."""
    if exact is None:
        if rgb is None:
            raise ValueError("shadow_error needs the map (rgb) or a precomputed exact field")
        exact = shadow_exact(rgb, scene, layout)
    return relative_rms(shadow_lights(lights, scene), exact)
