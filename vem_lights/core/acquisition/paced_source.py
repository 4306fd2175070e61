"""A recorded source played back at real time, as if it were a live device.

Used to rehearse a live session from a recording, and to test live capture: frames are
released at their own timestamps on the wall clock (skipped frames pass at once), and if
``watch_path`` disappears (a device node unplugged, a recording unmounted) the source raises
SourceError('device lost') mid-stream, like a camera does.  With ``max_late_s``, a frame the
consumer made later than that is dropped (``on_late(frame)``) so playback stays on time.
"""
import os
import time

from ..errors import SourceError


class PacedSource:
    """Wrap a frame source (iterable of Frame with close()) and release frames in real time."""

    def __init__(self, inner, watch_path=None, speed=1.0, clock=time.monotonic, sleep=time.sleep,
                 max_late_s=None, on_late=None, start_at=None):
        """start_at: the clock time at which timestamp 0 is due (default: the first frame is
        released at once); a looping player sets it so a new pass follows the last one on time."""
        self.inner, self.watch_path, self.speed = inner, watch_path, float(speed)
        self.clock, self.sleep = clock, sleep
        self.max_late_s, self.on_late, self.start_at = max_late_s, on_late, start_at
        self.skips = getattr(inner, "skips", None)
        self.fps = getattr(inner, "fps", None)

    def _check(self, index):
        if self.watch_path is not None and not os.path.exists(self.watch_path):
            raise SourceError(f"{self.watch_path}: device lost (disappeared before frame {index})")

    def __iter__(self):
        t0 = self.start_at
        self._check(0)
        frames = self.inner.frames() if hasattr(self.inner, "frames") else self.inner
        for frame in frames:
            if frame is None:
                yield None
                continue
            self._check(frame.index)
            if t0 is None:
                t0 = self.clock() - frame.timestamp / self.speed
            wait = t0 + frame.timestamp / self.speed - self.clock()
            if wait > 0:
                self.sleep(wait)
            elif self.max_late_s is not None and -wait > self.max_late_s and frame.skip is None:
                if self.on_late is not None:
                    self.on_late(frame)
                continue
            frame.meta["host_time"] = self.clock()   # a replayed frame is "captured" when released
            yield frame

    def close(self):
        close = getattr(self.inner, "close", None)
        if close is not None:
            close()
