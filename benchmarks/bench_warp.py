#!/usr/bin/env python3
"""Speed of the HDS warp in its two builds, AVX2 (sixteen lights a step) and generic, measured in
one run on one core, and of the paper-style frame at 360×90 with N = 300.

- lights/ms of vem_sampler_warp (points → directions and pixels) for N = 64 … 4096 on a
  360×90 polar hemisphere and a 1024×512 lat-long map of three bundled HDRIs, both builds;
  the fixed cost of one call (N = 1) is printed, so that what small N pays per call is known;
- the paper-style frame (CONFIGURATIONS['paper']: paper estimator, paper FIR, one native call)
  at 360×90, N = 300: the C call alone (preallocated outputs), NativeFrame.step and the whole
  Python API (make_temporal(...).step), each with the AVX2 and the generic warp, next to the
  time to read the same map once (numpy sum) measured in the same run.

Thread CPU time, best of repeats (the machine is shared). Prints the CPU model and its ISA flags
and writes docs/benchmarks/warp.json and warp.md:

    .venv/bin/python benchmarks/bench_warp.py [--quick]
(run from the repository root; --quick: fewer repeats, nothing written)
"""
import argparse
import json
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

NS = [64, 128, 256, 512, 1024, 2048, 4096]
MAPS = ("sunset", "city", "forest")
GENERIC, AVX2 = 0, 1


