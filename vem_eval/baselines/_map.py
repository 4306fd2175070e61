"""Shared set-up for the baselines: a validated map, its pixel energies and summed-area tables."""
import numpy as np

from vem_lights.core.envmap import LUMINANCE_REC709, check_map, layout_code, pixel_directions, pixel_solid_angles
from vem_lights.core.errors import MapError
from vem_lights.core.lights import Lights


def check_count(n):
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"light count must be a positive integer, got {n!r}")
    return int(n)


class PixelField:
    """Per-pixel quantities of a map, float64.

    energy  (H, W)    luminance × solid angle, W/m² (the sampling weight)
    power   (H, W, 3) rgb radiance × solid angle, W/m² per channel
    dirs    (H, W, 3) pixel-centre unit directions
    omega   (H, W)    pixel solid angle, sr"""

    def __init__(self, rgb, layout="latlong", sanitize=False, name="map"):
        rgb = check_map(rgb, name)
        layout_code(layout)
        bad = ~np.isfinite(rgb) | (rgb < 0)
        self.sanitized = int(bad.sum())
        if self.sanitized:
            if not sanitize:
                r, c = np.argwhere(bad.any(axis=2))[0]
                raise MapError(f"{name}: non-finite or negative pixel at (row {r}, column {c}); "
                               "pass sanitize=True to zero such channels")
            rgb = np.where(bad, 0.0, rgb).astype(np.float32)
        h, w = rgb.shape[:2]
        self.layout, self.shape = layout, (h, w)
        self.omega = np.broadcast_to(pixel_solid_angles(layout, w, h)[:, None], (h, w))
        self.power = rgb.astype(np.float64) * self.omega[..., None]
        self.energy = self.power @ LUMINANCE_REC709
        self.dirs = pixel_directions(layout, w, h)
        self.total = float(self.energy.sum())


def summed_area(a):
    """Summed-area table with a zero first row and column: S[r, c] = Σ a[:r, :c] (any trailing dims)."""
    s = np.zeros((a.shape[0] + 1, a.shape[1] + 1) + a.shape[2:])
    s[1:, 1:] = a.cumsum(axis=0).cumsum(axis=1)
    return s


def rect_sum(s, r0, r1, c0, c1):
    """Σ over rows [r0, r1) and columns [c0, c1) from a summed-area table."""
    return s[r1, c1] - s[r0, c1] - s[r1, c0] + s[r0, c0]


def lights_from_sums(energy_dir, power, omega, ids=None, fallback_dirs=None):
    """Lights from per-region sums: energy-weighted direction sums (N, 3), rgb power (N, 3),
    solid angle (N,). A region with no energy points at its fallback direction (zero power)."""
    energy_dir = np.asarray(energy_dir, dtype=np.float64)
    norm = np.linalg.norm(energy_dir, axis=1)
    dirs = np.empty_like(energy_dir)
    ok = norm > 0
    dirs[ok] = energy_dir[ok] / norm[ok, None]
    if (~ok).any():
        fb = np.array([0.0, 0.0, 1.0]) if fallback_dirs is None else np.asarray(fallback_dirs)[~ok]
        dirs[~ok] = fb
    n = len(dirs)
    ids = np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, dtype=np.int64)
    power = np.asarray(power, dtype=np.float64)
    return Lights(ids, dirs, power, np.asarray(omega, dtype=np.float64),
                  black=not float(power.sum()) > 0.0)
