"""Live mode without bpy: a worker thread turns captured maps into lights for the main thread.

Capture protocol (core/acquisition's live capture, or a fake in tests):
    read(timeout_s) → (rgb (H, W, 3) float32, capture_time) or None when no frame came in time;
                      raises errors.SourceError when the device is gone.
    close()
``capture_time`` is on the time.monotonic() clock, so latency = now − capture_time.
``QueueCapture`` adapts a capture thread's queue.Queue (items: (rgb, capture_time), or an
Exception instance that means the device went away).

``LiveWorker`` samples every frame in its own thread (numpy and the native core release the
GIL for the heavy parts) and keeps only the newest results in a short queue; the Blender timer
drains it with ``latest()`` on the main thread, which is the only thread that touches bpy.
When the device goes away the worker reports state ``lost`` and reopens it every
``reconnect_s`` seconds; ``stop()`` ends the thread and closes the capture on every path.
"""
import queue
import threading
import time

from ..errors import SourceError


class QueueCapture:
    """A capture fed through a queue by another thread."""

    def __init__(self, q):
        self.q = q

    def read(self, timeout_s=0.1):
        try:
            item = self.q.get(timeout=timeout_s)
        except queue.Empty:
            return None
        if isinstance(item, BaseException):
            raise SourceError(f"capture device lost: {item}")
        return item

    def close(self):
        pass


class LiveCaptureAdapter:
    """core/acquisition's LiveCapture (its own capture thread, drop-oldest queue, reconnects)
    seen through the capture protocol. It reconnects by itself, so ``read`` never raises; its
    ``state``/``last_error`` tell the worker when the device is gone. The capture time is the
    host clock when the frame left its queue (``meta['host_time']`` when the source gives one)."""

    def __init__(self, live_capture):
        self.cap = live_capture
        self.cap.start()

    @property
    def state(self):
        return self.cap.state

    @property
    def last_error(self):
        return self.cap.last_error or ""

    def read(self, timeout_s=0.1):
        frame = self.cap.get_latest(timeout_s)
        if frame is None:
            return None
        return frame.rgb, float(frame.meta.get("host_time", time.monotonic()))

    def close(self):
        self.cap.stop()


class LiveWorker:
    def __init__(self, open_capture, pipeline_step, maxsize=2, reconnect_s=1.0, read_timeout_s=0.1):
        """open_capture() → a capture (may raise SourceError: retried); pipeline_step(rgb) → Lights."""
        self.open_capture = open_capture
        self.pipeline_step = pipeline_step
        self.out = queue.Queue(maxsize=max(1, int(maxsize)))
        self.reconnect_s = float(reconnect_s)
        self.read_timeout_s = float(read_timeout_s)
        self.state = "stopped"
        self.error = ""
        self.frames_in = 0
        self.dropped = 0
        self.bad_frames = 0
        self._stop = threading.Event()
        self._thread = None

    def start(self):
        if self._thread is not None and self._thread.is_alive():
            return
        self._stop.clear()
        self.state = "starting"
        self._thread = threading.Thread(target=self._run, name="vem-live-worker", daemon=True)
        self._thread.start()

    def stop(self, timeout_s=2.0):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
        alive = self._thread is not None and self._thread.is_alive()
        self._thread = None
        self.state = "stopped"
        return not alive

    @property
    def running(self):
        return self._thread is not None and self._thread.is_alive()

    def latest(self):
        """Newest (index, capture_time, Lights, done_time) or None; older results are dropped."""
        item = None
        while True:
            try:
                item = self.out.get_nowait()
            except queue.Empty:
                return item

    def _put(self, item):
        while True:
            try:
                self.out.put_nowait(item)
                return
            except queue.Full:
                try:
                    self.out.get_nowait()
                    self.dropped += 1
                except queue.Empty:
                    pass

    def _run(self):
        cap = None
        index = 0
        try:
            while not self._stop.is_set():
                if cap is None:
                    try:
                        cap = self.open_capture()
                        self.state, self.error = "running", ""
                    except (SourceError, OSError) as exc:
                        self.state, self.error = "lost", str(exc)
                        self._stop.wait(self.reconnect_s)
                        continue
                try:
                    got = cap.read(self.read_timeout_s)
                except (SourceError, OSError) as exc:
                    self.state, self.error = "lost", str(exc)
                    _close(cap)
                    cap = None
                    self._stop.wait(self.reconnect_s)
                    continue
                st = getattr(cap, "state", None)
                if st in ("connecting", "reconnecting", "ended"):
                    self.state, self.error = "lost", getattr(cap, "last_error", "") or st
                elif got is not None and self.state != "running":
                    self.state, self.error = "running", ""
                if got is None:
                    continue
                rgb, t_cap = got
                self.frames_in += 1
                try:
                    lights = self.pipeline_step(rgb)
                except ValueError as exc:     # a bad frame: skip it, keep the session
                    self.bad_frames += 1
                    self.error = f"frame {index}: {exc}"
                    index += 1
                    continue
                self._put((index, t_cap, lights, time.monotonic()))
                index += 1
        finally:
            _close(cap)


def _close(cap):
    if cap is not None:
        try:
            cap.close()
        except Exception:   # closing a vanished device must not raise into the worker
            pass


class SequenceCapture:
    """A recording replayed as if it were a live device, at its frame rate, looping.
    For demos and tests; frames come from a sequence source (pipeline.py)."""

    def __init__(self, source, fps=None, loop=True):
        self.source = source
        self.fps = float(fps or source.fps)
        self.loop = loop
        self.i = 0
        self.t_next = time.monotonic()

    def read(self, timeout_s=0.1):
        now = time.monotonic()
        if self.t_next - now > timeout_s:
            time.sleep(timeout_s)
            return None
        time.sleep(max(0.0, self.t_next - now))
        if self.i >= len(self.source):
            if not self.loop:
                raise SourceError("end of the recording")
            self.i = 0
        rgb = self.source.read(self.i)
        self.i += 1
        t = time.monotonic()
        self.t_next += 1.0 / self.fps
        return rgb, t

    def close(self):
        pass
