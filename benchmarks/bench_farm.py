"""Farm scaling on this machine: the same 48 frames of a baked rig rendered by the Dask farm's
embedded cluster with 1 worker and with 2 workers in one run (alternated, best of --repeats),
plus the per-chunk overhead (bpy import once per worker, .blend load once per chunk) and the
per-frame render time, which docs/farm.md's model uses.

Measured: wall time of ``vem_lights.farm.dask_farm.render`` (cluster start included; wall is
what a farm sells, so not thread CPU time), the CPU time the worker processes got inside their
chunks (process CPU, render threads included: on a shared machine this says how many cores the
workers actually had), per-chunk .blend load (wall and thread CPU of the bpy thread), per-frame
render wall, the load average before and after each run.

    .venv/bin/python benchmarks/bench_farm.py [--frames 48] [--res 128x96] [--samples 8]
        [--chunk 6] [--repeats 1] [--json OUT]
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


def cpu_model():
    model, flags = "?", set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and model == "?":
                    model = line.split(":", 1)[1].strip()
                elif line.startswith("flags") and not flags:
                    flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    isa = ", ".join(x for x in ("avx2", "avx512f") if x in flags) or "no avx2"
    return f"{model} ({isa}), {os.cpu_count()} cores, shared"


def model(frames, nodes, chunk, frame_s, chunk_s, start_s):
    """Makespan of ``frames`` on ``nodes`` single-process workers cut into chunks of ``chunk``:
    every worker starts once (start_s: bpy import, connect), then runs whole rounds of chunks,
    each chunk costing its overhead (chunk_s: .blend load, scene set-up) plus chunk × frame_s.
    The last round may be partial (that is the tail a too-large chunk costs)."""
    import math

    chunks = math.ceil(frames / chunk)
    rounds = math.ceil(chunks / nodes)
    wall = start_s + rounds * (chunk_s + chunk * frame_s)
    ideal = frames * frame_s / nodes
    return wall, ideal / wall


def print_model(frame_s, chunk_s, start_s, label, frames=12600):
    print(f"  model, {frames} frames, {label}: frame {frame_s:g} s, chunk overhead {chunk_s:g} s, "
          f"worker start {start_s:g} s")
    for nodes in (10, 100):
        for chunk in (1, 10, 25, 126):
            wall, eff = model(frames, nodes, chunk, frame_s, chunk_s, start_s)
            print(f"    {nodes:3d} nodes, chunk {chunk:3d}: {wall / 3600:7.2f} h  efficiency {eff * 100:5.1f} %"
                  f"  (a lost chunk costs {chunk * frame_s / 60:.1f} min)")


def run(blend, frames, res, samples, chunk, workers, threads):
    from vem_lights.farm import dask_farm

    out = tempfile.mkdtemp(prefix="bench_farm_")
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    rep = dask_farm.render(blend, out, frames=f"1-{frames}", chunk=chunk, workers=workers, res=res,
                           samples=samples, render_threads=threads)
    wall = time.perf_counter() - t0
    assert not rep["missing"], rep["missing"]
    return {"workers": workers, "threads": threads, "wall_s": wall, "load_before": load0,
            "load_after": os.getloadavg()[0],
            "open_s": [c["open_s"] for c in rep["chunks"]], "open_cpu_s": [c["open_cpu_s"] for c in rep["chunks"]],
            "frame_s": [t for c in rep["chunks"] for t in c["frame_s"]],
            "bpy_import_s": sorted({c["bpy_import_s"] for c in rep["chunks"]}),
            "worker_cpu_s": sum(c["cpu_s"] for c in rep["chunks"])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--res", default="128x96")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--chunk", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=1, help="alternated repeats; best wall of each kept")
    ap.add_argument("--json", help="write the measurements here")
    a = ap.parse_args(argv)

    from vem_eval.farm_rig import make_rig_blend

    blend = make_rig_blend(tempfile.mkdtemp(prefix="bench_farm_rig_"), frames=a.frames)
    configs = [(1, 1), (2, 1), (1, 2)]   # (worker processes, Cycles threads each)
    runs = {c: [] for c in configs}
    for _ in range(a.repeats):
        for w, t in configs:
            runs[(w, t)].append(run(blend, a.frames, a.res, a.samples, a.chunk, w, t))
    best = {c: min(r, key=lambda x: x["wall_s"]) for c, r in runs.items()}
    one, two, one2 = best[(1, 1)], best[(2, 1)], best[(1, 2)]
    allr = [x for r in runs.values() for x in r]
    open_s = statistics.median(v for x in allr for v in x["open_s"])
    open_cpu = statistics.median(v for x in allr for v in x["open_cpu_s"])
    frame_1t = statistics.median(one["frame_s"])
    imp = statistics.median(v for x in allr for v in x["bpy_import_s"])
    print(f"farm benchmark: {a.frames} frames {a.res}, Cycles {a.samples} samples, chunk {a.chunk}; "
          f"CPU {cpu_model()}")
    for (w, t), x in best.items():
        print(f"  {w} worker(s) × {t} render thread(s): {x['wall_s']:.1f} s wall, workers got "
              f"{x['worker_cpu_s'] / x['wall_s']:.2f} cores on average ({x['worker_cpu_s']:.1f} s CPU in chunks; "
              f"load average {x['load_before']:.1f} → {x['load_after']:.1f})")
    print(f"  speedup 2 workers / 1 worker (1 thread each): {one['wall_s'] / two['wall_s']:.2f}×")
    print(f"  CPU per frame (1 worker × 1 thread): {one['worker_cpu_s'] / a.frames:.2f} s; "
          f"2 workers got {two['worker_cpu_s'] / two['wall_s'] / (one['worker_cpu_s'] / one['wall_s']):.2f}× "
          f"the CPU share of 1 worker")
    print(f"  speedup 2 workers × 1 thread / 1 worker × 2 threads: {one2['wall_s'] / two['wall_s']:.2f}×")
    print(f"  per worker: bpy import {imp:.2f} s; per chunk: .blend load {open_s * 1e3:.0f} ms wall "
          f"({open_cpu * 1e3:.0f} ms thread CPU); per frame (1 thread): {frame_1t:.2f} s wall")
    print_model(frame_1t, open_s, imp, "measured here")
    print_model(60.0, 5.0, imp + 3.0, "assumed production frame (HD Cycles)")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"cpu": cpu_model(), "args": vars(a),
                       "runs": {f"{w}x{t}": r for (w, t), r in runs.items()},
                       "speedup_2w_vs_1w": one["wall_s"] / two["wall_s"],
                       "speedup_2w_vs_1w2t": one2["wall_s"] / two["wall_s"],
                       "bpy_import_s": imp, "open_s": open_s, "open_cpu_s": open_cpu,
                       "frame_s_1thread": frame_1t}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
