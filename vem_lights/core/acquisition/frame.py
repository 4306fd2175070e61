"""What every frame source yields, and the per-source tally of frames it had to skip.

A source's ``frames(start=0)`` yields one Frame per position of the recording, from position
``start`` on: a frame it could not deliver (a missing number, an unreadable file, too many bad
pixels, a size change) comes as a Frame without pixels whose ``skip`` says why, at its own
index and timestamp, so consumers keep time across it and report it without parsing logs.
Iterating a source yields only the delivered frames.
"""
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Frame:
    """One captured frame.

    index      the frame's number in its source (file number in a sequence, frame count in a
               video or live stream); numbering gaps show up as jumps.
    timestamp  seconds from the start of the source (container time for files, the host's
               monotonic clock at grab for live devices).
    rgb        (H, W, 3) float32 linear RGB radiance: W/(m²·sr) once photometrically
               calibrated, the source's own linear units otherwise (meta['units'] says which).
    meta       where it came from and what was done to it (path, part, channels, repaired
               pixel counts, …).
    skip       None for a delivered frame; else (reason, message): the SkipLog reason
               ('gap', 'unreadable', 'bad_pixels', …) and a message naming the file or frame.
               rgb is then None.
    """

    index: int
    timestamp: float
    rgb: np.ndarray
    meta: dict = field(default_factory=dict)
    skip: tuple = None

    @property
    def ok(self):
        return self.skip is None


def skipped(index, timestamp, reason, message, meta=None):
    """The Frame for a position the source could not deliver."""
    return Frame(int(index), float(timestamp), None, dict(meta or {}), (reason, message))


class SkipLog:
    """Counted per-frame problems: a skipped frame, a missing number, a repaired pixel set.

    ``counts`` maps a reason ('unreadable', 'channels', 'size_change', 'bad_pixels', 'gap',
    'repaired_pixels', 'device_lost', …) to how often it happened; ``events`` keeps the last
    messages, each naming the file or frame and the cause.  Thread-safe enough for one writer
    and readers that only look (Counter updates are atomic under the GIL)."""

    def __init__(self, keep=500):
        self.counts = Counter()
        self.events = deque(maxlen=keep)

    def add(self, reason, message, n=1):
        self.counts[reason] += n
        self.events.append((reason, message))

    @property
    def skipped_frames(self):
        """Frames that were not delivered (gaps count once per missing number)."""
        return sum(v for k, v in self.counts.items() if k != "repaired_pixels")

    def summary(self):
        if not self.counts:
            return "no frames skipped"
        parts = ", ".join(f"{k}: {v}" for k, v in sorted(self.counts.items()))
        last = self.events[-1][1] if self.events else ""
        return f"{parts} (last: {last})"
