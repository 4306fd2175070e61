"""The standalone GPU harness (benchmarks/gpu_harness, moderngl + headless EGL, no bpy) against the
numpy reference renderer, with the error bound of tests/blender/test_preview_gpu.py (its _check_bound),
on a tiny sphere-on-plane frame. Without an EGL context the harness test fails and says which
library is missing (it is not skipped)."""
import importlib.util
import os
import sys
import types

import numpy as np
import pytest

from conftest import ROOT, run_py
from test_preview_gpu import _check_bound
from vem_eval.preview_oracle import render as rr
from vem_lights.core.preview import scene as sc
from vem_eval.preview_oracle import shader_interface as si
from vem_lights.core.preview import tonemap as tm
from vem_lights.core.preview.light_sets import build_light_sets
from vem_lights.core.preview.settings import PreviewSettings

sys.path.insert(0, ROOT)
from benchmarks.gpu_harness import gl_renderer, run as harness  # noqa: E402

RUN = os.path.join(ROOT, "benchmarks", "gpu_harness", "run.py")


@pytest.fixture(scope="module")
def check(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("harness"))
    r = run_py([RUN, "--out", out, "--check-only"], timeout=300)
    if "HARNESS ERROR" in r.stderr:
        pytest.fail("the GPU harness could not start: " + r.stderr.strip())
    assert r.returncode == 0 and "PASS" in r.stdout, r.stdout[-3000:] + r.stderr[-3000:]
    return dict(np.load(os.path.join(out, "check.npz")))


def test_harness_image_matches_reference(check):
    ids, dirs, rgb, _ = harness.load_lights(144)
    cfg = PreviewSettings(shadow_count=72, shadow_resolution=64)
    s = sc.test_scene(64, 64, roughness=0.3)
    ref = rr.render_reference(s, build_light_sets(ids, dirs, rgb, cfg.high_count, cfg.shadow_count), cfg)
    assert ref[..., 3].mean() > 0.3
    # Shadows matter in this frame (so the atlas is tested): ≥ 2 % of pixels ≥ 5 % darker.
    noshadow = check["noshadow"]
    assert (noshadow[..., :3].max(-1) > 1.05 * ref[..., :3].max(-1)).mean() > 0.02
    _check_bound(check["culled"][..., :3], ref)
    assert np.all(check["culled"][..., 3][ref[..., 3] > 0] == 1.0)
    # Culling and brute force sum the same lights in the same order.
    m = check["brute"][..., 3] > 0
    assert np.abs(check["culled"] - check["brute"])[m].max() <= 1e-4 * check["brute"][..., :3][m].max()


def test_harness_split_wide_lamps_match_reference(check):
    """16 wide lamps (cells of the 144) split into parts, each with its own shadow map: the
    GPU frame against the numpy reference of the same sets, with the same bound."""
    ids, dirs, rgb, _ = harness.load_lights(144)
    cfg = PreviewSettings(shadow_count=72, shadow_resolution=64)
    sets = harness.wide_lamp_sets(ids, dirs, rgb, cfg)
    assert harness.SPLIT_LAMPS < len(sets.l_dirs) <= cfg.high_count
    s = sc.test_scene(64, 64, roughness=0.3)
    ref = rr.render_reference(s, sets, cfg)
    np.testing.assert_allclose(ref, check["split_ref"], rtol=1e-12, atol=1e-12)
    _check_bound(check["split"][..., :3], ref)


def test_harness_tonemap_pass_matches_numpy(check):
    hdr = check["culled"]
    lavg, key = tm.TemporalTonemap(PreviewSettings().tau, 0.0).update(hdr, 1 / 24)
    want = tm.apply(hdr, lavg, key)[..., :3]
    got = check["tone"][..., :3]
    assert got.max() <= 1.0 + 1e-6 and got.max() > 0.3
    assert np.abs(got - want).max() <= 2e-5 + 1e-4 * want.max()


