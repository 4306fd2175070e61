"""Linked playback: the frame-change handler maps scene frames to rig frames (frame-rate
conversion, delay compensation) and what it sets is what an animation render renders."""
import json

import numpy as np
import pytest

from blender_helpers import run_blender


def _rig(path, energies, fps, delay=0):
    from vem_lights.core.rig import format as rig_format
    from vem_lights.core.lights import Lights

    frames = [(i, i / fps, Lights(np.array([0]), np.array([[0.0, 0.0, 1.0]]), np.array([[e, e, e]]),
                                  np.array([1e-4]))) for i, e in enumerate(energies)]
    rig_format.write_rig(path, frames, fps=fps, delay_frames=delay)


def test_handler_maps_frames_with_rate_conversion_and_delay(tmp_path):
    rig = str(tmp_path / "rig.json")
    _rig(rig, [float(i + 1) for i in range(20)], fps=50.0, delay=3)
    res = run_blender(f"""
    from vem_lights.blender import lamp_pool, playback
    sc = bpy.context.scene
    sc.render.fps, sc.render.fps_base = 25, 1.0
    s = sc.vem_lights
    s.source_kind = "RIG"; s.source_path = {rig!r}
    bpy.ops.vem.link_playback(enable=True)
    got = {{}}
    for mode in ("nearest", "linear"):
        s.frame_mapping = mode
        for f in (1, 2, 4):
            sc.frame_set(f)
            got[f"{{mode}}{{f}}"] = lamp_pool.read_params(sc).energy.tolist()
    s.compensate_delay = False
    sc.frame_set(2, subframe=0.25)
    got["nodelay2.25"] = lamp_pool.read_params(sc).energy.tolist()
    got["lock"] = sc.render.use_lock_interface
    bpy.ops.vem.link_playback(enable=False)
    sc.frame_set(4)
    got["unlinked"] = lamp_pool.read_params(sc).energy.tolist()
    done(got)
    """)
    # Scene frame f (25 fps) is plate time (f−1)/25 s → rig step 2(f−1) + 3 (delay); energy = step + 1.
    # Strength = power × the cone factor of the lamp's angle (1 − 8e-6 for 1e-4 sr)
    near = lambda v: pytest.approx([v], rel=1e-4)   # noqa: E731
    assert res["nearest1"] == near(4.0) and res["nearest2"] == near(6.0) and res["nearest4"] == near(10.0)
    assert res["linear2"] == near(6.0)
    assert res["nodelay2.25"] == near(3.5)   # linear: step 2.5 → between 3 and 4
    assert res["lock"] is True
    assert res["unlinked"] == res["nodelay2.25"], "unlinked: the handler no longer writes"


def test_animation_render_sees_the_handlers_lights(tmp_path):
    """Render frames 1–3 with Cycles (8×8, tiny) through render.render(animation=True): the
    plane's brightness must follow the rig's energy 1, 2, 4 frame by frame."""
    rig = str(tmp_path / "rig.json")
    _rig(rig, [1.0, 2.0, 4.0], fps=24.0)
    out = str(tmp_path / "r_")
    res = run_blender(f"""
    import OpenImageIO as oiio
    sc = bpy.context.scene
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    bpy.ops.mesh.primitive_plane_add(size=50)
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam")); sc.collection.objects.link(cam)
    cam.location = (0, 0, 5); sc.camera = cam
    sc.world = None
    sc.render.engine = "CYCLES"; sc.cycles.samples = 4; sc.cycles.use_denoising = False
    sc.cycles.max_bounces = 0
    sc.render.resolution_x = sc.render.resolution_y = 8; sc.render.resolution_percentage = 100
    sc.render.fps, sc.render.fps_base = 24, 1.0
    sc.frame_start, sc.frame_end = 1, 3
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.filepath = {out!r}
    s = sc.vem_lights
    s.source_kind = "RIG"; s.source_path = {rig!r}
    bpy.ops.vem.link_playback(enable=True)
    sc.frame_set(3)   # the render must not just keep whatever frame is current
    bpy.ops.render.render(animation=True)
    means = []
    for f in (1, 2, 3):
        inp = oiio.ImageInput.open({out!r} + f"{{f:04d}}.exr")
        px = np.asarray(inp.read_image(0, 0, 0, 3, oiio.FLOAT)); inp.close()
        means.append(float(px.mean()))
    done({{"means": means}})
    """)
    m = np.array(res["means"])
    assert m[0] > 0
    assert m / m[0] == pytest.approx([1.0, 2.0, 4.0], rel=0.02)
