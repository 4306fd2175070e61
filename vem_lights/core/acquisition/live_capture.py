"""Live capture: ONE thread that reads a frame source, remaps and samples each frame, and feeds
one bounded drop-oldest queue, with one reconnect loop.

The thread never touches bpy (nor anything of Blender): the consumer — Blender's UI timer
or a headless loop — takes results with ``get_latest()``; if it is late, the oldest queued
ones are dropped and counted, so capture never stalls.  When the device is lost (the source
raises, or a device/stream ends) the thread closes it and reopens it with ``opener`` after a
delay that doubles up to ``max_delay``, for as long as it runs: unplugging and replugging a
camera resumes the session.  In the same thread, per frame: ``transform`` (a RemapTable's
apply, Frame → Frame) and ``process`` (rgb → result, e.g. the temporal pipeline's step; the
result goes to ``frame.meta['result']``), so the consumer gets finished lights.

A recording (``pace=True``) plays at its own timestamps (paced_source.PacedSource; frames that
processing made late by more than a frame are dropped and counted, so the stream stays on time)
and, with ``loop=True``, starts again when it ends without a reconnect; without loop its end
is the state 'ended'.

A source may yield None when no frame came within its own timeout (a heartbeat), so stop()
never waits on a stalled device longer than that.

Timestamps: frame.timestamp = (host time the connection — or the loop's pass — began, since
start()) + the source's own timestamp, so they keep increasing across reconnects and loops; the
source's value is in meta['source_timestamp'], the host clock when the frame left the source
in meta['host_time'] (latency = now − host_time).
"""
import threading
import time

from .drop_queue import DropOldestQueue
from .frame import SkipLog
from .paced_source import PacedSource

STATES = ("stopped", "connecting", "running", "reconnecting", "ended")


class LiveCapture:
    """Capture thread around ``opener()`` (a callable returning a frame source: an iterable of
    Frame with close()).  Use as a context manager or call start()/stop()."""

    def __init__(self, opener, queue_size=2, reconnect_delay=0.25, max_delay=4.0, transform=None,
                 reconnect=True, clock=time.monotonic, name="live", process=None, pace=False, loop=False):
        self.opener, self.transform, self.reconnect = opener, transform, reconnect
        self.process, self.pace, self.loop = process, bool(pace), bool(loop)
        self.queue = DropOldestQueue(queue_size)
        self.reconnect_delay, self.max_delay = float(reconnect_delay), float(max_delay)
        self.clock, self.name = clock, name
        self.skips = SkipLog()
        self.state = "stopped"           # one of STATES
        self.connections = 0
        self.frames_captured = 0
        self.bad_frames = 0
        self.late = 0                    # recording frames dropped to stay on time
        self.loops = 0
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

    def status(self):
        """One line for the user: the state, and why when it is not running."""
        if self.state in ("reconnecting", "ended") and self.last_error:
            return f"{self.state}: {self.last_error}"
        return self.state

    def stats(self):
        return {"state": self.state, "captured": self.frames_captured, "dropped": self.dropped,
                "late": self.late, "bad_frames": self.bad_frames, "loops": self.loops,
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
        """Stop the thread and close the source; True when the thread has ended."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
        alive = self.is_alive()
        self.state = "stopped"
        return not alive

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def is_alive(self):
        return self._thread is not None and self._thread.is_alive()

    # -- capture thread ------------------------------------------------------------------
    def _deliver(self, frame, offset):
        """Timestamp, transform, process and queue one frame; False for a frame not queued."""
        frame.meta["source_timestamp"] = frame.timestamp
        frame.meta["connection"] = self.connections
        frame.meta.setdefault("host_time", self.clock())
        frame.timestamp = offset + frame.timestamp
        if frame.skip is not None:
            self.bad_frames += 1
            self.skips.add(frame.skip[0], frame.skip[1])
            return False
        try:
            if self.transform is not None:
                frame = self.transform(frame)
            if self.process is not None:
                frame.meta["result"] = self.process(frame.rgb)
        except ValueError as e:          # a bad frame: count it, keep the session
            self.bad_frames += 1
            self.skips.add("bad_frame", f"{self.name}: frame {frame.index}: {e}")
            return False
        self.frames_captured += 1
        self.queue.put(frame)
        return True

    def _play(self, src):
        """Deliver the source's frames; returns how it ended: 'stopped', 'ended' or 'lost'."""
        offset = self.clock() - self._t_start
        last_ts = 0.0
        period = 1.0 / (getattr(src, "fps", None) or 25.0)
        due = None                       # clock time at which this pass's timestamp 0 is due
        while True:
            frames = PacedSource(src, clock=self.clock, max_late_s=period, on_late=self._count_late,
                                 start_at=due) if self.pace else src
            for frame in frames:
                if self._stop.is_set():
                    return "stopped"
                if frame is None:        # a source's heartbeat: no frame yet, but alive
                    continue
                last_ts = frame.timestamp
                self._deliver(frame, offset)
            if self._stop.is_set():
                return "stopped"
            if not self.loop:
                return "ended"
            self.loops += 1
            offset += last_ts + period   # the next pass follows the last frame by one period
            due = (self._t_start + offset) if self.pace else None

    def _count_late(self, frame):
        self.late += 1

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
            self.last_error = None
            delay = self.reconnect_delay
            try:
                how = self._play(src)
                if how == "ended" and not self.pace:
                    # A device or stream that ends is a lost device; a recording just ended.
                    self.last_error = f"{self.name}: stream ended"
                    self.skips.add("device_lost", self.last_error)
            except Exception as e:
                how = "lost"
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
            if (how == "ended" and self.pace) or not self.reconnect:
                if how == "ended" and self.pace:
                    self.last_error = f"{self.name}: the recording ended (loop is off)"
                self.state = "ended"
                return
            self.state = "reconnecting"
            self._stop.wait(delay)
        self.state = "stopped"
