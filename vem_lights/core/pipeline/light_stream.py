"""Light streams: the seam between frame sources, the temporal sampler and the sinks (lamp pool,
bake, export).

A *light stream* is anything with

    fps            frames per second of its output (float)
    delay_frames   latency of its temporal filter in frames (float, 0 when unfiltered): output
                   step k holds the lights of capture step k − delay_frames
    __len__()      number of frames (recordings; live streams have none)
    signature()    a JSON-able dict that identifies the result (used to resume a bake)
    frames(start)  iterator of (position, time_s, Lights) from output step ``start`` on
    state() / restore_state(st)   (optional) the whole temporal state after the last frame
                   yielded, so a resumed bake continues bit-identically (temporal/snapshot.py)

The source is one of core/acquisition's (open_source: file sequences, stills, video files;
``MapSource`` for in-memory maps): ``frames(start)`` yields one acquisition Frame per position,
a frame it could not deliver as a Frame with ``skip`` = (reason, message) at its own time. So
a missing number or a bad file keeps its place in time. ``SourceLightStream(source, temporal)``
drives core/temporal's TemporalSampler (``delay_frames``, ``reset()``, ``step(rgb) → Lights``: it
samples and filters) once per input frame, in order.

A bad frame never stops a stream: the previous good map is fed again (so the temporal filter
keeps its clock), black lights before the first good frame; ``meta['error']`` holds the message. ``meta['note']`` says what was done to a frame
that was used (pixels repaired) or what it is (all black).
"""
import os

import numpy as np

from ..acquisition.frame import Frame, skipped
from ..errors import SourceError
from ..lights import Lights

DEFAULT_FPS = 25.0


def describe(source):
    d = source.describe() if hasattr(source, "describe") else repr(source)
    return d


class MapSource:
    """In-memory maps (a list of (H, W, 3) arrays) as a frame source — tests, synthetic
    sequences. An Exception in the list stands for a frame the source could not deliver."""

    def __init__(self, maps, fps=DEFAULT_FPS, name="maps"):
        self.maps, self.fps, self.name = maps, float(fps), name

    def __len__(self):
        return len(self.maps)

    def frames(self, start=0):
        for k in range(int(start), len(self.maps)):
            m = self.maps[k]
            if isinstance(m, Exception):
                msg = str(m) if str(m).startswith("frame") else f"frame {k}: {m}"
                yield skipped(k, k / self.fps, "unreadable", msg)
            else:
                yield Frame(k, k / self.fps, m, {})

    def describe(self):
        return {"kind": self.name, "count": len(self.maps), "fps": self.fps}


def _pixel_note(frame):
    counts = frame.meta.get("repaired_pixels")
    if not counts:
        return None
    what = ", ".join(f"{v} {k}" for k, v in counts.items())
    return f"repaired {what} pixels"


class SourceLightStream:
    """A frame source driven through a temporal sampler (core/temporal: sample → filter →
    cluster, one ``step(rgb)`` per input frame, in order) → (position, time, Lights)."""

    def __init__(self, source, temporal, fps=None):
        self.source = source
        self.temporal = temporal
        self.n = int(temporal.n_user)
        self.fps = float(fps or getattr(source, "fps", None) or DEFAULT_FPS)
        self.delay_frames = float(temporal.delay_frames or 0.0)
        self._last_rgb = None      # the last good map (fed again for a bad frame under a filter)
        self._last = None          # the last lights (held for a bad frame without a filter)
        self._next = 0             # the position the next frame has
        self._restored = False

    def __len__(self):
        return len(self.source)

    def signature(self):
        return {"source": describe(self.source), "temporal": self.temporal.config}

    def _step(self, rgb):
        return self.temporal.step(rgb)

    def state(self):
        """Everything the frames after the last yielded one depend on (snapshot.capture input)."""
        return {"temporal": self.temporal, "last_rgb": self._last_rgb, "last": self._last,
                "next": self._next}

    def restore_state(self, st):
        """Continue from a state() of a stream with the same signature."""
        self.temporal = st["temporal"]
        self._last_rgb, self._last, self._next = st["last_rgb"], st["last"], int(st["next"])
        self._restored = True

    def frames(self, start=0):
        start = int(start)
        warm = 0
        if not (self._restored and start == self._next):   # else the restored state is exactly here
            # A fresh start inside the recording: the filter primes on the frames before it.
            self.temporal.reset()
            self._last_rgb, self._last = None, None
            warm = min(start, int(np.ceil(getattr(self.temporal, "history_frames", 4 * self.delay_frames + 1))))
        self._restored = False
        k = start - warm
        for frame in self.source.frames(k):
            err = note = None
            if frame.skip is not None:
                err = frame.skip[1]
            else:
                try:
                    lights = self._step(frame.rgb)
                    self._last_rgb, self._last = frame.rgb, lights
                    note = _pixel_note(frame)
                    if not np.any(frame.rgb):   # the map itself (a filter's output still glows)
                        note = "all black" if note is None else f"{note}; all black"
                except (ValueError, OSError) as exc:   # MapError/native errors are ValueErrors
                    err = str(exc) if str(exc).startswith("frame") else f"frame {frame.index}: {exc}"
            if err is not None:
                if self._last_rgb is not None:
                    lights = self._step(self._last_rgb)      # hold the map: the filter's clock runs on
                    self._last = lights
                else:
                    lights = _hold(self._last, self.n)
            self._next = k + 1
            if k >= start:
                if err is not None:
                    lights.meta["error"] = err
                if note is not None:
                    lights.meta["note"] = f"frame {frame.index}: {note}"
                yield k, float(frame.timestamp), lights
            k += 1


def _hold(last, n):
    """The lights to show for a bad frame: the previous good ones, else black."""
    if last is not None:
        return Lights(last.ids.copy(), last.directions.copy(), last.rgb.copy(), last.solid_angle.copy(),
                      last.black, {})
    d = np.zeros((n, 3))
    d[:, 2] = 1.0
    return Lights(np.arange(n, dtype=np.int64), d, np.zeros((n, 3)), np.full(n, 4 * np.pi / n), True, {})


class RigLightStream:
    """A rig file (docs/rig-format.md) replayed as a light stream; its delay_frames is the file's."""

    def __init__(self, path):
        from ..rig import format as rig_format

        self.path = os.path.abspath(path)
        doc, self._frames = rig_format.read_rig(self.path)
        self.fps = float(doc.get("fps", 25.0))
        self.delay_frames = float(doc.get("delay_frames", 0) or 0)
        self.source = doc.get("source") or {}
        self.first_frame = doc.get("first_frame")

    def __len__(self):
        return len(self._frames)

    def signature(self):
        st = os.stat(self.path)
        return {"rig": self.path, "size": st.st_size, "mtime": st.st_mtime}

    def frames(self, start=0):
        yield from self._frames[start:]


class MapLightStream(SourceLightStream):
    """In-memory maps (a list of (H, W, 3) arrays; an Exception in the list is a bad frame) —
    tests, synthetic sequences. Without ``temporal``, the default TemporalSampler for n
    lights (``kw`` are its options)."""

    def __init__(self, maps, n, fps=25.0, name="maps", temporal=None, **kw):
        if temporal is None:
            from ..temporal.temporal_sampler import TemporalSampler

            temporal = TemporalSampler.from_options(n, **kw)
        super().__init__(MapSource(maps, fps, name), temporal)

