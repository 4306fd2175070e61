"""Numbered image sequences as a frame source: EXR through OpenEXR, other HDR images
(.hdr, float TIFF, …) through OpenImageIO.

A bad file never stops the sequence: it is skipped, counted in ``skips`` with a message
naming the file and the cause, and the next frame follows.  Causes: unreadable, truncated or
corrupt data, wrong channels, a size different from the sequence's, too many NaN/Inf/negative
pixels.  Missing numbers are counted as gaps; timestamps follow the frame numbers, so the
timing stays right across a gap.  ``frames(start)`` yields every position from the first
number to the last, a skipped one as a Frame with ``skip`` set (frame.py), and starts at any
position without decoding the ones before it; ``len()`` counts positions, ``frame_count``
files.  Decoding runs ``prefetch`` frames ahead in worker threads (the decoders release the
GIL), which is where a 2-core machine gets its second core's work; ``transform`` (a remap
table) runs there too.
"""
import os
from collections import deque
from concurrent.futures import ThreadPoolExecutor

from ..errors import SourceError
from . import numbering
from .exr_reader import header_fps, read_exr
from .frame import Frame, SkipLog, skipped
from .oiio_reader import read_oiio
from .pixel_check import check_pixels

DEFAULT_FPS = 24.0   # Blender's default scene rate, when neither caller nor file says


