"""Near-plane clipping of the numpy reference rasteriser (core/preview/raster.py) as GL
clips: a ground plane that runs under and behind a low camera crosses the near plane; its
visible part is drawn (not dropped), with the parent triangle's perspective-correct
barycentrics, and the image matches the GPU's (tests/blender/preview_clip_job.py, llvmpipe) within the
bound of test_preview_gpu."""
import os

import numpy as np

from conftest import ROOT, run_py
from vem_eval.preview_oracle import render as rr
from vem_lights.core.preview import scene as sc
from vem_lights.core.preview.light_sets import build_light_sets
from vem_eval.preview_oracle.raster import clip_near, rasterize
from vem_lights.core.preview.settings import PreviewSettings

RES = 64


def near_scene():
    """A 60 m ground square (two triangles, both crossing the near plane) and a glossy sphere,
    seen from 0.8 m above the ground looking slightly down."""
    gp, gn = sc.quad((0.0, 0.0), 30.0)
    sp, sn = sc.uv_sphere((0.0, 4.0, 1.0), 1.0, 24, 12)
    kd0, ks0, n0 = sc.material_params((0.8, 0.8, 0.8), 1.0, lambert=True)
    kd1, ks1, n1 = sc.material_params((0.7, 0.3, 0.2), 0.3)
    vp, eye, fwd = sc.look_at_camera((0.0, -1.0, 0.8), (0.0, 4.0, 0.5), RES, RES, fov_y=1.2)
    return sc.PreviewScene(np.concatenate([gp, sp]), np.concatenate([gn, sn]),
                           np.r_[np.zeros(len(gp), int), np.ones(len(sp), int)],
                           np.array([kd0, kd1]), np.array([ks0, ks1]), np.array([n0, n1]),
                           vp, eye, fwd, False, RES, RES)


def near_lights():
    """Two suns with shadow maps, two using theirs (the nearest), and fills from straight up and down (no
    geometry pixel is black: the GPU bound takes rgb > 0 as coverage)."""
    d = np.array([[0.3, -0.4, 0.87], [-0.5, 0.2, 0.84], [0.1, 0.7, 0.7], [0.8, 0.1, 0.3],
                  [0, 0, 1.0], [0, 0, -1.0]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.arange(6), d, np.array([[3.0, 3.0, 3.0], [1.0, 0.8, 0.6], [0.5, 0.5, 0.7], [0.4, 0.3, 0.2],
                                      [0.1, 0.1, 0.1], [0.1, 0.1, 0.1]])


def near_settings():
    return PreviewSettings(shadow_count=2, shadow_resolution=128)


def _clip(scene):
    hom = np.concatenate([scene.positions, np.ones(scene.positions.shape[:2] + (1,))], -1)
    return hom @ scene.view_proj.T


def test_the_ground_crosses_the_near_plane_and_is_drawn():
    s = near_scene()
    clip = _clip(s)
    behind = (clip[:2, :, 2] + clip[:2, :, 3] < 0).any(1)
    assert behind.all()                                   # both ground triangles cross it
    tri, bary, depth = rasterize(clip, RES, RES)
    ground = np.isin(tri, [0, 1])
    assert ground.mean() > 0.3                            # were dropped whole before clipping
    assert np.all(depth[ground] >= 0) and np.all(depth[ground] <= 1)
    # Barycentrics are the parent's: they rebuild points on the ground plane in front of the
    # camera, and the rebuilt point projects back onto its own pixel centre.
    m = np.flatnonzero(ground.ravel())
    p = np.einsum("pk,pkc->pc", bary.reshape(-1, 3)[m], s.positions[tri.ravel()[m]])
    assert np.abs(p[:, 2]).max() < 1e-9
    q = np.c_[p, np.ones(len(p))] @ s.view_proj.T
    xy = (q[:, :2] / q[:, 3:] * 0.5 + 0.5) * RES
    want = np.stack([m % RES + 0.5, m // RES + 0.5], 1)
    np.testing.assert_allclose(xy, want, atol=1e-6)


def test_clip_near_splits_and_weights():
    tri = np.array([[[0, 0, -2.0, 1], [1, 0, 0.0, 1], [0, 1, 0.0, 1]],     # one corner out: a quad
                    [[0, 0, 0.5, 1], [1, 0, -3.0, 1], [0, 1, -3.0, 1]],    # two out: one triangle
                    [[0, 0, -2, 1], [1, 0, -2, 1], [0, 1, -2, 1.0]],        # all out: gone
                    [[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1.0]]])          # all in: as is
    sub, parent, w = clip_near(tri)
    assert sorted(parent.tolist()) == [0, 0, 1, 3]
    np.testing.assert_allclose(np.einsum("sji,sic->sjc", w, tri[parent]), sub, atol=1e-12)
    assert np.all(sub[..., 2] + sub[..., 3] >= -1e-12)
    np.testing.assert_allclose(w.sum(-1), 1.0)


def test_reference_matches_the_gpu_across_the_near_plane(tmp_path):
    from test_preview_gpu import _check_bound

    out = str(tmp_path / "clip.npy")
    r = run_py([os.path.join(ROOT, "tests", "blender", "preview_clip_job.py"), out], timeout=600)
    assert r.returncode == 0 and "JOB OK" in r.stdout, r.stdout[-3000:] + r.stderr[-3000:]
    gpu = np.load(out)
    s, cfg = near_scene(), near_settings()
    ids, d, rgb = near_lights()
    ref = rr.render_reference(s, build_light_sets(ids, d, rgb, cfg.high_count, cfg.shadow_count,
                                                  fallback=cfg.shadow_fallback), cfg)
    assert ref[..., 3].mean() > 0.5                      # the ground fills the lower half and more
    _check_bound(gpu[..., :3], ref)
