"""Scene frame ↔ VEM frame: frame-rate conversion and temporal-filter delay compensation.

A VEM recording runs at ``vem_fps``; the scene at ``scene_fps`` (Blender: fps / fps_base).
Scene frame ``frame_start`` shows the plate at VEM time ``time_offset`` seconds. The temporal
filter outputs at step k the lights of capture time k − delay (``delay_frames``, possibly
fractional for an IIR), so the lights that line up with plate time t are output step
t·vem_fps + delay.
"""
import math

MAX_SCENE_FRAME = 1048574     # Blender's last frame (MAXFRAME)


def vem_position(scene_frame, scene_fps, vem_fps, frame_start=1, time_offset=0.0, delay_frames=0.0):
    """Fractional VEM output index for a (possibly sub-) scene frame."""
    if scene_fps <= 0 or vem_fps <= 0:
        raise ValueError(f"frame rates must be positive, got scene {scene_fps}, VEM {vem_fps}")
    t = (float(scene_frame) - frame_start) / scene_fps + time_offset
    return t * vem_fps + float(delay_frames)


def scene_frame_of(vem_index, scene_fps, vem_fps, frame_start=1, time_offset=0.0, delay_frames=0.0):
    """Inverse of vem_position: the scene frame (float) at which VEM output step vem_index is shown."""
    t = (float(vem_index) - float(delay_frames)) / vem_fps - time_offset
    return frame_start + t * scene_fps


def check_shown(count, scene_fps, vem_fps, frame_start=1, time_offset=0.0):
    """ValueError unless a recording of ``count`` VEM frames, its time 0 at scene frame
    ``frame_start`` + time_offset·scene_fps, overlaps the frames a scene can show
    (frame_start … MAX_SCENE_FRAME): a Time Offset past its end (or a start beyond Blender's last
    frame) would bake keys no frame shows, and the scene would hold one light for ever."""
    first = scene_frame_of(0, scene_fps, vem_fps, frame_start, time_offset)
    last = scene_frame_of(max(count - 1, 0), scene_fps, vem_fps, frame_start, time_offset)
    length = f"{count} frames, {max(count - 1, 0) / vem_fps:.4g} s"
    if last < frame_start:
        raise ValueError(f"time offset {time_offset:g} s: the recording ({length}) ends before scene "
                         f"frame {frame_start}, so the scene would show none of it")
    if first > MAX_SCENE_FRAME:
        raise ValueError(f"time offset {time_offset:g} s: the recording would start at scene frame "
                         f"{first:.0f}, after Blender's last frame {MAX_SCENE_FRAME}")


def pick(position, count, mode="nearest"):
    """Which VEM frames to show for a fractional position in a recording of ``count`` frames:
    returns (i0, i1, w) with the result = (1 − w)·frame[i0] + w·frame[i1]; clamped at both ends
    (before the start shows frame 0, after the end the last frame). mode: nearest | hold | linear."""
    if count < 1:
        raise ValueError("the recording has no frames")
    p = min(max(float(position), 0.0), count - 1.0)
    if mode == "nearest":
        i = int(math.floor(p + 0.5))
        return i, i, 0.0
    if mode == "hold":
        i = int(math.floor(p + 1e-9))
        return i, i, 0.0
    if mode == "linear":
        i0 = int(math.floor(p))
        i1 = min(i0 + 1, count - 1)
        return i0, i1, p - i0
    raise ValueError(f"unknown frame mapping mode {mode!r}; expected nearest, hold or linear")
