"""Reading one OpenEXR file (half or float; RGB, RGBA or Y; single or multi-part) into a
float32 linear RGB frame, through the OpenEXR Python binding.

Errors name the file and the cause: unreadable header, truncated or corrupt pixel data
(OpenEXR then returns a file without parts), a missing part or layer, channels that are not
R,G,B[,A] or Y, integer or subsampled channels.
"""
import os

import numpy as np

from ..errors import SourceError

_GROUPS = ("RGB", "RGBA")
# A display window larger than its data is filled with zeros; beyond 16384×8192 (1.6 GB of
# float RGB) that is a damaged header, not a map.
MAX_DISPLAY_PIXELS = 16384 * 8192


def _pick_channels(part, layer, path):
    """The (H, W, 3|4) or (H, W) array of the wanted colour channels of one part, and its name."""
    ch = part.channels
    if layer:
        if layer in ch and ch[layer].pixels.ndim == 3:
            return ch[layer].pixels, f"{layer}.RGB" + ("A" if ch[layer].pixels.shape[2] == 4 else "")
        if layer + ".Y" in ch:
            return ch[layer + ".Y"].pixels, f"{layer}.Y"
        raise SourceError(f"{path}: no layer {layer!r} with R,G,B or Y channels "
                          f"(part {part.name()!r} has {sorted(ch)})")
    for g in _GROUPS:
        if g in ch:
            return ch[g].pixels, g
    if "Y" in ch:
        if "RY" in ch or "BY" in ch:
            raise SourceError(f"{path}: luminance/chroma (Y, RY, BY) EXR is not supported; "
                              "convert it to RGB")
        return ch["Y"].pixels, "Y"
    # Only layered colour (a multi-layer render: 'ViewLayer.Combined.R', …): the one colour
    # layer, or among several the render itself (Blender's 'Combined').
    layers = sorted(k for k, c in ch.items() if c.pixels.ndim == 3)
    combined = [k for k in layers if k.rsplit(".", 1)[-1] == "Combined"]
    pick = layers if len(layers) == 1 else combined if len(combined) == 1 else []
    if pick:
        px = ch[pick[0]].pixels
        return px, f"{pick[0]}.RGB" + ("A" if px.shape[2] == 4 else "")
    if layers:
        raise SourceError(f"{path}: {len(layers)} colour layers ({', '.join(layers)}) and no plain "
                          "R,G,B; name the one that holds the environment (layer=…)")
    raise SourceError(f"{path}: channels {_channel_names(part)} in part {part.name()!r}; "
                      "expected R,G,B (optionally A) or Y")


def _channel_names(part):
    """The file's own channel names ('diffuse.R', …): the binding groups R,G,B[,A] under one key."""
    names = [c.name for c in part.header.get("channels", []) if hasattr(c, "name")]
    return sorted(names) or sorted(part.channels)


def _has_colour(part):
    return any(g in part.channels for g in _GROUPS + ("Y",))


