"""Speed of the sampling core, one core, ratios measured in one run (this machine is shared).

CDF build and lights for 360×90 (polar hemisphere, the paper's size) and 1024×512 (lat-long)
maps: native HDS, native standard inversion, numpy reference. Writes
docs/benchmarks/sampling.json and sampling.md. Targets (50× the paper's Pentium 4):
360×90 CDF ≤ 40 µs, ≥ 20,000 lights/ms, 1024×512 CDF ≤ 1 ms.

    .venv/bin/python benchmarks/bench_sampling.py [--quick]
"""
import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from vem_lights.core import envmap, native, paths  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402
from vem_lights.core.pixel_pdf_reference import pixel_pdf_reference  # noqa: E402
from vem_lights.core.sampling import estimators_reference, halton  # noqa: E402
from vem_lights.core.sampling.warp_reference import WarpReference  # noqa: E402


def best_time(fn, repeat, inner=1):
    """Best of `repeat` runs of `inner` calls, seconds per call. Thread CPU time, so time the
    scheduler gives to other processes on this shared machine is not counted."""
    best = float("inf")
    for _ in range(repeat):
        t = time.thread_time()
        for _ in range(inner):
            fn()
        best = min(best, (time.thread_time() - t) / inner)
    return best


def c_only():
    """The C library alone (native/bench/bench_sampler.c, same flags as the wheel): no Python
    in the loop. Returns its JSON, or None when no C compiler is available."""
    import shutil
    import subprocess
    import tempfile

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    nat = os.path.join(ROOT, "native")
    srcs = sorted(os.path.join(nat, "src", f) for f in os.listdir(os.path.join(nat, "src")) if f.endswith(".c"))
    with tempfile.TemporaryDirectory() as tmp:
        exe = os.path.join(tmp, "bench_sampler")
        subprocess.run([cc, "-std=c99", "-O3", "-I", os.path.join(nat, "include"), "-o", exe,
                        os.path.join(nat, "bench", "bench_sampler.c")] + srcs + ["-lm"], check=True)
        out = subprocess.run([exe, "25"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def maps():
    full = read_image(paths.bundled_hdri("sunrise"))
    full[~np.isfinite(full) | (full < 0)] = 0
    # 360×90 polar hemisphere: the upper half of the map resampled to 360 azimuth × 90 rings.
    top = full[:256]
    rows = (np.arange(90) + 0.5) / 90 * 256
    cols = (np.arange(360) + 0.5) / 360 * 1024
    hemi = np.ascontiguousarray(top[rows.astype(int)][:, cols.astype(int)])
    return {"360x90 polar_hemi": (hemi, "polar_hemi"), "1024x512 latlong": (full, "latlong")}


def main(quick=False):
    mod = native.load()
    rep = 5 if quick else 15
    n_lights = 4096
    pts = halton.halton_2d(n_lights)
    results = {"machine_note": "one core of a shared 2-core machine; best of repeated runs, thread CPU time",
               "c_only": c_only(),
               "lights_points": n_lights, "maps": {}}
    for name, (rgb, layout) in maps().items():
        h, w = rgb.shape[:2]
        ctx = mod.sampler_new(w, h, n_lights)
        lay = envmap.layout_code(layout)
        r = {}
        for warp, code in (("hds", 0), ("standard", 1)):
            cdf = best_time(lambda: mod.sampler_build(ctx, rgb, lay, code, False), rep, 20)
            dirs, out, sol = np.empty((n_lights, 3)), np.empty((n_lights, 3)), np.empty(n_lights)
            pix = np.empty(n_lights, np.int32)
            warp_t = best_time(lambda: mod.sampler_warp(ctx, pts, dirs, pix), rep, 5)
            paper_t = best_time(lambda: mod.sampler_lights(ctx, rgb, 0, pts, 0, dirs, out, sol), rep, 5)
            n64 = pts[:64]
            d64, o64, s64 = np.empty((64, 3)), np.empty((64, 3)), np.empty(64)
            cell_t = best_time(lambda: mod.sampler_lights(ctx, rgb, 1, n64, 4, d64, o64, s64), max(3, rep // 3))
            r[f"native_{warp}"] = {"cdf_us": cdf * 1e6, "warp_lights_per_ms": n_lights / (warp_t * 1e3),
                                   "paper_lights_per_ms": n_lights / (paper_t * 1e3),
                                   "cell64_iter4_ms": cell_t * 1e3}
        # numpy reference: pixel weights + tables, and the paper estimator's lights.
        for warp in ("hds", "standard"):
            pdf = pixel_pdf_reference(rgb, layout)
            cdf = best_time(lambda: WarpReference(pixel_pdf_reference(rgb, layout).weights, layout, warp), max(2, rep // 5))
            ref = WarpReference(pdf.weights, layout, warp)
            paper_t = best_time(lambda: estimators_reference.paper(pdf, ref, pts, np.arange(n_lights)), 2)
            r[f"numpy_{warp}"] = {"cdf_us": cdf * 1e6, "paper_lights_per_ms": n_lights / (paper_t * 1e3)}
        nh, ns, ph = r["native_hds"], r["native_standard"], r["numpy_hds"]
        r["ratios"] = {"cdf_numpy_over_native_hds": ph["cdf_us"] / nh["cdf_us"],
                       "lights_native_over_numpy_hds": nh["paper_lights_per_ms"] / ph["paper_lights_per_ms"],
                       "cdf_hds_over_standard": nh["cdf_us"] / ns["cdf_us"],
                       "lights_standard_over_hds": ns["paper_lights_per_ms"] / nh["paper_lights_per_ms"]}
        results["maps"][name] = r
    return results


def write(results):
    out = os.path.join(ROOT, "docs", "benchmarks")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "sampling.json"), "w") as f:
        json.dump(results, f, indent=1)
    lines = ["# Sampling speed (benchmarks/bench_sampling.py)", "",
             "One core of a shared machine, best of repeated runs; every ratio is taken in the same run.",
             f"Lights: the first {results['lights_points']} Halton points; 'paper' = warp + equal-power",
             "estimator; 'cell64' = 64 cell lights with 4 Lloyd steps (the default estimator).",
             "Targets: 360×90 CDF ≤ 40 µs, ≥ 20,000 lights/ms, 1024×512 CDF ≤ 1 ms.", "",
             "| map | variant | CDF build µs | warp lights/ms | paper lights/ms | cell64 ms |",
             "|---|---|---:|---:|---:|---:|"]
    for name, r in results["maps"].items():
        for k in ("native_hds", "native_standard", "numpy_hds", "numpy_standard"):
            v = r[k]
            lines.append(f"| {name} | {k} | {v['cdf_us']:.1f} | {v.get('warp_lights_per_ms', float('nan')):.0f} | "
                         f"{v['paper_lights_per_ms']:.0f} | {v.get('cell64_iter4_ms', float('nan')):.2f} |")
    lines += ["", "| map | CDF numpy/native (hds) | lights native/numpy (hds) | CDF hds/standard | lights standard/hds |",
              "|---|---:|---:|---:|---:|"]
    for name, r in results["maps"].items():
        q = r["ratios"]
        lines.append(f"| {name} | {q['cdf_numpy_over_native_hds']:.0f}× | {q['lights_native_over_numpy_hds']:.0f}× | "
                     f"{q['cdf_hds_over_standard']:.2f} | {q['lights_standard_over_hds']:.2f} |")
    if results.get("c_only"):
        lines += ["", "C library alone (native/bench/bench_sampler.c, random heavy-tailed maps, 4096 Halton points):", "",
                  "| map / warp | CDF build µs | warp lights/ms |", "|---|---:|---:|"]
        for k, v in results["c_only"].items():
            lines.append(f"| {k} | {v['cdf_us']:.1f} | {v['warp_lights_per_ms']:.0f} |")
    with open(os.path.join(out, "sampling.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="sampling speed (writes docs/benchmarks/sampling.json and .md)")
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    write(main(quick=ap.parse_args().quick))
