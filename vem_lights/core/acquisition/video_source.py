"""Video files, streams and capture devices through cv2.VideoCapture, as a frame source.

``spec``: a device index (0, '0') or device path ('/dev/video0'), a URL ('rtsp://…'), or a
video file.  Frames are 8-bit BGR from OpenCV; they are linearised per code value through a
photometric response (calibration.response: the paper's log fit or a Debevec/Robertson curve,
giving W/(m²·sr)); by default the sRGB transfer function (relative units).

Timestamps: files and streams use the container's presentation time (CAP_PROP_POS_MSEC of
the frame just read); devices use the host's monotonic clock at grab, relative to the
first frame.  A device or stream that stops delivering raises SourceError ('device lost');
a file that ends early (fewer frames than its header says) is counted as 'truncated'.
``frames(start)`` yields every frame from ``start`` on, one that could not be decoded (or
changed size) as a Frame with ``skip`` set; a file starts there by grabbing (not decoding)
the frames before it, which is exact whatever the codec's key frames.

Network streams (rtsp://, http://, …) open only with ``allow_network=True``: the caller says
whether the user allowed online access (Blender: bpy.app.online_access).
"""
import os
import time

import numpy as np

from ..errors import SourceError
from .frame import Frame, SkipLog, skipped
from .oiio_reader import srgb_to_linear


class SrgbResponse:
    """Default response: 8-bit display-encoded video decoded with the sRGB EOTF (relative units)."""

    units = "relative (sRGB decoded)"
    kind = "srgb"

    def to_dict(self):
        return {"model": self.kind}

    def lut(self, levels=256):
        v = srgb_to_linear(np.arange(levels, dtype=np.float32) / (levels - 1))
        return np.repeat(v[:, None], 3, axis=1)


def _classify(spec):
    if isinstance(spec, int) or (isinstance(spec, str) and spec.isdigit()):
        return "device", int(spec)
    spec = os.fspath(spec)
    if spec.startswith("/dev/"):
        return "device", spec
    if "://" in spec:
        return "stream", spec
    return "file", spec


