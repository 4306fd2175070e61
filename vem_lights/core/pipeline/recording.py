"""The seam between frame sources, the temporal pipeline and the sinks (lamp pool, bake, export).

A *light pipeline* is anything with

    fps            frames per second of its output (float)
    delay_frames   latency of its temporal filter in frames (float, 0 when unfiltered): output
                   step k holds the lights of capture step k − delay_frames
    __len__()      number of frames (recordings; live pipelines have none)
    signature()    a JSON-able dict that identifies the result (used to resume a bake)
    frames(start)  iterator of (index, time_s, Lights) from output step ``start`` on

A *sequence source* (recordings) has ``fps``, ``__len__``, ``read(i)`` → (H, W, 3) float32
radiance (raising errors.SourceError naming the frame on a bad frame) and ``describe()``.
``AcquisitionSequence`` adapts core/acquisition's FileSequence/video sources (iterables of
Frame that skip what they cannot decode) to it. ``SampledPipeline(source, temporal)`` runs
core/temporal's TemporalPipeline (``delay_frames``, ``reset()``, ``step(rgb) → Lights``: it
samples and filters) once per input frame, in order.

A bad frame never stops a pipeline: the previous good map is fed again (so the temporal filter
keeps its clock), black lights before the first good frame; ``meta['error']`` holds the message.
"""
import os

import numpy as np

from ..errors import SourceError
from ..lights import Lights


class ImageSequenceSource:
    """A recording as a list of HDR image files (EXR/HDR/TIFF), one per frame, at ``fps``."""

    def __init__(self, paths, fps=25.0, layout="latlong"):
        self.paths = [os.path.abspath(p) for p in paths]
        if not self.paths:
            raise SourceError("the image sequence is empty")
        self.fps = float(fps)
        self.layout = layout

    def __len__(self):
        return len(self.paths)

    def read(self, i):
        from .. import image_io

        try:
            return image_io.read_rgb(self.paths[i])
        except SourceError as exc:
            raise SourceError(f"frame {i}: {exc}") from exc

    def describe(self):
        return {"kind": "images", "first": self.paths[0], "count": len(self.paths), "fps": self.fps}


def expand_sequence(spec):
    """File list for an input spec: a folder (its EXR/HDR files, sorted), a glob pattern, a
    printf pattern with '#' runs (frame.####.exr) or a single file."""
    import glob
    import re

    if os.path.isdir(spec):
        files = sorted(os.path.join(spec, f) for f in os.listdir(spec)
                       if f.lower().endswith((".exr", ".hdr", ".tif", ".tiff")))
    elif "#" in spec:
        files = sorted(glob.glob(re.sub(r"#+", lambda m: "[0-9]" * len(m.group(0)), spec)))
    elif any(c in spec for c in "*?["):
        files = sorted(glob.glob(spec))
    else:
        files = [spec] if os.path.exists(spec) else []
    if not files:
        raise SourceError(f"{spec}: no frames found")
    return files


class SampledPipeline:
    """source frames → a temporal pipeline (core/temporal: sample → filter → cluster, one
    ``step(rgb)`` per input frame, in order) → (index, time, Lights)."""

    def __init__(self, source, temporal):
        self.source = source
        self.temporal = temporal
        self.n = int(temporal.n_user)
        self.fps = float(source.fps)
        self.delay_frames = float(temporal.delay_frames or 0.0)

    def __len__(self):
        return len(self.source)

    def signature(self):
        return {"source": self.source.describe(), "temporal": self.temporal.config}

    def _step(self, rgb):
        return self.temporal.step(rgb)

    def frames(self, start=0):
        # A temporal filter needs its history: restart it far enough back and drop the warm-up.
        self.temporal.reset()
        warm = min(start, int(np.ceil(getattr(self.temporal, "history_frames", 4 * self.delay_frames + 1))))
        last_rgb, last = None, None
        for i in range(start - warm, len(self.source)):
            err = None
            try:
                rgb = self.source.read(i)
                lights = self._step(rgb)
                last_rgb, last = rgb, lights
            except (ValueError, OSError) as exc:   # SourceError/MapError/native errors are ValueErrors
                err = str(exc) if str(exc).startswith("frame") else f"frame {i}: {exc}"
                if last_rgb is not None:
                    lights = self._step(last_rgb)      # hold the map: the filter's clock runs on
                else:
                    lights = _hold(last, self.n)
            if i < start:
                continue
            if err is not None:
                lights.meta["error"] = err
            yield i, i / self.fps, lights


