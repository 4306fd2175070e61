#!/usr/bin/env python3
"""The stability targets at N = 64 on every bundled HDRI (256×128, TemporalPipeline defaults):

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
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, machine  # noqa: E402

from vem_eval import stability_metrics as sm  # noqa: E402
from vem_eval.metrics.irradiance import irradiance_exact  # noqa: E402
from vem_eval.metrics.normals import fibonacci_sphere  # noqa: E402
from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact  # noqa: E402
from vem_eval.sequences import setting_sun  # noqa: E402
from vem_eval.stability_suite import run_case  # noqa: E402
from vem_lights.core.paths import BUNDLED_HDRI_NAMES  # noqa: E402
from vem_lights.core.temporal.temporal_pipeline import TemporalPipeline  # noqa: E402

TARGETS = {"pan_flicker_pct": 0.06, "pan_motion": 1.1, "pan_step_deg": 1.5, "pan_shadow_pct": 1.0,
           "sun_flicker_pct": 0.002, "sun_shadow_median_pct": 0.01, "sun_shadow_max_pct": 0.5}


def sunset(name, frames, n=64, pipeline=None):
    seq = setting_sun(name, frames)
    nrm = fibonacci_sphere(256)
    ex = [irradiance_exact(f, nrm, subdivide=1) for f in seq.frames]
    p = TemporalPipeline(n, **(pipeline or {}))
    st = [p.step(f) for f in seq.frames]
    d = int(round(p.delay_frames))
    scene = ShadowScene(grid=32)
    sh = [shadow_error(st[t], exact=shadow_exact(seq.frames[t - d], scene), scene=scene) for t in range(d, len(st))]
    return {"flicker_pct": 100 * sm.irradiance_flicker(st, ex, nrm, d),
            "shadow_median_pct": 100 * float(np.median(sh)), "shadow_max_pct": 100 * float(np.max(sh))}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--maps", type=int, default=len(BUNDLED_HDRI_NAMES))
    ap.add_argument("--pipeline", default="{}", help="TemporalPipeline keywords (a Python dict) to measure a variant")
    ap.add_argument("--out", default=DOCS)
    ap.add_argument("--tag", default="")
    ap.add_argument("--shadow-every", type=int, default=2)
    ap.add_argument("--no-axis-pan", action="store_true", help="only the azimuth pan (faster)")
    args = ap.parse_args()
    cfg = eval(args.pipeline)
    rows = []
    t0 = time.perf_counter()
    for name in BUNDLED_HDRI_NAMES[: args.maps]:
        row = {"map": name}
        pans = [("az", dict(axis=(0.0, 0.0, 1.0), px_per_frame=0.5, interpolation="bilinear", oversample=1)),
                ("axis", dict(px_per_frame=1.3, interpolation="bicubic"))]
        for label, kw in pans[: 1 if args.no_axis_pan else 2]:
            r = run_case("pan", name, 1, frames=args.frames, shadow_every=args.shadow_every, pipeline=cfg, grid=32, **kw)
            row[label] = {k: r[k] for k in ("flicker_pct", "floor_flicker_pct", "motion_ratio", "largest_step_deg",
                                            "blinks", "shadow_ratio_max")}
            row[label]["shadow_max_pct"] = float(np.max(r["shadow_pct"]))
            row[label]["static_shadow_max_pct"] = float(np.max(r["static_shadow_pct"]))
        row["sun"] = sunset(name, args.frames, pipeline=cfg)
        print(name, json.dumps(row, default=float), flush=True)
        rows.append(row)
    doc = {"machine": machine(), "frames": args.frames, "pipeline": args.pipeline, "targets": TARGETS,
           "seconds": time.perf_counter() - t0, "rows": rows}
    tag = f"_{args.tag}" if args.tag else ""
    with open(os.path.join(args.out, f"stability_targets{tag}.json"), "w") as f:
        json.dump(doc, f, indent=1, default=float)
    lines = ["# Stability targets at N = 64, every bundled HDRI", "",
             f"Machine: {doc['machine']}. {args.frames} frames, 256×128, TemporalPipeline({args.pipeline}). "
             "Written by benchmarks/bench_stability_targets.py. Pan az: +Z at 0.5 px/frame, bilinear at the output "
             "resolution; pan axis: a random axis at 1.3 px/frame, bicubic (4× oversampled). Floor: frame-0 lights "
             f"turned with the map, same run. Shadow: max over every {args.shadow_every}-th frame; static: the same "
             "estimator on that frame alone.", "",
             "| map | pan flicker % (floor) | motion / map | largest step ° | shadow max % (static) | "
             "axis pan flicker % (floor) | motion | step ° | shadow max % (static) | "
             "sun flicker % | sun shadow median % | sun shadow max % |", "|" + "---|" * 12]
    nan = {k: float("nan") for k in ("flicker_pct", "floor_flicker_pct", "motion_ratio", "largest_step_deg",
                                      "shadow_max_pct", "static_shadow_max_pct")}
    for r in rows:
        a, b, s = r["az"], r.get("axis", nan), r["sun"]
        lines.append(f"| {r['map']} | {a['flicker_pct']:.4f} ({a['floor_flicker_pct']:.4f}) | {a['motion_ratio']:.3f} | "
                     f"{a['largest_step_deg']:.2f} | {a['shadow_max_pct']:.3f} ({a['static_shadow_max_pct']:.3f}) | "
                     f"{b['flicker_pct']:.4f} ({b['floor_flicker_pct']:.4f}) | {b['motion_ratio']:.3f} | "
                     f"{b['largest_step_deg']:.2f} | {b['shadow_max_pct']:.3f} ({b['static_shadow_max_pct']:.3f}) | "
                     f"{s['flicker_pct']:.4f} | {s['shadow_median_pct']:.3f} | {s['shadow_max_pct']:.3f} |")
    lines += ["", "Targets: " + ", ".join(f"{k} ≤ {v:g}" for k, v in TARGETS.items()), ""]
    with open(os.path.join(args.out, f"stability_targets{tag}.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
