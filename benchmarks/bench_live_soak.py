"""Live soak: a 25 fps source paced at its timestamps through the add-on's live path, headless.

The add-on's own live code runs (blender/live.py: the one capture thread — pacing, sampling with
the default pipeline — and its timer, pumped here every 1/60 s as Blender's event loop would),
on a synthetic probe: a 256×128 lat-long pan of a bundled HDRI with a small sun added, 25 fps.
Reported: latency from frame capture (its release at its timestamp) to the lamps being set
(p50, p99, max), frames captured / shown / dropped, and resident memory over time (VmRSS every
10 s; "flat" = the last sample within 5 % of the first after warm-up). Phase 2 repeats it with
the source vanishing for ``--gone-s`` every ``--every-s`` seconds and coming back.

    .venv/bin/python benchmarks/bench_live_soak.py --minutes 30          # the full soak
    .venv/bin/python benchmarks/bench_live_soak.py --minutes 2 --every-s 30   # shortened
Not part of CI (it runs for as long as asked).
"""
import argparse
import json
import os
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from bench_eevee_shadows import cpu_line  # noqa: E402


def rss_mib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def make_maps(count=50):
    from vem_lights.core import paths
    from vem_lights.core.acquisition.open_source import read_image
    from vem_lights.core.envmap import box_downsample
    from vem_eval.sequences.map_ops import add_disc, rotate_azimuth

    base = box_downsample(read_image(paths.bundled_hdri("courtyard")), 4)     # 256×128
    return [add_disc(rotate_azimuth(base, 0.5 * i), (0.5, 0.3, 0.6), 2.0, [20.0, 19.0, 17.0]).astype(np.float32)
            for i in range(count)]


class Probe:
    """A 25 fps recording-like source; while ``gone`` is set it cannot be opened and a running
    pass ends with 'device lost', like an unplugged camera."""

    fps = 25.0

    def __init__(self, maps, gone):
        self.maps, self.gone = maps, gone

    def __call__(self):
        from vem_lights.core.errors import SourceError

        if self.gone.is_set():
            raise SourceError("probe unplugged")
        return self

    def frames(self, start=0):
        from vem_lights.core.acquisition.frame import Frame
        from vem_lights.core.errors import SourceError

        for i in range(start, 10 ** 9):
            if self.gone.is_set():
                raise SourceError("probe unplugged")
            yield Frame(i, i / self.fps, self.maps[i % len(self.maps)], {})

    def close(self):
        pass


def soak(seconds, maps, every_s=None, gone_s=5.0):
    import bpy

    from vem_lights.blender import lamp_pool, live, settings

    sc = bpy.context.scene
    gone = threading.Event()
    latencies, shown = [], 0
    orig = lamp_pool.apply_lights

    def spy(*a, **k):
        out = orig(*a, **k)
        f = spy.frame
        if f is not None:
            latencies.append(time.monotonic() - f.meta["host_time"])
        return out
    spy.frame = None
    lamp_pool.apply_lights = spy
    sess_get = None
    live.start(sc, settings.from_scene(sc), opener=Probe(maps, gone), recording=True, reconnect_delay=0.25)
    cap = live._session.capture
    # Record which frame the timer applies (the spy sees the lights, this sees the frame).
    sess_get = cap.get_latest

    def get_latest(timeout=None):
        f = sess_get(timeout)
        spy.frame = f
        return f
    cap.get_latest = get_latest
    t0 = time.monotonic()
    mem, statuses = [(0.0, rss_mib())], {}
    next_mem, next_gone = 10.0, every_s
    while True:
        now = time.monotonic() - t0
        if now >= seconds:
            break
        live._timer()
        st = sc.vem_lights.live_status.split(":")[0]
        statuses[st] = statuses.get(st, 0) + 1
        if now >= next_mem:
            mem.append((now, rss_mib()))
            next_mem += 10.0
        if every_s and now >= next_gone:
            gone.set()
            if now >= next_gone + gone_s:
                gone.clear()
                next_gone += every_s
        time.sleep(1 / 60)
    stats = cap.stats()
    live.stop()
    lamp_pool.apply_lights = orig
    lat = np.array(latencies) * 1e3
    warm = [m for t, m in mem if t >= 20.0] or [mem[-1][1]]
    return {"seconds": seconds, "captured": stats["captured"], "shown": len(latencies),
            "dropped_queue": stats["dropped"], "late": stats["late"], "reconnects": stats["reconnects"],
            "device_lost": stats["device_lost"],
            "latency_ms": {"p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99)),
                           "max": float(lat.max())} if len(lat) else None,
            "rss_mib": [(round(t), round(m, 1)) for t, m in mem],
            "rss_drift": float(warm[-1] / warm[0] - 1.0), "statuses": statuses}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--every-s", type=float, default=60.0, help="phase 2: the source vanishes this often")
    ap.add_argument("--gone-s", type=float, default=5.0, help="phase 2: for this long")
    ap.add_argument("--json")
    a = ap.parse_args()
    import bpy  # noqa: F401

    import vem_lights

    vem_lights.register()
    print(f"CPU: {cpu_line()}; live soak {a.minutes:g} min per phase, 25 fps probe 256×128, default pipeline")
    maps = make_maps()
    out = {"cpu": cpu_line(), "args": vars(a)}
    for phase, every in (("steady", None), ("vanishing", a.every_s)):
        r = soak(a.minutes * 60.0, maps, every, a.gone_s)
        out[phase] = r
        lat = r["latency_ms"]
        print(f"{phase}: captured {r['captured']}, shown {r['shown']}, dropped in queue {r['dropped_queue']}, "
              f"late {r['late']}, reconnects {r['reconnects']}; latency p50 {lat['p50']:.1f} ms, "
              f"p99 {lat['p99']:.1f} ms, max {lat['max']:.1f} ms; RSS {r['rss_mib'][0][1]} → {r['rss_mib'][-1][1]} MiB "
              f"(drift after warm-up {r['rss_drift']:+.1%}); statuses {r['statuses']}", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
