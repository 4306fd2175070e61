#!/usr/bin/env python3
"""Reflections from the world on a moving map: which world image goes with the lamps, measured
in Cycles on the set of benchmarks/cycles_accuracy.py (glossy sphere, diffuse sphere, plane).

A bundled HDRI panned about Z by --rate pixels a frame (1024 px = 360°) runs through the default
pipeline (make_temporal(DEFAULTS): the 25 fps FIR, delay 4 frames). At frame F the truth is
the world-lit render of map F. The rig is the pipeline's output that describes capture F (step
F + delay, the delay compensated as a bake does), lit with Reflections from the World, and the
world image is
  matched   map F, what the world now shows (blender/world_map.py);
  newest    map F + delay, the newest map at that step (a world fed without the delay);
  fixed     map 0, a world image that does not follow the recording.
Reported: rel. L1 of luminance against the truth (cycles_accuracy.compare), per object, and the
noise floor (the truth rendered with another seed).

    .venv/bin/python benchmarks/cycles_reflections_moving.py --hdri courtyard --lights 64 256 \
        --frame 24 --rate 4 --res 96 --samples 64 --json docs/benchmarks/cycles_reflections_moving.json
"""
import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from dataclasses import replace

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hdri", default="courtyard")
    ap.add_argument("--lights", nargs="+", type=int, default=[64, 256])
    ap.add_argument("--frame", type=int, default=24)
    ap.add_argument("--rate", type=float, default=4.0, help="pan, pixels of 1024 per frame")
    ap.add_argument("--res", type=int, default=96)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--json")
    a = ap.parse_args()

    import numpy as np
    import OpenImageIO as oiio

    import cycles_accuracy as ca  # imports bpy
    from bench_world_map import cpu
    from cycles_reflections import measures
    from vem_lights.blender import lamp_pool, world_reflections
    from vem_lights.core import paths
    from vem_lights.core.acquisition.open_source import read_image
    from vem_lights.core.pipeline.build import make_temporal
    from vem_lights.core.pipeline.settings import DEFAULTS

    base = read_image(paths.bundled_hdri(a.hdri))
    base[~np.isfinite(base) | (base < 0)] = 0.0
    scale = base.shape[1] / 1024.0

    def pan(k):   # sub-pixel pan: linear between the two whole-pixel rolls
        s = a.rate * scale * k
        i, w = int(np.floor(s)), s - np.floor(s)
        return ((1 - w) * np.roll(base, i, axis=1) + w * np.roll(base, i + 1, axis=1)).astype(np.float32)

    tmp = tempfile.mkdtemp(prefix="vem-moving-")

    def exr(k):
        p = os.path.join(tmp, f"map.{k:04d}.exr")
        if not os.path.exists(p):
            m = pan(k)
            o = oiio.ImageOutput.create(p)
            o.open(p, oiio.ImageSpec(m.shape[1], m.shape[0], 3, oiio.FLOAT))
            o.write_image(m)
            o.close()
        return p

    sc, objs = ca.build_scene(a.res, a.samples)
    masks = ca.object_masks(sc, objs)
    out = {"meta": {"hdri": a.hdri, "frame": a.frame, "rate_px_per_frame": a.rate, "res": a.res,
                    "samples": a.samples, "machine": cpu()}, "N": {}}
    print(f"# cycles_reflections_moving: {out['meta']['machine']}; {a.hdri} panned {a.rate:g} px/frame, "
          f"frame {a.frame}, {a.res} px, {a.samples} spp", flush=True)
    t0 = time.perf_counter()
    F = a.frame
    lamp_pool.clear(sc)
    ca.set_world(sc, exr(F))
    world_reflections.apply(sc, False)
    truth = ca.render(sc, seed=1)
    alpha = truth[..., 3] > 0.999
    out["noise_floor"] = measures(ca.render(sc, seed=2), truth, masks, alpha)
    for n in a.lights:
        tp = make_temporal(replace(DEFAULTS, light_count=n))
        d = int(round(tp.delay_frames))
        for k in range(F + d + 1):
            lights = tp.step(pan(k))
        assert lights.meta["frame"] == F, lights.meta["frame"]
        row = {"delay": d}
        for name, k in (("matched", F), ("newest", F + d), ("fixed", 0)):
            lamp_pool.clear(sc)
            lamp_pool.apply_lights(sc, lights)
            ca.set_world(sc, exr(k))
            world_reflections.apply(sc, True)
            row[name] = measures(ca.render(sc, seed=1), truth, masks, alpha)
            world_reflections.apply(sc, False)
        out["N"][str(n)] = row
        g = {k: 100 * row[k]["objects"]["glossy"] for k in ("matched", "newest", "fixed")}
        print(f"N={n}: glossy sphere {g['matched']:.1f} % matched, {g['newest']:.1f} % newest map "
              f"(delay {d}), {g['fixed']:.1f} % fixed map 0 (noise floor "
              f"{100 * out['noise_floor']['objects']['glossy']:.1f} %); whole set "
              f"{100 * row['matched']['rel_l1']:.2f} / {100 * row['newest']['rel_l1']:.2f} / "
              f"{100 * row['fixed']['rel_l1']:.2f} %", flush=True)
    out["seconds"] = time.perf_counter() - t0
    shutil.rmtree(tmp, ignore_errors=True)
    if a.json:
        os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
