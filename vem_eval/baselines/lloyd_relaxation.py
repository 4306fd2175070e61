"""Kollig (2003) Lloyd relaxation light probe sampling: ``light_probe_sampling_lloyd_relaxation_Kollig2003``,
lights from a Lloyd relaxation of sample directions with the map's energy as density.

Reference: Kollig, T., & Keller, A. (2003). Efficient Illumination by High Dynamic Range Images.
Eurographics Symposium on Rendering (EGSR) 2003.

Start: N directions importance-sampled from the pixel PDF through the first N Halton points
(standard inversion), so the start is deterministic and progressive. Each iteration assigns every
pixel to its nearest light (largest dot product) and moves the light to its cell's energy
centroid; an empty light is re-seeded at the farthest pixel of one of the cells with most energy
(KK03 insert new samples where a region carries most intensity). Finally each light carries its
cell's exact RGB power. Unlike the paper's method, relaxation moves every light when the map
changes (KK03's limitation noted by Havran et al., Section 2).
"""
import numpy as np

from vem_lights.core.sampling import halton, sampler
from ._map import PixelField, check_count, lights_from_sums


def _assign(dirs_px, lights, chunk=8192):
    out = np.empty(len(dirs_px), dtype=np.int64)
    for s in range(0, len(dirs_px), chunk):
        out[s:s + chunk] = np.argmax(dirs_px[s:s + chunk] @ lights.T, axis=1)
    return out


def light_probe_sampling_lloyd_relaxation_Kollig2003(rgb, n, layout="latlong", sanitize=False, iterations=16):
    """N lights (core.lights.Lights) after ``iterations`` Lloyd steps on the sphere."""
    n = check_count(n)
    f = PixelField(rgb, layout, sanitize)
    d0 = sampler.sample_lights(rgb, n, layout, warp="standard", estimator="paper", sanitize=sanitize,
                               points=halton.halton_2d(n)).directions
    px = f.dirs.reshape(-1, 3)
    e = f.energy.ravel()
    keep = e > 0
    if not keep.any():
        return lights_from_sums(np.zeros((n, 3)), np.zeros((n, 3)), np.full(n, 4 * np.pi / n),
                                fallback_dirs=d0)
    px_k, e_k = px[keep], e[keep]
    lights = d0.copy()
    for _ in range(int(iterations)):
        owner = _assign(px_k, lights)
        ed = np.stack([np.bincount(owner, e_k * px_k[:, k], n) for k in range(3)], 1)
        norm = np.linalg.norm(ed, axis=1)
        moved = norm > 0
        lights[moved] = ed[moved] / norm[moved, None]
        empty = np.flatnonzero(~moved)
        if len(empty):
            # Re-seed each empty light at the farthest pixel of one of the cells with most energy.
            cell_e = np.bincount(owner, e_k, n)
            order = [c for c in np.argsort(-cell_e) if cell_e[c] > 0][:len(empty)]
            for j, c in zip(empty, order):
                members = np.flatnonzero(owner == c)
                lights[j] = px_k[members[np.argmin(px_k[members] @ lights[c])]]
    owner_all = _assign(px, lights)
    e_all = f.energy.ravel()
    p = f.power.reshape(-1, 3)
    ed = np.stack([np.bincount(owner_all, e_all * px[:, k], n) for k in range(3)], 1)
    pw = np.stack([np.bincount(owner_all, p[:, k], n) for k in range(3)], 1)
    om = np.bincount(owner_all, f.omega.ravel(), n)
    out = lights_from_sums(ed, pw, om, fallback_dirs=lights)
    out.meta.update(method="kollig_keller", iterations=int(iterations), sanitized=f.sanitized)
    return out
