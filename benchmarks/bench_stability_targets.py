#!/usr/bin/env python3
"""The stability targets at N = 64 on every bundled HDRI (256×128, TemporalSampler defaults):

  pan          the map turning about +Z at 0.5 px/frame, resampled bilinearly at the output
               resolution (a compact source's peak pixel changes by ≈ 2× frame to frame), and
               about a random axis at 1.3 px/frame, bicubic (4× oversampled, random_motion.py):
               irradiance flicker (and its floor: frame-0 lights turned with the map, same run),
               light-set motion / the map's, largest step of an id (a missing id counts),
               per-frame shadow error (max over frames, every other frame)
  setting sun  vem_eval.sequences.setting_sun on the map (its own sun clipped, a 0.27° sun of
               60 W/m² setting through a hard horizon): flicker, per-frame shadow median / max

Targets: pan flicker ≤ 0.06 %, motion ≤ 1.1×, step ≤ 1.5°, shadow ≤ 1.0 %; setting sun
flicker ≤ 0.002 %, median shadow ≤ 0.01 %, max ≤ 0.5 %. Writes docs/benchmarks/stability_targets.{json,md}.

  python benchmarks/bench_stability_targets.py [--frames 24] [--maps 8] [--variant NAME]
"""
import argparse
import concurrent.futures
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_stability_suite import cpu  # noqa: E402
from common import DOCS, machine  # noqa: E402

from vem_eval import stability_metrics as sm  # noqa: E402
from vem_eval.metrics.irradiance import irradiance_exact  # noqa: E402
from vem_eval.metrics.normals import fibonacci_sphere  # noqa: E402
from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact  # noqa: E402
from vem_eval.sequences import setting_sun  # noqa: E402
from vem_eval.baselines.median_cut import light_probe_sampling_median_cut_Debevec2005 as median_cut  # noqa: E402
from vem_eval.stability_suite import run_case, static_lights  # noqa: E402
from vem_lights.core.paths import BUNDLED_HDRI_NAMES  # noqa: E402
from vem_lights.core.temporal.temporal_sampler import TemporalSampler  # noqa: E402

TARGETS = {"pan_flicker_pct": 0.06, "pan_motion": 1.1, "pan_step_deg": 1.5, "pan_shadow_pct": 1.0,
           "sun_flicker_pct": 0.002, "sun_shadow_median_pct": 0.01, "sun_shadow_max_pct": 0.5}


def sunset(name, frames, n=64, pipeline=None):
    seq = setting_sun(name, frames)
    nrm = fibonacci_sphere(256)
    ex = [irradiance_exact(f, nrm, subdivide=1) for f in seq.frames]
    p = TemporalSampler.from_options(n, **(pipeline or {}))
    st = [p.step(f) for f in seq.frames]
    d = int(round(p.delay_frames))
    scene = ShadowScene(grid=32)
    sh, static, mc = [], [], []
    est = {k: v for k, v in (pipeline or {}).items() if k in ("estimator", "tracked_options", "layout")}
    for t in range(d, len(st)):
        f = seq.frames[t - d]
        sx = shadow_exact(f, scene)
        sh.append(shadow_error(st[t], exact=sx, scene=scene))
        # In the same run, what a lone frame gives: the same estimator unfiltered, and median cut.
        static.append(shadow_error(static_lights(f, n, **est), exact=sx, scene=scene))
        mc.append(shadow_error(median_cut(f, n), exact=sx, scene=scene))
    return {"flicker_pct": 100 * sm.irradiance_flicker(st, ex, nrm, d),
            "shadow_median_pct": 100 * float(np.median(sh)), "shadow_max_pct": 100 * float(np.max(sh)),
            "static_shadow_median_pct": 100 * float(np.median(static)),
            "static_shadow_max_pct": 100 * float(np.max(static)),
            "median_cut_shadow_median_pct": 100 * float(np.median(mc)),
            "median_cut_shadow_max_pct": 100 * float(np.max(mc))}


