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



def drivers_variant(scene, fr):
    from vem_lights.core.rig import sun_params as sp

    have = lamp_pool.lamps(scene)
    n = len(have)
    holder = bpy.data.objects.new("VEM Driver Holder", None)
    scene.collection.objects.link(holder)
    names = ("t", "p", "e", "r", "g", "b", "a")
    for k in names:
        holder[k] = [0.0] * n

    def drv(idb, path, index, prop, j):
        fc = idb.driver_add(path, index) if index >= 0 else idb.driver_add(path)
        fc.driver.type = "AVERAGE"
        v = fc.driver.variables.new()
        v.targets[0].id = holder
        v.targets[0].data_path = f'["{prop}"][{j}]'

    for j in range(n):
        o = have[j]
        drv(o, "rotation_euler", 1, "t", j)
        drv(o, "rotation_euler", 2, "p", j)
        drv(o.data, "energy", -1, "e", j)
        drv(o.data, "angle", -1, "a", j)
        for c, ch in enumerate("rgb"):
            drv(o.data, "color", c, ch, j)
    bpy.context.view_layer.update()

    def apply(scene_, lights):
        p = sp.sun_params(lights)
        holder["t"], holder["p"], holder["e"] = p.euler[:, 1], p.euler[:, 2], p.energy
        holder["r"], holder["g"], holder["b"] = p.color[:, 0], p.color[:, 1], p.color[:, 2]
        holder["a"] = p.angle
        holder.update_tag()

    timed(apply, fr[:5], True)
    u, e = [], []
    for lights in fr:
        a, b = timed(apply, [lights], True)
        u.append(a)
        e.append(b)
    dg = bpy.context.evaluated_depsgraph_get()
    ev = [have[j].evaluated_get(dg) for j in range(n)]
    got = np.array([ob.data.energy for ob in ev])
    ok = bool(np.allclose(got, sp.sun_params(fr[-1]).energy, rtol=1e-5))
    for j in range(n):
        have[j].driver_remove("rotation_euler")
        for path in ("energy", "angle", "color"):
            have[j].data.driver_remove(path)
    bpy.data.objects.remove(holder)
    return {"drivers.update_ms": float(np.median(u)), "drivers.eval_ms": float(np.median(e)),
            "drivers.evaluated_correct": ok}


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
    # For the record, the drivers variant (not used by the add-on): every lamp property driven
    # by an AVERAGE driver reading one holder object's array properties; a frame is 7 array
    # writes + one tag. Cheap in Python, but the depsgraph then evaluates 7 drivers per lamp.
    out.update(drivers_variant(scene, fr))
    # Baked playback: keyframes on every lamp, then frame_set per frame.
    from vem_lights.blender import keyframes
    from vem_lights.core.rig import arrays as rig_arrays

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
