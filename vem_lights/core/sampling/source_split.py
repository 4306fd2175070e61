"""A compact source split into k lights of unequal power: an energy-weighted Lloyd partition of
its pixels, each pixel cut into sub-squares, in the tangent plane at the source's centroid.

Why: a source holding most of a map's energy (a sun two pixels wide, a soft box) casts the
shadow of its own shape; its lights must then tile that shape as finely as the cells tile the
sky. The moment patterns (sun_extraction.moment_lights) give at most 4 equal lights, which only
match the first two moments. Here each light is one part of the source: its power is the part's
exact power, its direction the part's energy centroid and its cone the part's own spread (what
a uniform Sun disk of that part's light renders), so the source's energy stays exact and the
lights render the source's shape to the resolution of k parts.

Sub-squares: a pixel is a uniform square in the map (closest lookup, as Cycles renders an
Environment Texture), so a source of few pixels is cut into s × s sub-squares (s the smallest
that gives the pixels carrying it at least 4 sub-squares per light, at most 8), each carrying
1/s² of its pixel (measured on city's two-pixel sun at N = 256, 16 parts: 0.097 % shadow error
whole pixels, 0.069–0.072 % with s = 3–6). Part boundaries are soft (a sub-square near the
bisector of two parts is shared between them), so powers and centroids move continuously.
Lloyd steps start from ``start`` (the last frame's parts, in tangent coordinates about the
centroid: the parts glide with the source instead of being re-placed) or, for a new source,
from a sunflower spiral shaped by the source's covariance (deterministic). Directions point
towards the light; energies luminance W/m²; solid angles sr.
"""
import numpy as np

from .sun_extraction import sqrt_spd2, tangent_frame

_GOLDEN = np.pi * (3.0 - np.sqrt(5.0))
SUBSQUARES_PER_LIGHT = 4
COLD_STEPS = 16
WARM_STEPS = 2


def _sub_squares(pix, weight, omega, dtheta, s):
    """The s × s sub-rectangles of each pixel: their centre directions (P·s², 3), weights (1/s²
    of the pixel's each) and their sides' squares summed, (P·s²,) sr. A pixel spans dθ along
    the local θ unit vector and Ω/dθ along φ (its exact solid angle)."""
    z = np.clip(pix[:, 2], -1.0, 1.0)
    sin_t = np.sqrt(np.clip(1.0 - z * z, 1e-12, None))
    e_phi = np.stack([-pix[:, 1], pix[:, 0], np.zeros(len(pix))], axis=1) / sin_t[:, None]
    e_th = np.cross(e_phi, pix)
    tall, wide = np.full(len(pix), dtheta / s), omega / dtheta / s
    k = s * s
    sides = np.repeat(tall * tall + wide * wide, k)
    if s == 1:
        return pix, weight, sides
    f = (np.arange(s) + 0.5) / s - 0.5
    u, v = np.meshgrid(f, f, indexing="ij")
    u, v = u.ravel(), v.ravel()
    p = (pix[:, None, :] + s * (tall[:, None, None] * u[None, :, None] * e_th[:, None, :]
                                + wide[:, None, None] * v[None, :, None] * e_phi[:, None, :]))
    p /= np.linalg.norm(p, axis=2, keepdims=True)
    return p.reshape(-1, 3), np.repeat(weight / k, k, axis=0), sides


