"""Linked playback: a frame-change handler sets the lamp pool from a rig file, no keyframes.

The scene frame (with subframe, for motion blur) maps to a VEM output step through
core.frame_map (frame-rate conversion, start offset, the filter's delay compensated); the
lamps get that frame, or a blend of its neighbours (Mapping: nearest/hold/linear).

Safe during renders: turning the link on sets Render ▸ Lock Interface, so while Blender
renders an animation and calls the handler the UI cannot edit the data being written. The
handler runs on ``frame_change_pre`` — before the depsgraph evaluates the new frame — so what
it writes is what the frame renders with (Blender's documentation: data changed in
frame_change_post is not guaranteed to be evaluated for that frame);
tests/blender/test_blender_playback.py renders an animation and checks each frame's brightness.
A baked rig needs none of this: its keyframes already carry the mapping (keyframes.py).
"""
import os

import bpy
from bpy.app.handlers import persistent

from ..core.rig import timing as frame_map, arrays as rig_arrays
from . import lamp_pool
from .settings import scene_fps

_cache = {}


def load_rig(path):
    """RigArrays of a rig file, cached by path and modification time."""
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such rig file")
    st = os.stat(path)
    key = (os.path.abspath(path), st.st_mtime_ns, st.st_size)
    if _cache.get("key") != key:
        _cache.clear()
        _cache["arr"] = rig_arrays.from_rig_file(path)
        _cache["key"] = key
    return _cache["arr"]


def lights_at(arr, frame, s, fps):
    """The Lights to show at a (fractional) scene frame, for plain Settings ``s``."""
    delay = arr.delay_frames if s.compensate_delay else 0.0
    pos = frame_map.vem_position(frame, fps, arr.fps, s.frame_start, s.time_offset, delay)
    i0, i1, w = frame_map.pick(pos, len(arr), s.frame_mapping)
    return arr.blend(i0, i1, w)


def apply_frame(scene, frame=None):
    """Set the pool for the scene's current frame from its linked rig file. Returns the Lights."""
    from .settings import from_scene

    s = from_scene(scene)
    s.frame_start = scene.frame_start
    arr = load_rig(s.source_path)
    f = scene.frame_current + scene.frame_subframe if frame is None else frame
    lights = lights_at(arr, f, s, scene_fps(scene))
    lamp_pool.apply_lights(scene, lights, s.intensity_scale, s.rotation_offset, s.shadow_count)
    return lights


@persistent
def on_frame_change(scene, depsgraph=None):
    p = getattr(scene, "vem_lights", None)
    if p is None or not p.playback_linked:
        return
    try:
        apply_frame(scene)
        if p.last_report.startswith("playback:"):
            p.last_report = ""
    except (ValueError, OSError) as exc:   # a missing or bad rig must not break playback/render
        msg = f"playback: {exc}"
        if p.last_report != msg:
            p.last_report = msg
            print(f"VEM Lights {msg}")


def set_linked(scene, on):
    """Turn linked playback on/off; on locks the interface during renders and removes baked
    keyframes from the pool (they would override the handler)."""
    p = scene.vem_lights
    p.playback_linked = bool(on)
    if on:
        scene.render.use_lock_interface = True
        lamp_pool.clear_animation(scene)
        apply_frame(scene)


HANDLERS = ((bpy.app.handlers.frame_change_pre, on_frame_change),)