class VideoSource:
    """Frames from cv2.VideoCapture.  ``response`` linearises codes (default SrgbResponse);
    ``api`` picks an OpenCV backend (cv2.CAP_FFMPEG, cv2.CAP_V4L2…); ``props`` are
    {cv2.CAP_PROP_…: value} set after opening (resolution, fps, exposure of a device)."""

    def __init__(self, spec, response=None, api=None, props=None, clock=time.monotonic, fps=None,
                 transform=None, allow_network=False):
        """fps: the rate to assume when the container states none (its own rate wins: the
        timestamps are the container's); transform: rgb → rgb after linearising (a remap)."""
        import cv2

        self.kind, self.target = _classify(spec)
        self.name = f"camera {self.target}" if self.kind == "device" else str(self.target)
        if self.kind == "file" and not os.path.isfile(self.target):
            raise SourceError(f"{self.target}: no such video file")
        if self.kind == "stream" and not allow_network:
            raise SourceError(f"{self.target}: a network stream, and online access is off; allow it "
                              "(Blender: Preferences > System > Network > Allow Online Access) to connect")
        self.transform = transform
        self._api, self._props, self._used = api, props, False
        self.cap = self._open()
        if not self.cap.isOpened():
            why = {"device": "no such device, unplugged or busy",
                   "stream": "unreachable or unsupported stream",
                   "file": "not a video OpenCV can decode"}[self.kind]
            raise SourceError(f"{self.name}: could not be opened ({why})")
        self.response = response or SrgbResponse()
        lut = np.asarray(self.response.lut(256), np.float32).reshape(256, 3)
        self._lut = np.ascontiguousarray(lut[None, :, :])               # (1, 256, 3) for cv2.LUT
        self.units = getattr(self.response, "units", "W/(m²·sr)")
        own = float(self.cap.get(cv2.CAP_PROP_FPS) or 0.0)
        if own > 0 and own < 1000:
            self.fps, self.fps_source = own, "container"
        elif fps:
            if not fps > 0:
                raise SourceError(f"{self.name}: frame rate must be positive, got {fps}")
            self.fps, self.fps_source = float(fps), "caller"
        else:
            self.fps, self.fps_source = None, "unknown"
        n = int(self.cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self.frame_count = n if (self.kind == "file" and n > 0) else None
        self.size = (int(self.cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(self.cap.get(cv2.CAP_PROP_FRAME_HEIGHT)))
        self.skips = SkipLog()
        self.clock = clock
        self.delivered = 0

    def _open(self):
        import cv2

        # OpenCV prints a warning per failed open; our SourceError says it once, in our words
        # (a reconnect loop would otherwise print one every retry).
        old = cv2.getLogLevel()
        cv2.setLogLevel(2 if self.kind == "file" else 0)     # 2: errors only; 0: silent
        try:
            cap = cv2.VideoCapture(self.target, self._api) if self._api is not None else cv2.VideoCapture(self.target)
        finally:
            cv2.setLogLevel(old)
        for k, v in (self._props or {}).items():
            cap.set(k, v)
        return cap

    def linearise(self, bgr8):
        """8-bit BGR (H, W, 3) → float32 linear RGB through the response LUT."""
        import cv2

        if bgr8.dtype != np.uint8:
            raise SourceError(f"{self.name}: frames are {bgr8.dtype}; only 8-bit video is linearised")
        if bgr8.ndim == 2:
            bgr8 = cv2.cvtColor(bgr8, cv2.COLOR_GRAY2BGR)
        rgb8 = cv2.cvtColor(bgr8, cv2.COLOR_BGR2RGB)
        return cv2.LUT(rgb8, self._lut)

    def __len__(self):
        if self.frame_count is None:
            raise TypeError(f"{self.name}: a live source has no length")
        return self.frame_count

    def frames(self, start=0):
        """Every frame from index ``start`` on; undecodable ones as skipped Frames."""
        import cv2

        if self._used and self.kind == "file":   # a second pass reads the file from its start
            self.cap.release()
            self.cap = self._open()
        self._used = True
        t0 = None
        index = 0
        period = 1.0 / self.fps if self.fps else 0.0
        while index < start:           # grab without decoding: exact, and cheap
            if not self.cap.grab():
                return
            index += 1
        while True:
            ok = self.cap.grab()
            t_host = self.clock()
            if not ok:
                break
            ok, img = self.cap.retrieve()
            if self.kind == "device":
                t0 = t_host if t0 is None else t0
                ts = t_host - t0
            else:
                ts = self.cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0
                if ts <= 0.0 and index > 0:   # some backends give no time for a frame
                    ts = index * period
            meta = {"source": self.name, "units": self.units, "host_time": t_host}
            if not ok or img is None:
                msg = f"{self.name}: frame {index} could not be decoded"
                self.skips.add("unreadable", msg)
                yield skipped(index, ts, "unreadable", msg, meta)
                index += 1
                continue
            h, w = img.shape[:2]
            if (w, h) != self.size and self.delivered:
                msg = (f"{self.name}: frame {index} is {w}×{h}, the stream is "
                       f"{self.size[0]}×{self.size[1]}; skipped")
                self.skips.add("size_change", msg)
                yield skipped(index, ts, "size_change", msg, meta)
                index += 1
                continue
            self.size = (w, h)
            rgb = self.linearise(img)
            if self.transform is not None:
                try:
                    rgb = self.transform(rgb)
                except ValueError as e:
                    msg = f"{self.name}: frame {index}: {e}"
                    self.skips.add("transform", msg)
                    yield skipped(index, ts, "transform", msg, meta)
                    index += 1
                    continue
            self.delivered += 1
            yield Frame(index, ts, rgb, meta)
            index += 1
        if self.kind == "file":
            if self.frame_count and index < self.frame_count:
                self.skips.add("truncated", f"{self.name}: ended after {index} of {self.frame_count} frames",
                               n=self.frame_count - index)
                for k in range(index, self.frame_count):
                    yield skipped(k, k * period, "truncated",
                                  f"{self.name}: frame {k} missing (the file ends after {index} of "
                                  f"{self.frame_count} frames)")
            return
        raise SourceError(f"{self.name}: device lost (stopped delivering frames after {index})")

    def __iter__(self):
        return (f for f in self.frames() if f.skip is None)

    def close(self):
        self.cap.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def describe(self):
        fps = f"{self.fps:g} fps" if self.fps else "fps unknown"
        n = f"{self.frame_count} frames" if self.frame_count else "live"
        return f"{self.kind} {self.name}: {self.size[0]}×{self.size[1]}, {fps}, {n}"
