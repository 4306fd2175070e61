#!/usr/bin/env python3
"""Cost of one frame of the default path against reading the map once, on one core.

The default path is ``TemporalSampler.from_options(n)`` with its defaults (tracked cells — on
the block level where Settings.block_pixels_per_light leaves a factor ≥ 2 — compact sources, the
FIR), stepped through a pan of the sunset map (np.roll by one column a frame). "Read once" is
numpy's sum of the same float32 map, timed in the same run.
Thread CPU time, best of repeats (the machine is shared). Prints and writes
docs/benchmarks/frame_cost.json, frame_cost.md and frame_cost.png:
  - ms per frame and its ratio to read-once for 256×128 … 4096×2048 at N = 64, with the C
    one-read (vem_blocks_read at the block side the pipeline reads with: block sums, the exposure's
    histogram and the tracker's copy of the frame) alone, in ns per pixel beside numpy's sum; a
    chart of time per frame against pixels with the read-once line;
  - 360×90 polar hemisphere at N = 300 (default path and the paper-style frame);
  - N = 16 … 4096 at 1024×512; peak memory (RSS growth of a fresh process) against map size
    and N; memory of a 12,600-frame bake (BakeJob over a 64×32 map);
  - both builds of the C core: the AVX2 kernels picked at run time, and the baseline
    (generic x86-64, built with -DVEM_NO_CLONES into a temporary folder).

    .venv/bin/python benchmarks/bench_frame_cost.py [--quick] [--no-generic] [--no-memory]
(run from the repository root; --quick: fewer sizes and repeats, nothing written)
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

SIZES = [(256, 128), (512, 256), (1024, 512), (2048, 1024), (4096, 2048)]
NS = [16, 64, 256, 1024, 4096]
BAKE_FRAMES = 12600


def cpu():
    """CPU model and the instruction-set flags that pick a SIMD path."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and model in ("", platform.machine()):
                    model = line.split(":", 1)[1].strip()
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    isa = [k for k in ("sse4_2", "avx", "avx2", "fma", "avx512f") if k in flags]
    try:
        from vem_lights.core import native
        best = native.load().simd_best() if native.available() else 0
    except Exception:     # an old build without simd_best
        best = 0
    return {"model": model, "isa": isa, "cores": os.cpu_count(),
            "simd_path": "AVX2 kernels picked at run time (cpuid + XGETBV; no FMA)" if best == 1 else "generic"}


def best(fn, reps):
    b = float("inf")
    for _ in range(reps):
        t = time.thread_time()
        fn()
        b = min(b, time.thread_time() - t)
    return b