def test_interface_table_is_what_shaders_py_builds():
    """Record the create-info calls of blender/preview/shaders.py (loaded with a recording gpu
    module) and compare them with the shared table the harness declares from."""
    calls = {}

    class Info:
        def __init__(self):
            self.d = dict(vertex_in=[], push_constants=[], typedef=[], uniform_bufs=[], samplers=[],
                          vertex_out=None, fragment_out=[], vertex_source=[], fragment_source=[])

        def vertex_in(self, k, t, n):
            assert k == len(self.d["vertex_in"])
            self.d["vertex_in"].append((t, n))

        def push_constant(self, t, n):
            self.d["push_constants"].append((t, n))

        def typedef_source(self, src):
            self.d["typedef"] = src

        def uniform_buf(self, slot, t, n):
            self.d["uniform_bufs"].append((slot, t, n))

        def sampler(self, slot, t, n):
            self.d["samplers"].append((slot, t, n))

        def vertex_out(self, iface):
            self.d["vertex_out"] = (iface.name, iface.vars)

        def fragment_out(self, slot, t, n):
            self.d["fragment_out"].append((slot, t, n))

        def vertex_source(self, src):
            self.d["vertex_source"] = src

        def fragment_source(self, src):
            self.d["fragment_source"] = src

    class Iface:
        def __init__(self, name):
            self.name, self.vars = name, []

        def smooth(self, t, n):
            self.vars.append((t, n))

    gpu = types.ModuleType("gpu")
    gpu.types = types.SimpleNamespace(GPUShaderCreateInfo=Info, GPUStageInterfaceInfo=Iface)
    gpu.shader = types.SimpleNamespace(create_from_info=lambda info: info.d)
    path = os.path.join(ROOT, "vem_lights", "blender", "preview", "shaders.py")
    spec = importlib.util.spec_from_file_location("_vem_shaders_recorded", path)
    mod = importlib.util.module_from_spec(spec)
    saved = sys.modules.get("gpu")
    sys.modules["gpu"] = gpu
    try:
        spec.loader.exec_module(mod)
        calls = {"shadow": mod.shadow_shader(), "main": mod.main_shader(), "tonemap": mod.tonemap_shader(),
                 "background": mod.background_shader()}
    finally:
        if saved is None:
            sys.modules.pop("gpu", None)
        else:
            sys.modules["gpu"] = saved
    read = gl_renderer.read_glsl
    for name, want in si.SHADERS.items():
        got = calls[name]
        for key in ("vertex_in", "push_constants", "uniform_bufs", "samplers", "fragment_out"):
            assert [tuple(x) for x in got[key]] == [tuple(x) for x in want[key]], (name, key)
        assert (got["vertex_out"] is None) == (want["vertex_out"] is None), name
        if want["vertex_out"] is not None:
            assert got["vertex_out"][0] == want["vertex_out"][0]
            assert got["vertex_out"][1] == want["vertex_out"][1]
        # Sources: the same files, in the same order, as the engine concatenates them.
        for key in ("typedef", "vertex_source", "fragment_source"):
            expect = "\n".join(read(f) for f in want[key]) if want[key] else []
            assert got[key] == expect, (name, key)


def test_light_cache_is_fresh_sampling():
    """The lights the harness falls back to without bpy's data files are sample_lights' output."""
    for n in harness.LIGHT_COUNTS:
        z = np.load(harness.cache_path(n))
        ids, d, c = harness.sample(n)
        np.testing.assert_array_equal(z["ids"], ids)
        np.testing.assert_allclose(z["directions"], d, rtol=0, atol=1e-12)
        np.testing.assert_allclose(z["rgb"], c, rtol=1e-12, atol=0)


def test_missing_egl_names_the_library(monkeypatch):
    import moderngl

    def fail(**_):
        raise Exception("libEGL.so: cannot open shared object file")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    monkeypatch.setattr(gl_renderer.ctypes.util, "find_library", lambda n: None)
    with pytest.raises(gl_renderer.ContextError, match="missing library: libEGL"):
        gl_renderer.create_context()
