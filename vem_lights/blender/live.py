"""Live mode: a Blender timer reads the live capture's queue (core/pipeline/live_worker.py) and
sets the lamp pool.

Only the main thread touches bpy: the capture thread captures, remaps and samples, the timer
(``bpy.app.timers``, ~60 Hz) takes the newest lights straight from its queue, writes the lamps
and the panel's fps/latency/status; with World Shows the Map, the world image gets the map those
lights describe (world_map.LiveWorld: the input the filter's delay back). With VEM Preview's Frame Budget on, the sampled N follows
the lights the viewport preview can draw at its target fps (preview_budget_for). Stopping
(operator, unregister, file load) stops the thread and closes the device on every path; a lost
device shows as status ``reconnecting: why`` while it reconnects, and the lamps keep their last
values. A recording used as the probe plays at its own timestamps (looped with Loop Recording).
A stream URL connects only with Blender's online access allowed. Nothing of a session is saved
in the .blend: ``live_running`` reads the session, the status fields are reset on load.
"""
import time

import bpy

from ..core.pipeline import live_worker
from . import lamp_pool, world_map

TICK_S = 1.0 / 60.0
_session = None


class LiveSession:
    def __init__(self, scene_name, capture, s):
        self.scene_name = scene_name
        self.capture = capture
        self.s = s
        self.shown = 0
        self.t_start = time.monotonic()
        self.fps_window = []
        self.latency_ms = 0.0
        self.world = world_map.LiveWorld(s.projection, s.rotation_offset) if s.world_map else None

    def tick(self):
        """One timer step; returns False when the session must end (scene gone)."""
        scene = bpy.data.scenes.get(self.scene_name)
        if scene is None:
            return False
        frame = self.capture.get_latest(0)
        p = scene.vem_lights
        now = time.monotonic()
        if frame is not None:
            lights = frame.meta["result"]
            lamp_pool.apply_lights(scene, lights, self.s.intensity_scale, self.s.rotation_offset,
                                   self.s.shadow_count)
            if self.world is not None:   # the map those lights describe (the filter's delay back)
                self.world.show(scene, lights.meta.get("map"), lights.meta.get("map_frame"))
            self.shown += 1
            self.latency_ms = (time.monotonic() - frame.meta["host_time"]) * 1e3
            self.fps_window.append(now)
        self.fps_window = [t for t in self.fps_window if now - t <= 1.0]
        fps = len(self.fps_window) / min(1.0, max(now - self.t_start, 1e-3))
        status = self.capture.status()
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


def running_on(scene_name):
    return _session is not None and _session.scene_name == scene_name


def preview_budget_for(scene):
    """The viewport preview's frame stats when the scene renders with VEM Preview and its Frame
    Budget is on (the sampled N then follows what the preview can draw), else None."""
    p = getattr(scene, "vem_preview", None)
    if scene.render.engine != "VEM_PREVIEW" or p is None or not p.frame_budget:
        return None
    from ..core.preview.frame_budget import stats_for, stats_key

    return stats_for(stats_key(scene.name, "viewport"))


def start(scene, s, pipeline_step=None, opener=None, recording=None, reconnect_delay=0.25):
    """Start live mode on ``scene`` for the Settings' Path (or ``opener``: a callable returning
    a frame source; ``recording``: play it at its timestamps). Raises ValueError/SourceError
    (a missing Path, a stream without online access) before anything starts."""
    global _session
    stop()
    if pipeline_step is None:
        pipeline_step = live_worker.make_step(s, preview_budget=preview_budget_for(scene))
    capture = live_worker.open_live(s, pipeline_step, allow_network=bool(bpy.app.online_access),
                                    opener=opener, recording=recording, reconnect_delay=reconnect_delay)
    lamp_pool.clear_animation(scene)
    _session = LiveSession(scene.name, capture, s)
    capture.start()
    scene.vem_lights.live_status = "starting"
    if not bpy.app.timers.is_registered(_timer):
        bpy.app.timers.register(_timer, first_interval=TICK_S)
    return _session


def stop():
    """Stop the session (thread joined, device closed, timer gone). Safe to call any time."""
    global _session
    sess, _session = _session, None
    if bpy.app.timers.is_registered(_timer):
        bpy.app.timers.unregister(_timer)
    if sess is None:
        return False
    sess.capture.stop()
    scene = bpy.data.scenes.get(sess.scene_name)
    if scene is not None and hasattr(scene, "vem_lights"):
        scene.vem_lights.live_status = "stopped"
    return True


@bpy.app.handlers.persistent
def _on_load_pre(*_args):
    stop()


@bpy.app.handlers.persistent
def _on_load_post(*_args):
    # A file saved while live ran holds the last status; none of it is true in this session.
    for scene in bpy.data.scenes:
        p = getattr(scene, "vem_lights", None)
        if p is not None:
            p.live_status, p.live_fps, p.live_latency_ms = "", 0.0, 0.0


HANDLERS = ((bpy.app.handlers.load_pre, _on_load_pre), (bpy.app.handlers.load_post, _on_load_post))
TIMERS = (_timer,)
