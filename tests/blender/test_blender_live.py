"""Live mode with a fake, queue-fed capture: frames reach the lamps through the timer on the
main thread, fps/latency/status are shown, the device going away and coming back is
survived, and stop (and unregister) leave no thread, timer or open device behind."""
from blender_helpers import run_blender
import pytest

pytestmark = pytest.mark.fault


def test_live_mode_with_fake_queue_device():
    res = run_blender("""
    import os, queue, tempfile, threading, time
    from vem_lights.blender import live, lamp_pool, settings
    from vem_lights.core.acquisition.frame import Frame
    from vem_lights.core.errors import SourceError
    from vem_lights.core.lights import Lights
    sc = bpy.context.scene
    q = queue.Queue()
    opened, closed = [], []
    fail_open = {"n": 0}
    class FakeDevice:
        # A device fed through a queue: a number is a frame, an exception the device going away.
        def __iter__(self):
            i = 0
            while True:
                try:
                    item = q.get(timeout=0.05)
                except queue.Empty:
                    yield None          # no frame yet: lets the capture thread see a stop
                    continue
                if isinstance(item, BaseException):
                    raise SourceError(f"capture device lost: {item}")
                v, t = item
                yield Frame(i, 0.04 * i, v, {"host_time": t})
                i += 1
        def close(self):
            closed.append(threading.current_thread().name)
    def open_capture():
        if fail_open["n"] > 0:
            fail_open["n"] -= 1
            raise SourceError("probe unplugged")
        opened.append(1)
        return FakeDevice()
    # The "map" is a scalar; the pipeline step turns it into one light of that power.
    def step(rgb):
        if rgb < 0:
            raise ValueError("corrupt frame")
        return Lights(np.array([0, 1]), np.array([[0, 0, 1.0], [1.0, 0, 0]]), np.full((2, 3), float(rgb)),
                      np.array([0.01, 0.01]))
    main = threading.current_thread()
    touched = []
    orig = lamp_pool.apply_lights
    def spy(*a, **k):
        touched.append(threading.current_thread() is main)
        return orig(*a, **k)
    lamp_pool.apply_lights = spy
    s = settings.from_scene(sc)
    live.start(sc, s, pipeline_step=step, opener=open_capture, reconnect_delay=0.05)
    worker = live._session.capture
    def pump(seconds):   # what Blender's event loop does with the registered timer
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            assert live._timer() is not None
            time.sleep(0.005)
    out = {}
    for v in (1.0, 2.0, 3.0):
        q.put((v, time.monotonic()))
    pump(0.3)
    out["energy_after_3"] = lamp_pool.read_params(sc).energy.tolist()
    out["status1"] = sc.vem_lights.live_status
    q.put((-1.0, time.monotonic()))          # a corrupt frame: skipped, session goes on
    q.put((5.0, time.monotonic() - 0.04))    # captured 40 ms ago
    pump(0.2)
    out["energy_after_bad"] = lamp_pool.read_params(sc).energy.tolist()
    out["latency_ms"] = sc.vem_lights.live_latency_ms
    out["bad_frames"] = worker.bad_frames
    # The device goes away (twice refuses to reopen), then comes back.
    fail_open["n"] = 2
    q.put(RuntimeError("USB disconnect"))
    pump(0.05)
    out["status_lost"] = sc.vem_lights.live_status
    out["energy_while_lost"] = lamp_pool.read_params(sc).energy.tolist()
    pump(0.4)
    for v in range(20):
        q.put((7.0, time.monotonic())); pump(0.01)
    pump(0.1)
    out["status_back"] = sc.vem_lights.live_status
    out["energy_back"] = lamp_pool.read_params(sc).energy.tolist()
    out["opened"] = len(opened)
    out["fps"] = sc.vem_lights.live_fps
    out["main_thread_only"] = all(touched) and len(touched) > 0
    th = worker._thread
    live.stop()
    out["stopped"] = [live.running(), th.is_alive(), bpy.app.timers.is_registered(live._timer),
                      sc.vem_lights.live_running, sc.vem_lights.live_status]
    out["closed"] = len(closed)
    # A .blend saved while live runs opens with live off and baking allowed.
    live.start(sc, s, pipeline_step=step, opener=open_capture)
    out["running_flag"] = sc.vem_lights.live_running
    path = os.path.join(tempfile.mkdtemp(), "live.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)
    live.stop()
    bpy.ops.wm.open_mainfile(filepath=path)
    sc = bpy.context.scene
    out["reopened"] = [sc.vem_lights.live_running, sc.vem_lights.live_status,
                       bpy.ops.vem.bake.poll()]
    # Unregister while running stops it too.
    live.start(sc, s, pipeline_step=step, opener=open_capture)
    th2 = live._session.capture._thread
    vem_lights.unregister()
    out["after_unregister"] = [th2.is_alive(), any(t.name == "vem-probe" and t.is_alive() for t in threading.enumerate())]
    done(out)
    """)
    # a Sun's Strength is the power times the cone factor of its angle (solid angle 0.01 sr)
    from vem_lights.core.rig import sun_params as sp

    k = float(sp.cone_factor(sp.sun_angle(0.01)))
    res = {key: ([v / k for v in val] if key.startswith("energy") else val) for key, val in res.items()}
    assert res["energy_after_3"] == pytest.approx([3.0, 3.0])
    assert res["status1"] == "running"
    assert res["energy_after_bad"] == pytest.approx([5.0, 5.0]) and res["bad_frames"] == 1
    assert 40.0 <= res["latency_ms"] < 1000.0
    assert res["status_lost"].startswith("reconnecting") and \
        ("USB disconnect" in res["status_lost"] or "probe unplugged" in res["status_lost"])
    assert res["energy_while_lost"] == pytest.approx([5.0, 5.0]), "lamps keep their last values while the device is gone"
    assert res["status_back"] == "running" and res["energy_back"] == pytest.approx([7.0, 7.0]) and res["opened"] == 2
    assert res["fps"] > 0 and res["main_thread_only"]
    assert res["stopped"] == [False, False, False, False, "stopped"] and res["closed"] >= 2
    assert res["running_flag"] is True and res["reopened"] == [False, "", True]
    assert res["after_unregister"] == [False, False]


