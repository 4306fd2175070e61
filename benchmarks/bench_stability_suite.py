#!/usr/bin/env python3
"""The randomized stability suite (vem_eval/stability_suite.py) in full: every bundled HDRI ×
every kind of motion (pans about random axes at 0.1–3 px/frame, bilinear and bicubic, shake,
exposure steps, sensor noise, a setting sun, a lamp switched on and off, N changed), seeded,
each against its floor computed in the same run. Writes docs/benchmarks/stability_suite.{json,md,png}
(chart: flicker against the floor, per HDRI and kind). Failing cases print their seed.

  python benchmarks/bench_stability_suite.py [--frames 24] [--n 64] [--seeds 1] [--maps 8] [--jobs 1]
                                            [--large-factor 1] [--large-maps 2]

Every case runs at 256×128; --large-maps maps per kind (a different pair for each kind, so
every HDRI appears) run again at 1024/--large-factor wide (default 1024×512, the size of a
live probe), where failures that only a larger map shows are found (0 skips the large cases).

--jobs runs cases in that many processes (each case is single-threaded; results are the same).
Where N changes, the motion bound counts the transport the change itself needs
(stability_suite.change_transport); the table gives the plain ratio and median cut's beside it.
"""
import argparse
import concurrent.futures
import json
import os
import sys
import time
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, machine  # noqa: E402

from vem_eval.sequences.random_motion import KINDS, seeds as make_seeds  # noqa: E402
from vem_eval.stability_suite import describe, run_case  # noqa: E402
from vem_lights.core.paths import BUNDLED_HDRI_NAMES as BUNDLED_HDRIS  # noqa: E402


