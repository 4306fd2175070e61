"""Ctrl-C and SIGTERM (what ``kill``, a scheduler or a closing terminal send) for a long verb.

The first one only asks to stop: the verb stops at its next safe point (a bake after the frame
being sampled), so its checkpoint holds a consistent state and the same command resumes it.
Until the verb reaches its work loop nothing is interrupted at all: a KeyboardInterrupt raised
inside Blender's start-up (``import bpy``, add-on registration) can leave it half initialised or
crash it. A second Ctrl-C interrupts at once.
"""
import signal

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class GracefulStop:
    """``with GracefulStop() as stop:`` … ``stop.job = job`` (anything with ``cancel()``) …
    ``stop.requested`` / ``stop.exit_code`` (128 + the signal: 130 Ctrl-C, 143 SIGTERM)."""

    def __init__(self):
        self.signum = None
        self.job = None
        self._old = {}

    def __enter__(self):
        for s in SIGNALS:
            self._old[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        return False

    def _handle(self, signum, frame):
        if self.signum is None:
            signal.signal(signal.SIGINT, signal.default_int_handler)   # a second Ctrl-C: at once
        self.signum = signum
        if self.job is not None:
            self.job.cancel()

    @property
    def requested(self):
        return self.signum is not None

    @property
    def exit_code(self):
        return 128 + int(self.signum or signal.SIGINT)

    @property
    def name(self):
        return "Ctrl-C" if self.signum in (None, signal.SIGINT) else signal.Signals(self.signum).name
