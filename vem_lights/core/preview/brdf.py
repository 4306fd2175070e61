"""The specular layer as Cycles' Principled BSDF has it, in numpy: GGX, height-correlated Smith,
the dielectric's real Fresnel, and the albedo table the shader reads for layering.

Cycles (Principled BSDF, Blender 4.x/5.0): the dielectric layer is GGX with α = roughness²,
Smith's height-correlated G₂ = 1/(1 + Λ(l) + Λ(v)), and the real dielectric Fresnel at v·h
for η from the layer's f0 (Specular IOR Level rescales f0, then η = ior_from_F0); the metallic
layer is GGX with Schlick's Fresnel of the base colour (F82 with a white tint); the diffuse
under the dielectric keeps base·(1 − a(μ_v)), a the layer's directional albedo; Multiscatter
GGX (the default) adds the energy single scattering loses (Kulla & Conty 2017), here
× (1 + F_avg (1 − E)/E) with E the single-scattering albedo at F = 1 and F_avg = f0 + (1 − f0)/21.

The table (``albedo_table``): (LUT_RES, LUT_RES, 4) float32, row j = roughness (j + ½)/R,
column i = μ_v = (i + ½)/R; channels: E(μ, α) at F = 1, then the dielectric albedo a at
f0 = ALBEDO_F0 (piecewise linear in f0 through (0, 0) and (1, E)); read with bilinear
interpolation between texel centres (``albedo_lookup``, vem_albedo in main_frag.glsl).
"""
import functools

import numpy as np

from . import disc_parts as dp

LUT_RES = 32
ALBEDO_F0 = (0.04, 0.12, 0.36)
MIN_ALPHA = 1e-2          # GGX α floor: a sharper lobe is a mirror the lights' discs alias in
_QUAD = 96                # quadrature samples per axis for the table


def ior_from_f0(f0):
    """η of a dielectric whose normal-incidence reflectance is f0 (∈ [0, 1))."""
    s = np.sqrt(np.clip(f0, 0.0, 0.999999))
    return (1.0 + s) / (1.0 - s)


def fresnel_dielectric(c, eta):
    """Unpolarised Fresnel reflectance at cos c of the incident angle, relative IOR eta ≥ 1
    (c clipped to [0, 1]); eta = 1: 0."""
    c = np.clip(np.asarray(c, np.float64), 0.0, 1.0)
    g = np.sqrt(np.maximum(np.asarray(eta, np.float64) ** 2 - 1.0 + c * c, 0.0))
    a = (g - c) / np.maximum(g + c, 1e-12)
    b = (c * (g + c) - 1.0) / np.maximum(c * (g - c) + 1.0, 1e-12)
    return 0.5 * a * a * (1.0 + b * b)


def smith_lambda(c, a2):
    """GGX Smith Λ at cos c to the normal, α² = a2."""
    c = np.clip(np.asarray(c, np.float64), 1e-6, 1.0)
    return 0.5 * (np.sqrt(1.0 + a2 * (1.0 - c * c) / (c * c)) - 1.0)


def ggx_d(ch, a2):
    """GGX normal distribution at cos ch of the half vector, α² = a2 (per sr of h, ∫D cos = 1)."""
    ch = np.asarray(ch, np.float64)
    t = 1.0 + (a2 - 1.0) * ch * ch
    return a2 / (np.pi * t * t)


