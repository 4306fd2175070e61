"""Lamp-pool update cost: 256 Sun lamps set from one frame of lights, per frame.

Compares, in one run on the same scene: the naive per-property RNA loop, the bulk path
(foreach_set + one update_tag per ID, blender/lamp_pool.py) and, for the record, the cost of
the depsgraph evaluation that follows either (view_layer.update()), and the playback of a
baked rig (frame_set with keyframes; no Python per lamp). Prints medians and ratios.

    .venv/bin/python benchmarks/bench_lamp_pool.py [--lights 256] [--frames 200]
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from vem_lights.blender import lamp_pool  # noqa: E402
from vem_lights.core.lights import Lights  # noqa: E402


def frames(n, count, seed=1):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        out.append(Lights(np.arange(n), d, rng.uniform(0, 5, (n, 3)), rng.uniform(1e-3, 0.1, n)))
    return out


def timed(fn, fr, evaluate):
    scene = bpy.context.scene
    upd, ev = [], []
    for lights in fr:
        t0 = time.perf_counter()
        fn(scene, lights)
        t1 = time.perf_counter()
        if evaluate:
            bpy.context.view_layer.update()
        t2 = time.perf_counter()
        upd.append(t1 - t0)
        ev.append(t2 - t1)
    return float(np.median(upd) * 1e3), float(np.median(ev) * 1e3)



def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lights", type=int, default=256)
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--json", help="write the figures here")
    a = ap.parse_args()
    fr = frames(a.lights, a.frames)
    scene = bpy.context.scene
    lamp_pool.ensure(scene, range(a.lights))
    bpy.context.view_layer.update()
    out = {"lights": a.lights, "frames": a.frames, "target_update_ms": 1.0}
    paths = (("naive", lamp_pool.apply_lights_naive), ("bulk", lamp_pool.apply_lights))
    for config in ("with_point_light", "suns_only"):
        if config == "suns_only":   # the default scene's Point light stops angle going through foreach_set
            for l in [l for l in bpy.data.lights if l.type != "SUN"]:
                bpy.data.lights.remove(l)
        for _, fn in paths:   # warm-up
            timed(fn, fr[:5], True)
        res = {name: ([], []) for name, _ in paths}
        for lights in fr:     # interleaved per frame: load on the shared machine hits both alike
            for name, fn in paths:
                u, e = timed(fn, [lights], True)
                res[name][0].append(u)
                res[name][1].append(e)
        for name, (u, e) in res.items():
            out[f"{config}.{name}_update_ms"] = float(np.median(u))
            out[f"{config}.{name}_eval_ms"] = float(np.median(e))
        out[f"{config}.ratio_naive_over_bulk"] = out[f"{config}.naive_update_ms"] / out[f"{config}.bulk_update_ms"]
        # Correctness of the bulk path against the naive one on the last frame.
        lamp_pool.apply_lights(scene, fr[-1])
        pb = lamp_pool.read_params(scene)
        lamp_pool.apply_lights_naive(scene, fr[-1])
        pn = lamp_pool.read_params(scene)
        out[f"{config}.bulk_equals_naive"] = bool(all(np.allclose(getattr(pb, k), getattr(pn, k), atol=1e-6)
                                                      for k in ("euler", "energy", "color", "angle")))
    # Baked playback: keyframes on every lamp, then frame_set per frame.
    from vem_lights.blender import keyframes
    from vem_lights.core import rig_arrays

    arr = rig_arrays.from_frames([(i, i / 25.0, l) for i, l in enumerate(fr)], fps=25.0)
    scene.render.fps, scene.render.fps_base = 25, 1.0
    keyframes.bake_arrays(scene, arr, frame_start=1)
    ts = []
    for f in range(1, len(fr)):
        t0 = time.perf_counter()
        scene.frame_set(f)
        ts.append(time.perf_counter() - t0)
    out["baked_frame_set_ms"] = float(np.median(ts) * 1e3)
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
