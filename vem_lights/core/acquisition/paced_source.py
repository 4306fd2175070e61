"""A recorded source played back at real time, as if it were a live device.

Used to rehearse a live session from a recording, and to test live capture: frames are
released at their own timestamps on the wall clock, and if ``watch_path`` disappears (a
device node unplugged, a recording unmounted) the source raises SourceError('device lost')
mid-stream, like a camera does.
"""
import os
import time

from ..errors import SourceError


class PacedSource:
    """Wrap a frame source (iterable of Frame with close()) and release frames in real time."""

    def __init__(self, inner, watch_path=None, speed=1.0, clock=time.monotonic, sleep=time.sleep):
        self.inner, self.watch_path, self.speed = inner, watch_path, float(speed)
        self.clock, self.sleep = clock, sleep
        self.skips = getattr(inner, "skips", None)

    def _check(self, index):
        if self.watch_path is not None and not os.path.exists(self.watch_path):
            raise SourceError(f"{self.watch_path}: device lost (disappeared before frame {index})")

    def __iter__(self):
        t0 = None
        self._check(0)
        for frame in self.inner:
            self._check(frame.index)
            if t0 is None:
                t0 = self.clock() - frame.timestamp / self.speed
            wait = t0 + frame.timestamp / self.speed - self.clock()
            if wait > 0:
                self.sleep(wait)
            yield frame

    def close(self):
        close = getattr(self.inner, "close", None)
        if close is not None:
            close()
