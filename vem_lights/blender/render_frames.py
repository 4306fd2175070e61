"""Rendering frames of an opened .blend headless: the render settings every entry point uses
(``render`` verb, farm workers) and one frame written atomically (core/atomic: a temporary
name, then a rename, so a frame that has its final name is whole)."""
import errno
import os
import shutil

from ..core.atomic import atomic_write
from ..farm.frames import frame_name, png_valid

ENGINES = {"cycles": "CYCLES", "workbench": "BLENDER_WORKBENCH", "eevee": "BLENDER_EEVEE",
           "vem_preview": "VEM_PREVIEW"}


def parse_res(res):
    if not res:
        return None
    try:
        w, h = (int(v) for v in res.lower().split("x"))
        if w < 1 or h < 1:
            raise ValueError
    except ValueError:
        raise ValueError(f"--res {res!r}: expected WIDTHxHEIGHT, e.g. 320x240") from None
    return w, h


def configure(scene, engine="cycles", samples=16, res=None, threads=0, blend=""):
    """Render settings for reproducible headless frames: the engine, CPU Cycles with a fixed
    seed and no denoiser (the same pixels from any process), PNG output; ``threads`` > 0 fixes
    the render thread count (a farm worker process shares its machine with others)."""
    if scene.camera is None:
        raise ValueError(f"{blend or 'the .blend'}: scene {scene.name!r} has no camera to render from")
    if engine == "eevee":
        from . import compat   # EEVEE's id differs across Blender releases

        scene.render.engine = compat.EEVEE
    else:
        scene.render.engine = ENGINES[engine]
    if engine == "cycles":
        scene.cycles.device = "CPU"
        scene.cycles.samples = samples
        scene.cycles.use_denoising = False
        scene.cycles.seed = 1
        scene.cycles.use_animated_seed = False
    size = parse_res(res)
    if size:
        scene.render.resolution_x, scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
    if threads > 0:
        scene.render.threads_mode = "FIXED"
        scene.render.threads = threads
    scene.render.image_settings.file_format = "PNG"
    scene.render.use_file_extension = True


def output_size(scene):
    r = scene.render
    pct = r.resolution_percentage / 100.0
    return int(r.resolution_x * pct), int(r.resolution_y * pct)


def render_frame(scene, frame, out_dir):
    """Render ``frame`` into out_dir/frame_NNNNN.png through a temporary name (atomic_write);
    returns the path. A full disk is an OSError(ENOSPC) naming the folder and frame; frames
    written before are untouched."""
    import bpy

    final = os.path.join(out_dir, frame_name(frame))
    scene.frame_set(frame)
    try:
        with atomic_write(final) as tmp:
            scene.render.filepath = tmp
            try:
                res = bpy.ops.render.render(write_still=True)
                why = ""
            except RuntimeError as exc:   # Blender reports a failed image write as an operator error
                res, why = {"CANCELLED"}, str(exc).strip()
            if "FINISHED" not in res or not png_valid(tmp, output_size(scene)):
                raise _WriteFailed(why)
    except (_WriteFailed, OSError) as exc:
        if isinstance(exc, OSError) and exc.errno not in (errno.ENOSPC, None):
            raise
        free = _free_bytes(out_dir)
        if free is not None and free < 1 << 20:
            raise OSError(errno.ENOSPC, f"output folder {out_dir} is full ({free} bytes free): "
                                        f"frame {frame} could not be written") from None
        raise OSError(f"frame {frame}: the render did not produce a whole PNG in {out_dir}"
                      f"{': ' + str(exc) if str(exc) else ''}") from None
    return final


class _WriteFailed(Exception):
    pass


def _free_bytes(path):
    try:
        return shutil.disk_usage(path).free
    except OSError:
        return None
