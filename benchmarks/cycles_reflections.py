#!/usr/bin/env python3
"""Reflections from the world, light from the lamps (blender/world_reflections.py), measured in
Cycles on the set of benchmarks/cycles_accuracy.py (diffuse sphere, glossy metal sphere GGX 0.3,
diffuse plane; 4 bounces, film transparent).

Per HDRI: the world-lit render (seeds 1 and 2: the noise floor), and for N = 64, 256 the rig the
add-on bakes (TemporalSampler, settled on the still map)
  rig      lamps only, black world (the rig as before);
  option   lamps + the same world, the world invisible to diffuse and scatter rays, the lamps
           invisible to glossy rays.
Reported (rel. L1 of luminance, as cycles_accuracy.compare, and on 4×4-pixel blocks): the whole
set, the glossy sphere, the diffuse sphere and the plane, each against the world-lit render.

    .venv/bin/python benchmarks/cycles_reflections.py --hdri courtyard sunset --lights 64 256 \
        --res 96 --samples 64 --json docs/benchmarks/cycles_reflections.json
"""
import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import cycles_accuracy as ca  # noqa: E402  (imports bpy)
from common import machine  # noqa: E402
from vem_lights.blender import lamp_pool, world_reflections  # noqa: E402
from vem_lights.core import paths  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402
from vem_lights.core.temporal.temporal_sampler import TemporalSampler  # noqa: E402


def rig(rgb, n):
    tp = TemporalSampler.from_options(n, sanitize=True)
    for _ in range(int(math.ceil(tp.delay_frames)) + 3):
        out = tp.step(rgb)
    return out


def measures(img, world, masks, alpha):
    row = ca.compare(img, world, alpha)
    row["objects"] = {k: ca.compare(img, world, m & alpha)["rel_l1"] for k, m in masks.items()}
    row["objects_block"] = {k: ca.compare(img, world, m & alpha)["rel_l1_block"] for k, m in masks.items()}
    return row


def run(hdris, counts, res, samples, out_json=None, log=print):
    sc, objs = ca.build_scene(res, samples)
    masks = ca.object_masks(sc, objs)
    res_json = {"meta": {"res": [sc.render.resolution_x, sc.render.resolution_y], "samples": samples,
                         "bounces": sc.cycles.max_bounces, "machine": machine()}, "hdris": {}}
    for name in hdris:
        t0 = time.perf_counter()
        path = paths.bundled_hdri(name)
        rgb = read_image(path)
        lamp_pool.clear(sc)
        ca.set_world(sc, path)
        world_reflections.apply(sc, False)
        world = ca.render(sc, seed=1)
        alpha = world[..., 3] > 0.999
        per = {"noise_floor": measures(ca.render(sc, seed=2), world, masks, alpha), "N": {}}
        for n in counts:
            lights = rig(rgb, n)
            ca.set_world(sc, None)
            lamp_pool.apply_lights(sc, lights)
            world_reflections.apply(sc, False)
            r_rig = measures(ca.render(sc, seed=1), world, masks, alpha)
            ca.set_world(sc, path)
            world_reflections.apply(sc, True)
            r_opt = measures(ca.render(sc, seed=1), world, masks, alpha)
            world_reflections.apply(sc, False)
            per["N"][str(n)] = {"rig": r_rig, "option": r_opt}
            log(f"{name} N={n}: glossy sphere {100 * r_rig['objects']['glossy']:.1f} % → "
                f"{100 * r_opt['objects']['glossy']:.1f} % with the option (noise floor "
                f"{100 * per['noise_floor']['objects']['glossy']:.1f} %); whole set {100 * r_rig['rel_l1']:.2f} → "
                f"{100 * r_opt['rel_l1']:.2f} %, ratio {r_rig['ratio']:.3f} → {r_opt['ratio']:.3f}", flush=True)
        lamp_pool.clear(sc)
        per["seconds"] = time.perf_counter() - t0
        res_json["hdris"][name] = per
        if out_json:
            os.makedirs(os.path.dirname(os.path.abspath(out_json)), exist_ok=True)
            with open(out_json, "w") as fh:
                json.dump(res_json, fh, indent=1)
    return res_json


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hdri", nargs="+", default=["courtyard", "sunset"])
    ap.add_argument("--lights", nargs="+", type=int, default=[64, 256])
    ap.add_argument("--res", type=int, default=96)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--json")
    a = ap.parse_args()
    run(a.hdri, a.lights, a.res, a.samples, a.json)


if __name__ == "__main__":
    main()