def chart(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    maps = sorted({r["map"] for r in rows})
    fig, axes = plt.subplots(1, len(KINDS), figsize=(3.2 * len(KINDS), 4.5), sharey=True)
    for ax, kind in zip(axes, KINDS):
        sel = [r for r in rows if r["kind"] == kind]
        x = np.arange(len(maps))
        fl = [np.mean([r["flicker_pct"] for r in sel if r["map"] == m] or [np.nan]) for m in maps]
        fo = [np.mean([r["floor_flicker_pct"] for r in sel if r["map"] == m] or [np.nan]) for m in maps]
        ax.bar(x - 0.2, fl, 0.4, label="ours (default)")
        ax.bar(x + 0.2, fo, 0.4, label="floor")
        ax.scatter(x, 1.5 * np.array(fo), marker="_", s=200, color="k", label="1.5 × floor")
        ax.set_yscale("log")
        ax.set_xticks(x)
        ax.set_xticklabels(maps, rotation=60, fontsize=7)
        ax.set_title(kind, fontsize=9)
    axes[0].set_ylabel("irradiance flicker (%)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def cpu():
    """CPU model and the SIMD sets that matter here (avx2, avx512f), from /proc/cpuinfo."""
    try:
        info = open("/proc/cpuinfo").read()
    except OSError:
        return "cpu unknown"
    model = next((ln.split(":", 1)[1].strip() for ln in info.splitlines() if ln.startswith("model name")), "?")
    flags = next((ln.split(":", 1)[1].split() for ln in info.splitlines() if ln.startswith("flags")), [])
    return f"{model}, " + ("+".join(f for f in ("avx2", "avx512f") if f in flags) or "no avx2")


def _case(job):
    kind, m, seed, kw = job
    return run_case(kind, m, seed, **kw)


def kind_summary(rows):
    """Lines of the per-kind table: cases meeting every bound and each bound, of the kind's."""
    out = ["| kind | size | all bounds | flicker ≤ 1.5× floor | motion | no blink | shadow | median flicker ÷ floor |",
           "|---|---|---|---|---|---|---|---|"]
    for kind, size in dict.fromkeys((r["kind"], r.get("size", "")) for r in rows):
        sel = [r for r in rows if r["kind"] == kind and r.get("size", "") == size]
        met = {b: sum(r["pass"][b] for r in sel) for b in ("flicker", "motion", "blinks", "shadow")}
        med = float(np.median([r["flicker_pct"] / max(r["floor_flicker_pct"], 1e-12) for r in sel]))
        out.append(f"| {kind} | {size} | {sum(all(r['pass'].values()) for r in sel)}/{len(sel)} | {met['flicker']} | "
                   f"{met['motion']} | {met['blinks']} | {met['shadow']} | {med:.2f} |")
    return out


def large_maps(kind_index, count, maps):
    """The maps a kind runs on at the large size: ``count`` consecutive ones starting at
    count × kind_index, so the kinds between them cover every HDRI."""
    return [maps[(count * kind_index + j) % len(maps)] for j in range(min(count, len(maps)))]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--maps", type=int, default=len(BUNDLED_HDRIS))
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--out", default=DOCS)
    ap.add_argument("--oversample", type=int, default=4, help="turns interpolated at this × the output size")
    ap.add_argument("--shadow-every", type=int, default=4)
    ap.add_argument("--jobs", type=int, default=1, help="processes running cases at once")
    ap.add_argument("--large-factor", type=int, default=1, help="the large size: 1024/this wide")
    ap.add_argument("--large-maps", type=int, default=2, help="maps per kind run at the large size (0: none)")
    ap.add_argument("--large-only", action="store_true", help="only the large cases (written as stability_suite_large.*)")
    ap.add_argument("--first-seed", type=int, default=0,
                    help="skip each case's first seeds (--seeds 2 --first-seed 1: only seeds never committed)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    kw = dict(n=args.n, frames=args.frames, shadow_every=args.shadow_every, grid=16, oversample=args.oversample)
    kinds = args.kinds.split(",")
    maps = BUNDLED_HDRIS[: args.maps]
    jobs = [(kind, m, seed, kw) for kind in kinds for m in maps
            for seed in make_seeds(args.seeds, base_seed=zlib.crc32(f"{kind}:{m}".encode()))[args.first_seed:]]
    if args.large_only:
        jobs = []
    n_base = len(jobs)
    big = dict(kw, factor=args.large_factor)
    if args.large_maps > 0 and args.large_factor != 4:
        # The same seeds as at 256×128: the same motion, only the size differs.
        jobs += [(kind, m, seed, big) for i, kind in enumerate(kinds) for m in large_maps(i, args.large_maps, maps)
                 for seed in make_seeds(args.seeds, base_seed=zlib.crc32(f"{kind}:{m}".encode()))[args.first_seed:]]
    rows = []
    with concurrent.futures.ProcessPoolExecutor(max(args.jobs, 1)) as pool:
        for r in pool.map(_case, jobs):
            print(describe(r), flush=True)
            rows.append(r)
    doc = {"machine": f"{machine()}, {cpu()}", "jobs": args.jobs, "frames": args.frames, "n": args.n,
           "seconds": time.perf_counter() - t0, "cases": rows}
    os.makedirs(args.out, exist_ok=True)
    stem = "stability_suite_large" if args.large_only else "stability_suite"
    with open(os.path.join(args.out, f"{stem}.json"), "w") as f:
        json.dump(doc, f, indent=1, default=lambda o: o.tolist() if hasattr(o, "tolist") else float(o))
    lines = ["# Randomized stability suite", "",
             f"Machine: {doc['machine']}. N = {args.n}, {args.frames} frames, "
             f"{' and '.join(dict.fromkeys(r['size'] for r in rows))} "
             f"(the large size on {args.large_maps} maps a kind, same seeds; turns interpolated at ≥ {args.oversample}× the output and ≥ 2× the base map, "
             f"box-reduced), shadow every {args.shadow_every} frames on a 16×16 grid, "
             "TemporalSampler defaults. "
             "Written by benchmarks/bench_stability_suite.py (vem_eval/stability_suite.py: floor and bounds); "
             "chart stability_suite.png. Rerun a case: run_case(kind, map, seed). Motion where N changes "
             "(n_change): our motion ÷ (the map's own + the transport the change needs, "
             "stability_suite.change_transport); beside it the plain ratio to the map's own and median cut's "
             "(re-split every frame) in the same run.", ""] + kind_summary(rows) + ["",
             "| kind | map | size | seed | interp. | px/frame | flicker % | floor % | ratio | motion/map | largest step ° | "
             "blinks | shadow % max | static % max | shadow/static | fails |", "|" + "---|" * 16]
    for r in rows:
        bad = ",".join(k for k, v in r["pass"].items() if not v) or "–"
        mo = "–" if r["motion_ratio"] is None else f"{r['motion_ratio']:.3f}"
        if r.get("change_transport_deg") is not None:
            mc = r.get("median_cut_motion_ratio")
            mo += (f" (plain {r['plain_motion_ratio']:.2f}, median cut "
                   f"{'–' if mc is None else format(mc, '.2f')}; change {r['change_transport_deg']:.1f}°)")
        lines.append(f"| {r['kind']} | {r['map']} | {r.get('size', '')} | {r['seed']} | {r['interpolation']} | {r['px_per_frame']:.2f} | "
                     f"{r['flicker_pct']:.4f} | {r['floor_flicker_pct']:.4f} | "
                     f"{r['flicker_pct'] / max(r['floor_flicker_pct'], 1e-12):.2f} | {mo} | {r['largest_step_deg']:.2f} | "
                     f"{r['blinks']} | {np.max(r['shadow_pct']):.3f} | {np.max(r['static_shadow_pct']):.3f} | "
                     f"{r['shadow_ratio_max']:.3f} | {bad} |")
    tally = [f"{sum(all(r['pass'].values()) for r in sel)} of {len(sel)} cases at {size}"
             for size in dict.fromkeys(r["size"] for r in rows) for sel in [[r for r in rows if r["size"] == size]]]
    lines += ["", f"{'; '.join(tally)} meet every bound (chart: 256×128); {doc['seconds']:.0f} s in all.", ""]
    with open(os.path.join(args.out, f"{stem}.md"), "w") as f:
        f.write("\n".join(lines))
    if n_base:
        chart(rows[:n_base], os.path.join(args.out, f"{stem}.png"))
    print("\n".join(lines[-2:]))


if __name__ == "__main__":
    main()
