"""Rig export/import between the scene and files: JSON (docs/rig-format.md) and USD
(core/rig_io_usd.py). Export reads the baked keyframes directly (foreach_get on each f-curve,
no frame stepping); an unbaked pool exports as one frame. Import bakes the file's frames."""
import numpy as np

from ..core.rig import arrays as rig_arrays, format as rig_format, usd as rig_io_usd, sun_params as sp
from . import keyframes, lamp_pool
from .settings import scene_fps


def _curve(fc):
    n = len(fc.keyframe_points)
    co = np.empty(2 * n, dtype=np.float32)
    fc.keyframe_points.foreach_get("co", co)
    return co[0::2].astype(np.float64), co[1::2].astype(np.float64)


def _slot_curves(act, idb):
    """{(data_path, index): fcurve} of the ID's slot in the rig action."""
    slot = idb.animation_data.action_slot if idb.animation_data else None
    if slot is None:
        return {}
    for strip in (s for layer in act.layers for s in layer.strips):
        cb = strip.channelbag(slot)
        if cb is not None:
            return {(fc.data_path, fc.array_index): fc for fc in cb.fcurves}
    return {}


def scene_arrays(scene):
    """(RigArrays, time codes = scene frames, scene fps) of what the pool shows: the baked rig
    when there is one, else the current lamp values as one frame."""
    import bpy

    fps = scene_fps(scene)
    have = lamp_pool.lamps(scene)
    if not have:
        raise ValueError("the scene has no VEM Lights lamps to export")
    ids = np.array(sorted(have), dtype=np.int64)
    act = bpy.data.actions.get(keyframes.ACTION)
    if act is None:
        p = lamp_pool.read_params(scene)
        d = sp.euler_to_direction(p.euler)[None]
        rgb = (p.energy[:, None] * p.color / sp.cone_factor(p.angle)[:, None])[None]   # Strength → power
        solid = (2 * np.pi * (1 - np.cos(p.angle / 2)))[None]
        arr = rig_arrays.RigArrays(p.ids, d, rgb, solid, np.ones(solid.shape, bool),
                                   np.array([0]), np.array([0.0]), np.array([False]), fps, 0.0)
        return arr, np.array([float(scene.frame_current)]), fps
    x = None
    cols = {}
    for j, lid in enumerate(ids):
        obj = have[int(lid)]
        oc, lc = _slot_curves(act, obj), _slot_curves(act, obj.data)
        try:
            x, theta = _curve(oc[("rotation_euler", 1)])
            _, phi = _curve(oc[("rotation_euler", 2)])
            _, energy = _curve(lc[("energy", 0)])
            color = np.stack([_curve(lc[("color", c)])[1] for c in range(3)], axis=1)
            _, angle = _curve(lc[("angle", 0)])
        except KeyError as exc:
            raise ValueError(f"{obj.name}: baked rig incomplete (no f-curve {exc.args[0]})") from None
        cols[j] = (theta, phi, energy, color, angle)
    F, L = len(x), len(ids)
    d, rgb, solid = np.zeros((F, L, 3)), np.zeros((F, L, 3)), np.zeros((F, L))
    for j, (theta, phi, energy, color, angle) in cols.items():
        d[:, j] = sp.euler_to_direction(np.stack([np.zeros(F), theta, phi], axis=1))
        rgb[:, j] = energy[:, None] * color / sp.cone_factor(angle)[:, None]   # Strength → power
        solid[:, j] = 2 * np.pi * (1 - np.cos(angle / 2))
    vem_fps = float(act.get("vem_fps", fps))
    delay = float(act.get("vem_delay_frames", 0.0))
    arr = rig_arrays.RigArrays(ids, d, rgb, solid, np.ones((F, L), bool), np.arange(F),
                               (x - x[0]) / fps, np.zeros(F, bool), vem_fps, delay)
    return arr, x, fps


def export_json(scene, path):
    arr, x, fps = scene_arrays(scene)
    # Frames in the file are the scene's keys: times in seconds of the scene's clock from
    # first_frame (the scene frame of the first key), fps the rate the keys were made at.
    frames = [(int(i), float((x[i] - x[0]) / fps), arr.lights(i)) for i in range(len(arr))]
    rig_format.write_rig(path, frames, fps=arr.fps, delay_frames=0, first_frame=float(x[0]), scene_fps=fps,
                         source={"blender_scene": scene.name,
                                 "note": "exported from Blender: intensity scale, rotation offset and delay compensation applied"})
    return len(arr)


def export_usd(scene, path):
    arr, x, fps = scene_arrays(scene)
    rig_io_usd.write_usd(path, arr, x, fps)
    return len(arr)


def import_file(scene, path, s):
    """Bake a rig file (JSON or USD) onto the pool; returns the number of frames."""
    if path.lower().endswith((".usd", ".usda", ".usdc")):
        arr, x, tcps = rig_io_usd.read_usd(path)
        if abs(tcps - scene_fps(scene)) > 1e-6:
            raise ValueError(f"{path}: {tcps} time codes per second, the scene runs at {scene_fps(scene)} fps")
        # USD time codes are scene frames already: key at them as written.
        keyframes.bake_arrays(scene, arr, frame_start=float(x[0]), time_offset=0.0, compensate_delay=False,
                              interpolation=s.interpolation)
        _retime(scene, x)
        return len(arr)
    doc, frames = rig_format.read_rig(path)
    arr = rig_arrays.from_rig_file(path)
    if "first_frame" in doc:
        # Exported from a scene: every key goes back to its own time (first_frame + time·fps).
        x = float(doc["first_frame"]) + arr.time * scene_fps(scene)
        keyframes.bake_arrays(scene, arr, frame_start=float(x[0]), time_offset=0.0, compensate_delay=False,
                              intensity_scale=s.intensity_scale, rotation_offset=s.rotation_offset,
                              shadow_count=s.shadow_count, interpolation=s.interpolation)
        _retime(scene, x)
        return len(arr)
    keyframes.bake_arrays(scene, arr, frame_start=scene.frame_start, time_offset=s.time_offset,
                          compensate_delay=s.compensate_delay, intensity_scale=s.intensity_scale,
                          rotation_offset=s.rotation_offset, shadow_count=s.shadow_count,
                          interpolation=s.interpolation)
    return len(arr)


def _retime(scene, x):
    """Put the rig action's keys exactly at the time codes x (USD import at the file's times)."""
    import bpy

    act = bpy.data.actions.get(keyframes.ACTION)
    for strip in (s for layer in act.layers for s in layer.strips):
        for cb in strip.channelbags:
            for fc in cb.fcurves:
                n = len(fc.keyframe_points)
                co = np.empty(2 * n, dtype=np.float32)
                fc.keyframe_points.foreach_get("co", co)
                co[0::2] = x[:n]
                for attr in ("co", "handle_left", "handle_right"):
                    fc.keyframe_points.foreach_set(attr, co)
    # Keys come back as float32: a key at 1 may read 0.9999999, which is still frame 1.
    scene.frame_start, scene.frame_end = int(np.floor(x[0] + 1e-4)), int(np.ceil(x[-1] - 1e-4))
