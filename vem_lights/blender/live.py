"""Live mode: a Blender timer drains the live worker (core/live.py) and sets the lamp pool.

Only the main thread touches bpy: the worker thread captures and samples, the timer
(``bpy.app.timers``, ~60 Hz) takes the newest lights, writes the lamps and the panel's
fps/latency/status. With VEM Preview's Frame Budget on, the sampled N follows the lights the
viewport preview can draw at its target fps (preview_budget_for). Stopping (operator,
unregister, file load) stops the worker and closes the device on every path; a lost device
shows as status ``lost`` while the worker reconnects, and the lamps keep their last values.
"""
import time

import bpy

from ..core.pipeline import live_worker as core_live
from . import lamp_pool

TICK_S = 1.0 / 60.0
_session = None


class LiveSession:
    def __init__(self, scene_name, worker, s):
        self.scene_name = scene_name
        self.worker = worker
        self.s = s
        self.shown = 0
        self.t_start = time.monotonic()
        self.fps_window = []
        self.latency_ms = 0.0

    def tick(self):
        """One timer step; returns False when the session must end (scene gone)."""
        scene = bpy.data.scenes.get(self.scene_name)
        if scene is None:
            return False
        item = self.worker.latest()
        p = scene.vem_lights
        now = time.monotonic()
        if item is not None:
            index, t_cap, lights, _ = item
            lamp_pool.apply_lights(scene, lights, self.s.intensity_scale, self.s.rotation_offset,
                                   self.s.shadow_count)
            self.shown += 1
            self.latency_ms = (time.monotonic() - t_cap) * 1e3
            self.fps_window.append(now)
        self.fps_window = [t for t in self.fps_window if now - t <= 1.0]
        fps = len(self.fps_window) / min(1.0, max(now - self.t_start, 1e-3))
        status = self.worker.state
        if self.worker.error:
            status += f": {self.worker.error}"
        # Only write what changed: every write redraws the panel.
        if abs(p.live_fps - fps) > 0.05:
            p.live_fps = fps
        if abs(p.live_latency_ms - self.latency_ms) > 0.05:
            p.live_latency_ms = self.latency_ms
        if p.live_status != status:
            p.live_status = status
        return True


def _timer():
    global _session
    if _session is None:
        return None
    try:
        alive = _session.tick()
    except Exception as exc:   # never leave a timer raising every tick: stop cleanly instead
        print(f"VEM Lights live mode stopped: {exc}")
        alive = False
    if not alive:
        stop()
        return None
    return TICK_S


def running():
    return _session is not None


def preview_budget_for(scene):
    """The viewport preview's frame stats when the scene renders with VEM Preview and its Frame
    Budget is on (the sampled N then follows what the preview can draw), else None."""
    p = getattr(scene, "vem_preview", None)
    if scene.render.engine != "VEM_PREVIEW" or p is None or not p.frame_budget:
        return None
    from ..core.preview.frame_budget import stats_for, stats_key

    return stats_for(stats_key(scene.name, "viewport"))


def start(scene, open_capture, s, pipeline_step=None):
    """Start live mode on ``scene`` with a capture factory (core/live.py protocol)."""
    global _session
    stop()
    if pipeline_step is None:
        from ..core.pipeline.build import make_temporal

        # the one pipeline every entry point runs, its N within what the preview can draw
        pipeline_step = make_temporal(s, preview_budget=preview_budget_for(scene)).step
    lamp_pool.clear_animation(scene)
    worker = core_live.LiveWorker(open_capture, pipeline_step)
    _session = LiveSession(scene.name, worker, s)
    worker.start()
    scene.vem_lights.live_running = True
    scene.vem_lights.live_status = "starting"
    if not bpy.app.timers.is_registered(_timer):
        bpy.app.timers.register(_timer, first_interval=TICK_S)
    return _session


def stop():
    """Stop the session (worker joined, device closed, timer gone). Safe to call any time."""
    global _session
    sess, _session = _session, None
    if bpy.app.timers.is_registered(_timer):
        bpy.app.timers.unregister(_timer)
    if sess is None:
        return False
    sess.worker.stop()
    scene = bpy.data.scenes.get(sess.scene_name)
    if scene is not None and hasattr(scene, "vem_lights"):
        scene.vem_lights.live_running = False
        scene.vem_lights.live_status = "stopped"
    return True


def open_capture_for(s):
    """The capture factory for the settings' live source. With core/acquisition: its
    LiveCapture thread around open_source(Path) — a camera index, /dev/video*, a stream URL or
    a video file — and a recording (sequence/image) replayed in real time (PacedSource) as a
    rehearsal device. Without it: the recording replayed by core/live.SequenceCapture."""
    from ..core.pipeline import recording as pipeline

    if not s.source_path:
        raise ValueError("live mode needs a device (index, /dev/video0, URL) or a recording to replay (Path)")
    try:
        from ..core.acquisition.live_capture import LiveCapture
        from ..core.acquisition.open_source import VIDEO_EXTS, open_source
        from ..core.acquisition.paced_source import PacedSource
    except ImportError:
        LiveCapture = None
    spec = s.source_path
    if LiveCapture is not None:
        import os

        is_device = spec.isdigit() or spec.startswith("/dev/") or "://" in spec or \
            os.path.splitext(spec)[1].lower() in VIDEO_EXTS

        def opener():
            if is_device:
                return open_source(int(spec) if spec.isdigit() else spec)
            return PacedSource(open_source(spec, fps=s.source_fps))
        return lambda: core_live.LiveCaptureAdapter(LiveCapture(opener, name="probe"))
    files = pipeline.expand_sequence(spec)
    src = pipeline.ImageSequenceSource(files, s.source_fps, s.projection)
    return lambda: core_live.SequenceCapture(src)


@bpy.app.handlers.persistent
def _on_load_pre(*_args):
    stop()


HANDLERS = ((bpy.app.handlers.load_pre, _on_load_pre),)
TIMERS = (_timer,)
