"""Bake cost: keyframing a whole recording onto the lamp pool, frame decoding excluded.

Default: 12,600 frames (10 min at 21 Hz) × 64 lights (target: ≤ 10 s). The lights are
made up (random, seeded) and stacked into RigArrays beforehand; the timed part is
blender/keyframes.bake_arrays (layered action, bulk keyframe API) and, separately, the atomic
.blend save. Prints the figures and checks a few evaluated frames against the input.

    .venv/bin/python benchmarks/bench_bake.py [--frames 12600] [--lights 64] [--fps 21]
"""
import argparse
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from vem_lights.blender import bake, keyframes, lamp_pool  # noqa: E402
from vem_lights.core.rig import arrays as rig_arrays, sun_params  # noqa: E402


def make_arrays(F, L, fps, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(F) / fps
    az = rng.uniform(0, 2 * np.pi, L)[None, :] + 0.05 * t[:, None]          # slow pan
    el = rng.uniform(0.05, 1.4, L)[None, :] + 0.0 * t[:, None]
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)
    rgb = rng.uniform(0.1, 3.0, (1, L, 3)) * (1 + 0.1 * np.sin(2 * np.pi * 2 * t))[:, None, None]
    solid = np.broadcast_to(rng.uniform(1e-3, 0.2, L), (F, L)).copy()
    return rig_arrays.RigArrays(np.arange(L), d, rgb, solid, np.ones((F, L), bool), np.arange(F), t,
                                np.zeros(F, bool), fps, 0.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=12600)
    ap.add_argument("--lights", type=int, default=64)
    ap.add_argument("--fps", type=float, default=21.0)
    ap.add_argument("--json")
    a = ap.parse_args()
    arr = make_arrays(a.frames, a.lights, a.fps)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 21, 1.0
    t0 = time.perf_counter()
    keyframes.bake_arrays(scene, arr, frame_start=1)
    t_bake = time.perf_counter() - t0
    act = bpy.data.actions[keyframes.ACTION]
    nkeys = sum(len(fc.keyframe_points) for cb in act.layers[0].strips[0].channelbags for fc in cb.fcurves)
    # Spot check: evaluated lamps at a few frames equal the input.
    err = 0.0
    for f in (0, a.frames // 3, a.frames - 1):
        scene.frame_set(f + 1)
        p = lamp_pool.read_params(scene)
        want = sun_params.direction_to_euler(arr.directions[f])
        d_got = sun_params.euler_to_direction(p.euler)
        err = max(err, float(np.abs(d_got - sun_params.euler_to_direction(want)).max()))
        e, _ = sun_params.split_rgb(arr.rgb[f])
        err = max(err, float(np.abs(p.energy - e).max() / e.max()))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bake.blend")
        t0 = time.perf_counter()
        bake.save_blend_atomic(path, compress=False)
        t_save = time.perf_counter() - t0
        size = os.path.getsize(path)
        t0 = time.perf_counter()
        bake.save_blend_atomic(path, compress=True)
        t_save_z = time.perf_counter() - t0
        size_z = os.path.getsize(path)
    out = {"frames": a.frames, "lights": a.lights, "keys": nkeys, "bake_s": t_bake, "target_s": 10.0,
           "meets_target": t_bake <= 10.0, "keys_per_s": nkeys / t_bake, "save_blend_s": t_save,
           "blend_mb": size / 1e6, "save_blend_compressed_s": t_save_z, "blend_compressed_mb": size_z / 1e6,
           "max_spot_error": err}
    print(json.dumps(out, indent=1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
