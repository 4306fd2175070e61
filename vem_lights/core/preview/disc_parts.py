"""A Sun's disc cut into equal-area parts, each drawn as a disc of its own: the split the
preview uses for wide lamps (their shadows, light_sets.build_light_sets) and for the specular
lobe over a disc wider than the lobe (brdf.spec_disc, vem_spec_disc in main_frag.glsl).

A layout is the centre disc and rings of sectors, counts (1, c_1, c_2, …), ring i holding
3 ≤ c_i ≤ 6i sectors; every part has the same solid angle (ring boundaries 1 − cos θ_k =
(1 − cos a)·(c_0 + … + c_{k−1}) / Σc), ring i's sectors centred at azimuth 2πj/c_i + π(i − 1)/c_i
about the disc's direction d. The full layout of R rings (hex_layout: c_i = 6i, 1 + 3R(R + 1)
parts) is what the specular split uses; the lamp split grows a layout one part at a time.
Each part is the Sun that keeps the part's moments under the disc's uniform radiance
L = E / (π sin²a): its direction is the unit first moment m̂ = ∫ ω dω / |∫ ω dω| (an angle β
from d), its Strength E|m| L, its radius r with (1 + cos r)/2 = |m|/Ω (a cap of radius r has
that ratio), so the parts' Strengths·directions add up to E·d (every normal that sees the whole
disc gets the disc's irradiance) and their solid angles to the disc's. Closed forms over a
sector θ ∈ [θ0, θ1], azimuth width Δ: Ω = (cos θ0 − cos θ1)Δ, m_z = (sin²θ1 − sin²θ0)Δ/2,
m_⊥ = ½(θ1 − θ0 − cos(θ0 + θ1) sin(θ1 − θ0)) · 2 sin(Δ/2) (∫ sin²θ dθ over the sector's
azimuthal chord).
"""
import numpy as np


def hex_layout(rings):
    """Counts of the full layout of `rings` rings: (1,), (1, 6), (1, 6, 12), …"""
    return (1,) + tuple(6 * i for i in range(1, int(rings) + 1))


def part_count(rings):
    """Parts of the full layout of `rings` rings: 1, 7, 19, 37, …"""
    r = np.asarray(rings)
    return 1 + 3 * r * (r + 1)


def centre_radius(half, rings):
    """Angular radius of the centre part of the full layout of `rings` rings."""
    half = np.asarray(half, np.float64)
    return _angle_of(_one_minus_cos(half) / part_count(rings))


def _one_minus_cos(a):
    return 2.0 * np.sin(np.asarray(a, np.float64) / 2) ** 2


def _angle_of(u):
    """θ with 1 − cos θ = u ∈ [0, 2], without acos's loss near 1."""
    return 2.0 * np.arcsin(np.sqrt(np.clip(np.asarray(u, np.float64) / 2, 0.0, 1.0)))


def _counts(layout):
    return hex_layout(layout) if np.ndim(layout) == 0 else tuple(int(c) for c in layout)


def grow(layout):
    """The layout with one part more (a first ring starts with 3 sectors): (1,) → (1, 3) →
    (1, 4) … (1, 6) → (1, 6, 3) …"""
    c = _counts(layout)
    if len(c) == 1:
        return (1, 3)
    if c[-1] < 6 * (len(c) - 1):
        return c[:-1] + (c[-1] + 1,)
    return c + (3,)


def ring_terms(half, layout):
    """Per ring of the layout (counts, or an int: the full layout of that many rings) of a disc
    of angular radius half: (count c_i, β_i the parts' angle from d, r_i their radius, w_i each
    part's Strength / the disc's), arrays (rings + 1,)."""
    half = float(half)
    count = np.array(_counts(layout))
    cum = np.r_[0, np.cumsum(count)]
    theta = _angle_of(_one_minus_cos(half) * cum / cum[-1])
    t0, t1 = theta[:-1], theta[1:]
    delta = 2.0 * np.pi / count
    omega = _one_minus_cos(half) * count / cum[-1] * delta               # equal-area parts
    s = 0.5 * ((t1 - t0) - np.cos(t0 + t1) * np.sin(t1 - t0))      # ∫ sin²θ dθ, no cancellation
    m_perp = s * 2.0 * np.sin(delta / 2)
    m_z = (np.sin(t1) ** 2 - np.sin(t0) ** 2) * delta / 2
    m = np.hypot(m_perp, m_z)
    beta = np.arctan2(m_perp, m_z)
    r = _angle_of(2.0 - 2.0 * m / np.maximum(omega, 1e-300))           # (1 + cos r)/2 = |m|/Ω
    r[0] = t1[0]                              # the centre is a disc: its own radius, exactly
    w = m / (np.pi * np.sin(half) ** 2)
    return count, beta, r, w


