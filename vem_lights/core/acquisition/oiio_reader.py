"""Reading one non-EXR image (.hdr, float TIFF, PFM; 8/16-bit as a fallback) through
OpenImageIO into float32 linear RGB.

Float and half images are linear already.  Integer images are display-encoded: they are
decoded with the sRGB transfer function (what Blender does with 8-bit images) unless the
caller linearises them with a photometric response; meta['encoding'] says which was done.
"""
import os

import numpy as np

from ..errors import SourceError


def srgb_to_linear(v):
    """sRGB EOTF (IEC 61966-2-1) for values in [0, 1]."""
    v = np.asarray(v, dtype=np.float32)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4).astype(np.float32)


def read_oiio(path, subimage=0):
    """Read an image as (H, W, 3) float32 linear RGB and a meta dict.

    One channel is broadcast to grey; alpha and extra channels are dropped; two channels
    are refused."""
    import OpenImageIO as oiio

    if not os.path.isfile(path):
        raise SourceError(f"{path}: no such file")
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise SourceError(f"{path}: cannot be read as an image ({oiio.geterror() or 'unknown format'})")
    try:
        if subimage and not inp.seek_subimage(subimage, 0):
            raise SourceError(f"{path}: has no subimage {subimage}")
        spec = inp.spec()
        fmt = str(spec.format)
        pixels = inp.read_image(subimage, 0, 0, spec.nchannels, oiio.FLOAT)
        err = inp.geterror()
    finally:
        inp.close()
    if pixels is None or (hasattr(pixels, "size") and pixels.size == 0) or err:
        raise SourceError(f"{path}: truncated or corrupt image data ({err or 'no pixels'})")
    arr = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    if spec.nchannels == 1:
        arr = np.repeat(arr, 3, axis=2)
    elif spec.nchannels == 2:
        raise SourceError(f"{path}: 2 channels ({', '.join(spec.channelnames)}); expected Y, RGB or RGBA")
    else:
        arr = np.ascontiguousarray(arr[:, :, :3])
    meta = {"format": fmt, "channels": ",".join(spec.channelnames)}
    if fmt in ("float", "half", "double"):
        meta["encoding"] = "linear"
    else:
        arr = srgb_to_linear(arr)
        meta["encoding"] = f"{fmt} decoded as sRGB"
    return arr, meta