def one_map(job):
    """The targets' measurements on one bundled map (a row of the table)."""
    name, frames, shadow_every, no_axis_pan, pipeline = job
    cfg = eval(pipeline)
    row = {"map": name}
    pans = [("az", dict(axis=(0.0, 0.0, 1.0), px_per_frame=0.5, interpolation="bilinear", oversample=1)),
            ("axis", dict(px_per_frame=1.3, interpolation="bicubic"))]
    for label, kw in pans[: 1 if no_axis_pan else 2]:
        r = run_case("pan", name, 1, frames=frames, shadow_every=shadow_every, pipeline=cfg, grid=32, **kw)
        row[label] = {k: r[k] for k in ("flicker_pct", "floor_flicker_pct", "motion_ratio", "largest_step_deg",
                                        "blinks", "shadow_ratio_max")}
        row[label]["shadow_max_pct"] = float(np.max(r["shadow_pct"]))
        row[label]["static_shadow_max_pct"] = float(np.max(r["static_shadow_pct"]))
    row["sun"] = sunset(name, frames, pipeline=cfg)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--maps", type=int, default=len(BUNDLED_HDRI_NAMES))
    ap.add_argument("--pipeline", default="{}", help="TemporalSampler keywords (a Python dict) to measure a variant")
    ap.add_argument("--out", default=DOCS)
    ap.add_argument("--tag", default="")
    ap.add_argument("--shadow-every", type=int, default=2)
    ap.add_argument("--no-axis-pan", action="store_true", help="only the azimuth pan (faster)")
    ap.add_argument("--replot", action="store_true", help="the table again from OUT/stability_targets.json")
    ap.add_argument("--jobs", type=int, default=1, help="maps measured at once (processes)")
    args = ap.parse_args()
    if args.replot:
        replot(os.path.join(args.out, "stability_targets.json"))
        return
    t0 = time.perf_counter()
    jobs = [(name, args.frames, args.shadow_every, args.no_axis_pan, args.pipeline)
            for name in BUNDLED_HDRI_NAMES[: args.maps]]
    rows = []
    with concurrent.futures.ProcessPoolExecutor(max(args.jobs, 1)) as pool:
        for row in pool.map(one_map, jobs):
            print(row["map"], json.dumps(row, default=float), flush=True)
            rows.append(row)
    doc = {"machine": f"{machine()}, {cpu()}", "frames": args.frames, "pipeline": args.pipeline, "targets": TARGETS,
           "seconds": time.perf_counter() - t0, "rows": rows}
    tag = f"_{args.tag}" if args.tag else ""
    with open(os.path.join(args.out, f"stability_targets{tag}.json"), "w") as f:
        json.dump(doc, f, indent=1, default=float)
    write_md(doc, os.path.join(args.out, f"stability_targets{tag}.md"))
    print(open(os.path.join(args.out, f"stability_targets{tag}.md")).read())


def write_md(doc, path):
    rows = doc["rows"]
    axis = all("axis" in r for r in rows)
    lines = ["# Stability targets at N = 64, every bundled HDRI", "",
             f"Machine: {doc['machine']}. {doc['frames']} frames, 256×128, TemporalSampler.from_options({doc['pipeline']}). "
             "Written by benchmarks/bench_stability_targets.py. Pan: +Z at 0.5 px/frame, bilinear at the output "
             "resolution" + ("; axis pan: a random axis at 1.3 px/frame, bicubic (4× oversampled)" if axis else "") +
             ". Floor: frame-0 lights turned with the map, same run. Shadow: max over the frames scored; static: "
             "the same estimator on that frame alone. Setting sun: vem_eval.sequences.setting_sun on the map; in "
             "brackets what a lone frame gives at the same N, same run: the same estimator unfiltered (static) and "
             "median cut.", ""]
    head = "| map | pan flicker % (floor) | motion / map | largest step ° | shadow max % (static) | "
    if axis:
        head += "axis pan flicker % (floor) | motion | step ° | shadow max % (static) | "
    head += "sun flicker % | sun shadow median % (static, median cut) | sun shadow max % (static, median cut) |"
    lines += [head, "|" + "---|" * (12 if axis else 8)]
    for r in rows:
        a, s = r["az"], r["sun"]
        line = (f"| {r['map']} | {a['flicker_pct']:.4f} ({a['floor_flicker_pct']:.4f}) | {a['motion_ratio']:.3f} | "
                f"{a['largest_step_deg']:.2f} | {a['shadow_max_pct']:.3f} ({a['static_shadow_max_pct']:.3f}) | ")
        if axis:
            b = r["axis"]
            line += (f"{b['flicker_pct']:.4f} ({b['floor_flicker_pct']:.4f}) | {b['motion_ratio']:.3f} | "
                     f"{b['largest_step_deg']:.2f} | {b['shadow_max_pct']:.3f} ({b['static_shadow_max_pct']:.3f}) | ")
        line += f"{s['flicker_pct']:.4f} | {s['shadow_median_pct']:.3f}"
        if "static_shadow_max_pct" in s:
            line += f" ({s['static_shadow_median_pct']:.3f}, {s['median_cut_shadow_median_pct']:.3f})"
        line += f" | {s['shadow_max_pct']:.3f}"
        if "static_shadow_max_pct" in s:
            line += f" ({s['static_shadow_max_pct']:.3f}, {s['median_cut_shadow_max_pct']:.3f})"
        line += " |"
        lines.append(line)
    t = doc["targets"]
    met = {"pan flicker": sum(r["az"]["flicker_pct"] <= t["pan_flicker_pct"] for r in rows),
           "pan motion": sum(r["az"]["motion_ratio"] <= t["pan_motion"] for r in rows),
           "pan step": sum(r["az"]["largest_step_deg"] <= t["pan_step_deg"] for r in rows),
           "pan shadow": sum(r["az"]["shadow_max_pct"] <= t["pan_shadow_pct"] for r in rows),
           "sun flicker": sum(r["sun"]["flicker_pct"] <= t["sun_flicker_pct"] for r in rows),
           "sun shadow median": sum(r["sun"]["shadow_median_pct"] <= t["sun_shadow_median_pct"] for r in rows),
           "sun shadow max": sum(r["sun"]["shadow_max_pct"] <= t["sun_shadow_max_pct"] for r in rows)}
    lines += ["", "Targets: " + ", ".join(f"{k} ≤ {v:g}" for k, v in t.items()) + ".",
              "Met (of {}): ".format(len(rows)) + ", ".join(f"{k} {v}" for k, v in met.items()) + ".", ""]
    with open(path, "w") as f:
        f.write("\n".join(lines))


def replot(path_json):
    with open(path_json) as f:
        doc = json.load(f)
    write_md(doc, path_json[:-5] + ".md")




if __name__ == "__main__":
    main()
