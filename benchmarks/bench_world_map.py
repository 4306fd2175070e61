"""Live world image cost per lamp update (blender/world_map.py LiveWorld.show), 256×128 and
1024×512 maps, beside the lamp update of the same tick (64 lamps, lamp_pool.apply_lights).

Compared in one run, thread CPU time (time.thread_time), best of --repeats:
  show        what live mode runs: flipped copy into the kept RGBA buffer, pixels.foreach_set,
              image.update(), the generation counter
  fill / foreach_set / update     its parts alone (fill: OpenCV's RGB→RGBA + in-place flip)
  fill_numpy  the numpy reference of fill (a strided flipped copy)
  realloc     the same with a new RGBA array built per frame (np.dstack + flip), for the buffer's worth
  list        pixels[:] = a Python list (the slow, common way), fewer repeats
  ring        MapMatchedStep's own bookkeeping per step (the ring of delayed maps)

    .venv/bin/python benchmarks/bench_world_map.py [--repeats 30] [--json docs/benchmarks/world_map.json]
"""
import argparse
import json
import os
import platform
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def cpu():
    model, flags = platform.processor() or "unknown CPU", set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and model in ("", "unknown CPU", platform.processor()):
                    model = line.split(":", 1)[1].strip()
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    isa = [x for x in ("avx2", "avx512f") if x in flags]
    return f"{model}; {', '.join(isa) if isa else 'no avx2/avx512f'}; {os.cpu_count()} cores (shared)"


def best(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.thread_time()
        fn()
        ts.append(time.thread_time() - t)
    return min(ts) * 1e3


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--json")
    a = ap.parse_args()

    import bpy
    import numpy as np

    import vem_lights
    from vem_lights.blender import lamp_pool, world_map
    from vem_lights.core.lights import Lights
    from vem_lights.core.pipeline.map_ring import MapMatchedStep

    vem_lights.register()
    sc = bpy.context.scene
    rng = np.random.default_rng(1)
    d = rng.normal(size=(64, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    frames = [Lights(np.arange(64), d, rng.uniform(0, 5, (64, 3)), rng.uniform(1e-3, 0.1, 64)) for _ in range(2)]
    lamp_pool.apply_lights(sc, frames[0])
    k = [0]

    def lamps():
        k[0] ^= 1
        lamp_pool.apply_lights(sc, frames[k[0]])

    out = {"machine": cpu(), "python": platform.python_version(), "blender": bpy.app.version_string,
           "repeats": a.repeats, "lamps_64_ms": best(lamps, a.repeats), "sizes": {}}
    print(f"# bench_world_map: {out['machine']}, Blender {out['blender']}, thread CPU time, best of {a.repeats}")
    print(f"lamp update, 64 lamps: {out['lamps_64_ms']:.3f} ms")
    for w, h in ((256, 128), (1024, 512)):
        maps = [rng.uniform(0, 4, (h, w, 3)).astype(np.float32) for _ in range(2)]
        lw = world_map.LiveWorld()
        lw.show(sc, maps[0])
        img = bpy.data.images[world_map.LIVE_IMAGE]
        flat = lw.pixels.fill(maps[1])
        j = [0]

        def show():
            j[0] ^= 1
            lw.show(sc, maps[j[0]])

        def fill():
            j[0] ^= 1
            lw.pixels.fill(maps[j[0]])

        def realloc():
            j[0] ^= 1
            m = maps[j[0]]
            rgba = np.ascontiguousarray(np.dstack([m[::-1], np.ones((h, w, 1), np.float32)]))
            img.pixels.foreach_set(rgba.ravel())
            img.update()

        def as_list():
            img.pixels[:] = flat.tolist()
            img.update()

        tp_step = MapMatchedStep(lambda rgb: Lights(np.arange(1), d[:1], np.ones((1, 3)), np.ones(1),
                                                    meta={"delay_frames": 4.0}))
        base = lambda: Lights(np.arange(1), d[:1], np.ones((1, 3)), np.ones(1), meta={"delay_frames": 4.0})  # noqa: E731
        r = {"show_ms": best(show, a.repeats), "fill_ms": best(fill, a.repeats),
             "fill_numpy_ms": best(lambda: lw.pixels.fill(maps[0], use_cv2=False), a.repeats),
             "foreach_set_ms": best(lambda: img.pixels.foreach_set(flat), a.repeats),
             "update_ms": best(img.update, a.repeats), "realloc_ms": best(realloc, a.repeats),
             "list_ms": best(as_list, max(3, a.repeats // 10)),
             "ring_ms": best(lambda: tp_step(maps[0]), a.repeats) - best(base, a.repeats)}
        r["show_over_lamps"] = r["show_ms"] / out["lamps_64_ms"]
        r["fill_numpy_over_fill"] = r["fill_numpy_ms"] / r["fill_ms"]
        r["realloc_over_show"] = r["realloc_ms"] / r["show_ms"]
        r["list_over_show"] = r["list_ms"] / r["show_ms"]
        out["sizes"][f"{w}x{h}"] = r
        print(f"{w}×{h}: show {r['show_ms']:.3f} ms (fill {r['fill_ms']:.3f}, foreach_set {r['foreach_set_ms']:.3f}, "
              f"update {r['update_ms']:.3f}; numpy fill {r['fill_numpy_ms']:.3f} = {r['fill_numpy_over_fill']:.1f}×); "
              f"{r['show_over_lamps']:.2f}× the lamp update; per-frame "
              f"allocation {r['realloc_ms']:.3f} ms ({r['realloc_over_show']:.2f}×); Python list "
              f"{r['list_ms']:.1f} ms ({r['list_over_show']:.0f}×); ring {r['ring_ms'] * 1e3:.1f} µs", flush=True)
    if a.json:
        os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
