"""Reading one HDR image into an (H, W, 3) float32 linear RGB map, through OpenImageIO.

OpenImageIO is bundled with Blender 5.0 and pinned for development, so this works inside
the extension too. Errors name the file and the cause (missing, unreadable, channels).
"""
import os

import numpy as np

from .errors import SourceError


def read_rgb(path):
    """Read an HDR image (EXR, HDR, float TIFF…) as float32 linear RGB, shape (H, W, 3).

    One-channel images are broadcast to grey; an alpha channel is dropped."""
    import OpenImageIO as oiio

    if not os.path.isfile(path):
        raise SourceError(f"{path}: no such file")
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise SourceError(f"{path}: cannot be read as an image ({oiio.geterror() or 'unknown format'})")
    try:
        spec = inp.spec()
        pixels = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        if pixels is None or (hasattr(pixels, "size") and pixels.size == 0):
            raise SourceError(f"{path}: truncated or corrupt image data ({inp.geterror() or 'no pixels'})")
    finally:
        inp.close()
    arr = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    if spec.nchannels == 1:
        arr = np.repeat(arr, 3, axis=2)
    elif spec.nchannels >= 3:
        arr = arr[:, :, :3]
    else:
        raise SourceError(f"{path}: {spec.nchannels} channels; expected 1 (Y), 3 (RGB) or 4 (RGBA)")
    return np.ascontiguousarray(arr)
