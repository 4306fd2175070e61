"""Live capture: a thread that reads a frame source and feeds a bounded drop-oldest queue.

The thread never touches bpy (nor anything of Blender): the consumer — Blender's UI timer
or a headless loop — takes frames with ``get_latest()``; if it is late, the oldest queued
frames are dropped and counted, so capture never stalls.  When the device is lost (the source
raises, or ends) the thread closes it and reopens it with ``opener`` after a delay that
doubles up to ``max_delay``, for as long as it runs: unplugging and replugging a camera
resumes the session.  ``transform`` (e.g. a RemapTable's apply) runs in the capture thread,
so the consumer gets sampler-ready maps.

Timestamps: frame.timestamp = (host time the connection opened, since start()) + the
source's own timestamp, so they keep increasing across reconnects; the source's value is in
meta['source_timestamp'].
"""
import threading
import time

from .drop_queue import DropOldestQueue
from .frame import SkipLog


class LiveCapture:
    """Capture thread around ``opener()`` (a callable returning a frame source: an iterable of
    Frame with close()).  Use as a context manager or call start()/stop()."""

    def __init__(self, opener, queue_size=2, reconnect_delay=0.25, max_delay=4.0, transform=None,
                 reconnect=True, clock=time.monotonic, name="live"):
        self.opener, self.transform, self.reconnect = opener, transform, reconnect
        self.queue = DropOldestQueue(queue_size)
        self.reconnect_delay, self.max_delay = float(reconnect_delay), float(max_delay)
        self.clock, self.name = clock, name
        self.skips = SkipLog()
        self.state = "stopped"           # stopped | connecting | running | reconnecting | ended
        self.connections = 0
        self.frames_captured = 0
        self.last_error = None
        self._stop = threading.Event()
        self._thread = None
        self._t_start = None

    # -- consumer side -------------------------------------------------------------------
    @property
    def dropped(self):
        """Frames dropped because the consumer was late."""
        return self.queue.dropped

    @property
    def reconnects(self):
        return max(0, self.connections - 1)

    def get(self, timeout=None):
        return self.queue.get(timeout)

    def get_latest(self, timeout=None):
        return self.queue.get_latest(timeout)

    def stats(self):
        return {"state": self.state, "captured": self.frames_captured, "dropped": self.dropped,
                "connections": self.connections, "reconnects": self.reconnects,
                "open_failures": self.skips.counts.get("open_failed", 0),
                "device_lost": self.skips.counts.get("device_lost", 0),
                "last_error": self.last_error}

    # -- lifecycle -----------------------------------------------------------------------
    def start(self):
        if self._thread is not None and self._thread.is_alive():
            return self
        self._stop.clear()
        self._t_start = self.clock()
        self._thread = threading.Thread(target=self._run, name=f"vem-{self.name}", daemon=True)
        self.state = "connecting"
        self._thread.start()
        return self

    def stop(self, timeout=5.0):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
        self.state = "stopped"

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def is_alive(self):
        return self._thread is not None and self._thread.is_alive()

    # -- capture thread ------------------------------------------------------------------
    def _run(self):
        delay = self.reconnect_delay
        while not self._stop.is_set():
            try:
                src = self.opener()
            except Exception as e:
                self.last_error = f"{self.name}: open failed: {e}"
                self.skips.add("open_failed", self.last_error)
                self.state = "reconnecting"
                self._stop.wait(delay)
                delay = min(self.max_delay, delay * 2.0)
                continue
            self.connections += 1
            self.state = "running"
            delay = self.reconnect_delay
            offset = self.clock() - self._t_start
            try:
                for frame in src:
                    if self._stop.is_set():
                        break
                    frame.meta["source_timestamp"] = frame.timestamp
                    frame.meta["connection"] = self.connections
                    frame.timestamp = offset + frame.timestamp
                    if self.transform is not None:
                        frame = self.transform(frame)
                    self.frames_captured += 1
                    self.queue.put(frame)
                else:
                    if not self._stop.is_set():
                        self.last_error = f"{self.name}: stream ended"
                        self.skips.add("device_lost", self.last_error)
            except Exception as e:
                self.last_error = f"{self.name}: {e}"
                self.skips.add("device_lost", self.last_error)
            finally:
                close = getattr(src, "close", None)
                if close is not None:
                    try:
                        close()
                    except Exception:
                        pass
            if self._stop.is_set():
                break
            if not self.reconnect:
                self.state = "ended"
                return
            self.state = "reconnecting"
            self._stop.wait(delay)
        self.state = "stopped"
