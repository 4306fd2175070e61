"""Reference renderer: the preview's image computed in numpy (float64), the GLSL renderer's oracle.

Same scene, light sets, tables and shadow-map semantics as the shaders:
  shadow atlas   one T² depth tile per shadowed light, P·lookAt(d) (shadow.py), window depth
  visibility     (2p+1)² PCF taps of texel-centre depths, lit when d_recv − bias ≤ d_tap
  diffuse        Σ_{h ∈ row_H(N)} E_h (N·l) V_h, times kd/π
  specular       Σ_{l ∈ row_L(R)} w(R·l) f(R·l) E_l (N·l) V_l + Σ_{h ∈ row_H(N)} (1 − w) f E_h (N·l) V_h,
                 times ks, with f(c) = (n+2)/2π · c^n (normalised Phong) and w the cone C weight;
                 without the glossy path, w = 0 (H alone).
Output (H, W, 4) float64: linear radiance W/(m²·sr) per channel, alpha 1 on geometry; row 0 bottom.
"""
import numpy as np

from vem_lights.core.preview import shadow as sh
from vem_lights.core.preview.light_sets import build_tables
from .raster import rasterize


def cone_weight(cos_r, half_angle, softness):
    """Weight of an L light at cos(angle to R): 1 inside the cone's inner part, 0 outside C,
    smoothstep over angles between (1 − softness)·γ/2 and γ/2 (hard step when softness = 0)."""
    c_out = np.cos(half_angle)
    if softness <= 0:
        return (cos_r >= c_out).astype(np.float64)
    c_in = np.cos(half_angle * (1.0 - softness))
    t = np.clip((cos_r - c_out) / (c_in - c_out), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def shadow_atlas(scene, sets, settings):
    """(atlas (gT, gT) window depths, centre, radius, grid) for sets.shadow_dirs."""
    dirs = sets.shadow_dirs
    centre, radius = sh.bounding_sphere(scene.positions)
    res = int(settings.shadow_resolution)
    g = sh.grid_size(len(dirs))
    atlas = np.ones((g * res, g * res))
    proj = sh.projection(radius)
    hom = np.concatenate([scene.positions, np.ones(scene.positions.shape[:2] + (1,))], -1)
    for k, d in enumerate(dirs):
        clip = hom @ (proj @ sh.look_at(d, centre, radius)).T
        _, _, depth = rasterize(clip, res, res)
        cx, cy = sh.atlas_tile(k, g)
        atlas[cy * res:(cy + 1) * res, cx * res:(cx + 1) * res] = depth
    return atlas, centre, radius, g


def visibility(atlas, k, d, p, ndl, centre, radius, grid, settings):
    """PCF visibility in [0, 1] of (P, 3) points p for shadow map k of direction d."""
    res = int(settings.shadow_resolution)
    m = sh.projection(radius) @ sh.look_at(d, centre, radius)
    q = p @ m[:3, :3].T + m[:3, 3]
    uv = q[:, :2] * 0.5 + 0.5
    depth = q[:, 2] * 0.5 + 0.5 - sh.shadow_bias(ndl, radius, res, settings.bias_const, settings.bias_slope)
    tx = np.clip(np.floor(uv[:, 0] * res), 0, res - 1).astype(np.int64)
    ty = np.clip(np.floor(uv[:, 1] * res), 0, res - 1).astype(np.int64)
    cx, cy = sh.atlas_tile(k, grid)
    r = int(settings.pcf_radius)
    lit = np.zeros(len(p))
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            x = np.clip(tx + dx, 0, res - 1) + cx * res
            y = np.clip(ty + dy, 0, res - 1) + cy * res
            lit += depth <= atlas[y, x]
    vis = lit / (2 * r + 1) ** 2
    outside = (uv < 0).any(1) | (uv > 1).any(1) | (depth > 1)
    return np.where(outside, 1.0, vis)


def gbuffer(scene):
    """Per-pixel (mask, position, normal, view vector, material) from the camera."""
    hom = np.concatenate([scene.positions, np.ones(scene.positions.shape[:2] + (1,))], -1)
    tri, bary, _ = rasterize(hom @ scene.view_proj.T, scene.width, scene.height)
    mask = tri >= 0
    t, b = tri[mask], bary[mask]
    p = np.einsum("pk,pkc->pc", b, scene.positions[t])
    n = np.einsum("pk,pkc->pc", b, scene.normals[t])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    if scene.ortho:
        v = np.broadcast_to(-np.asarray(scene.cam_forward), p.shape).copy()
    else:
        v = scene.cam_pos - p
        v /= np.linalg.norm(v, axis=1, keepdims=True)
    flip = (n * v).sum(1) < 0          # shade back faces from the side the camera sees
    n[flip] = -n[flip]
    return mask, p, n, v, scene.material[t]


def _accumulate(rows, region, p, n, r, kd_part, spec_fn, want_spec, shadow_fn):
    """Walk each pixel's row: returns (Σ E (N·l) V, Σ spec_fn(...) E (N·l) V) per pixel."""
    dsum = np.zeros((len(p), 3))
    ssum = np.zeros((len(p), 3))
    for reg in np.unique(region):
        sel = np.flatnonzero(region == reg)
        k = int(rows[reg, 0, 0])
        for e in range(k):
            d = rows[reg, 1 + 2 * e, :3].astype(np.float64)
            sid = int(rows[reg, 1 + 2 * e, 3])
            c = rows[reg, 2 + 2 * e, :3].astype(np.float64)
            ndl = n[sel] @ d
            lit = ndl > 0
            if not lit.any():
                continue
            s = sel[lit]
            e_n = ndl[lit]
            vis = shadow_fn(sid, d, p[s], n[s]) if sid >= 0 else 1.0
            contrib = (e_n * vis)[:, None] * c
            if kd_part:
                dsum[s] += contrib
            if want_spec:
                ssum[s] += spec_fn(s, r[s] @ d)[:, None] * contrib
    return dsum, ssum


def render_reference(scene, sets, settings, tables=None):
    """(H, W, 4) float64 HDR image of the scene under LightSets (see module docstring)."""
    tables = tables or build_tables(sets, settings)
    mask, p, n, v, mat = gbuffer(scene)
    r = 2 * (n * v).sum(1, keepdims=True) * n - v
    kd, ks, ex = scene.kd[mat], scene.ks[mat], scene.exponent[mat]
    glossy_px = ks.max(1) > 0
    atlas, centre, radius, grid = shadow_atlas(scene, sets, settings)
    sdirs = sets.shadow_dirs

    def shadow_fn(sid, _d, pts, nrm):
        sd = sdirs[sid]
        return visibility(atlas, sid, sd, pts, nrm @ sd, centre, radius, grid, settings)

    phong = lambda s, c: (ex[s] + 2) / (2 * np.pi) * np.clip(c, 0, None) ** ex[s]
    ha, soft = settings.cone_half_angle, settings.cone_softness
    if settings.use_glossy:
        h_spec = lambda s, c: (1 - cone_weight(c, ha, soft)) * phong(s, c)
        l_spec = lambda s, c: cone_weight(c, ha, soft) * phong(s, c)
    else:
        h_spec = phong
    reg_h = tables.table_h.lookup(n) if len(tables.table_h) > 1 else np.zeros(len(n), int)
    dsum, ssum = _accumulate(tables.tex_h, reg_h, p, n, r, True, h_spec, True, shadow_fn)
    if settings.use_glossy:
        gi = np.flatnonzero(glossy_px)
        reg_l = tables.table_l.lookup(r[gi]) if len(tables.table_l) > 1 else np.zeros(len(gi), int)
        _, s2 = _accumulate(tables.tex_l, reg_l, p[gi], n[gi], r[gi], False,
                            lambda s, c: l_spec(gi[s], c), True, shadow_fn)
        ssum[gi] += s2
    rgb = kd / np.pi * dsum + ks * ssum
    out = np.zeros((scene.height, scene.width, 4))
    out[mask, :3] = rgb
    out[mask, 3] = 1.0
    return out
