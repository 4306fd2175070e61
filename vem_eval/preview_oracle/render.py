"""Reference renderer: the preview's image computed in numpy (float64), the GLSL renderer's oracle.

Same scene, light sets, tables and shadow-map semantics as the shaders:
  shadow atlas   one T² depth tile per shadowed light, P·lookAt(d) (shadow.py), window depth
  visibility     receiver moved along N, (2p+1)² PCF taps of texel-centre depths, lit when
                 d_recv − bias ≤ d_tap; PCSS from the map's Sun angle (``visibility``)
  diffuse        Σ_{h ∈ row_H(N)} E_h c_h V_h, times kd (1 − a(N·V))/π; c_h the Sun's disc
                 clipped by the horizon (regions.cap_cosine: N·l away from the horizon), a the
                 dielectric layer's albedo (brdf.layer_terms)
  specular       M · [Σ_{l ∈ row_L(R)} w(R·l) S_l E_l V_l + Σ_{h ∈ row_H(N)} (1 − w) S_h E_h V_h],
                 S brdf.spec_disc (GGX with the real dielectric Fresnel over the Sun's disc),
                 M the multiple-scattering factor, w the cone C weight; without the glossy
                 path, w = 0 (H alone).
Output (H, W, 4) float64: linear radiance W/(m²·sr) per channel, alpha 1 on geometry; row 0 bottom.
"""
import numpy as np

from vem_lights.core.preview import brdf as br
from vem_lights.core.preview import regions as rg
from vem_lights.core.preview import shadow as sh
from vem_lights.core.preview.light_sets import LUM, build_tables
from vem_lights.core.preview.params_block import GRAZING_COS, MAX_PENUMBRA_TEXELS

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


def _taps_lit(atlas, tx, ty, cx, cy, res, m, step, depth, grad=None):
    """Lit fraction of the (2m+1)² taps at texel (tx, ty) + o, o = round((dx, dy)·step), of tile
    (cx, cy); a tap o texels away compares depth + o·grad/T (grad (P, 2): the receiver's own
    plane, texels of depth per texel; None: 0)."""
    lit = np.zeros(len(depth))
    for dy in range(-m, m + 1):
        for dx in range(-m, m + 1):
            ox, oy = np.floor(dx * step + 0.5), np.floor(dy * step + 0.5)
            x = np.clip(tx + ox.astype(np.int64), 0, res - 1) + cx * res
            y = np.clip(ty + oy.astype(np.int64), 0, res - 1) + cy * res
            dd = depth if grad is None else depth + (ox * grad[:, 0] + oy * grad[:, 1]) / res
            lit += dd <= atlas[y, x]
    return lit / (2 * m + 1) ** 2


def visibility(atlas, k, d, tan_r, p, n, centre, radius, grid, settings):
    """Visibility in [0, 1] of (P, 3) points p with shading normals n for shadow map k of
    direction d, whose Sun has tan(angular radius) tan_r. The receiver moves along n by
    bias_normal × sin(incidence) texels, its depth is biased by (const + slope·tan) texels;
    PCF of (2p+1)² taps, or with soft_shadows and tan_r > 0 PCSS: blocker search over the widest
    penumbra possible from the receiver's depth, taps spread over blocker-to-receiver depth ×
    T × tan_r texels (≤ MAX_PENUMBRA_TEXELS). Below the receiver's horizon (N·d ≤ 0: a wide Sun
    lights it with the part of its disc above) unshadowed; shadows fade in over N·d < GRAZING_COS
    (past the slope bias's clamp no bias separates a receiver from itself). Mirrors
    vem_visibility (main_frag.glsl)."""
    res = int(settings.shadow_resolution)
    texel = 2.0 * radius / res
    ndl = n @ d
    fade = np.clip(ndl / GRAZING_COS, 0.0, 1.0)       # 0 below the horizon: unshadowed
    nl = np.clip(ndl, 1e-3, 1.0)
    sinv = np.sqrt(1.0 - nl * nl)
    tanv = np.minimum(sinv / nl, 10.0)
    po = p + n * (settings.bias_normal * texel * sinv)[:, None]
    m4 = sh.projection(radius) @ sh.look_at(d, centre, radius)
    q = po @ m4[:3, :3].T + m4[:3, 3]
    uv = q[:, :2] * 0.5 + 0.5
    depth = q[:, 2] * 0.5 + 0.5 - (settings.bias_const + settings.bias_slope * tanv) / res
    tx = np.clip(np.floor(uv[:, 0] * res), 0, res - 1).astype(np.int64)
    ty = np.clip(np.floor(uv[:, 1] * res), 0, res - 1).astype(np.int64)
    cx, cy = sh.atlas_tile(k, grid)
    pcf = int(settings.pcf_radius)
    outside = (uv < 0).any(1) | (uv > 1).any(1) | (depth > 1)
    # Depth of the receiver's tangent plane per texel along the map's s, u axes (the view's
    # rows 0, 1): (N·s, N·u)/(N·d), at most the slope bias's tan.
    grad = (n @ m4[:2, :3].T * radius) / nl[:, None]
    grad *= np.minimum(1.0, 10.0 / np.maximum(np.linalg.norm(grad, axis=1), 1e-6))[:, None]
    if not settings.soft_shadows or tan_r <= 0:
        vis = _taps_lit(atlas, tx, ty, cx, cy, res, pcf, 1.0, depth, grad)
        return np.where(outside, 1.0, 1.0 - fade * (1.0 - vis))
    m = max(pcf, 2)
    search = np.minimum(depth * res * tan_r, MAX_PENUMBRA_TEXELS)
    bsum = np.zeros(len(p))
    bcount = np.zeros(len(p))
    for dy in range(-m, m + 1):
        for dx in range(-m, m + 1):
            ox, oy = np.floor(dx * (search / m) + 0.5), np.floor(dy * (search / m) + 0.5)
            x = np.clip(tx + ox.astype(np.int64), 0, res - 1) + cx * res
            y = np.clip(ty + oy.astype(np.int64), 0, res - 1) + cy * res
            z = atlas[y, x]
            blk = z < depth + (ox * grad[:, 0] + oy * grad[:, 1]) / res
            bsum += np.where(blk, z, 0.0)
            bcount += blk
    avg = bsum / np.maximum(bcount, 1)
    pen = np.clip((depth - avg) * res * tan_r, pcf, MAX_PENUMBRA_TEXELS)
    vis = np.ones(len(p))
    sel = bcount > 0
    if sel.any():
        vis[sel] = _taps_lit(atlas, tx[sel], ty[sel], cx, cy, res, m, pen[sel] / m, depth[sel], grad[sel])
    return np.where(outside, 1.0, 1.0 - fade * (1.0 - vis))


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
    # Back faces (the camera behind the triangle's plane: GL's gl_FrontFacing with CCW front
    # faces) are shaded from the side the camera sees. By the face, not the smooth normal: at a
    # low-poly silhouette the interpolated normal may point away from a front face, and flipping
    # it there would shade the point as if it faced the other way (black specks under spheres).
    q = scene.positions[t]
    face = np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0])
    flip = (face * v).sum(1) < 0
    n[flip] = -n[flip]
    return mask, p, n, v, scene.material[t]


