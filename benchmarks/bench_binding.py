"""Cost of the binding the extension zips ship (ctypes over the shared library) against the
CPython extension of the development build, per call, on the same C core built by the host
compiler; and the cost of the numpy fallback (no native module) per frame.

    .venv/bin/python benchmarks/bench_binding.py

Thread CPU time (time.thread_time), best of repeats; ratios from one run. Prints the CPU model
and whether it has AVX2 / AVX-512.
"""
import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def cpu():
    model, flags = "?", set()
    with open("/proc/cpuinfo", encoding="utf-8") as f:
        for line in f:
            if line.startswith("model name") and model == "?":
                model = line.split(":", 1)[1].strip()
            if line.startswith("flags") and not flags:
                flags = set(line.split(":", 1)[1].split())
    return f"{model}; avx2={'avx2' in flags} avx512f={'avx512f' in flags}"


def best(fn, calls, reps=7):
    """Best per-call thread CPU time (µs) over reps batches of `calls` calls."""
    out = float("inf")
    for _ in range(reps):
        t0 = time.thread_time()
        for _ in range(calls):
            fn()
        out = min(out, (time.thread_time() - t0) / calls)
    return out * 1e6


def load_ctypes_binding():
    subprocess.run(["make", "-s", "-C", os.path.join(ROOT, "native"), "shared"], check=True)
    d = tempfile.mkdtemp(prefix="vem-ctypes-")
    shutil.copytree(os.path.join(ROOT, "native", "ctypes", "vem_native"), os.path.join(d, "vem_native"))
    shutil.copy(os.path.join(ROOT, "native", "build-c", "libvem.so"), os.path.join(d, "vem_native"))
    ext = importlib.import_module("vem_native")
    del sys.modules["vem_native"]
    sys.path.insert(0, d)
    ct = importlib.import_module("vem_native")
    sys.path.pop(0)
    sys.modules["vem_native"] = ext
    assert ct.__file__.startswith(d) and ext.__file__.endswith(".so")
    return ext, ct


def cases(mod, rgb):
    """name -> zero-argument call of one routine on small inputs (call cost dominates)."""
    h, w = rgb.shape[:2]
    rng = np.random.default_rng(0)
    pts = rng.uniform(0, 1, (64, 2))
    s = mod.sampler_new(w, h, 64)
    mod.sampler_build(s, rgb, 0, 0, False)
    dirs = np.empty((64, 3))
    bank = mod.filter_bank_alloc(np.full(5, 0.2), np.ones(1), 1024, 8)
    ids = np.arange(64, dtype=np.int64)
    vals, out = rng.uniform(0, 1, (64, 8)), np.empty((64, 8))
    fr = mod.frame_alloc(w, h, 64, 1024, np.full(5, 0.2), np.ones(1), 2.0)
    o = dict(ids=np.empty(64, np.int64), dirs=np.empty((64, 3)), rgb=np.empty((64, 3)), solid=np.empty(64))
    return {
        "pixel_solid_angle (scalars)": lambda: mod.pixel_solid_angle(0, w, h, 3),
        "sampler_warp (64 points)": lambda: mod.sampler_warp(s, pts, dirs, None),
        "filter_bank_step (64 ids x 8)": lambda: mod.filter_bank_step(bank, ids, vals, None, out),
        f"frame_step (64 lights, {w}x{h} map, 11 arrays)": lambda: mod.frame_step(
            fr, rgb, pts, o["ids"], o["dirs"], o["rgb"], o["solid"], None, None, None, None),
    }


def main():
    from vem_lights.core import envmap, paths
    from vem_lights.core.acquisition.open_source import read_image
    from vem_lights.core.sampling.sampler import sample_lights
    from vem_lights.core.sampling.sampler_reference import sample_lights_reference

    print("CPU:", cpu())
    ext, ct = load_ctypes_binding()
    small = envmap.box_downsample(read_image(paths.bundled_hdri("sunset")), 16)
    small = np.ascontiguousarray(np.nan_to_num(np.maximum(small, 0)), np.float32)
    print(f"\nper call, µs (best of 7 batches)        CPython ext   ctypes   overhead   ratio")
    ce, cc = cases(ext, small), cases(ct, small)
    for name in ce:
        calls = 2000 if "scalars" in name else 300
        a, b = best(ce[name], calls), best(cc[name], calls)
        print(f"  {name:38s} {a:9.2f} {b:9.2f} {b - a:9.2f} {b / a:7.2f}x")

    full = read_image(paths.bundled_hdri("sunset"))
    full = np.ascontiguousarray(np.nan_to_num(np.maximum(full, 0)), np.float32)
    h, w = full.shape[:2]
    print(f"\nper frame, ms: sample_lights on sunset {w}x{h}, 64 lights")
    for est in ("cell", "paper"):
        nat = best(lambda: sample_lights(full, 64, estimator=est), 3, reps=3) / 1e3
        ref = best(lambda: sample_lights_reference(full, 64, estimator=est), 1, reps=3) / 1e3
        print(f"  estimator {est:6s} native {nat:8.2f}   numpy fallback {ref:8.2f}   {ref / nat:6.1f}x slower")


if __name__ == "__main__":
    import argparse
    argparse.ArgumentParser(description="binding cost (ctypes vs CPython extension) and the numpy "
                            "fallback per frame; prints only").parse_args()
    main()