def _table(res=LUT_RES, q=_QUAD):
    """The albedo table (see module docstring) by stratified quadrature over GGX half vectors
    (pdf D(h) cos θ_h): estimator F G₂ (v·h) / (cos_v cos_h)."""
    mu = (np.arange(res) + 0.5) / res
    rough = (np.arange(res) + 0.5) / res
    u1 = (np.arange(q) + 0.5) / q
    u2 = (np.arange(q) + 0.5) / q
    u1, u2 = np.meshgrid(u1, u2, indexing="ij")
    u1, u2 = u1.ravel(), u2.ravel()
    out = np.zeros((res, res, 4))
    etas = [ior_from_f0(f) for f in ALBEDO_F0]
    for j, r in enumerate(rough):
        a = max(r * r, MIN_ALPHA)
        a2 = a * a
        t2 = a2 * u1 / (1.0 - u1)
        ch = 1.0 / np.sqrt(1.0 + t2)
        sh_ = np.sqrt(1.0 - ch * ch)
        ph = 2.0 * np.pi * u2
        h = np.stack([sh_ * np.cos(ph), sh_ * np.sin(ph), ch], -1)
        for i, m in enumerate(mu):
            v = np.array([np.sqrt(1.0 - m * m), 0.0, m])
            vh = h @ v
            l = 2.0 * vh[:, None] * h - v
            cl = l[:, 2]
            ok = (cl > 0) & (vh > 0)
            g = 1.0 / (1.0 + smith_lambda(cl, a2) + smith_lambda(m, a2))
            w = np.where(ok, g * vh / (m * ch), 0.0)
            out[j, i, 0] = w.mean()
            for k, eta in enumerate(etas):
                out[j, i, 1 + k] = (w * fresnel_dielectric(vh, eta)).mean()
    return out.astype(np.float32)


@functools.lru_cache(maxsize=1)
def albedo_table():
    """(LUT_RES, LUT_RES, 4) float32 table, built once (≈ 1 s)."""
    return _table()


def _bilinear(table, mu, rough):
    """(…, 4) bilinear read of table at μ, roughness ∈ [0, 1] between texel centres (clamped),
    as vem_albedo does with texelFetch."""
    res = table.shape[0]
    x = np.clip(np.asarray(mu, np.float64) * res - 0.5, 0.0, res - 1.0)
    y = np.clip(np.asarray(rough, np.float64) * res - 0.5, 0.0, res - 1.0)
    x0, y0 = np.minimum(np.floor(x).astype(int), res - 2), np.minimum(np.floor(y).astype(int), res - 2)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    t = table.astype(np.float64)
    return ((t[y0, x0] * (1 - fx) + t[y0, x0 + 1] * fx) * (1 - fy)
            + (t[y0 + 1, x0] * (1 - fx) + t[y0 + 1, x0 + 1] * fx) * fy)


def albedo_lookup(table, mu, alpha, f0):
    """(E, a): the single-scattering albedo at F = 1 and the dielectric layer's albedo for
    f0 (…), at μ_v, α (roughness = √α)."""
    c = _bilinear(table, mu, np.sqrt(np.asarray(alpha, np.float64)))
    e = c[..., 0]
    knots_f = np.array((0.0,) + ALBEDO_F0 + (1.0,))
    f = np.clip(np.asarray(f0, np.float64), 0.0, 1.0)
    vals = np.stack([np.zeros_like(e), c[..., 1], c[..., 2], c[..., 3], e], -1)
    k = np.clip(np.searchsorted(knots_f, f, side="right") - 1, 0, len(knots_f) - 2)
    f_lo, f_hi = knots_f[k], knots_f[k + 1]
    t = (f - f_lo) / (f_hi - f_lo)
    lo = np.take_along_axis(vals, k[..., None], -1)[..., 0]
    hi = np.take_along_axis(vals, (k + 1)[..., None], -1)[..., 0]
    return e, lo + (hi - lo) * t


# A Sun's disc on the specular lobe: Cycles integrates the BSDF over the disc (uniform radiance
# E/(π sin²a)). The preview cuts a disc wider than the lobe into the equal-area parts of
# disc_parts (each the Sun of its part's moments) and widens D over each part's radius ρ:
# α'² = α² + WIDEN·tan²ρ (a disc of angular radius ρ in l is one of ρ/2 in h, whose slope
# variance per axis is ρ²/16 against GGX's α²/4 near its peak: WIDEN = ¼). The widening is a
# second-order match, so a part resolves the lobe only while it is small against it:
# WIDEN·tan²ρ ≤ RESOLVE·α² (the widened lobe at most 1.03× as wide). Rings are added until the
# centre part resolves the lobe, at most MAX_RINGS (37 parts).
WIDEN = 0.25
RESOLVE = 0.0625
MAX_RINGS = 3