def _accumulate(rows, region, p, n, v, ks, gloss, kd_part, spec_w, shadow_fn):
    """Walk each pixel's row: returns (Σ E c(N·l) V, Σ spec_w(R·l) S(l) E V) per pixel, c the
    Sun's clipped-cap cosine, S brdf.spec_disc (the specular lobe over the Sun's disc); a light
    counts where part of its disc is above the pixel's horizon (c > 0). spec_w None: no specular."""
    dsum = np.zeros((len(p), 3))
    ssum = np.zeros((len(p), 3))
    r = 2 * (n * v).sum(1, keepdims=True) * n - v
    for reg in np.unique(region):
        sel = np.flatnonzero(region == reg)
        k = int(rows[reg, 0, 0])
        for e in range(k):
            d = rows[reg, 1 + 2 * e, :3].astype(np.float64)
            sid = int(rows[reg, 1 + 2 * e, 3])
            c = rows[reg, 2 + 2 * e, :3].astype(np.float64)
            s2 = float(rows[reg, 2 + 2 * e, 3])
            irr = rg.cap_cosine(n[sel] @ d, s2)
            lit = irr > 0
            if not lit.any():
                continue
            s = sel[lit]
            vis = shadow_fn(sid, d, p[s], n[s]) if sid >= 0 else 1.0
            if kd_part:
                dsum[s] += (irr[lit] * vis)[:, None] * c
            g = ks[s].max(1) > 0
            if spec_w is not None and g.any():
                sg = s[g]
                w = spec_w(r[sg] @ d) * (vis[g] if np.ndim(vis) else vis)
                ssum[sg] += br.spec_disc(n[sg], v[sg], d, s2, ks[sg], gloss[sg]) * (w[:, None] * c)
    return dsum, ssum


def render_reference(scene, sets, settings, tables=None):
    """(H, W, 4) float64 HDR image of the scene under LightSets (see module docstring)."""
    tables = tables or build_tables(sets, settings)
    mask, p, n, v, mat = gbuffer(scene)
    r = 2 * (n * v).sum(1, keepdims=True) * n - v
    kd, ks, gloss = scene.kd[mat], scene.ks[mat], scene.gloss[mat]
    glossy_px = ks.max(1) > 0
    atlas, centre, radius, grid = shadow_atlas(scene, sets, settings)
    sdirs, stan = sets.shadow_dirs, sets.shadow_tan

    def shadow_fn(sid, _d, pts, nrm):
        return visibility(atlas, sid, sdirs[sid], float(stan[sid]), pts, nrm, centre, radius, grid, settings)

    ha, soft = settings.cone_half_angle, settings.cone_softness
    if settings.use_glossy:
        h_w = lambda c: 1.0 - cone_weight(c, ha, soft)
    else:
        h_w = lambda c: np.ones_like(c)
    reg_h = tables.table_h.lookup(n) if len(tables.table_h) > 1 else np.zeros(len(n), int)
    dsum, ssum = _accumulate(tables.tex_h, reg_h, p, n, v, ks, gloss, True, h_w, shadow_fn)
    if settings.use_glossy:
        gi = np.flatnonzero(glossy_px)
        reg_l = tables.table_l.lookup(r[gi]) if len(tables.table_l) > 1 else np.zeros(len(gi), int)
        _, s2 = _accumulate(tables.tex_l, reg_l, p[gi], n[gi], v[gi], ks[gi], gloss[gi], False,
                            lambda c: cone_weight(c, ha, soft), shadow_fn)
        ssum[gi] += s2
    # The diffuse under the dielectric keeps what the layer does not reflect; the lobe gets the
    # energy single scattering loses (Principled BSDF, Multiscatter GGX: brdf.layer_terms).
    dw, ms = br.layer_terms(br.albedo_table(), n, v, ks, gloss)
    rgb = kd * dw[:, None] / np.pi * dsum + ms * ssum
    out = np.zeros((scene.height, scene.width, 4))
    out[mask, :3] = rgb
    out[mask, 3] = 1.0
    return out