def read_exr(path, part=None, layer=None, num_threads=1):
    """Read an EXR as float32 linear RGB, shape (H, W, 3), and a dict describing it.

    part   index or name of the part in a multi-part file; default the first with colour.
    layer  channel-name prefix ('diffuse' for diffuse.R/G/B); default the unprefixed channels.
    Y-only images are broadcast to grey; alpha is dropped.  Returns (rgb, info) with info keys
    'part', 'channels', 'pixel_type' ('half'|'float'), 'header' (the part's header dict)."""
    import OpenEXR

    if not os.path.isfile(path):
        raise SourceError(f"{path}: no such file")
    try:
        f = OpenEXR.File(path, num_threads=num_threads)
    except Exception as e:  # the binding raises RuntimeError/IndexError on bad headers
        raise SourceError(f"{path}: not a readable OpenEXR file ({e})") from None
    if not f.parts:
        raise SourceError(f"{path}: pixel data truncated or corrupt "
                          f"(header readable, {os.path.getsize(path)} bytes on disk)")
    parts = f.parts
    if part is None:
        chosen = next((p for p in parts if _has_colour(p)), parts[0])
    elif isinstance(part, int):
        if not 0 <= part < len(parts):
            raise SourceError(f"{path}: has {len(parts)} parts, no part {part}")
        chosen = parts[part]
    else:
        chosen = next((p for p in parts if p.name() == part), None)
        if chosen is None:
            raise SourceError(f"{path}: no part named {part!r} (parts: {[p.name() for p in parts]})")
    px, name = _pick_channels(chosen, layer, path)
    if px.dtype not in (np.float16, np.float32):
        raise SourceError(f"{path}: channels {name} are {px.dtype} integers; expected half or float")
    header = chosen.header
    for c in header.get("channels", []):
        if getattr(c, "xSampling", 1) != 1 or getattr(c, "ySampling", 1) != 1:
            raise SourceError(f"{path}: channel {c.name} is subsampled; not supported")
    pixel_type = "half" if px.dtype == np.float16 else "float"
    if px.ndim == 2:
        rgb = np.repeat(_to_float32(px)[:, :, None], 3, axis=2)
    else:
        rgb = _to_float32(px[:, :, :3])
    rgb = _into_display_window(rgb, header, path)
    return rgb, {"part": chosen.name() or chosen.part_index, "channels": name,
                 "pixel_type": pixel_type, "header": header}


def _to_float32(px):
    """C-contiguous float32 copy of half or float pixels. Half goes through OpenCV's hardware
    conversion: numpy's float16 cast is ~16× slower (13 ms for a 1024×512 RGB frame here)."""
    if px.dtype == np.float16:
        import cv2

        return cv2.convertFp16(np.ascontiguousarray(px).view(np.int16))
    return np.ascontiguousarray(px, dtype=np.float32)


def _into_display_window(rgb, header, path):
    """Place the data window inside the display window (zero elsewhere: EXR has no data there)."""
    dw, disp = header.get("dataWindow"), header.get("displayWindow")
    if dw is None or disp is None:
        return rgb
    (dx0, dy0), (dx1, dy1) = (tuple(int(v) for v in dw[0]), tuple(int(v) for v in dw[1]))
    (sx0, sy0), (sx1, sy1) = (tuple(int(v) for v in disp[0]), tuple(int(v) for v in disp[1]))
    if (dx0, dy0, dx1, dy1) == (sx0, sy0, sx1, sy1):
        return rgb
    w, h = sx1 - sx0 + 1, sy1 - sy0 + 1
    if w < 1 or h < 1 or w * h > MAX_DISPLAY_PIXELS:
        raise SourceError(f"{path}: display window {w}×{h} around a {rgb.shape[1]}×{rgb.shape[0]} "
                          "data window is not an image size (a damaged header?)")
    out = np.zeros((h, w, 3), np.float32)
    # Intersection of the two windows, in each one's own pixel coordinates.
    x0, y0, x1, y1 = max(dx0, sx0), max(dy0, sy0), min(dx1, sx1), min(dy1, sy1)
    if x1 < x0 or y1 < y0:
        raise SourceError(f"{path}: data window {dw} lies outside the display window {disp}")
    out[y0 - sy0:y1 - sy0 + 1, x0 - sx0:x1 - sx0 + 1] = rgb[y0 - dy0:y1 - dy0 + 1, x0 - dx0:x1 - dx0 + 1]
    return out


def header_fps(header):
    """Frames per second from an EXR header's 'framesPerSecond' attribute, or None."""
    v = header.get("framesPerSecond") if header else None
    if v is None:
        return None
    try:
        if hasattr(v, "n") and hasattr(v, "d"):                  # OpenEXR.Rational
            num, den = float(v.n), float(v.d)
        elif np.ndim(v) == 1 and len(v) == 2:                    # written as (n, d)
            num, den = float(v[0]), float(v[1])
        else:                                                    # Fraction or float
            num, den = float(v), 1.0
    except (TypeError, ValueError):
        return None
    return num / den if den > 0 and num > 0 else None
