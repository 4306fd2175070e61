"""Writing a whole recording as keyframes on the lamp pool (Blender 5.0 layered actions).

One action "VEM Rig" holds a slot per lamp object (rotation_euler[1], [2]) and per Sun data
(energy, color[0..2], angle, and use_shadow when a shadow budget is set). F-curves are made
in each slot's channelbag and filled with the bulk API: ``keyframe_points.add(n)`` then
``foreach_set('co', …)`` and ``foreach_set('interpolation', …)`` — no per-key Python.

Keys sit at the scene frames where each VEM frame is shown (core.frame_map.scene_frame_of:
frame-rate conversion and filter-delay compensation are in the key times, so playback needs
no handler and renders see the animation like any other). Azimuths are unwrapped over time so
a light crossing φ = ±π does not spin round between keys.
"""
import bpy
import numpy as np

from ..core.envmap import LUMINANCE_REC709
from ..core.rig import timing as frame_map, sun_params as sp
from . import lamp_pool

ACTION = "VEM Rig"
INTERPOLATION = {"CONSTANT": 0, "LINEAR": 1, "BEZIER": 2}


def remove_rig_action(scene=None):
    """Delete the rig action (and detach it from the lamps), leaving no orphan action."""
    act = bpy.data.actions.get(ACTION)
    if scene is not None:
        for obj in lamp_pool.lamps(scene).values():
            for idb in (obj, obj.data):
                if idb.animation_data is not None:
                    idb.animation_data.action = None
    if act is not None:
        bpy.data.actions.remove(act)


def key_frames(arr, scene_fps, frame_start=1, time_offset=0.0, compensate_delay=True):
    """Scene frame (float) of every VEM frame of RigArrays ``arr``."""
    delay = arr.delay_frames if compensate_delay else 0.0
    return np.array([frame_map.scene_frame_of(i, scene_fps, arr.fps, frame_start, time_offset, delay)
                     for i in range(len(arr))])


def _fcurve(cb, path, index, x, y, interp):
    fc = cb.fcurves.new(path, index=index)
    n = len(x)
    kp = fc.keyframe_points
    kp.add(n)
    co = np.empty(2 * n, dtype=np.float32)
    co[0::2] = x
    co[1::2] = y
    kp.foreach_set("co", co)
    # Handles on the key itself: right for LINEAR/CONSTANT, a flat start if made Bezier later.
    kp.foreach_set("handle_left", co)
    kp.foreach_set("handle_right", co)
    kp.foreach_set("interpolation", np.full(n, interp, dtype=np.int32))
    return fc


def bake_arrays(scene, arr, frame_start=1, time_offset=0.0, compensate_delay=True,
                intensity_scale=1.0, rotation_offset=0.0, shadow_count=-1,
                interpolation="LINEAR", progress=None, set_frame_range=True):
    """Keyframe every lamp for every frame of core.rig_arrays.RigArrays; returns the action.

    progress(done_lamps, total_lamps) is called as lamps are written."""
    from .settings import scene_fps

    F, L = arr.rgb.shape[:2]
    if F == 0:
        raise ValueError("nothing to bake: the recording has no frames")
    x = key_frames(arr, scene_fps(scene), frame_start, time_offset, compensate_delay)
    lamp_pool.clear_animation(scene)
    remove_rig_action(scene)
    lamps = lamp_pool.ensure(scene, arr.ids)
    interp = INTERPOLATION[interpolation]

    euler = sp.direction_to_euler(arr.directions.reshape(-1, 3), rotation_offset).reshape(F, L, 3)
    theta = euler[..., 1]
    phi = np.unwrap(euler[..., 2], axis=0)
    energy, color, angle = sp.sun_strength(arr.rgb, arr.solid_angle, intensity_scale)
    shadow = None
    if shadow_count >= 0:
        lum = arr.rgb @ LUMINANCE_REC709
        shadow = np.stack([sp.shadow_mask(lum[f], shadow_count) for f in range(F)]).astype(np.float32)

    act = bpy.data.actions.new(ACTION)
    act.use_fake_user = False
    strip = act.layers.new("VEM").strips.new(type="KEYFRAME")
    for j, lid in enumerate(arr.ids):
        obj = lamps[int(lid)]
        obj.rotation_euler = (0.0, theta[0, j], phi[0, j])
        slot = act.slots.new(id_type="OBJECT", name=obj.name)
        cb = strip.channelbag(slot, ensure=True)
        _fcurve(cb, "rotation_euler", 1, x, theta[:, j], interp)
        _fcurve(cb, "rotation_euler", 2, x, phi[:, j], interp)
        ad = obj.animation_data_create()
        ad.action = act
        ad.action_slot = slot
        data = obj.data
        lslot = act.slots.new(id_type="LIGHT", name=data.name)
        lcb = strip.channelbag(lslot, ensure=True)
        _fcurve(lcb, "energy", 0, x, energy[:, j], interp)
        for c in range(3):
            _fcurve(lcb, "color", c, x, color[:, j, c], interp)
        _fcurve(lcb, "angle", 0, x, angle[:, j], interp)
        if shadow is not None:
            _fcurve(lcb, "use_shadow", 0, x, shadow[:, j], INTERPOLATION["CONSTANT"])
        lad = data.animation_data_create()
        lad.action = act
        lad.action_slot = lslot
        if progress is not None and (j % 16 == 15 or j == L - 1):
            progress(j + 1, L)
    act["vem_frames"] = F
    act["vem_fps"] = arr.fps
    act["vem_delay_frames"] = arr.delay_frames
    if set_frame_range:   # the plate starts at frame_start; keys before it are filter warm-up
        scene.frame_start = max(0, int(np.floor(frame_start)))
        scene.frame_end = max(scene.frame_start, int(np.ceil(x[-1])))
    return act


def read_baked(scene, frames):
    """Evaluate the baked lamps at scene frames (frame_set per frame): {id: SunParams rows}
    as SunParams per frame — for export and tests."""
    out = []
    for f in frames:
        scene.frame_set(int(np.floor(f)), subframe=float(f - np.floor(f)))
        out.append(lamp_pool.read_params(scene))
    return out