def widest_part(half, layout):
    """Angular radius of the widest part of the layout (a ring's sector, or the disc itself)."""
    if len(_counts(layout)) == 1:
        return float(half)
    return float(ring_terms(half, layout)[2].max())


def tangent_frame(d):
    """(t, b) unit vectors with (t, b, d) right-handed: t = d × up, up = +Z unless |d_z| ≥ 0.9,
    then +X (as vem_spec_disc builds it)."""
    d = np.asarray(d, np.float64)
    up = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    t = np.cross(d, up)
    t /= np.linalg.norm(t)
    return t, np.cross(d, t)


def parts(d, half, layout):
    """(directions (P, 3), radii (P,), weights (P,), ring (P,)) of the layout's parts (counts,
    or an int: full rings) of the disc of direction d (unit), angular radius half; weights are
    Strength fractions (Σ w·direction = d)."""
    d = np.asarray(d, np.float64)
    if len(_counts(layout)) == 1:
        return d[None], np.array([float(half)]), np.ones(1), np.zeros(1, int)
    t, b = tangent_frame(d)
    count, beta, r, w = ring_terms(half, layout)
    dirs, rad, wt, ring = [], [], [], []
    for i, c in enumerate(count):
        ph = 2.0 * np.pi * np.arange(c) / c + np.pi * max(i - 1, 0) / c
        ax = np.cos(ph)[:, None] * t + np.sin(ph)[:, None] * b
        dirs.append(np.cos(beta[i]) * d + np.sin(beta[i]) * ax)
        rad.append(np.full(c, r[i]))
        wt.append(np.full(c, w[i]))
        ring.append(np.full(c, i))
    return np.concatenate(dirs), np.concatenate(rad), np.concatenate(wt), np.concatenate(ring)


def split_plan(half, slots, part_half, weight=None):
    """Layouts (counts tuples, N) of lamps of angular radii half (N,) when at most `slots`
    lights (≥ N) may be drawn: while slots remain, the lamp of largest weight × (1 − cos widest
    part) (weight: its luminance, None: 1; the light whose shadow one map misplaces most) gets
    one part more (grow; ties: the earlier lamp), as long as its widest part is wider than
    part_half (radians; a lamp no wider stays whole) and the new part(s) fit. part_half ≤ 0:
    no split."""
    half = np.asarray(half, np.float64)
    n = len(half)
    layouts = [(1,)] * n
    left = int(slots) - n
    if part_half <= 0 or left <= 0 or not n:
        return layouts
    wgt = np.ones(n) if weight is None else np.maximum(np.asarray(weight, np.float64), 0.0)
    width = half.copy()                       # radius of each lamp's widest part now
    while True:
        cost = np.array([sum(grow(c)) - sum(c) for c in layouts])
        ok = (width > part_half) & (cost <= left) & (wgt > 0)
        if not ok.any():
            return layouts
        j = int(np.argmax(np.where(ok, wgt * (1.0 - np.cos(width)), -1.0)))
        layouts[j] = grow(layouts[j])
        left -= int(cost[j])
        width[j] = widest_part(half[j], layouts[j])


def split_lamps(directions, rgb, half, layouts):
    """(directions (P, 3), rgb (P, 3), half (P,), source (P,)) of the parts of N lamps cut by
    layouts (N), ring-major: every lamp's centre part first (in lamp order), then the first
    rings' sectors, and so on, so a prefix (the shadow maps' owners) covers every lamp before
    any lamp twice. source: the lamp each part comes from."""
    out = []
    for j, lay in enumerate(layouts):
        dirs, rad, w, ring = parts(directions[j], half[j], lay)
        for p in range(len(dirs)):
            out.append((int(ring[p]), j, p, dirs[p], np.asarray(rgb[j], np.float64) * w[p], rad[p]))
    out.sort(key=lambda x: (x[0], x[1], x[2]))
    if not out:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, int)
    return (np.array([o[3] for o in out]), np.array([o[4] for o in out]),
            np.array([o[5] for o in out]), np.array([o[1] for o in out], int))
