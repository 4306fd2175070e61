"""One product: every entry point runs the defaults of core/pipeline/settings.py.

One short panning sequence goes through the Python API (``TemporalSampler()`` and
``make_pipeline(Settings)``), the ``sample`` and ``bake`` CLI verbs, the panel's Sample Lights
and Bake Rig operators, and live mode; the same lights (ids, directions, power) must come out of
each. The Blender property defaults are Settings' defaults, field by field."""
import json
import os

import numpy as np
import pytest

from blender_helpers import run_blender
from conftest import run_py

FRAMES = 6


@pytest.fixture(scope="module")
def sequence(tmp_path_factory, bundled_maps):
    """FRAMES float32 maps (forest, 128×64, panned 1 px a frame) and the folder of their EXRs."""
    import OpenImageIO as oiio

    from vem_lights.core.envmap import box_downsample

    d = tmp_path_factory.mktemp("onedefault")
    base = box_downsample(bundled_maps["forest"], 8)
    maps = [np.ascontiguousarray(np.roll(base, i, axis=1), dtype=np.float32) for i in range(FRAMES)]
    for i, m in enumerate(maps):
        p = str(d / f"shot.{i + 1:04d}.exr")
        o = oiio.ImageOutput.create(p)
        o.open(p, oiio.ImageSpec(m.shape[1], m.shape[0], 3, oiio.FLOAT))
        o.write_image(m)
        o.close()
    return maps, d


@pytest.fixture(scope="module")
def reference(sequence):
    """The Python API with nothing chosen: TemporalSampler() stepped over the maps."""
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler

    tp = TemporalSampler()
    return [tp.step(m) for m in sequence[0]]


def _same(a_ids, a_dir, a_rgb, lights, tol_dir=1e-12, tol_rgb=1e-12):
    order = np.argsort(lights.ids)
    ids = np.asarray(a_ids)
    k = np.argsort(ids)
    assert np.array_equal(ids[k], lights.ids[order])
    assert np.abs(np.asarray(a_dir)[k] - lights.directions[order]).max() <= tol_dir
    scale = max(float(np.abs(lights.rgb).max()), 1e-30)
    assert np.abs(np.asarray(a_rgb)[k] - lights.rgb[order]).max() <= tol_rgb * scale


def test_defaults_are_the_product_defaults(reference):
    """What runs with nothing chosen: tracked cells with source lights, the HDS warp, the FIR of
    the source's frame rate (25 fps), 64 lights — and a filter delay to compensate."""
    from vem_lights.core.pipeline.build import make_temporal
    from vem_lights.core.pipeline.settings import DEFAULTS, configured

    cfg = make_temporal(DEFAULTS).config
    assert (cfg["estimator"], cfg["warp"], cfg["filter"], cfg["n"]) == ("tracked", "hds", "fir_25fps", 64)
    assert cfg["tracked_options"]["sources"] is True
    assert reference[-1].meta["delay_frames"] == 4.0
    assert configured(source_fps=30.0).filter_name() == "fir_30fps"
    assert configured("paper").filter_name() == "paper" and configured("paper").estimator == "paper"
    with pytest.raises(ValueError, match="unknown configuration"):
        configured("bogus")


def test_python_entry_points_agree(sequence, reference):
    from vem_lights.core.pipeline.build import make_pipeline, sample_image
    from vem_lights.core.pipeline.settings import DEFAULTS, configured

    maps, d = sequence
    pipe = make_pipeline(configured(source_kind="SEQUENCE", source_path=str(d / "shot.####.exr")))
    frames = list(pipe.frames())
    assert len(frames) == FRAMES and pipe.delay_frames == 4.0
    for (_, _, lights), ref in zip(frames, reference):
        _same(lights.ids, lights.directions, lights.rgb, ref)
    # one still image: the pipeline's first frame
    first = sample_image(maps[0], DEFAULTS)
    _same(first.ids, first.directions, first.rgb, reference[0])


def test_cli_sample_is_the_first_frame(sequence, reference, tmp_path):
    _, d = sequence
    out = tmp_path / "s.json"
    r = run_py(["-m", "vem_lights", "sample", str(d / "shot.0001.exr"), "--json", str(out)])
    assert r.returncode == 0, r.stderr
    doc = json.load(open(out))
    ls = doc["frames"][0]["lights"]
    ids = [l["id"] for l in ls]
    _same(ids, [l["direction"] for l in ls], [l["rgb"] for l in ls], reference[0], 1e-9, 1e-9)


