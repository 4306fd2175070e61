#!/usr/bin/env python3
"""Merge runs of benchmarks/cycles_shadow.py (one JSON per batch of HDRIs) into
docs/benchmarks/cycles_shadow.{json,md}, and write cycles_reflections.md from
cycles_reflections.json. No bpy needed.

    .venv/bin/python benchmarks/report_cycles.py --shadow a.json b.json … [--reflections r.json]
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS  # noqa: E402


def merge_shadow(paths_in, out):
    res = {"meta": {"runs": []}, "hdris": {}}
    for p in paths_in:
        d = json.load(open(p))
        res["meta"]["runs"].append({"hdris": list(d["hdris"]), **d["meta"]})
        for name, per in d["hdris"].items():
            per["samples"] = d["meta"]["samples"]
            res["hdris"][name] = per
    with open(os.path.join(out, "cycles_shadow.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    m0 = res["meta"]["runs"][0]
    lines = ["# The shadow scene rendered in Cycles (world against rig)", "",
             f"`benchmarks/cycles_shadow.py` (Blender {m0['blender']}, {m0['machine']}): the disk metric's own scene — "
             "Lambertian plane (albedo 1) under a sphere that casts shadows but is not seen, orthographic camera "
             f"straight down, {m0['grid']} × {m0['grid']} pixels = the metric's points, direct light only, no "
             "denoising. World: the 256×128 map (closest lookup); rig: the lamp pool. Errors over pixels and RGB, %: "
             "**Cycles** = sqrt(Σ(r₁ − w₁)(r₂ − w₂))/sqrt(Σ w₁w₂) with rig and world rendered with seeds 1 and 2 "
             "(noise-free in expectation; 0 where the cross term came out negative, i.e. below resolution); "
             "per pixel / 4×4 block = the rig's seed-1 render against the world's; noise floor = world seed 2 "
             "against seed 1. Metric: the disk metric (vem_eval.metrics.shadow_disk) on the same lights; point = "
             "lights as points.", "",
             "| HDRI | samples | noise floor pixel / block % | method | N | Cycles % | pixel % | block % | disk metric % | point metric % |",
             "|---|---:|---|---|---:|---:|---:|---:|---:|---:|"]
    for name, per in res["hdris"].items():
        nf = f"{100 * per['noise_floor']:.2f} / {100 * per['noise_floor_block']:.2f}"
        for meth, rows in per["methods"].items():
            for n, r in rows.items():
                lines.append(f"| {name} | {per['samples']} | {nf} | {meth} | {n} | {100 * r['rel_rms_unbiased']:.2f} | "
                             f"{100 * r['rel_rms']:.2f} | {100 * r['rel_rms_block']:.2f} | {100 * r['disk_metric']:.2f} | "
                             f"{100 * r['point_metric']:.2f} |")
    lines += ["", "| HDRI | N | ours / median cut, Cycles | ours / median cut, disk metric |", "|---|---:|---:|---:|"]
    for name, per in res["hdris"].items():
        ms = per["methods"]
        if "ours" in ms and "median_cut" in ms:
            for n in ms["ours"]:
                c = ms["ours"][n]["rel_rms_unbiased"] / max(ms["median_cut"][n]["rel_rms_unbiased"], 1e-12)
                d = ms["ours"][n]["disk_metric"] / ms["median_cut"][n]["disk_metric"]
                lines.append(f"| {name} | {n} | {c:.2f} | {d:.2f} |")
    with open(os.path.join(out, "cycles_shadow.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")


def reflections(path, out):
    d = json.load(open(path))
    with open(os.path.join(out, "cycles_reflections.json"), "w") as fh:
        json.dump(d, fh, indent=1)
    m = d["meta"]
    lines = ["# Reflections from the world, light from the lamps (Cycles)", "",
             f"`benchmarks/cycles_reflections.py` ({m['machine']}): the set of cycles_accuracy.py at "
             f"{m['res'][0]}×{m['res'][1]} px, {m['samples']} samples, {m['bounces']} bounces. Each render against "
             "the world-lit render: rel. L1 of luminance per pixel / on 4×4-pixel blocks, %. rig = lamps and a "
             "black world; option = lamps + the world, the world seen by glossy rays only and the lamps by the "
             "others (blender/world_reflections.py). Noise floor = the world rendered with another seed.", "",
             "| HDRI | N | glossy sphere: rig → option (block) | diffuse sphere: rig → option | plane: rig → option | whole set: rig → option | energy ratio rig → option |",
             "|---|---:|---|---|---|---|---|"]
    for name, per in d["hdris"].items():
        nf = per["noise_floor"]
        lines.append(f"| {name} | noise floor | {100 * nf['objects']['glossy']:.1f} ({100 * nf['objects_block']['glossy']:.1f}) | "
                     f"{100 * nf['objects']['diffuse']:.1f} | {100 * nf['objects']['plane']:.1f} | {100 * nf['rel_l1']:.2f} | — |")
        for n, r in per["N"].items():
            a, b = r["rig"], r["option"]
            lines.append(f"| {name} | {n} | {100 * a['objects']['glossy']:.1f} ({100 * a['objects_block']['glossy']:.1f}) → "
                         f"{100 * b['objects']['glossy']:.1f} ({100 * b['objects_block']['glossy']:.1f}) | "
                         f"{100 * a['objects']['diffuse']:.1f} → {100 * b['objects']['diffuse']:.1f} | "
                         f"{100 * a['objects']['plane']:.1f} → {100 * b['objects']['plane']:.1f} | "
                         f"{100 * a['rel_l1']:.2f} → {100 * b['rel_l1']:.2f} | {a['ratio']:.3f} → {b['ratio']:.3f} |")
    with open(os.path.join(out, "cycles_reflections.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--shadow", nargs="*", default=[])
    ap.add_argument("--reflections")
    ap.add_argument("--out", default=DOCS)
    a = ap.parse_args()
    if a.shadow:
        merge_shadow(a.shadow, a.out)
    if a.reflections:
        reflections(a.reflections, a.out)


if __name__ == "__main__":
    main()
