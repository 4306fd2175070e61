"""Live mode without bpy: what the add-on's timer reads — one acquisition LiveCapture thread
that opens the probe, remaps and samples each frame and keeps the newest results in one bounded
queue (core/acquisition/live_capture.py).

``live_source(s, allow_network)`` says how the Settings' Path is played: a camera index,
/dev/video* or a stream URL is a device (reconnected when lost); a video file, sequence or image
is a recording, replayed at its own timestamps (looped with ``s.live_loop``). A stream URL
needs ``allow_network`` (Blender: bpy.app.online_access; the manifest declares why).
``open_live(s, step, …)`` returns the started-on-demand LiveCapture whose queue holds Frames
with ``meta['result']`` = step(rgb) (the lights) and ``meta['host_time']`` (for latency); the
lights carry the map they describe, the input the filter's delay back (map_ring.py:
``meta['map']``, ``meta['map_frame']``), for the world image and the preview's background.
"""
from ..acquisition.live_capture import LiveCapture
from ..acquisition.open_source import is_live_device, is_network
from ..errors import SourceError
from .map_ring import MapMatchedStep


def live_source(s, allow_network=False):
    """(opener, is_recording) for the Settings' live Path; raises before anything starts when
    the Path is missing, a stream is not allowed, or a recording cannot be opened."""
    from .build import make_source

    spec = s.source_path
    if not spec:
        raise ValueError("live mode needs a device (index, /dev/video0, URL) or a recording to replay (Path)")
    if is_network(spec) and not allow_network:
        raise SourceError(f"{spec}: a network stream, and online access is off; allow it (Blender: "
                          "Preferences > System > Network > Allow Online Access) to connect")

    def opener():
        return make_source(s, allow_network=allow_network)
    recording = not is_live_device(spec)
    if recording:
        # A file is there or not: a missing or unreadable recording is the user's to fix, named
        # now, not retried for ever as if it were a camera unplugged for a moment.
        src = opener()
        close = getattr(src, "close", None)
        if close is not None:
            close()
    return opener, recording


def make_step(s, preview_budget=None):
    """rgb → Lights for live frames: the one pipeline every entry point runs (build.make_temporal),
    its N within what the preview can draw."""
    from .build import make_temporal

    return make_temporal(s, preview_budget=preview_budget).step


def open_live(s, step, allow_network=False, opener=None, recording=None, queue_size=2,
              reconnect_delay=0.25):
    """The LiveCapture for the Settings (not started). ``opener``/``recording`` override the
    Path (tests, rehearsal rigs)."""
    if not isinstance(step, MapMatchedStep):
        owner = getattr(step, "__self__", step)    # a TemporalSampler's bound step states its delay
        step = MapMatchedStep(step, getattr(owner, "delay_frames", 0.0))
    if opener is None:
        opener, recording = live_source(s, allow_network)
    return LiveCapture(opener, queue_size=queue_size, reconnect_delay=reconnect_delay, name="probe",
                       process=step, pace=bool(recording), loop=bool(recording and s.live_loop))
