"""The rig file format ``vem-lights-rig`` (JSON), documented in docs/rig-format.md.

    {"format": "vem-lights-rig", "version": 1,
     "units": {"rgb": "W/m^2 irradiance at normal incidence", "solid_angle": "sr",
               "direction": "unit vector towards the light, Blender world frame, Z up"},
     "source": {...free-form description...},
     "fps": 25.0, "delay_frames": 0,
     "frames": [{"index": 0, "time": 0.0, "black": false,
                 "lights": [{"id": 0, "direction": [x, y, z], "rgb": [r, g, b],
                             "solid_angle": sr}, ...]}, ...]}
"""
import json
import os

import numpy as np

from ..atomic import atomic_write
from ..lights import Lights

FORMAT_NAME = "vem-lights-rig"
FORMAT_VERSION = 1
UNITS = {"rgb": "W/m^2 irradiance at normal incidence", "solid_angle": "sr",
         "direction": "unit vector towards the light, Blender world frame, Z up"}


def frame_to_dict(index, time, lights):
    return {
        "index": int(index), "time": float(time), "black": bool(lights.black),
        "lights": [
            {"id": int(i), "direction": [float(v) for v in d], "rgb": [float(v) for v in c],
             "solid_angle": float(s)}
            for i, d, c, s in zip(lights.ids, lights.directions, lights.rgb, lights.solid_angle)
        ],
    }


def frame_from_dict(entry):
    ls = entry.get("lights", [])
    ids = np.array([l["id"] for l in ls], dtype=np.int64)
    dirs = np.array([l["direction"] for l in ls], dtype=np.float64).reshape(-1, 3)
    rgb = np.array([l["rgb"] for l in ls], dtype=np.float64).reshape(-1, 3)
    solid = np.array([l["solid_angle"] for l in ls], dtype=np.float64)
    return int(entry["index"]), float(entry["time"]), Lights(ids, dirs, rgb, solid, bool(entry.get("black", False)))


def write_rig(path, frames, fps=25.0, delay_frames=0, source=None, first_frame=None, scene_fps=None):
    """Write frames [(index, time, Lights), ...] atomically (temp file, then rename).
    first_frame / scene_fps (an export from a scene): the scene frame that shows time 0, and
    the scene's rate, so an import puts every key back at its own time."""
    doc = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "units": UNITS,
           "source": source or {}, "fps": float(fps), "delay_frames": float(delay_frames),
           "frames": [frame_to_dict(i, t, l) for i, t, l in frames]}
    if first_frame is not None:
        doc["first_frame"] = float(first_frame)
    if scene_fps is not None:
        doc["scene_fps"] = float(scene_fps)
    with atomic_write(path) as tmp, open(tmp, "w") as f:
        json.dump(doc, f, indent=1)


def read_rig(path):
    """Read a rig file; returns (doc without frames, [(index, time, Lights), ...]). The whole
    document is validated first (validate.py): one ValueError naming the file and the field."""
    from .validate import MAX_ENTRIES, RigError, validate_rig

    if not os.path.isfile(path):
        raise RigError(f"{path}: no such file")
    if os.path.getsize(path) > 400 * MAX_ENTRIES:
        raise RigError(f"{path}: {os.path.getsize(path)} bytes, larger than any rig within the limits")
    try:
        # utf-8-sig: also a file saved with a byte-order mark (Windows editors write one)
        with open(path, encoding="utf-8-sig") as f:
            doc = json.load(f)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RigError(f"{path}: not a JSON rig file ({exc})") from None
    except RecursionError:
        raise RigError(f"{path}: not a rig file (JSON nested too deeply to read)") from None
    validate_rig(doc, path)
    frames = [frame_from_dict(e) for e in doc.pop("frames")]
    return doc, frames
