"""The VEM Preview engine headless (bpy + llvmpipe in a subprocess) against the numpy reference.

Error bound, GPU vs reference (stated before measuring, from what differs between them):
float32 shading vs float64 sums over ≤ 100 lights (relative ~1e-5), plus pixels where GL's
rasterisation (subpixel snapping, top-left rule) or a depth tie flips a silhouette pixel or one
PCF tap (one tap of one of 72 lights ≈ 0.15 %). So: coverage masks agree on ≥ 99.5 % of pixels;
on ≥ 99.5 % of geometry pixels |gpu − ref| ≤ 1e-3 · max(ref, 1e-2 · max ref) per channel; the
mean absolute error ≤ 1e-4 · mean(ref).
"""
import dataclasses
import os

import numpy as np
import pytest

from conftest import ROOT, run_py
from vem_eval.preview_oracle import render as rr
from vem_lights.core.preview import tonemap as tm
from vem_lights.core.preview.light_sets import FOREIGN_ID_BASE, build_light_sets
from vem_lights.core.preview.scene import PreviewScene
from vem_lights.core.preview.settings import PreviewSettings


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("preview") / "job.npz")
    r = run_py([os.path.join(ROOT, "tests", "blender", "preview_gpu_job.py"), out], timeout=900)
    assert r.returncode == 0 and "JOB OK" in r.stdout, r.stdout[-3000:] + r.stderr[-3000:]
    return dict(np.load(out))


def _scene(job):
    f = {k: job["scene_" + k] for k in PreviewScene.__dataclass_fields__}
    for k in ("ortho", "width", "height"):
        f[k] = f[k].item()
    return PreviewScene(**f)


def _settings():
    return PreviewSettings(shadow_count=16, shadow_resolution=128)


def _check_bound(gpu, ref):
    m = ref[..., 3] > 0
    gm = gpu.max(-1) > 0
    assert (m == gm).mean() >= 0.995
    scale = np.maximum(ref[..., :3], 1e-2 * ref[..., :3].max())
    ok = np.all(np.abs(gpu - ref[..., :3]) <= 1e-3 * scale, axis=-1)
    assert ok[m].mean() >= 0.995, ok[m].mean()
    assert np.abs(gpu - ref[..., :3])[m].mean() <= 1e-4 * ref[..., :3][m].mean()


def _sets(job, src, cfg, shadow_count=None):
    k = cfg.shadow_count if shadow_count is None else shadow_count
    return build_light_sets(job[f"{src}_ids"], job[f"{src}_dirs"], job[f"{src}_rgb"], cfg.high_count, k,
                            job[f"{src}_angle"], job[f"{src}_casts"], cfg.shadow_fallback)


def test_engine_reads_the_vem_lamp_pool(job):
    order = np.argsort(job["pool_ids"])
    assert list(job["VEM_ids"]) == list(job["pool_ids"][order])
    np.testing.assert_allclose(job["VEM_dirs"], job["pool_dirs"][order], atol=1e-6)
    # what the lamps deliver at normal incidence: the power times the cone factor of the angle
    from vem_lights.core.rig.sun_params import cone_factor, sun_angle

    k = cone_factor(sun_angle(job["pool_solid"][order]))[:, None]
    np.testing.assert_allclose(job["VEM_rgb"], job["pool_rgb"][order] * k, rtol=1e-5, atol=1e-9)
    # The lamps' angles come along (the penumbra) and all of them cast shadows.
    np.testing.assert_allclose(job["VEM_angle"], np.minimum(job["pool_angle"][order], np.pi), rtol=1e-5)
    assert job["VEM_casts"].all()
    # "All Suns" (what the render uses) adds the extra sun after the pool, outside the sequence.
    assert len(job["ALL_ids"]) == len(job["pool_ids"]) + 1
    assert job["ALL_ids"][-1] == FOREIGN_ID_BASE
    np.testing.assert_allclose(job["ALL_rgb"][-1], [3.0, 3.0, 3.0], rtol=1e-6)


def test_gpu_image_matches_reference(job):
    s, cfg = _scene(job), _settings()
    ref = rr.render_reference(s, _sets(job, "VEM", cfg), cfg)
    assert ref[..., 3].mean() > 0.3
    # The scene has visible shadows (so the atlas is being tested): they change ≥ 2 % of pixels by ≥ 5 %.
    noshadow = rr.render_reference(s, _sets(job, "VEM", cfg, 0), cfg)
    assert (noshadow[..., :3].max(-1) > 1.05 * ref[..., :3].max(-1)).mean() > 0.02
    _check_bound(job["img_culled"], ref)
    # The extra (non-pool) sun is used only under "All Suns".
    _check_bound(job["img_all"], rr.render_reference(s, _sets(job, "ALL", cfg), cfg))
    assert np.abs(job["img_all"] - job["img_culled"]).max() > 1e-3


def test_gpu_culling_matches_gpu_brute_force(job):
    m = job["img_brute"].max(-1) > 0
    diff = np.abs(job["img_culled"] - job["img_brute"])
    # Same lights summed in the same order: only float32 rounding differs.
    assert diff[m].max() <= 1e-4 * job["img_brute"][m].max()


def test_gpu_tonemap_pass_matches_numpy(job):
    # The engine takes its statistics over the geometry (alpha 1 with Film Transparent).
    assert set(np.unique(job["alpha_culled"])) <= {0.0, 1.0} and job["alpha_culled"].mean() > 0.3
    hdr = np.concatenate([job["img_culled"], job["alpha_culled"][..., None]], -1)
    state = tm.TemporalTonemap(PreviewSettings().tau, 0.0)
    lavg, key = state.update(hdr, 1 / 24)
    want = tm.apply(hdr, lavg, key)[..., :3]
    got = job["img_tonemapped"]
    assert got.max() <= 1.0 + 1e-6 and got.max() > 0.3
    assert np.abs(got - want).max() <= 2e-5 + 1e-4 * want.max()
