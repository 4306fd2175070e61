"""One entry point from a user's string to a frame source.

  'shot.####.exr', 'shot.%04d.exr', 'seq/*.exr', a folder,
  a numbered file                                             → FileSequence (EXR or OIIO)
  'probe.hdr', 'probe.exr' (no number)                        → StillImage (one frame)
  0, '0', '/dev/video0', 'rtsp://…', 'take.mp4'               → VideoSource (cv2.VideoCapture)
"""
import os
import re

from ..errors import SourceError
from .exr_reader import read_exr
from .file_sequence import FileSequence
from .frame import Frame, SkipLog, skipped
from .oiio_reader import read_oiio
from .pixel_check import check_pixels
from .video_source import VideoSource

IMAGE_EXTS = (".exr", ".hdr", ".tif", ".tiff", ".pfm")
VIDEO_EXTS = (".mp4", ".mov", ".avi", ".mkv", ".webm", ".m4v", ".mxf", ".mpg", ".mpeg")


class StillImage:
    """A single HDR image as a one-frame source (timestamp 0)."""

    def __init__(self, path, part=None, layer=None, pixel_policy="repair", max_bad_fraction=0.01,
                 transform=None):
        self.path, self.part, self.layer = os.fspath(path), part, layer
        self.pixel_policy, self.max_bad_fraction = pixel_policy, max_bad_fraction
        self.skips = SkipLog()
        self.frame_count = 1
        self.fps = None
        self.transform = transform

    def __len__(self):
        return 1

    def frame(self, k=0):
        """The image as frame 0 (its errors raise: there is no other frame to go on with)."""
        if k != 0:
            raise SourceError(f"{self.path}: a single image has no frame {k}")
        if self.path.lower().endswith(".exr"):
            rgb, info = read_exr(self.path, self.part, self.layer)
            meta = {"path": self.path, "channels": info["channels"], "pixel_type": info["pixel_type"]}
        else:
            rgb, meta = read_oiio(self.path)
            meta["path"] = self.path
        rgb, counts = check_pixels(rgb, self.path, self.pixel_policy, self.max_bad_fraction)
        if counts:
            meta["repaired_pixels"] = counts
            self.skips.add("repaired_pixels", f"{self.path}: repaired {counts}")
        if self.transform is not None:
            rgb = self.transform(rgb)
        return Frame(0, 0.0, rgb, meta)

    def frames(self, start=0):
        if start == 0:
            yield self.frame(0)

    def __iter__(self):
        return self.frames()

    def describe(self):
        return f"image {self.path}"

    def close(self):
        pass


def read_image_report(path, sanitize=False, max_bad_fraction=0.01):
    """(rgb, counts): one HDR image as (H, W, 3) float32 linear RGB, through the one pixel policy
    of every source: up to ``max_bad_fraction`` bad pixels (NaN, ±Inf, negative — lossy EXR
    compression leaves tiny negatives) are repaired and counted in ``counts``; more are refused
    with a SourceError naming the file and the first bad pixel; ``sanitize`` repairs any number."""
    try:
        frame = StillImage(path, max_bad_fraction=1.0 if sanitize else max_bad_fraction).frame(0)
    except SourceError as exc:
        if "pixels are bad" in str(exc) and not sanitize:
            raise SourceError(f"{exc}; sanitize (CLI: --sanitize) repairs them all") from None
        raise
    return frame.rgb, frame.meta.get("repaired_pixels", {})


def read_image(path):
    """One HDR image as (H, W, 3) float32 linear RGB, bad pixels repaired (read_image_report)."""
    return read_image_report(path)[0]


def is_live_device(spec):
    """A camera index, a /dev/ node or a URL: a source that has no end and no length."""
    s = str(spec)
    return isinstance(spec, int) or s.isdigit() or s.startswith("/dev/") or "://" in s


def is_network(spec):
    return "://" in str(spec) and not str(spec).startswith("file://")


def open_source(spec, **kw):
    """A frame source for ``spec`` (see module doc); keyword arguments go to its class
    (``fps``, ``transform``, ``prefetch``, ``size``, ``allow_network`` as each takes them)."""
    video_kw = ("response", "api", "props", "clock", "fps", "transform", "allow_network")
    if isinstance(spec, int):
        return VideoSource(spec, **{k: v for k, v in kw.items() if k in video_kw})
    s = os.fspath(spec)
    ext = os.path.splitext(s)[1].lower()
    if is_live_device(s) or ext in VIDEO_EXTS:
        return VideoSource(s, **{k: v for k, v in kw.items() if k in video_kw})
    kw.pop("allow_network", None), kw.pop("response", None)   # photometry applies to video codes
    if os.path.isdir(s) or "#" in s or re.search(r"%0?\d*d", s) or re.search(r"[*?\[]", os.path.basename(s)):
        return FileSequence(s, **kw)
    if ext in IMAGE_EXTS or ext in (".png", ".jpg", ".jpeg"):
        if not os.path.isfile(s):
            raise SourceError(f"{s}: no such file")
        if re.search(r"\d+$", os.path.splitext(os.path.basename(s))[0]):
            return FileSequence(s, **kw)
        kw.pop("fps", None), kw.pop("prefetch", None), kw.pop("size", None)
        return StillImage(s, **kw)
    raise SourceError(f"{s}: not a known image, sequence or video (extension {ext or 'none'})")