def disc_rings(sin2, alpha):
    """Rings of the split of a disc (sin² of its angular radius) on a lobe of GGX α: 0 (the disc
    as one part) when the disc resolves the lobe (WIDEN·tan²(radius) ≤ RESOLVE·α²), else the
    fewest whose centre part does, at most MAX_RINGS."""
    half = np.arcsin(np.sqrt(np.clip(sin2, 0.0, 1.0)))
    a2 = alpha * alpha
    for rings in range(MAX_RINGS + 1):
        r = half if rings == 0 else dp.centre_radius(half, rings)
        if WIDEN * np.tan(min(r, 1.5)) ** 2 <= RESOLVE * a2:
            return rings
    return MAX_RINGS


def sub_discs(d, sin2, alpha):
    """(directions (S, 3), tan²ρ (S,), weights (S,)) of the parts a Sun of direction d,
    sin²(angular radius) sin2 is split into on a lobe of GGX α (disc_rings); weights are the
    parts' Strength fractions."""
    d = np.asarray(d, np.float64)
    rings = disc_rings(sin2, alpha)
    half = float(np.arcsin(np.sqrt(np.clip(sin2, 0.0, 1.0))))
    dirs, rad, w, _ = dp.parts(d, half, rings)
    return dirs, np.tan(np.minimum(rad, 1.5)) ** 2 if rings else np.array([sin2 / max(1.0 - sin2, 1e-6)]), w


def fresnel(ks, gloss, u):
    """(P, 3) Fresnel of the specular layers at cos u (P,): Schlick's of ks, the dielectric's
    part replaced by its real Fresnel: F = Schlick(ks) + (1 − m)(F_real(η(f0)) − Schlick(f0))."""
    u = np.asarray(u, np.float64)
    x = np.clip(1.0 - u, 0.0, 1.0) ** 5
    f0, m = gloss[:, 1], gloss[:, 2]
    sch = ks + (1.0 - ks) * x[:, None]
    real = np.where(f0 > 0, fresnel_dielectric(u, ior_from_f0(f0)), 0.0)
    return sch + ((1.0 - m) * (real - (f0 + (1.0 - f0) * x)))[:, None]


def spec_disc(n, v, d, sin2, ks, gloss):
    """(P, 3) specular reflection f·cos θ_l of a Sun of unit irradiance (direction d, sin² of its
    angular radius sin2) for points with normals n, view vectors v (P, 3) and materials ks,
    gloss (P, 3): Σ over the disc's parts (sub_discs) of weight × F D' G₂ / (4 cos_v), D'
    widened over the part, G₂ with the material's α; 0 where the part is below the horizon or v is."""
    out = np.zeros((len(n), 3))
    cv = (n * v).sum(1)
    alpha = gloss[:, 0]
    for a in np.unique(alpha):
        sel = np.flatnonzero(alpha == a)
        dirs, t2, wt = sub_discs(d, sin2, a)
        a2 = a * a
        for l, tj, wj in zip(dirs, t2, wt):
            a2w = min(a2 + WIDEN * tj, 1.0)
            cl = n[sel] @ l
            h = v[sel] + l
            h /= np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-30)
            g = 1.0 / (1.0 + smith_lambda(cl, a2) + smith_lambda(cv[sel], a2))
            val = ggx_d((n[sel] * h).sum(1), a2w) * g / (4.0 * np.maximum(cv[sel], 1e-6))
            val = np.where((cl > 0) & (cv[sel] > 0), wj * val, 0.0)
            out[sel] += fresnel(ks[sel], gloss[sel], (v[sel] * h).sum(1)) * val[:, None]
    return out


def layer_terms(table, n, v, ks, gloss):
    """(diffuse weight (P,), multiple-scattering factor (P, 3)) at each point: 1 − a(μ_v), the
    dielectric layer's albedo taken from the diffuse under it, and 1 + F_avg (1 − E)/E."""
    mu = np.clip((n * v).sum(1), 0.0, 1.0)
    e, a = albedo_lookup(table, mu, gloss[:, 0], gloss[:, 1])
    e = np.maximum(e, 1e-3)
    favg = ks + (1.0 - ks) / 21.0
    ms = 1.0 + favg * ((1.0 - e) / e)[:, None]
    return 1.0 - a, ms