def sunset(w, h, layout="latlong"):
    import cv2
    from vem_lights.core import paths
    from vem_lights.core.acquisition.open_source import read_image
    full = read_image(paths.bundled_hdri("sunset"))
    full[~np.isfinite(full) | (full < 0)] = 0
    if layout == "polar_hemi":
        full = full[: full.shape[0] // 2]
    return np.ascontiguousarray(cv2.resize(full, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32))


def frame_cost(w, h, n, reps, layout="latlong", frames=8, **kw):
    """(seconds per frame of TemporalSampler.from_options(n, **kw) on a pan, seconds to read the map once,
    seconds of the C one-read alone or None)."""
    from vem_lights.core.sampling.map_blocks import NativeBlocks, block_factor
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler
    m = sunset(w, h, layout)
    seq = [np.ascontiguousarray(np.roll(m, k, axis=1)) for k in range(frames)]
    cap = max(4096, 2 * n + 64)
    p = TemporalSampler.from_options(n, layout=layout, capacity=cap, **kw)
    for f in seq[:3]:
        p.step(f)
    per = best(lambda: [p.step(f) for f in seq], reps) / frames
    read = best(lambda: m.sum(), 5 * reps)
    from vem_lights.core.pipeline.settings import DEFAULTS
    from vem_lights.core.sampling.map_blocks import SCAN_FACTOR
    ppl = kw.get("tracked_options", {}).get("pixels_per_light", DEFAULTS.block_pixels_per_light)
    fac = block_factor(w, h, n, ppl) if ppl > 0 else 1
    nb = NativeBlocks(layout, w, h, fac if fac > 1 else SCAN_FACTOR)   # the read the pipeline makes:
    room = np.empty_like(m)                                            # sums, histogram, the copy
    red = best(lambda: nb.reduce(m, histogram=True, copy=room), 3 * reps)
    return per, read, red


def speed(quick):
    reps = 2 if quick else 4
    sizes = SIZES[:3] if quick else SIZES
    out = {"sizes": {}, "n": {}, "polar": {}}
    for w, h in sizes:
        per, read, red = frame_cost(w, h, 64, reps if w < 4096 else 2)
        out["sizes"][f"{w}x{h}"] = {"pixels": w * h, "ms_per_frame": per * 1e3, "read_once_ms": read * 1e3,
                                    "ratio": per / read, "c_one_read_ms": red * 1e3, "c_one_read_ratio": red / read,
                                    "read_once_ns_per_pixel": read * 1e9 / (w * h),
                                    "c_one_read_ns_per_pixel": red * 1e9 / (w * h)}
        print(f"{w}x{h} N=64: {per * 1e3:.3f} ms/frame, read once {read * 1e3:.3f} ms "
              f"({read * 1e9 / (w * h):.2f} ns/px), ratio {per / read:.1f}; C one-read {red * 1e3:.3f} ms "
              f"({red * 1e9 / (w * h):.2f} ns/px, {red / read:.1f}x)", flush=True)
    for n in (NS[:3] if quick else NS):
        per, read, _ = frame_cost(1024, 512, n, 2)
        out["n"][str(n)] = {"ms_per_frame": per * 1e3, "read_once_ms": read * 1e3, "ratio": per / read}
        print(f"1024x512 N={n}: {per * 1e3:.3f} ms/frame, ratio {per / read:.1f}", flush=True)
    for name, kw in (("default", {}), ("paper-style (paper estimator, paper FIR)", dict(estimator="paper", filter="paper"))):
        per, read, _ = frame_cost(360, 90, 300, reps, layout="polar_hemi", **kw)
        out["polar"][name] = {"us_per_frame": per * 1e6, "read_once_us": read * 1e6, "ratio": per / read}
        print(f"360x90 polar N=300 {name}: {per * 1e6:.1f} us/frame (read once {read * 1e6:.1f} us)", flush=True)
    return out


# --- peak memory: a fresh process per configuration --------------------------------------------
def _hwm_reset():
    """Reset the process's peak RSS (Linux: /proc/self/clear_refs) and return the current RSS, MiB."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
    return _status_mib("VmRSS")


def _status_mib(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no {key} in /proc/self/status")


def _child_memory(w, h, n):
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler
    m = sunset(w, h)
    seq = [np.ascontiguousarray(np.roll(m, k, axis=1)) for k in range(3)]
    base = _hwm_reset()
    p = TemporalSampler.from_options(n, capacity=max(4096, 2 * n + 64))
    for _ in range(2):
        for f in seq:
            p.step(f)
    return {"map_mib": m.nbytes / 2 ** 20, "peak_growth_mib": _status_mib("VmHWM") - base}


def _child_bake(frames):
    from vem_lights.core.pipeline.bake_job import BakeJob
    from vem_lights.core.pipeline.light_stream import SourceLightStream
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler

    class Source:                       # a recording held in memory: the pan of a 64×32 map
        fps, layout = 25.0, "latlong"

        def __init__(self):
            self.m = sunset(64, 32)

        def __len__(self):
            return frames

        def read(self, i):
            return np.roll(self.m, i % 64, axis=1)

        def frames(self, start=0):
            from vem_lights.core.acquisition.frame import Frame
            for k in range(int(start), frames):
                yield Frame(k, k / self.fps, self.read(k), {})

        def describe(self):
            return {"kind": "memory", "count": frames}
    src = Source()
    base = _hwm_reset()
    job = BakeJob(SourceLightStream(src, TemporalSampler.from_options(64)))
    t = time.perf_counter()
    for _ in job.steps():
        pass
    arrays = job.result()
    peak = _status_mib("VmHWM")
    nbytes = sum(v.nbytes for v in vars(arrays).values() if isinstance(v, np.ndarray))
    return {"frames": frames, "lights": 64, "peak_growth_mib": peak - base,
            "rig_arrays_mib": nbytes / 2 ** 20, "seconds": time.perf_counter() - t}


def memory(quick):
    def run(args):
        r = subprocess.run([sys.executable, os.path.abspath(__file__)] + args, capture_output=True, text=True,
                           cwd=ROOT, env=_env())
        if r.returncode:
            raise RuntimeError(r.stderr[-2000:])
        return json.loads(r.stdout.strip().splitlines()[-1])
    out = {"sizes": {}, "n": {}}
    for w, h in (SIZES[:3] if quick else SIZES):
        out["sizes"][f"{w}x{h}"] = run(["--child-memory", f"{w},{h},64"])
        print(f"memory {w}x{h} N=64: {out['sizes'][f'{w}x{h}']}", flush=True)
    for n in (NS[:2] if quick else NS):
        out["n"][str(n)] = run(["--child-memory", f"1024,512,{n}"])
        print(f"memory 1024x512 N={n}: {out['n'][str(n)]}", flush=True)
    out["bake"] = run(["--child-bake", str(500 if quick else BAKE_FRAMES)])
    print(f"bake: {out['bake']}", flush=True)
    return out


def _env(extra=None):
    e = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if extra:
        e["PYTHONPATH"] = extra
    return e


def generic_build(tmp):
    """The C core built without the AVX2 kernels (baseline x86-64) into tmp; its folder."""
    lib = os.path.join(tmp, "lib")
    env = dict(os.environ, CFLAGS="-DVEM_NO_CLONES")
    subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--build-lib", lib, "--build-temp",
                    os.path.join(tmp, "obj")], cwd=os.path.join(ROOT, "native"), env=env, check=True,
                   capture_output=True)
    return lib


def chart(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for key, style in (("simd", "o-"), ("generic", "s--")):
        if key not in res:
            continue
        rows = res[key]["speed"]["sizes"]
        px = [v["pixels"] for v in rows.values()]
        ax.loglog(px, [v["ms_per_frame"] for v in rows.values()], style, label=f"default frame ({key} C)")
        ax.loglog(px, [v["c_one_read_ms"] for v in rows.values()], style, alpha=0.5, label=f"C one-read ({key})")
    rows = res["simd"]["speed"]["sizes"]
    px = [v["pixels"] for v in rows.values()]
    read = [v["read_once_ms"] for v in rows.values()]
    ax.loglog(px, read, "k-", label="read the map once (numpy sum)")
    ax.loglog(px, [3 * r for r in read], "k:", label="3 × read once")
    ax.set_xlabel("map pixels (N = 64)")
    ax.set_ylabel("ms per frame, one core (thread CPU)")
    ax.set_title(res["cpu"]["model"][:60], fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def write_md(res, path):
    c = res["cpu"]
    L = ["# Frame cost against reading the map once (benchmarks/bench_frame_cost.py)", "",
         f"CPU: {c['model']}, {c['cores']} cores (shared by several jobs); instruction set: "
         f"{', '.join(c['isa'])}; SIMD path: {c['simd_path']}. One core, thread CPU time, "
         "best of repeats; every ratio is to the read-once time of the same map measured in the same run "
         "(numpy's sum of the float32 map). Default path: `TemporalSampler.from_options(64)` on a pan of the sunset map.",
         "", "What the columns are: *ms / frame* the whole default step through the Python API; *C one-read* "
         "vem_blocks_read alone at the block side the pipeline reads with (the cells' level, or 8 when the "
         "cells run on every pixel): the block sums and check, the exposure's log-luminance histogram "
         "(exposure_reference.py, the same bins bit for bit) and the copy of the frame the source tracker "
         f"keeps, in one pass, with its ns per pixel beside numpy's sum. Block level: Settings.block_pixels_per_light = {res.get('block_pixels_per_light', 'not recorded')} "
         "(0: the cells run on every pixel; else on f × f blocks leaving at least that many per light, "
         "sources per pixel; docs/benchmarks/block_level.md measures coarser levels: 256 and 128 per "
         "light leave some static errors more than 2 % above every pixel's). Per frame the C read "
         "checks the map and gives the total, the bright pixels, the exposure's quantiles and the "
         "tracker's last frame; the cells' search skips every tile whose cap lies inside one cell (its "
         "sums added whole, bit-identical to the per-pixel search) and reads the sources' held share in "
         "C; the damping's second step reuses the frame's read on either field. What is left: two "
         "searches of the cell borders per frame (the damping's step and the final assignment at the "
         "damped lights: with the first step's sums instead, the quick stability suite's flicker moved "
         "by up to 37 %, so both stay), the read itself from 2048×1024 up (most of those frames: the "
         "histogram's per-pixel adds, ≈ 3 ns a pixel, scalar — an AVX2 try with table gathers measured "
         "slower, and the adds must stay in pixel order to match numpy bit for bit — and the block sums' "
         "per-pixel work at small blocks), the "
         "source tracker's windows, and ≈ 3–4 ms of Python a frame that touches no pixel (the 256×128 "
         "row is almost all of it). "
         "The machine is shared: a run under other jobs' load moves single rows by up to 2× (generic rows "
         "below the SIMD ones are that noise, not a faster build); compare ratios within a row.",
         "", "![time per frame against pixels](frame_cost.png)", "",
         "| map | build | ms / frame | read once ms | ratio | C one-read ms | its ratio |", "|---|---|---:|---:|---:|---:|---:|"]
    for key in ("simd", "generic"):
        if key not in res:
            continue
        for name, v in res[key]["speed"]["sizes"].items():
            L.append(f"| {name} | {key} | {v['ms_per_frame']:.3f} | {v['read_once_ms']:.3f} | {v['ratio']:.1f} | "
                     f"{v['c_one_read_ms']:.3f} | {v['c_one_read_ratio']:.1f} |")
    L += ["", "The C one-read per pixel against numpy's sum of the same map (one run):", "",
          "| map | build | read once ns/px | C one-read ns/px |", "|---|---|---:|---:|"]
    for key in ("simd", "generic"):
        if key in res:
            for name, v in res[key]["speed"]["sizes"].items():
                if "c_one_read_ns_per_pixel" in v:
                    L.append(f"| {name} | {key} | {v['read_once_ns_per_pixel']:.2f} | {v['c_one_read_ns_per_pixel']:.2f} |")
    L += ["", "N at 1024×512:", "", "| N | build | ms / frame | ratio to read once |", "|---:|---|---:|---:|"]
    for key in ("simd", "generic"):
        if key in res:
            for n, v in res[key]["speed"]["n"].items():
                L.append(f"| {n} | {key} | {v['ms_per_frame']:.3f} | {v['ratio']:.1f} |")
    L += ["", "360×90 polar hemisphere, N = 300, through the Python API:", "",
          "| frame | build | µs / frame | read once µs |", "|---|---|---:|---:|"]
    for key in ("simd", "generic"):
        if key in res:
            for name, v in res[key]["speed"]["polar"].items():
                L.append(f"| {name} | {key} | {v['us_per_frame']:.1f} | {v['read_once_us']:.1f} |")
    if "memory" in res:
        mem = res["memory"]
        L += ["", "Peak memory (growth of a fresh process's peak RSS over stepping the pipeline; the map "
              "itself is allocated before):", "", "| configuration | map MiB | peak growth MiB |", "|---|---:|---:|"]
        for name, v in mem["sizes"].items():
            L.append(f"| {name}, N = 64 | {v['map_mib']:.1f} | {v['peak_growth_mib']:.1f} |")
        for n, v in mem["n"].items():
            L.append(f"| 1024x512, N = {n} | {v['map_mib']:.1f} | {v['peak_growth_mib']:.1f} |")
        b = mem["bake"]
        L += ["", f"Bake of {b['frames']} frames (BakeJob over SourceLightStream, N = {b['lights']}, 64×32 map): "
              f"peak growth {b['peak_growth_mib']:.0f} MiB, of which the resulting RigArrays hold "
              f"{b['rig_arrays_mib']:.1f} MiB ({b['seconds']:.0f} s wall)."]
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def main():
    ap = argparse.ArgumentParser(description="frame cost against reading the map once "
                                 "(writes docs/benchmarks/frame_cost.json, .md, .png)")
    ap.add_argument("--quick", action="store_true", help="fewer sizes and repeats; nothing written")
    ap.add_argument("--no-generic", action="store_true", help="skip the baseline (no-SIMD) build")
    ap.add_argument("--no-memory", action="store_true", help="skip the memory runs")
    ap.add_argument("--memory-only", action="store_true",
                    help="redo only the memory runs, into the last frame_cost.json (and .md)")
    ap.add_argument("--child-speed", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--child-memory", help=argparse.SUPPRESS)
    ap.add_argument("--child-bake", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child_memory:
        w, h, n = (int(v) for v in a.child_memory.split(","))
        print(json.dumps(_child_memory(w, h, n)))
        return
    if a.child_bake:
        print(json.dumps(_child_bake(a.child_bake)))
        return
    if a.child_speed:
        print(json.dumps(speed(a.quick)))
        return
    out = os.path.join(ROOT, "docs", "benchmarks")
    if a.memory_only:
        with open(os.path.join(out, "frame_cost.json")) as f:
            res = json.load(f)
        res["memory"] = memory(a.quick)
        with open(os.path.join(out, "frame_cost.json"), "w") as f:
            json.dump(res, f, indent=1)
        write_md(res, os.path.join(out, "frame_cost.md"))
        return
    from vem_lights.core.pipeline.settings import DEFAULTS
    res = {"cpu": cpu(), "block_pixels_per_light": DEFAULTS.block_pixels_per_light}
    print(f"CPU: {res['cpu']}", flush=True)
    print("== SIMD build (AVX2 kernels picked at run time)", flush=True)
    res["simd"] = {"speed": speed(a.quick)}
    if not a.no_generic:
        print("== baseline build (generic x86-64, -DVEM_NO_CLONES: no AVX2 kernels built)", flush=True)
        with tempfile.TemporaryDirectory() as tmp:
            lib = generic_build(tmp)
            args = [sys.executable, os.path.abspath(__file__), "--child-speed"] + (["--quick"] if a.quick else [])
            r = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=_env(lib + os.pathsep + ROOT))
            if r.returncode:
                raise RuntimeError(r.stderr[-3000:])
            print(r.stdout.rsplit("\n", 2)[0], flush=True)
            res["generic"] = {"speed": json.loads(r.stdout.strip().splitlines()[-1])}
    if not a.no_memory:
        res["memory"] = memory(a.quick)
    if a.quick:
        return
    with open(os.path.join(out, "frame_cost.json"), "w") as f:
        json.dump(res, f, indent=1)
    chart(res, os.path.join(out, "frame_cost.png"))
    write_md(res, os.path.join(out, "frame_cost.md"))
    print(open(os.path.join(out, "frame_cost.md")).read())


if __name__ == "__main__":
    main()