def _soft_assign(x, c, width):
    """(first, second, weight of first) per sample: its two nearest parts, split linearly
    within about a sub-rectangle's width of their bisector (weight ½ + d/width, d the distance
    to the bisector), so a part's power and centroid move continuously as the source moves
    across the sub-rectangles (a hard partition hands whole sub-rectangles over: its parts'
    powers jump)."""
    d2 = ((x[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)
    if c.shape[0] < 2:
        z = np.zeros(len(x), np.int64)
        return z, z, np.ones(len(x))
    two = np.argpartition(d2, 1, axis=1)[:, :2]
    r = np.arange(len(x))
    near = d2[r, two[:, 0]] <= d2[r, two[:, 1]]
    first = np.where(near, two[:, 0], two[:, 1])
    second = np.where(near, two[:, 1], two[:, 0])
    gap = np.linalg.norm(c[first] - c[second], axis=1)
    bis = (d2[r, second] - d2[r, first]) / (2.0 * np.maximum(gap, 1e-300))
    wf = np.clip(0.5 + bis / np.maximum(width, 1e-300), 0.5, 1.0)
    return first, second, wf


def spiral_start(x, w, k):
    """(k, 2) a sunflower spiral of k points over the weighted samples x (P, 2): the unit disk
    of radius √2 (a uniform disk's covariance is r²/4·I) mapped through the covariance's root."""
    mu = w @ x
    d = x - mu
    cov = (w[:, None] * d).T @ d
    i = np.arange(k)
    r = np.sqrt((i + 0.5) / k) * 2.0
    spiral = np.stack([r * np.cos(i * _GOLDEN), r * np.sin(i * _GOLDEN)], axis=1)
    return mu + spiral @ sqrt_spd2(cov).T


def split_source(pix, energy, rgb, omega, centre, k, dtheta, start=None):
    """k parts of a source. pix (P, 3) its pixels' centre directions, energy (P,) luminance
    L·Ω·membership (W/m²), rgb (P, 3) rgb·Ω·membership (W/m²), omega (P,) the pixels' solid
    angles (sr), centre its energy centroid, dtheta the map's row height (rad). Returns
    (directions (k, 3), rgb (k, 3) W/m², cone solid angle (k,) sr, tangent coordinates (k, 2)
    for the next frame's ``start``)."""
    k = int(k)
    total = float(energy.sum())
    # Pixels that carry the source (participation ratio (Σe)²/Σe²: a two-pixel sun in a dim
    # window counts 2, not the window's hundred).
    held = total * total / max(float(energy @ energy), 1e-300)
    s = int(min(np.ceil(np.sqrt(SUBSQUARES_PER_LIGHT * k / held)), 8)) if held > 0 else 1
    p, e, sides = _sub_squares(pix, energy, omega, dtheta, s)
    _, col, _ = _sub_squares(pix, rgb, omega, dtheta, s)
    a, b = tangent_frame(centre)
    x = np.stack([p @ a, p @ b], axis=1) / (p @ centre)[:, None]
    w = e / total if total > 0 else np.full(len(e), 1.0 / len(e))
    c = np.array(start, np.float64) if start is not None and len(start) == k else spiral_start(x, w, k)
    steps = WARM_STEPS if start is not None and len(start) == k else COLD_STEPS
    width = np.sqrt(0.5 * sides)          # a sub-rectangle's side (tangent units ≈ rad)
    for _ in range(steps + 1):
        first, second, wf = _soft_assign(x, c, width)
        ew = np.bincount(first, w * wf, k) + np.bincount(second, w * (1.0 - wf), k)
        has = ew > 0
        for j in range(2):
            m = np.bincount(first, w * wf * x[:, j], k) + np.bincount(second, w * (1.0 - wf) * x[:, j], k)
            c[has, j] = m[has] / ew[has]

    def part_sum(v):
        return np.bincount(first, v * wf, k) + np.bincount(second, v * (1.0 - wf), k)

    vec = np.stack([part_sum(e * p[:, j]) for j in range(3)], axis=1)
    en = part_sum(e)
    norm = np.linalg.norm(vec, axis=1)
    ok = norm > 0
    dirs = centre[None, :] + c[:, :1] * a + c[:, 1:] * b
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    dirs[ok] = vec[ok] / norm[ok, None]
    rgb_k = np.stack([part_sum(col[:, j]) for j in range(3)], axis=1)
    # The part's cone: a uniform cone whose mean direction is as long as the part's, each
    # sub-rectangle counted with its own extent (a uniform a × b rectangle shortens the mean by
    # (a² + b²)/24).
    within = part_sum(e * sides) / 24.0
    spread = np.clip(en - norm, 0.0, None) + within
    cone = np.where(en > 0, 4.0 * np.pi * spread / np.where(en > 0, en, 1.0), 0.0)
    return dirs, rgb_k, cone, c
