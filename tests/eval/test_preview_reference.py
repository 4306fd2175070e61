"""The numpy reference renderer of the preview: culling, energy bookkeeping, shadows, seams,
tone mapping. These fix the semantics the GLSL renderer is tested against (test_preview_gpu)."""
import dataclasses

import numpy as np
import pytest

from vem_lights.core import paths
from vem_lights.core.acquisition.open_source import read_image
from vem_eval.preview_oracle import render as rr
from vem_lights.core.preview import scene as sc
from vem_lights.core.preview import tonemap as tm
from vem_lights.core.preview.light_sets import build_light_sets
from vem_lights.core.preview.settings import PreviewSettings
from vem_lights.core.sampling.sampler import sample_lights


@pytest.fixture(scope="module")
def sunrise():
    return sample_lights(read_image(paths.bundled_hdri("sunrise")), 288, sanitize=True)


def _sets(lights, cfg):
    return build_light_sets(lights.ids, lights.directions, lights.rgb, cfg.high_count, cfg.shadow_count)


def _pixel(scene, p):
    q = scene.view_proj @ np.r_[p, 1.0]
    x, y = (q[:2] / q[3] * 0.5 + 0.5) * [scene.width, scene.height]
    return int(y), int(x)


def test_culling_gives_the_brute_force_image(sunrise):
    cfg = PreviewSettings(shadow_resolution=64, shadow_count=8)
    s = sc.test_scene(96, 96)
    sets = _sets(sunrise, cfg)
    culled = rr.render_reference(s, sets, cfg)
    brute = rr.render_reference(s, sets, dataclasses.replace(cfg, use_culling=False))
    assert culled[..., 3].sum() > 0.3 * 96 * 96
    # Same lights, same order of summation per light: equal to rounding.
    np.testing.assert_allclose(culled, brute, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("softness", [0.0, 0.5])
def test_glossy_path_counts_no_energy_twice(sunrise, softness):
    """With H = L the two strata (L inside C, H outside) must add up to H alone everywhere."""
    n = 48
    few = dataclasses.replace(sunrise, ids=sunrise.ids[:n], directions=sunrise.directions[:n],
                              rgb=sunrise.rgb[:n], solid_angle=sunrise.solid_angle[:n])
    cfg = PreviewSettings(high_count=n, shadow_count=n, shadow_resolution=48, cone_softness=softness)
    s = sc.test_scene(64, 64, roughness=0.25)
    sets = _sets(few, cfg)
    glossy = rr.render_reference(s, sets, cfg)
    plain = rr.render_reference(s, sets, dataclasses.replace(cfg, use_glossy=False))
    np.testing.assert_allclose(glossy, plain, rtol=1e-9, atol=1e-12)


def test_shadow_of_an_overhead_sun_matches_geometry():
    """One sun straight up: the ground under the sphere is black, the open ground is kd/π·E."""
    cfg = PreviewSettings(shadow_count=1, shadow_resolution=128)
    s = sc.test_scene(128, 128)
    sets = build_light_sets([0], [[0, 0, 1.0]], [[2.0, 2.0, 2.0]], 1, 1)
    img = rr.render_reference(s, sets, cfg)
    under = img[_pixel(s, (0.25, -0.6, 0.0))]
    open_ground = img[_pixel(s, (1.0, -3.0, 0.0))]
    assert under[3] == 1 and open_ground[3] == 1
    np.testing.assert_allclose(open_ground[:3], 0.8 / np.pi * 2.0, rtol=1e-9)
    assert under[:3].max() == 0.0
    unshadowed = rr.render_reference(s, build_light_sets([0], [[0, 0, 1.0]], [[2.0] * 3], 1, 0), cfg)
    np.testing.assert_allclose(unshadowed[_pixel(s, (0.25, -0.6, 0.0))][:3], 0.8 / np.pi * 2.0, rtol=1e-9)


def _sphere_only(res, roughness, base=(0.2, 0.2, 0.2), metallic=0.0):
    sp, sn = sc.uv_sphere((0, 0, 0), 1.0, 96, 48)
    kd, ks, n = sc.material_params(base, roughness, metallic)
    vp, eye, fwd = sc.look_at_camera((0, -3.2, 0.0), (0, 0, 0), res, res, fov_y=0.7)
    return sc.PreviewScene(sp, sn, np.zeros(len(sp), int), kd[None], ks[None], np.array([n]),
                           vp, eye, fwd, False, res, res)


def _max_jump(err, ndv):
    """Largest difference between horizontally adjacent pixels of err, both on the sphere away
    from its silhouette (N·V > 0.3: at grazing angles R turns without bound per pixel)."""
    m = ndv > 0.3
    return np.abs(np.diff(err, axis=1))[m[:, 1:] & m[:, :-1]].max()


def test_no_seam_where_the_glossy_sphere_crosses_cone_boundaries():
    """A seam is a jump that does not shrink with the pixel size. The error of the two-strata
    estimate against L alone (the smooth, high-density estimate) is rendered at two resolutions:
    a continuous error halves its largest neighbour jump when pixels halve (ratio ≈ 0.5), a seam
    keeps it (≈ 1); the bound is the midpoint 0.75. The paper's hard cone is the control that
    must show the seam (its H lights switch off as they cross the cone rim). The sphere is a
    white metal (ks = 1: Schlick's Fresnel is 1 at every angle), so the measure sees the H/L
    partition alone: a dielectric's Fresnel rise at grazing view sharpens highlights in the
    band N·V 0.3–0.5 past what 80 px resolve (there the soft cone's ratio reads 0.75; above
    N·V 0.5 it is 0.53 with or without Fresnel, the hard cone's 1.23)."""
    n = 600
    rng = np.random.default_rng(11)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    rgb = np.ones((n, 3)) * (4 * np.pi / n)          # a uniform white sky, E per light
    ratios = {}
    for softness in (0.0, 0.6):
        cfg = PreviewSettings(high_count=48, shadow_count=0, cone_softness=softness,
                              cone_half_angle=np.radians(12))
        jumps = []
        for res in (80, 160):
            s = _sphere_only(res, 0.5, (1.0, 1.0, 1.0), 1.0)
            mask, _, nrm, v, _ = rr.gbuffer(s)
            ndv = np.zeros((res, res))
            ndv[mask] = (nrm * v).sum(1)
            two = rr.render_reference(s, build_light_sets(np.arange(n), d, rgb, 48, 0), cfg)
            only_l = rr.render_reference(s, build_light_sets(np.arange(n), d, rgb, n, 0),
                                         dataclasses.replace(cfg, use_glossy=False, use_culling=False))
            jumps.append(_max_jump((two - only_l)[..., :3].max(-1), ndv))
        ratios[softness] = jumps[1] / jumps[0]
    assert ratios[0.0] > 0.75, ratios       # the hard cone's seam: the jump stays
    assert ratios[0.6] < 0.75, ratios       # the soft cone: the jump shrinks (continuous)


def test_tonemap_operator_and_temporal_smoothing():
    hdr = np.ones((4, 4, 4))
    hdr[..., :3] = np.linspace(0.01, 100, 16).reshape(4, 4, 1)
    lavg, lmin, lmax = tm.frame_statistics(hdr)
    assert lmin < lavg < lmax
    out = tm.apply(hdr, lavg, 0.18)
    lum = out[..., :3] @ tm.LUM
    assert np.all(np.diff(lum.ravel()) > 0) and lum.max() < 1 and lum.min() > 0
    # L = L̄_w maps to key/(1+key).
    one = np.ones((1, 1, 4))
    one[..., :3] = 3.0
    np.testing.assert_allclose(tm.apply(one, 3.0, 0.18)[..., :3] @ tm.LUM, 0.18 / 1.18, rtol=1e-6)
    # White point: L = L_white maps to 1.
    np.testing.assert_allclose(tm.apply(one, 3.0, 2.0, white=2.0)[..., :3] @ tm.LUM, 1.0, rtol=1e-6)
    # Temporal: a step in brightness is followed with time constant tau.
    t = tm.TemporalTonemap(tau=0.5, key_override=0.18)
    dark, bright = np.ones((1, 1, 4)), np.ones((1, 1, 4))
    bright[..., :3] = 100.0
    assert t.update(dark, 1 / 25)[0] == pytest.approx(1.0, rel=1e-5)
    lv = [t.update(bright, 1 / 20)[0] for _ in range(10)]   # 10 frames at 20 fps = tau
    assert 1.0 < lv[0] < lv[-1] < 100.0
    # After one tau, log L̄ has gone 1 − 1/e of the way.
    assert np.log(lv[-1]) / np.log(100.0) == pytest.approx(1 - np.exp(-1), abs=1e-5)
    assert tm.estimate_key(1.0, 1.0, 1.0) == 0.18


def _acne(seg, d, cfg):
    """Fraction of a lone sphere's pixels facing the sun (N·L > 0.2) that its own shadow map
    darkens (shadowed < 0.99 × unshadowed): self-shadowing acne."""
    sp, sn = sc.uv_sphere((0, 0, 1.0), 1.0, seg, seg // 2)
    qp, qn = sc.quad((0.0, 0.0), 4.0)
    kd, ks, n = sc.material_params((0.8, 0.8, 0.8), 1.0, lambert=True)
    vp, eye, fwd = sc.look_at_camera((4.0, -3.0, 2.5), (0, 0, 1.0), 96, 96)
    s = sc.PreviewScene(np.concatenate([qp, sp]), np.concatenate([qn, sn]),
                        np.r_[np.zeros(len(qp), int), np.ones(len(sp), int)],
                        np.array([kd, kd]), np.array([ks, ks]), np.array([n, n]), vp, eye, fwd, False, 96, 96)
    lit = rr.render_reference(s, build_light_sets([0], [d], [[3.0] * 3], 1, 1), cfg)
    free = rr.render_reference(s, build_light_sets([0], [d], [[3.0] * 3], 1, 0), cfg)
    mask, p, nrm, _, mat = rr.gbuffer(s)
    on = np.zeros(mask.shape, bool)
    on[mask] = (mat == 1) & (nrm @ d > 0.2)
    dark = lit[..., :3].max(-1) < 0.99 * free[..., :3].max(-1)
    return float(dark[on].mean()), int(on.sum())


def test_no_shadow_acne_on_a_sphere_at_the_default_bias():
    """Seeded random suns over spheres of 16 to 64 segments (flat facets under smooth normals):
    at the default bias no pixel facing the sun is self-shadowed; with the normal offset off
    (the control) the same scenes show acne."""
    rng = np.random.default_rng(21)
    cfg = PreviewSettings(shadow_count=1)
    control = []
    for trial in range(6):
        el, az = rng.uniform(0.25, 1.4), rng.uniform(0, 2 * np.pi)
        d = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        seg = (16, 32, 64)[trial % 3]
        frac, count = _acne(seg, d, cfg)
        assert count > 200 and frac == 0.0, (trial, seg, d, frac)
        control.append(_acne(seg, d, dataclasses.replace(cfg, bias_normal=0.0, bias_slope=0.0))[0])
    assert max(control) > 0.01, control
