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


def write_rig(path, frames, fps=25.0, delay_frames=0, source=None):
    """Write frames [(index, time, Lights), ...] atomically (temp file, then rename)."""
    doc = {"format": FORMAT_NAME, "version": FORMAT_VERSION, "units": UNITS,
           "source": source or {}, "fps": float(fps), "delay_frames": int(delay_frames),
           "frames": [frame_to_dict(i, t, l) for i, t, l in frames]}
    with atomic_write(path) as tmp, open(tmp, "w") as f:
        json.dump(doc, f, indent=1)


def read_rig(path):
    """Read a rig file; returns (doc without frames, [(index, time, Lights), ...])."""
    with open(path) as f:
        doc = json.load(f)
    if doc.get("format") != FORMAT_NAME:
        raise ValueError(f"{path}: not a {FORMAT_NAME} file (format={doc.get('format')!r})")
    if doc.get("version") != FORMAT_VERSION:
        raise ValueError(f"{path}: rig format version {doc.get('version')} is not supported (want {FORMAT_VERSION})")
    frames = [frame_from_dict(e) for e in doc.pop("frames")]
    return doc, frames
