"""Single-sun threshold light probe sampling: ``light_probe_sampling_single_sun_threshold``, an
EEVEE-like sun extraction (Blender 4.2+ World ▸ Sun ▸ Threshold). No paper describes it: it is
modelled on what Blender's EEVEE does, so the name carries the method only.

EEVEE keeps the world clamped at a threshold in its light probe and turns the excess into one
sun. Here the excess luminance over the threshold, per pixel L·max(0, 1 − t/Y), becomes one sun
at its energy centroid with its summed power; the clamped remainder becomes N − 1 "ambient"
lights, each taking the exact power of the pixels nearest to one of N − 1 spherical-Fibonacci
directions, placed at that cell's energy centroid. The threshold defaults to 10× the map's mean
luminance radiance (Blender's default of 10 assumes maps of mean ≈ 1; scaling with the mean makes
the split independent of exposure). N = 1: the sun carries the whole map.
"""
import numpy as np

from ..metrics.normals import fibonacci_sphere
from ._map import PixelField, check_count, lights_from_sums


def light_probe_sampling_single_sun_threshold(rgb, n, layout="latlong", sanitize=False, threshold=None):
    """Lights (core.lights.Lights): id 0 the sun, ids 1 … N−1 the ambient cells.
    ``threshold``: luminance radiance W/(m²·sr) above which light goes to the sun."""
    n = check_count(n)
    f = PixelField(rgb, layout, sanitize)
    lum = f.energy / f.omega                                   # luminance radiance per pixel
    t = 10.0 * f.total / f.omega.sum() if threshold is None else float(threshold)
    frac = np.where(lum > t, 1.0 - t / np.where(lum > 0, lum, 1.0), 0.0)
    if n == 1 or not frac.any():
        frac = np.ones_like(frac) if n == 1 else frac
    sun_p = f.power * frac[..., None]
    sun_e = f.energy * frac
    rest_p = f.power - sun_p
    rest_e = f.energy - sun_e
    ed = [np.tensordot(sun_e, f.dirs, axes=([0, 1], [0, 1]))]
    pw = [sun_p.sum(axis=(0, 1))]
    om = [float((f.omega * (frac > 0)).sum())]
    if n > 1:
        cells = fibonacci_sphere(n - 1)
        owner = np.argmax(f.dirs.reshape(-1, 3) @ cells.T, axis=1)
        m = n - 1
        e = rest_e.ravel()
        ed_r = np.stack([np.bincount(owner, e * f.dirs.reshape(-1, 3)[:, k], m) for k in range(3)], 1)
        pw_r = np.stack([np.bincount(owner, rest_p.reshape(-1, 3)[:, k], m) for k in range(3)], 1)
        om_r = np.bincount(owner, (f.omega * (frac == 0)).ravel(), m)   # the sun's pixels are its own
        ed, pw, om = np.vstack([ed, ed_r]), np.vstack([pw, pw_r]), np.concatenate([om, om_r])
        fallback = np.vstack([[0.0, 0.0, 1.0], cells])
    else:
        ed, pw, om, fallback = np.array(ed), np.array(pw), np.array(om), np.array([[0.0, 0.0, 1.0]])
    lights = lights_from_sums(ed, pw, om, fallback_dirs=fallback)
    lights.meta.update(method="single_sun", threshold=t, sanitized=f.sanitized)
    return lights