def test_blender_entry_points_agree(sequence, reference, tmp_path):
    """CLI bake, the panel's Bake Rig and Sample Lights, and live mode, with nothing chosen."""
    _, d = sequence
    blend = str(tmp_path / "cli.blend")
    r = run_py(["-m", "vem_lights", "bake", str(d / "shot.####.exr"), "--scene-fps", "25", "--out", blend])
    assert r.returncode == 0, r.stderr
    res = run_blender(f"""
    import queue, time
    from vem_lights.blender import keyframes, lamp_pool, live, settings
    from vem_lights.core.pipeline.settings import DEFAULTS
    from vem_lights.core.rig import sun_params as sp

    def lamps_at(scene, x):
        scene.frame_set(int(np.floor(x)), subframe=float(x - np.floor(x)))
        p = lamp_pool.read_params(scene)
        return {{"ids": p.ids.tolist(), "dir": sp.euler_to_direction(p.euler).tolist(),
                 "rgb": (p.energy[:, None] * p.color / sp.cone_factor(p.angle)[:, None]).tolist()}}

    def baked(scene):
        act = bpy.data.actions[keyframes.ACTION]
        n, fps, delay = act["vem_frames"], act["vem_fps"], act["vem_delay_frames"]
        x = [scene.frame_start + (k - delay) * scene.render.fps / fps for k in range(n)]
        return [lamps_at(scene, xi) for xi in x]

    out = {{}}
    # 1. what the bake verb wrote
    bpy.ops.wm.open_mainfile(filepath={blend!r})
    out["cli"] = baked(bpy.context.scene)
    # 2. the panel: a new scene, Scene properties at their defaults, Bake Rig then Sample Lights
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.fps, sc.render.fps_base = 25, 1.0
    p = sc.vem_lights
    props = {{name: getattr(p, name) for name in DEFAULTS.__dataclass_fields__ if hasattr(p, name)}}
    out["property_defaults"] = {{k: (v if isinstance(v, (bool, int, float, str)) else str(v)) for k, v in props.items()}}
    p.source_kind, p.source_path = "SEQUENCE", {str(d / "shot.####.exr")!r}
    assert bpy.ops.vem.bake() == {{"FINISHED"}}
    out["panel"] = baked(sc)
    lamp_pool.clear(sc)
    p.source_kind, p.source_path = "IMAGE", {str(d / "shot.0001.exr")!r}
    assert bpy.ops.vem.sample_image() == {{"FINISHED"}}
    out["sample"] = lamps_at(sc, sc.frame_current)
    # 3. live mode: every frame through the add-on's live path, one at a time
    lamp_pool.clear(sc)
    import OpenImageIO as oiio
    maps = []
    for i in range({FRAMES}):
        buf = oiio.ImageBuf({str(d)!r} + f"/shot.{{i + 1:04d}}.exr")
        maps.append(np.ascontiguousarray(buf.get_pixels(oiio.FLOAT)[..., :3]))
    q = queue.Queue()
    applied = []
    orig = lamp_pool.apply_lights
    def spy(scene, lights, *a, **k):
        applied.append({{"ids": lights.ids.tolist(), "dir": lights.directions.tolist(), "rgb": lights.rgb.tolist()}})
        return orig(scene, lights, *a, **k)
    lamp_pool.apply_lights = spy
    from vem_lights.core.acquisition.frame import Frame
    class QueueDevice:
        # frames put on a queue; None while none came (so the capture thread can stop)
        def __iter__(self):
            i = 0
            while True:
                try:
                    m, t = q.get(timeout=0.05)
                except queue.Empty:
                    yield None
                    continue
                yield Frame(i, i / 25.0, m, {{"host_time": t}})
                i += 1
        def close(self):
            pass
    live.start(sc, settings.from_scene(sc), opener=QueueDevice)
    for m in maps:
        n0 = len(applied)
        q.put((m, time.monotonic()))
        t_end = time.monotonic() + 60
        while len(applied) == n0 and time.monotonic() < t_end:
            live._timer()
            time.sleep(0.005)
    live.stop()
    out["live"] = applied
    done(out)
    """, timeout=600)
    from vem_lights.core.pipeline.settings import DEFAULTS

    for name, v in res["property_defaults"].items():
        assert v == pytest.approx(getattr(DEFAULTS, name)), f"Scene property {name}: {v!r} is not Settings' {getattr(DEFAULTS, name)!r}"
    # keyframes and lamps hold float32: directions to ~1e-6, power to float32 precision
    for where in ("cli", "panel"):
        assert len(res[where]) == FRAMES
        for got, ref in zip(res[where], reference):
            _same(got["ids"], got["dir"], got["rgb"], ref, 2e-6, 2e-6)
    _same(res["sample"]["ids"], res["sample"]["dir"], res["sample"]["rgb"], reference[0], 2e-6, 2e-6)
    assert len(res["live"]) == FRAMES
    for got, ref in zip(res["live"], reference):
        _same(got["ids"], got["dir"], got["rgb"], ref)
