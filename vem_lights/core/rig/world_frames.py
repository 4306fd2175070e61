"""The world image that goes with the lamps: which recorded map a scene frame shows, and a map
as Blender Image pixels.

The lamps at scene frame f show filter output step p = timing.vem_position(f, …, delay used)
(the delay is compensated in the keys or not: Settings.compensate_delay), held at both ends of
the recording; output step p describes capture position p − delay_frames. The world shows that
capture's map, the nearest one (a world image cannot blend two; mode 'hold' takes the one
before). A position whose frame the source could not deliver (Frame.skip: a missing number, an
unreadable file) shows the last good map before it, as the lamps hold the last good map there;
before the first good one, the first good one.
"""
import numpy as np

from ..errors import SourceError
from . import timing


def world_positions(scene_frames, scene_fps, vem_fps, count, frame_start=1, time_offset=0.0,
                    delay_frames=0.0, compensate_delay=True, mode="nearest", bad=()):
    """(len(scene_frames),) int: the recording position (0 … count − 1) whose map the world
    shows at each scene frame, bad positions replaced by the held good one."""
    if count < 1:
        raise ValueError("the recording has no frames")
    delay = float(delay_frames or 0.0)
    used = delay if compensate_delay else 0.0
    good = np.ones(int(count), dtype=bool)
    bad = [int(b) for b in bad if 0 <= int(b) < count]
    good[bad] = False
    if not good.any():
        raise SourceError(f"every one of the {count} frames failed; the world has no map to show")
    # held[k]: the last good position ≤ k, or the first good one where none is before k
    idx = np.where(good, np.arange(count), -1)
    held = np.maximum.accumulate(idx)
    held[held < 0] = int(np.flatnonzero(good)[0])
    out = np.empty(len(scene_frames), dtype=np.int64)
    for j, f in enumerate(scene_frames):
        p = timing.vem_position(f, scene_fps, vem_fps, frame_start, time_offset, used)
        p = min(max(p, 0.0), count - 1.0) - delay          # the lamps hold the ends
        k = int(np.floor(p + 1e-9)) if mode == "hold" else int(np.floor(p + 0.5))
        out[j] = held[min(max(k, 0), count - 1)]
    return out


class WorldPixels:
    """A map (H, W, 3) as Blender Image pixels: RGBA float32, bottom row first, alpha 1, in one
    buffer kept from frame to frame (allocated again only when the size changes).

    latlong maps fill the image; a polar_hemi map (the upper hemisphere, zenith row first) fills
    the top half of a (2H, W) lat-long image whose lower half stays black."""

    def __init__(self):
        self.buf = None

    @staticmethod
    def image_size(shape, layout="latlong"):
        """(width, height) of the lat-long image for a map of array shape (H, W, …)."""
        h, w = int(shape[0]), int(shape[1])
        return w, (2 * h if layout == "polar_hemi" else h)

    def fill(self, rgb, layout="latlong", use_cv2=True):
        """The buffer holding ``rgb``; returns it flat (a view, for foreach_set). OpenCV's
        RGB→RGBA conversion and in-place flip when it is there (1024×512: 7× the numpy copy,
        docs/benchmarks/world_map.md); numpy otherwise, the reference it is tested against."""
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"a map is (H, W, 3), got shape {rgb.shape}")
        w, hh = self.image_size(rgb.shape, layout)
        if self.buf is None or self.buf.shape[:2] != (hh, w):
            self.buf = np.zeros((hh, w, 4), dtype=np.float32)
            self.buf[..., 3] = 1.0
        h = rgb.shape[0]
        cv2 = _cv2() if use_cv2 else None
        if cv2 is not None:
            dst = self.buf[hh - h:]          # rows of one image: contiguous
            cv2.cvtColor(np.asarray(rgb, dtype=np.float32), cv2.COLOR_RGB2RGBA, dst=dst)   # alpha 1
            cv2.flip(dst, 0, dst=dst)
        else:
            self.buf[hh - h:, :, :3] = rgb[::-1]
        return self.buf.reshape(-1)


def _cv2():
    try:
        import cv2
    except ImportError:
        return None
    return cv2
