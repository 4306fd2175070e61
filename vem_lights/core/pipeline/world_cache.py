"""The maps a bake's world shows when they are not the recording's files: a camera image remapped
by its calibration preset, a polar hemisphere. They are written once as a half-float EXR
sequence (``map.0001.exr`` = position 0) in a folder named by what made them, so a rerun of the
same bake reuses them, and Blender plays that sequence as it plays a plain recording.

Disk: half RGB is 6 bytes a texel before ZIP compression: the sampler's 512×256 lat-long map is
0.79 MB raw, 0.39–0.57 MB on disk (the eight studio HDRIs of the bpy wheel); at 1024×512, 3.1 MB
raw, 1.4–2.2 MB on disk; a 360×90 polar hemisphere (shown as a 360×180 lat-long, its lower half
black) under 0.39 MB. Only the positions the scene's frames show are written.

Each folder records the recording it was made from (``source.json``); once a bake has its maps,
older folders of the same recording (made before its files, calibration or projection changed)
are removed, so the cache holds one set of maps per recording instead of one per rerun.
"""
import hashlib
import json
import os
import shutil

import numpy as np

from ..atomic import atomic_write

NAME = "map.{:04d}.exr"
MANIFEST = "source.json"


def cache_key(s, files=()):
    """Folder name for the maps of Settings ``s``: the source's name and a hash of what the maps
    depend on (path, calibration preset, projection, the files' sizes and times)."""
    stat = []
    for f in files:
        try:
            st = os.stat(f)
            stat.append([os.path.basename(f), st.st_size, int(st.st_mtime_ns)])
        except OSError:
            stat.append([os.path.basename(f), None, None])
    what = json.dumps([os.path.abspath(s.source_path), s.calibration, s.projection, stat])
    stem = os.path.basename(s.source_path).split(".")[0].replace("#", "") or "maps"
    return f"{stem}_{hashlib.sha1(what.encode()).hexdigest()[:12]}"


def as_latlong(rgb, layout):
    """(H, W, 3) lat-long, zenith row first: a polar_hemi map (upper hemisphere, zenith row
    first) on top of a black lower half."""
    rgb = np.asarray(rgb, dtype=np.float32)
    if layout == "polar_hemi":
        return np.concatenate([rgb, np.zeros_like(rgb)], axis=0)
    return rgb


def write_exr(path, rgb):
    """(H, W, 3) float as a half-float, ZIP-compressed RGB EXR, atomically."""
    import OpenImageIO as oiio

    h, w = rgb.shape[:2]
    spec = oiio.ImageSpec(w, h, 3, oiio.HALF)
    spec.attribute("compression", "zip")
    with atomic_write(path) as tmp:
        out = oiio.ImageOutput.create(tmp)
        if out is None or not out.open(tmp, spec):
            raise OSError(f"{path}: cannot write ({oiio.geterror()})")
        ok = out.write_image(np.ascontiguousarray(rgb, dtype=np.float32))
        out.close()
        if not ok:
            raise OSError(f"{path}: cannot write ({oiio.geterror()})")


def write_maps(src, positions, folder, layout="latlong", source_path=None):
    """Write the source's map at each recording position in ``positions`` (delivered frames
    only: the caller holds bad ones) as ``folder``/map.(k+1).exr, skipping files already there;
    ``source_path`` (the recording) goes into the folder's manifest for ``prune_stale``.
    Returns (path of the first file, files written, MB on disk of the needed files)."""
    need = sorted({int(p) for p in positions})
    os.makedirs(folder, exist_ok=True)
    _write_manifest(folder, source_path)
    todo = {k for k in need if not os.path.exists(os.path.join(folder, NAME.format(k + 1)))}
    written = 0
    if todo:
        for k, frame in enumerate(src.frames(min(todo)), start=min(todo)):
            if k > max(todo):
                break
            if k in todo:
                if frame.skip is not None:
                    raise ValueError(f"position {k}: no map to write ({frame.skip[1]})")
                write_exr(os.path.join(folder, NAME.format(k + 1)), as_latlong(frame.rgb, layout))
                written += 1
    size = sum(os.path.getsize(os.path.join(folder, NAME.format(k + 1))) for k in need)
    return os.path.join(folder, NAME.format(need[0] + 1)), written, size / 1e6


def _write_manifest(folder, source_path):
    if source_path is None or os.path.exists(os.path.join(folder, MANIFEST)):
        return
    with atomic_write(os.path.join(folder, MANIFEST)) as tmp:
        with open(tmp, "w") as f:
            json.dump({"source": os.path.abspath(str(source_path))}, f)


def _manifest_source(folder):
    try:
        with open(os.path.join(folder, MANIFEST)) as f:
            return json.load(f).get("source")
    except (OSError, ValueError, AttributeError):
        return None          # no manifest (or not ours): never removed


def prune_stale(folder, source_path):
    """Remove the sibling folders of ``folder`` made from the same recording ``source_path``
    (by their manifest); folders of other recordings and folders without a manifest stay.
    Returns the names removed."""
    base, keep = os.path.split(os.path.abspath(folder))
    want = os.path.abspath(str(source_path))
    removed = []
    for name in sorted(os.listdir(base)) if os.path.isdir(base) else ():
        other = os.path.join(base, name)
        if name != keep and os.path.isdir(other) and _manifest_source(other) == want:
            shutil.rmtree(other, ignore_errors=True)
            removed.append(name)
    return removed