def _hold(last, n):
    """The lights to show for a bad frame: the previous good ones, else black."""
    if last is not None:
        return Lights(last.ids.copy(), last.directions.copy(), last.rgb.copy(), last.solid_angle.copy(),
                      last.black, {})
    d = np.zeros((n, 3))
    d[:, 2] = 1.0
    return Lights(np.arange(n, dtype=np.int64), d, np.zeros((n, 3)), np.full(n, 4 * np.pi / n), True, {})


class AcquisitionSequence:
    """core/acquisition's recorded sources (FileSequence, video) as a sequence source: frames
    are decoded in order (with its prefetching) and cached one ahead, so ``read(i)`` in
    increasing i costs one decode each; a frame the source skipped (unreadable, bad pixels,
    size change, a missing number) raises SourceError naming it and its reason."""

    def __init__(self, src, fps=None):
        self.src = src
        self.fps = float(fps or getattr(src, "fps", 25.0))
        self.numbers = list(getattr(src, "numbers", range(len(src))))
        self._pos = {n: k for k, n in enumerate(self.numbers)}
        self._it = None
        self._next = None
        self._at = -1

    def __len__(self):
        return len(self.numbers)

    def _advance(self):
        try:
            self._next = next(self._it)
        except StopIteration:
            self._next = None

    def read(self, i):
        if self._it is None or i <= self._at:
            self._it = iter(self.src)
            self._advance()
        self._at = i
        want = self.numbers[i]
        while self._next is not None and self._pos.get(self._next.index, -1) < i:
            self._advance()
        if self._next is not None and self._next.index == want:
            frame, self._next = self._next, None
            self._advance()
            return frame.rgb
        events = list(getattr(getattr(self.src, "skips", None), "events", []))
        why = next((e for e in reversed(events) if f"frame {want}" in str(e)), "skipped by the source")
        raise SourceError(f"frame {i}: {why}" if not str(why).startswith("frame") else str(why))

    def describe(self):
        d = self.src.describe() if hasattr(self.src, "describe") else repr(self.src)
        return {"kind": "acquisition", "source": d, "count": len(self), "fps": self.fps}


class CalibratedSequence:
    """A sequence of camera images (fisheye, mirror ball, …) turned into the sampler's maps
    through a camera preset (presets/cameras/, core/calibration): the preset's remap table is
    built once, then every frame is resampled in radiance (its photometric part converts camera
    codes for video sources; float EXR/HDR frames are taken as linear radiance)."""

    MAP_SIZES = {"latlong": (512, 256), "polar_hemi": (360, 90)}

    def __init__(self, seq, preset, layout="latlong"):
        from ..acquisition.remap_table import RemapTable

        self.seq, self.preset, self.layout = seq, preset, layout
        self.fps = seq.fps
        w, h = self.MAP_SIZES[layout]
        self.table = RemapTable(preset.model, layout, w, h, orientation=preset.orientation,
                                mask=preset.mask())

    def __len__(self):
        return len(self.seq)

    def read(self, i):
        return self.table.apply(self.seq.read(i), f"frame {i}")

    def describe(self):
        d = self.seq.describe() if hasattr(self.seq, "describe") else repr(self.seq)
        return {"kind": "calibrated", "camera": self.preset.name, "layout": self.layout, "source": d}


class RigPipeline:
    """A rig file (docs/rig-format.md) replayed as a pipeline; its delay_frames is the file's."""

    def __init__(self, path):
        from ..rig import format as rig_format

        self.path = os.path.abspath(path)
        doc, self._frames = rig_format.read_rig(self.path)
        self.fps = float(doc.get("fps", 25.0))
        self.delay_frames = float(doc.get("delay_frames", 0) or 0)
        self.source = doc.get("source") or {}

    def __len__(self):
        return len(self._frames)

    def signature(self):
        st = os.stat(self.path)
        return {"rig": self.path, "size": st.st_size, "mtime": st.st_mtime}

    def frames(self, start=0):
        yield from self._frames[start:]


class MapListPipeline(SampledPipeline):
    """In-memory maps (a list of (H, W, 3) arrays; an Exception in the list is a bad frame) —
    tests, synthetic sequences. Without ``temporal``, the default TemporalPipeline for n
    lights (``kw`` are its options)."""

    def __init__(self, maps, n, fps=25.0, name="maps", temporal=None, **kw):
        class _Src:
            def __init__(s):
                s.fps = float(fps)

            def __len__(s):
                return len(maps)

            def read(s, i):
                m = maps[i]
                if isinstance(m, Exception):
                    raise m
                return m

            def describe(s):
                return {"kind": name, "count": len(maps), "fps": float(fps)}

        if temporal is None:
            from ..temporal.temporal_pipeline import TemporalPipeline

            temporal = TemporalPipeline(n, **kw)
        super().__init__(_Src(), temporal)
