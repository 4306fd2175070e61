"""Baking a recording into the lamp pool: collect (core.bake_job) → keyframe (keyframes.py) →
save (atomic .blend). The same function serves the modal operator (operators_bake.py) and the
command line (cli/); neither reads bpy properties below this line.
"""
import os

import bpy

from ..core.atomic import atomic_write
from ..core.pipeline.bake_job import BakeJob, bake_checkpoint_path, check_writable
from . import compat, keyframes
from .settings import scene_fps


def user_cache():
    """The add-on's own writable folder for checkpoints (compat.user_folder: Blender's
    per-extension user folder, or the add-on's folder in Blender's user data files when it runs
    as a plain bpy module)."""
    return compat.user_folder("bake-checkpoints")


def checkpoint_path(s, blend_path=None):
    """Where a bake keeps its checkpoint: beside the output .blend, else in the add-on's user
    cache — never beside the footage, which is only ever read."""
    return bake_checkpoint_path(blend_path or s.bake_blend_path, s.source_path, user_cache())


def make_job(pipeline, s, checkpoint=None, start=0, count=None, scene=None):
    """The bake job, resumed (or its old checkpoint discarded); an unwritable checkpoint or
    output folder raises OSError here, before the first frame is sampled, and so does (with
    ``scene``) a Time Offset that would put the recording outside the frames the scene shows."""
    job = BakeJob(pipeline, checkpoint=checkpoint, start=start, count=count)
    if scene is not None:
        from ..core.rig.timing import check_shown
        from .settings import scene_fps

        check_shown(job.total, scene_fps(scene), pipeline.fps, scene.frame_start, s.time_offset)
    job.preflight()
    if s.bake_blend_path:
        check_writable(os.path.dirname(os.path.abspath(s.bake_blend_path)), "baked .blend")
    if s.bake_resume and checkpoint:
        job.resume()
    elif checkpoint:
        job.discard_checkpoint()
    return job


def finish(scene, job, s, frame_start=None, progress=None):
    """Write the keyframes of a completed job and save the .blend if asked; returns a report dict."""
    arr = job.result()
    fs = scene.frame_start if frame_start is None else frame_start
    act = keyframes.bake_arrays(scene, arr, frame_start=fs, time_offset=s.time_offset,
                                compensate_delay=s.compensate_delay, intensity_scale=s.intensity_scale,
                                rotation_offset=s.rotation_offset, shadow_count=s.shadow_count,
                                interpolation=s.interpolation, progress=progress)
    rep = {"frames": len(arr), "lights": int(len(arr.ids)), "bad_frames": sorted(arr.errors),
           "errors": arr.errors, "notes": dict(job.notes), "action": act.name, "scene_fps": scene_fps(scene),
           "vem_fps": arr.fps, "delay_frames": arr.delay_frames,
           "frame_range": (scene.frame_start, scene.frame_end), "resumed_from": job.resumed_from}
    if s.world_map:
        from . import world_map

        try:   # the keys are written: a world that cannot follow must not lose them
            rep["world"] = world_map.follow_recording(scene, s, arr, fs)
        except (ValueError, OSError, RuntimeError) as exc:
            rep["world"] = f"world unchanged: {exc}"
    if s.bake_blend_path:
        save_blend_atomic(s.bake_blend_path)
        rep["blend"] = s.bake_blend_path
    job.discard_checkpoint()
    return rep


def save_blend_atomic(path, compress=True):
    """Save a copy of the open file to ``path`` atomically: write a temporary .blend in the same
    folder, then rename over the target (an interrupted save leaves the old file intact)."""
    path = os.path.abspath(path)
    with atomic_write(path, suffix=".blend") as tmp:
        res = bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True, check_existing=False, compress=compress)
        if "FINISHED" not in res or not os.path.exists(tmp) or not os.path.getsize(tmp):
            raise OSError(f"{path}: Blender could not save the file")
    return path
