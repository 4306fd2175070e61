"""Baking in Blender: keys land where frame-rate conversion and delay compensation put them,
evaluate to the input lights, the operator bakes a sequence with a bad frame and saves the
.blend atomically, and a stopped bake resumes from its checkpoint."""
import os

import numpy as np
import pytest

from blender_helpers import run_blender


@pytest.fixture(scope="module")
def sequence(tmp_path_factory, bundled_maps):
    import OpenImageIO as oiio

    from vem_lights.core.envmap import box_downsample

    d = tmp_path_factory.mktemp("seq")
    base = box_downsample(bundled_maps["sunset"], 16)
    for i in range(8):
        m = np.ascontiguousarray(np.roll(base, 3 * i, axis=1))
        p = str(d / f"shot.{i:04d}.exr")
        out = oiio.ImageOutput.create(p)
        out.open(p, oiio.ImageSpec(m.shape[1], m.shape[0], 3, oiio.FLOAT))
        out.write_image(m)
        out.close()
    (d / "shot.0003.exr").write_bytes(b"not an exr")
    return str(d / "shot.####.exr")


def test_keys_follow_frame_rate_and_delay():
    res = run_blender("""
    from vem_lights.blender import keyframes, lamp_pool
    from vem_lights.core.rig import arrays as rig_arrays, sun_params as sp
    from vem_lights.core.lights import Lights
    sc = bpy.context.scene
    sc.render.fps, sc.render.fps_base = 24, 1.0
    rng = np.random.default_rng(1)
    fr = []
    for i in range(21):
        d = rng.normal(size=(5, 3)); d /= np.linalg.norm(d, axis=1, keepdims=True)
        fr.append((i, i / 21.0, Lights(np.arange(5), d, rng.uniform(0.1, 3, (5, 3)), rng.uniform(1e-3, .1, 5))))
    arr = rig_arrays.from_frames(fr, fps=21.0, delay_frames=2.0)
    act = keyframes.bake_arrays(sc, arr, frame_start=1)
    x = keyframes.key_frames(arr, 24.0, 1)
    err = 0.0
    for k in (2, 9, 20):   # VEM output step k is shown at scene frame 1 + (k - 2)/21*24
        f = x[k]
        sc.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
        p = lamp_pool.read_params(sc)
        err = max(err, float(np.abs(sp.euler_to_direction(p.euler) - arr.directions[k]).max()),
                  float(np.abs(p.energy[:, None] * p.color / sp.cone_factor(p.angle)[:, None] - arr.rgb[k]).max()))
    fc = act.layers[0].strips[0].channelbags[0].fcurves[0]
    out = {"x2": float(x[2]), "x9": float(x[9]), "err": err, "interp": fc.keyframe_points[0].interpolation,
           "n_keys": len(fc.keyframe_points), "range": [sc.frame_start, sc.frame_end],
           "actions": len(bpy.data.actions)}
    keyframes.bake_arrays(sc, arr, frame_start=1)        # a re-bake replaces the action
    out["actions_after_rebake"] = len(bpy.data.actions)
    lamp_pool.clear_animation(sc)                        # live/linked playback take over
    out["actions_after_clear"] = len(bpy.data.actions)
    done(out)
    """)
    assert res["x2"] == pytest.approx(1.0) and res["x9"] == pytest.approx(1 + 7 / 21 * 24)
    assert res["err"] < 1e-4   # float32 key values
    assert res["interp"] == "LINEAR" and res["n_keys"] == 21 and res["actions"] == 1
    assert res["actions_after_rebake"] == 1 and res["actions_after_clear"] == 0, "no orphan actions"
    assert res["range"] == [1, int(np.ceil(1 + 18 / 21 * 24))]


def test_operator_bakes_sequence_with_bad_frame_and_saves_atomically(sequence, tmp_path):
    out = str(tmp_path / "shot.blend")
    res = run_blender(f"""
    s = bpy.context.scene.vem_lights
    s.source_kind = "SEQUENCE"; s.source_path = {sequence!r}; s.light_count = 8
    s.bake_blend_path = {out!r}; s.source_fps = 24.0
    r = bpy.ops.vem.bake()
    from vem_lights.blender import lamp_pool
    done({{"ret": sorted(r), "lamps": len(lamp_pool.lamps(bpy.context.scene)), "report": s.last_report,
          "files": sorted(os.listdir({str(tmp_path)!r}))}})
    """)
    assert res["ret"] == ["FINISHED"] and res["lamps"] == 8
    assert res["files"] == ["shot.blend"], "no temporary files or checkpoints may be left behind"
    check = run_blender(f"""
    bpy.ops.wm.open_mainfile(filepath={out!r})
    act = bpy.data.actions["VEM Rig"]
    done({{"slots": len(act.slots), "keys": len(act.layers[0].strips[0].channelbags[0].fcurves[0].keyframe_points)}})
    """)
    assert check == {"slots": 16, "keys": 8}


def test_stopped_bake_resumes_from_checkpoint(sequence, tmp_path):
    out = str(tmp_path / "r.blend")
    res = run_blender(f"""
    from vem_lights.blender import bake
    from vem_lights.core.pipeline.build import make_pipeline
    from vem_lights.core.pipeline.settings import Settings
    s = Settings(source_kind="SEQUENCE", source_path={sequence!r}, light_count=8, bake_blend_path={out!r})
    ck = bake.checkpoint_path(s)
    job = bake.make_job(make_pipeline(s), s, checkpoint=ck)
    job.step_frames = 3
    steps = job.steps(); next(steps); steps.close()     # a bake stopped after 3 frames
    saved = os.path.exists(ck)
    job2 = bake.make_job(make_pipeline(s), s, checkpoint=ck)
    job2.run()
    rep = bake.finish(bpy.context.scene, job2, s)
    done({{"saved": saved, "resumed_from": rep["resumed_from"], "frames": rep["frames"],
          "bad": rep["bad_frames"], "ck_left": os.path.exists(ck)}})
    """)
    assert res == {"saved": True, "resumed_from": 3, "frames": 8, "bad": [3], "ck_left": False}