def cpu():
    """CPU model and the instruction-set flags that pick a SIMD build."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return {"model": model, "isa": [k for k in ("sse4_2", "avx", "avx2", "fma", "avx512f") if k in flags]}


def best(fn, reps, inner=1):
    """Best of reps runs of inner calls, seconds per call (thread CPU time)."""
    b = float("inf")
    for _ in range(reps):
        t = time.thread_time()
        for _ in range(inner):
            fn()
        b = min(b, (time.thread_time() - t) / inner)
    return b


def load_maps():
    import cv2
    import numpy as np
    from vem_lights.core import paths
    from vem_lights.core.acquisition.open_source import read_image
    out = {}
    for name in MAPS:
        full = read_image(paths.bundled_hdri(name))
        full[~np.isfinite(full) | (full < 0)] = 0
        hemi = cv2.resize(full[: full.shape[0] // 2], (360, 90), interpolation=cv2.INTER_AREA)
        out[name] = {"360x90 polar_hemi": (np.ascontiguousarray(hemi, dtype=np.float32), "polar_hemi"),
                     "1024x512 latlong": (np.ascontiguousarray(full, dtype=np.float32), "latlong")}
    return out


def warp_speed(mod, maps, reps):
    import numpy as np
    from vem_lights.core import envmap
    from vem_lights.core.sampling import halton
    pts = halton.halton_2d(max(NS))
    out = {}
    for name, by_size in maps.items():
        for size, (rgb, layout) in by_size.items():
            h, w = rgb.shape[:2]
            ctx = mod.sampler_new(w, h, max(NS))
            mod.sampler_build(ctx, rgb, envmap.layout_code(layout), 0, False)
            row = {}
            for simd, label in ((AVX2, "avx2"), (GENERIC, "generic")):
                if mod.sampler_set_simd(ctx, simd) != simd:
                    continue
                r = {}
                for n in [1] + NS:
                    p, d, px = pts[:n], np.empty((n, 3)), np.empty(n, np.int32)
                    inner = max(1, 4096 // n)
                    t = best(lambda: mod.sampler_warp(ctx, p, d, px), reps, inner)
                    r[str(n)] = {"us_per_call": t * 1e6, "lights_per_ms": n / (t * 1e3)}
                row[label] = r
            out[f"{name} {size}"] = row
            line = "  ".join(f"{k} {v['4096']['lights_per_ms']:.0f}/ms" for k, v in row.items())
            print(f"{name:7s} {size}: N=4096 {line}", flush=True)
    return out


def frame_speed(mod, maps, reps):
    import numpy as np
    from vem_lights.core.pipeline.build import make_temporal
    from vem_lights.core.pipeline.settings import configured
    out = {}
    for name, by_size in maps.items():
        rgb = by_size["360x90 polar_hemi"][0]
        read = best(lambda: rgb.sum(), reps * 4, 10)
        row = {"read_once_us": read * 1e6}
        for simd, label in ((AVX2, "avx2"), (GENERIC, "generic")):
            p = make_temporal(configured("paper", light_count=300, projection="polar_hemi"))
            p.step(rgb)
            nf = p._native
            if mod.frame_set_simd(nf._ctx, simd) != simd:
                continue
            for _ in range(3):
                p.step(rgb)
            pts = nf._points[:300]
            bufs = (np.empty(300, np.int64), np.empty((300, 3)), np.empty((300, 3)), np.empty(300),
                    None, None, None, None)
            c = best(lambda: mod.frame_step(nf._ctx, rgb, pts, *bufs), reps, 10)
            f = best(lambda: nf.step(rgb, 300), reps, 10)
            a = best(lambda: p.step(rgb), reps, 10)
            row[label] = {"c_call_us": c * 1e6, "native_frame_us": f * 1e6, "api_us": a * 1e6}
        out[name] = row
        print(f"{name:7s} 360x90 paper frame N=300: " + "  ".join(
            f"{k}: C {v['c_call_us']:.1f} / API {v['api_us']:.1f} us" for k, v in row.items() if k != "read_once_us")
            + f"  (read once {read * 1e6:.1f} us)", flush=True)
    return out


def write(res):
    docs = os.path.join(ROOT, "docs", "benchmarks")
    with open(os.path.join(docs, "warp.json"), "w") as f:
        json.dump(res, f, indent=1)
    c = res["cpu"]
    L = ["# HDS warp and the paper-style frame (benchmarks/bench_warp.py)", "",
         f"CPU: {c['model']}, flags {', '.join(c['isa'])}; one core of a shared machine, thread CPU",
         "time, best of repeats; both builds measured in the same run (vem_sampler_set_simd).",
         "The AVX2 build runs the generic build's double-precision operations sixteen lights a",
         "step, and the CDF build's block sums four blocks a step (tests/core/sampling/test_warp_simd.py:",
         "identical pixels, directions within 1e-12).", "",
         "## Warp: lights/ms (points → directions and pixels)", "",
         "| map | build | " + " | ".join(f"N={n}" for n in NS) + " | µs per call at N=1 |",
         "|---|---|" + "---:|" * (len(NS) + 1)]
    for key, row in res["warp"].items():
        for label, r in row.items():
            L.append(f"| {key} | {label} | " + " | ".join(f"{r[str(n)]['lights_per_ms']:.0f}" for n in NS)
                     + f" | {r['1']['us_per_call']:.2f} |")
    L += ["", "## Paper-style frame, 360×90 polar hemisphere, N = 300 (µs)", "",
          "CONFIGURATIONS['paper'] through make_temporal: CDF tables, warp, restarts, FIR, one native call.",
          "", "| map | build | C call | NativeFrame.step | Python API | read once |", "|---|---|---:|---:|---:|---:|"]
    for name, row in res["frame"].items():
        for label in ("avx2", "generic"):
            if label in row:
                v = row[label]
                L.append(f"| {name} | {label} | {v['c_call_us']:.1f} | {v['native_frame_us']:.1f} | "
                         f"{v['api_us']:.1f} | {row['read_once_us']:.1f} |")
    with open(os.path.join(docs, "warp.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print("\n".join(L))


def main():
    ap = argparse.ArgumentParser(description="HDS warp speed (AVX2 and generic builds) and the paper-style "
                                             "frame; writes docs/benchmarks/warp.json and warp.md")
    ap.add_argument("--quick", action="store_true", help="fewer repeats, one map, nothing written")
    args = ap.parse_args()
    from vem_lights.core import native
    mod = native.load()
    c = cpu()
    print(f"CPU: {c['model']}  ISA: {' '.join(c['isa'])}  best native build: "
          f"{'avx2' if mod.simd_best() == AVX2 else 'generic'}", flush=True)
    maps = load_maps()
    if args.quick:
        maps = {MAPS[0]: maps[MAPS[0]]}
    reps = 5 if args.quick else 25
    # The warp's calls are short and L2-bound: more repeats find the runs a shared core leaves alone.
    res = {"cpu": c, "warp": warp_speed(mod, maps, reps * 3), "frame": frame_speed(mod, maps, reps * 4)}
    if not args.quick:
        write(res)


if __name__ == "__main__":
    main()