def test_live_mode_reconnects_a_source_that_dies(tmp_path, bundled_maps):
    """The one capture thread behind the timer: a source that dies after 3 frames shows
    'reconnecting', reconnects and lights again; a stream URL is refused while online access
    is off, before anything connects."""
    res = run_blender("""
    import time, threading
    from vem_lights.blender import live, lamp_pool, settings
    from vem_lights.core.acquisition.frame import Frame
    from vem_lights.core.errors import SourceError
    sc = bpy.context.scene
    m = np.ones((16, 32, 3), np.float32)
    conn = {"n": 0}
    class Dev:
        def __iter__(self):
            conn["n"] += 1
            for i in range(3):
                time.sleep(0.02)
                yield Frame(i, i * 0.04, m * (conn["n"] + i))
            time.sleep(0.15)
            raise SourceError("camera unplugged")
        def close(self):
            pass
    s = settings.from_scene(sc); s.light_count = 4
    live.start(sc, s, opener=Dev, reconnect_delay=0.1)
    seen, statuses = [], set()
    t_end = time.monotonic() + 2.0
    while time.monotonic() < t_end:
        live._timer()
        statuses.add(sc.vem_lights.live_status.split(":")[0])
        p = lamp_pool.read_params(sc)
        if len(p):
            seen.append(round(float(p.energy.sum()), 3))
        time.sleep(0.01)
    live.stop()
    s.source_path = "rtsp://127.0.0.1:8554/probe"
    refused = ""
    try:
        live.start(sc, s)
    except SourceError as e:
        refused = str(e)
    done({"statuses": sorted(statuses), "levels": sorted(set(seen)), "conn": conn["n"],
          "threads": [t.name for t in threading.enumerate() if t.name.startswith("vem-")],
          "online": bpy.app.online_access, "refused": refused, "running": live.running()})
    """)
    assert "running" in res["statuses"] and "reconnecting" in res["statuses"]
    assert res["conn"] >= 2, "the capture reconnected"
    assert len(res["levels"]) >= 3, "lamps followed the frames across the reconnect"
    assert res["threads"] == [], "no capture thread left after stop"
    assert res["online"] is False
    assert "online access is off" in res["refused"] and "rtsp://127.0.0.1:8554/probe" in res["refused"]
    assert res["running"] is False
