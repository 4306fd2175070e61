"""Checking a whole rig document (docs/rig-format.md) before anything is built from it.

Every field is checked against the schema and the size limits first, and the first problem is
raised as one ValueError naming the file and the field (``frames[3].lights[7].id``), so a
malformed or hostile file never reaches numpy or Blender as a traceback or a bake of hours.
"""
import math

FORMAT_NAME = "vem-lights-rig"
FORMAT_VERSION = 1
MAX_FRAMES = 1_000_000
MAX_LIGHTS_PER_FRAME = 4096          # the temporal filter's id capacity (Settings.LIMITS)
MAX_LIGHT_ID = (1 << 20) - 1
MAX_ENTRIES = 20_000_000             # lights summed over frames (~3 GB of keys in Blender)
MAX_FPS = 1000.0
MAX_DELAY_FRAMES = 10_000.0
MAX_ABS_FRAME = 1e7


class RigError(ValueError):
    """A rig document that does not follow docs/rig-format.md."""


def _number(v, where, lo=-math.inf, hi=math.inf, lo_open=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise RigError(f"{where}: {v!r} is not a finite number")
    if v < lo or v > hi or (lo_open and v == lo):
        rng = f"{'above' if lo_open else 'at least'} {lo:g}" + (f" and at most {hi:g}" if hi < math.inf else "")
        raise RigError(f"{where}: {v!r} must be {rng}")
    return float(v)


def _integer(v, where, lo, hi):
    if isinstance(v, bool) or not isinstance(v, int) and not (isinstance(v, float) and v.is_integer()):
        raise RigError(f"{where}: {v!r} is not an integer")
    if not lo <= v <= hi:
        raise RigError(f"{where}: {v!r} must be {lo} … {hi}")
    return int(v)


def _vector(v, where, nonneg=False):
    if not isinstance(v, list) or len(v) != 3:
        raise RigError(f"{where}: {v!r} is not a list of 3 numbers")
    return [_number(c, f"{where}[{k}]", lo=0.0 if nonneg else -math.inf) for k, c in enumerate(v)]


def validate_rig(doc, path):
    """Raise RigError naming ``path`` and the first bad field; returns doc unchanged."""
    def bad(msg):
        raise RigError(f"{path}: {msg}") from None

    try:
        if not isinstance(doc, dict):
            bad(f"the document is a {type(doc).__name__}, not an object with 'format', 'fps', 'frames'")
        if doc.get("format") != FORMAT_NAME:
            bad(f"format: {doc.get('format')!r} is not {FORMAT_NAME!r}")
        if doc.get("version") != FORMAT_VERSION:
            bad(f"version: rig format version {doc.get('version')!r} is not supported (want {FORMAT_VERSION})")
        _number(doc.get("fps", 25.0), "fps", lo=0.0, hi=MAX_FPS, lo_open=True)
        _number(doc.get("delay_frames", 0), "delay_frames", lo=0.0, hi=MAX_DELAY_FRAMES)
        if "first_frame" in doc:
            _number(doc["first_frame"], "first_frame", lo=-MAX_ABS_FRAME, hi=MAX_ABS_FRAME)
        if "scene_fps" in doc:
            _number(doc["scene_fps"], "scene_fps", lo=0.0, hi=MAX_FPS, lo_open=True)
        if not isinstance(doc.get("source", {}), dict):
            bad("source: must be an object")
        frames = doc.get("frames")
        if not isinstance(frames, list):
            bad(f"frames: {type(frames).__name__} is not a list of frames")
        if not frames:
            bad("frames: the rig has no frames")
        if len(frames) > MAX_FRAMES:
            bad(f"frames: {len(frames)} frames, more than the {MAX_FRAMES} a rig may hold")
        entries, last_index, last_time = 0, -1, -math.inf
        for f, fr in enumerate(frames):
            w = f"frames[{f}]"
            if not isinstance(fr, dict):
                bad(f"{w}: {type(fr).__name__} is not a frame object")
            index = _integer(fr.get("index"), f"{w}.index", 0, 10 ** 9)
            if index <= last_index:
                bad(f"{w}.index: {index} does not follow {last_index} (indices must increase)")
            t = _number(fr.get("time"), f"{w}.time")
            if t <= last_time:
                bad(f"{w}.time: {t!r} does not follow {last_time!r} (times must increase)")
            last_index, last_time = index, t
            if not isinstance(fr.get("black", False), bool):
                bad(f"{w}.black: {fr['black']!r} is not true or false")
            lights = fr.get("lights", [])
            if not isinstance(lights, list):
                bad(f"{w}.lights: {type(lights).__name__} is not a list")
            if len(lights) > MAX_LIGHTS_PER_FRAME:
                bad(f"{w}.lights: {len(lights)} lights, more than the {MAX_LIGHTS_PER_FRAME} a frame may hold")
            entries += len(lights)
            if entries > MAX_ENTRIES:
                bad(f"frames: more than {MAX_ENTRIES} lights in all")
            seen = set()
            for j, l in enumerate(lights):
                lw = f"{w}.lights[{j}]"
                if not isinstance(l, dict):
                    bad(f"{lw}: {type(l).__name__} is not a light object")
                lid = _integer(l.get("id"), f"{lw}.id", 0, MAX_LIGHT_ID)
                if lid in seen:
                    bad(f"{lw}.id: {lid} appears twice in the frame")
                seen.add(lid)
                d = _vector(l.get("direction"), f"{lw}.direction")
                norm = math.sqrt(sum(c * c for c in d))
                if abs(norm - 1.0) > 1e-3:
                    bad(f"{lw}.direction: length {norm:.6g}, not a unit vector")
                _vector(l.get("rgb"), f"{lw}.rgb", nonneg=True)
                _number(l.get("solid_angle"), f"{lw}.solid_angle", lo=0.0, hi=4 * math.pi)
    except RigError as exc:
        msg = str(exc)
        raise RigError(msg if msg.startswith(f"{path}:") else f"{path}: {msg}") from None
    return doc