class FileSequence:
    """Frames of a numbered file sequence.

    Parameters
    ----------
    spec : str
        'shot.####.exr', 'shot.%04d.exr', a folder, or one numbered file.
    fps : float, optional
        Frame rate for timestamps (s = (number − first)/fps); default the EXR header's
        framesPerSecond, else 24.
    part, layer : EXR part (index or name) and layer prefix; see exr_reader.read_exr.
    size : (width, height), optional
        Expected frame size (a remap table's); default the first good frame's.
    pixel_policy, max_bad_fraction : see pixel_check.check_pixels.
    prefetch : int
        Frames decoded ahead in threads (0: decode in the caller's thread).
    transform : callable, optional
        rgb → rgb run in the worker right after decoding (a RemapTable's ``apply``), so the
        remap runs in parallel with the next decode.  meta['source_size'] keeps the file's size.
    """

    def __init__(self, spec, fps=None, part=None, layer=None, size=None, pixel_policy="repair",
                 max_bad_fraction=0.01, prefetch=2, units="source linear", transform=None):
        self.spec = os.fspath(spec)
        ext = os.path.splitext(self.spec)[1].lower()
        self.kind = "exr" if ext == ".exr" or (os.path.isdir(self.spec) and self._folder_has_exr()) else "oiio"
        exts = (".exr",) if self.kind == "exr" else (".hdr", ".tif", ".tiff", ".pfm", ".png", ".jpg", ".jpeg")
        self.files = numbering.find_sequence(self.spec, exts)
        self.numbers = [n for n, _ in self.files]
        self.first = self.numbers[0]
        self._path_of = dict(self.files)
        self.gaps = numbering.gaps(self.numbers)
        self.part, self.layer, self.size = part, layer, tuple(size) if size else None
        self.pixel_policy, self.max_bad_fraction = pixel_policy, max_bad_fraction
        self.prefetch, self.units, self.transform = int(prefetch), units, transform
        if self.size is None and transform is not None:
            self.size = getattr(getattr(transform, "__self__", None), "source_size", None)
        if self.size is None:
            self.size = self._common_size()
        self.skips = SkipLog()
        for a, b in self.gaps:
            self.skips.add("gap", f"{self.spec}: frames {a}–{b} missing" if b > a
                           else f"{self.spec}: frame {a} missing", n=b - a + 1)
        self.fps, self.fps_source = self._frame_rate(fps)
        self.delivered = 0

    def _common_size(self, probe=3):
        """The size most of the first ``probe`` readable headers have (None: no majority), so
        one odd file at the start (a slate, a thumbnail) is the frame skipped, not all the rest."""
        from collections import Counter

        sizes = []
        for _, path in self.files:
            if len(sizes) == probe:
                break
            try:
                sizes.append(_header_size(path, self.kind))
            except Exception:   # unreadable here: the decode names it
                continue
        if not sizes:
            return None
        (size, n), = Counter(sizes).most_common(1)
        return size if n * 2 > len(sizes) else None

    def _folder_has_exr(self):
        return any(n.lower().endswith(".exr") for n in os.listdir(self.spec))

    def _frame_rate(self, fps):
        if fps:
            if not fps > 0:
                raise SourceError(f"{self.spec}: frame rate must be positive, got {fps}")
            return float(fps), "caller"
        if self.kind == "exr":
            import OpenEXR

            for _, path in self.files[:3]:
                try:
                    h = OpenEXR.File(path, header_only=True).parts[0].header
                except Exception:
                    continue
                v = header_fps(h)
                if v:
                    return v, "exr header"
        return DEFAULT_FPS, "default"

    def __len__(self):
        """Positions from the first number to the last, gaps included."""
        return self.numbers[-1] - self.first + 1

    @property
    def frame_count(self):
        """Files present (missing numbers excluded)."""
        return len(self.files)

    def timestamp(self, number):
        return (number - self.first) / self.fps

    def _decode(self, number, path):
        """Worker: decode + check one file.  Returns (Frame, None) or (None, (reason, message))."""
        try:
            if self.kind == "exr":
                rgb, info = read_exr(path, self.part, self.layer)
                meta = {"path": path, "part": info["part"], "channels": info["channels"],
                        "pixel_type": info["pixel_type"]}
            else:
                rgb, meta = read_oiio(path)
                meta["path"] = path
        except SourceError as e:
            msg = str(e)
            reason = "channels" if "channel" in msg or "layer" in msg or "part" in msg else "unreadable"
            return None, (reason, f"frame {number}: {msg}")
        except Exception as e:  # a decoder failing in a way it does not document
            return None, ("unreadable", f"frame {number}: {path}: {type(e).__name__}: {e}")
        try:
            rgb, counts = check_pixels(rgb, f"frame {number} ({path})", self.pixel_policy,
                                       self.max_bad_fraction)
        except SourceError as e:
            return None, ("bad_pixels", str(e))
        if counts:
            meta["repaired_pixels"] = counts
        meta["units"] = self.units
        h, w = rgb.shape[:2]
        meta["source_size"] = (w, h)
        if self.size is not None and (w, h) != tuple(self.size):
            return None, ("size_change", f"frame {number} ({path}): {w}×{h}, but the sequence is "
                          f"{self.size[0]}×{self.size[1]}; skipped")
        if self.transform is not None:
            try:
                rgb = self.transform(rgb)
            except ValueError as e:
                return None, ("transform", f"frame {number} ({path}): {e}")
        return Frame(number, self.timestamp(number), rgb, meta), None

    def _decode_position(self, k):
        number = self.first + k
        path = self._path_of.get(number)
        if path is None:
            return None, ("gap", f"frame {number} missing ({self._name_of(number)})")
        return self._decode(number, path)

    def _name_of(self, number):
        """The file name a missing number would have (its nearest neighbour's pattern)."""
        near = os.path.basename(min(self.files, key=lambda f: abs(f[0] - number))[1])
        m = numbering.trailing_number(near)
        if m is None:
            return near
        pre, digits, post = m
        return pre + str(number).rjust(len(digits), "0") + post

    def _results(self, start, prefetch):
        positions = range(int(start), len(self))
        if prefetch <= 0:
            for k in positions:
                yield k, self._decode_position(k)
            return
        with ThreadPoolExecutor(max_workers=prefetch, thread_name_prefix="vem-seq") as pool:
            pending = deque()
            for k in positions:
                pending.append((k, pool.submit(self._decode_position, k)))
                if len(pending) > prefetch:
                    j, fut = pending.popleft()
                    yield j, fut.result()
            while pending:
                j, fut = pending.popleft()
                yield j, fut.result()

    def frames(self, start=0, prefetch=None):
        """Every position from ``start`` on: delivered frames, and skipped ones with ``skip``
        set (reason, message) at their own index and timestamp."""
        if not 0 <= int(start) <= len(self):
            raise SourceError(f"{self.spec}: no position {start} (the sequence has {len(self)})")
        prefetch = self.prefetch if prefetch is None else prefetch
        for k, (frame, problem) in self._results(start, prefetch):
            number = self.first + k
            if problem is None:
                w, h = frame.meta["source_size"]
                if self.size is None:
                    self.size = (w, h)
                elif (w, h) != tuple(self.size):
                    problem = ("size_change", f"frame {number} ({frame.meta['path']}): {w}×{h}, but the "
                               f"sequence is {self.size[0]}×{self.size[1]}; skipped")
            if problem is not None:
                if problem[0] != "gap":   # gaps are counted once, when the sequence is opened
                    self.skips.add(*problem)
                yield skipped(number, self.timestamp(number), *problem,
                              meta={"path": self._path_of.get(number)})
                continue
            if "repaired_pixels" in frame.meta:
                self.skips.add("repaired_pixels", f"frame {frame.index}: repaired "
                               f"{_counts_text(frame.meta['repaired_pixels'])}")
            self.delivered += 1
            yield frame

    def frame(self, k):
        """The frame at position k alone (random access), skipped or not."""
        if not 0 <= int(k) < len(self):
            raise SourceError(f"{self.spec}: no position {k} (the sequence has {len(self)})")
        return next(self.frames(k, prefetch=0))

    def __iter__(self):
        return (f for f in self.frames() if f.skip is None)

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def describe(self):
        return (f"{self.kind} sequence {self.spec}: {len(self.files)} files, frames "
                f"{self.first}–{self.numbers[-1]}, {self.fps:g} fps ({self.fps_source})")


def _header_size(path, kind):
    """(width, height) of an image from its header alone (EXR: the display window)."""
    if kind == "exr":
        import OpenEXR

        (x0, y0), (x1, y1) = OpenEXR.File(path, header_only=True).parts[0].header["displayWindow"]
        return int(x1) - int(x0) + 1, int(y1) - int(y0) + 1
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise SourceError(f"{path}: unreadable")
    try:
        spec = inp.spec()
        return int(spec.full_width or spec.width), int(spec.full_height or spec.height)
    finally:
        inp.close()


def _counts_text(counts):
    """{'nan': 1, 'negative': 3} → '1 NaN, 3 negative pixels'."""
    names = {"nan": "NaN", "posinf": "+Inf", "neginf": "-Inf", "negative": "negative"}
    return ", ".join(f"{v} {names.get(k, k)}" for k, v in counts.items()) + " pixels"
