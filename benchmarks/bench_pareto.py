#!/usr/bin/env python3
"""Speed against accuracy: every method's error against its time per frame, with
the physical limit of reading the map once, all measured in one run on the same maps.

Methods: ours = every warp × estimator the sampler offers (sampler.WARPS × ESTIMATORS; the
sampler's default pair is "ours"), the temporal pipeline with its run-time defaults as it runs per
frame ("ours:pipeline", steady state on a still frame), and every baseline of core.baselines.
Time per frame: for each map the fastest of ``reps`` calls in process CPU time (common.min_time;
this 2-core machine is shared),
then the median over maps. Error: relative RMS irradiance / shadow error (bench_accuracy's
metrics and exact fields), median over maps.

Physical limit: the time to stream the frame's bytes through memory once — frame bytes ÷ the
fastest read rate measured here (memcpy and a float64 sum over a 64 MiB buffer, far larger than
the caches) — and, for reference, a memcpy of the frame itself while it sits in cache.

    .venv/bin/python benchmarks/bench_pareto.py --quick --out /tmp/p    # standalone
Normally run by benchmarks/run_all.py (scripts/benchmarks.sh).
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, bundled_maps, implementation, machine, min_time, write_json  # noqa: E402

import bench_accuracy  # noqa: E402
from vem_eval import metrics  # noqa: E402
from vem_eval.baselines import BASELINES  # noqa: E402
from vem_lights.core.sampling import sampler  # noqa: E402
from vem_lights.core.temporal import temporal_sampler  # noqa: E402

PARETO_METRICS = ("irradiance", "shadow")
OURS = "ours"                  # the sampler's default warp/estimator
PIPELINE = "ours:pipeline"     # the temporal pipeline's defaults, per frame


def sampler_methods():
    """name -> f(map, n) for every warp × estimator; the default pair is named 'ours'."""
    out = {}
    for warp in sampler.WARPS:
        for est in sampler.ESTIMATORS:
            default = warp == sampler.DEFAULT_WARP and est == sampler.DEFAULT_ESTIMATOR
            name = OURS if default else f"ours:{warp}/{est}"
            out[name] = (lambda m, n, w=warp, e=est: sampler.sample_lights(m, n, warp=w, estimator=e))
    return dict(sorted(out.items(), key=lambda kv: kv[0] != OURS))


def pipeline_frame(m, n, reps):
    """The temporal pipeline (run-time defaults) stepping on a still frame: (fastest step s,
    lights once the filter has settled, description)."""
    p = temporal_sampler.TemporalSampler.from_options(n)
    warm = int(np.ceil(p.delay_frames)) + 2
    for _ in range(warm):
        lights = p.step(m)
    t, lights = min_time(lambda: p.step(m), reps)
    return t, lights


def physical_limit(frame_bytes, big_mib=64, reps=5):
    """Seconds to read frame_bytes once: from memory (frame bytes / fastest measured read rate over
    a big_mib buffer) and from cache (memcpy of a frame-sized buffer)."""
    big = np.ones(big_mib * 2 ** 20 // 8)
    dst = np.empty_like(big)
    t_copy, _ = min_time(lambda: np.copyto(dst, big), reps)
    t_sum, _ = min_time(lambda: big.sum(), reps)
    rate = big.nbytes / min(t_copy, t_sum)           # bytes read per second, best of the two
    small = np.ones(max(frame_bytes // 8, 1))
    sdst = np.empty_like(small)
    t_cache, _ = min_time(lambda: np.copyto(sdst, small), 200)
    return {"frame_bytes": int(frame_bytes), "read_rate_GBps": rate / 1e9,
            "memcpy_rate_GBps": big.nbytes / t_copy / 1e9, "sum_rate_GBps": big.nbytes / t_sum / 1e9,
            "stream_from_memory_s": frame_bytes / rate, "memcpy_in_cache_s": t_cache,
            "buffer_mib": big_mib}


def run(maps, ns, reps=3, skip=(), exact=None, scene=None, log=print):
    """{method: {n: {...}}} with per-map fastest time and errors, medians over maps."""
    scene = scene or metrics.ShadowScene()
    exact = exact or {k: bench_accuracy.exact_fields(m, scene) for k, m in maps.items()}
    methods = dict(sampler_methods())
    methods[PIPELINE] = None
    methods.update({k: f for k, f in BASELINES.items() if k not in skip})
    res = {}
    for meth, f in methods.items():
        res[meth] = {"implementation": implementation(meth), "by_n": {}}
        for n in ns:
            times, errs, failure = {}, {}, None
            for name, m in maps.items():
                try:
                    if f is None:
                        t, lights = pipeline_frame(m, n, reps)
                    else:
                        f(m, n)                                 # warm caches, first-call set-up
                        t, lights = min_time(lambda: f(m, n), reps, budget_s=5.0)
                except Exception as exc:   # a method under construction must not sink the run
                    failure = f"{type(exc).__name__}: {exc}"
                    break
                times[name] = t
                e = bench_accuracy.errors(lights, exact[name], scene)
                errs[name] = {k: e[k] for k in PARETO_METRICS}
            if failure:
                res[meth]["by_n"][n] = {"failed": failure}
                log(f"pareto {meth:22s} N={n:5d} FAILED {failure}")
                continue
            med = {k: float(np.median([e[k] for e in errs.values()])) for k in PARETO_METRICS}
            tm = float(np.median(list(times.values())))
            res[meth]["by_n"][n] = {"time_s": tm, "error": med, "time_s_per_map": times, "error_per_map": errs}
            log(f"pareto {meth:22s} N={n:5d} {1e3 * tm:9.3f} ms  irr {100 * med['irradiance']:7.3f}%  "
                f"shadow {100 * med['shadow']:7.3f}%")
    return res


def write_chart(doc, path, claims=None):
    """One panel per metric: error (log) against time per frame (log), one line per method
    through its N values, the physical limit as a vertical line; below, the accuracy and time
    claims of the same run, PASS or FAIL with their ratios."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, lim = doc["results"], doc["physical_limit"]
    fig, axes = plt.subplots(1, len(PARETO_METRICS), figsize=(14, 7.5))
    colours = plt.cm.tab20.colors
    for ax, metric in zip(axes, PARETO_METRICS):
        for i, (meth, v) in enumerate(res.items()):
            pts = [(int(n), c) for n, c in v["by_n"].items() if "time_s" in c]
            if not pts:
                continue
            pts.sort()
            xs = [1e3 * c["time_s"] for _, c in pts]
            ys = [100 * c["error"][metric] for _, c in pts]
            ours = meth.startswith("ours")
            ax.loglog(xs, ys, "-o" if ours else "--s", color=colours[i % len(colours)], ms=4,
                      lw=2.2 if meth in (OURS, PIPELINE) else 1.1,
                      label=f"{meth} — {v['implementation']}")
            for (n, _), x, y in zip(pts, xs, ys):
                ax.annotate(str(n), (x, y), fontsize=6, xytext=(2, 2), textcoords="offset points")
        x_lim = 1e3 * lim["stream_from_memory_s"]
        ax.axvline(x_lim, color="k", lw=1.5)
        ax.text(x_lim, ax.get_ylim()[0], f" read the map once\n ({x_lim * 1e3:.0f} µs)", fontsize=7,
                va="bottom")
        ax.set_xlabel("CPU time per frame (ms, log) — fastest of repeats, median over maps")
        ax.set_ylabel(f"{metric} error, relative RMS (%, log) — median over maps")
        ax.set_title(f"{metric}: accuracy against speed (labels = N)")
        ax.grid(True, which="both", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower left", ncol=2, bbox_to_anchor=(0.01, 0.0))
    if claims:
        cs = [c for c in claims if c["group"] in ("accuracy", "time") and not c.get("info")]
        bad = [c for c in cs if not c["pass"]]
        txt = [f"claims (this run): {len(cs) - len(bad)}/{len(cs)} accuracy & time claims pass"]
        txt += [f"FAIL {c['claim']}: {c['value']:.2f}×" for c in bad[:10] if c["value"] is not None]
        if len(bad) > 10:
            txt.append(f"… and {len(bad) - 10} more (claims.md)")
        fig.text(0.99, 0.005, "\n".join(txt), ha="right", va="bottom", fontsize=7,
                 color="red" if bad else "green")
    fig.suptitle(f"Speed against accuracy, {doc['meta']['resolution'][0]}×{doc['meta']['resolution'][1]} maps, "
                 f"{doc['meta']['machine']}", fontsize=9)
    fig.tight_layout(rect=(0, 0.2, 1, 1))
    fig.savefig(path, dpi=105)
    plt.close(fig)
    return path


def markdown(doc):
    res, lim = doc["results"], doc["physical_limit"]
    ns = doc["meta"]["ns"]
    lines = ["# Speed against accuracy (Pareto)", "",
             f"Generated by `benchmarks/bench_pareto.py` via `scripts/benchmarks.sh` ({doc['meta']['when']}, "
             f"{doc['meta']['machine']}). Maps: {', '.join(doc['meta']['maps'])}, "
             f"{doc['meta']['resolution'][0]}×{doc['meta']['resolution'][1]}. Time per frame: process CPU time, fastest of "
             f"{doc['meta']['reps']} calls per map, median over maps, one core of a shared machine; compare "
             "within this run only. Error: relative RMS against the exact integrals, median over maps.", "",
             f"Physical limit: reading the frame's {lim['frame_bytes']} bytes once — "
             f"**{1e6 * lim['stream_from_memory_s']:.0f} µs** from memory at the fastest read rate measured "
             f"here ({lim['read_rate_GBps']:.1f} GB/s over a {lim['buffer_mib']} MiB buffer: memcpy "
             f"{lim['memcpy_rate_GBps']:.1f}, float64 sum {lim['sum_rate_GBps']:.1f} GB/s); "
             f"{1e6 * lim['memcpy_in_cache_s']:.0f} µs to memcpy it while it sits in cache.", "",
             "| method | implementation | " + " | ".join(f"N={n} ms | irr % | shadow % | × limit" for n in ns) + " |",
             "|---|---|" + "---:|---:|---:|---:|" * len(ns)]
    for meth, v in res.items():
        cells = []
        for n in ns:
            c = v["by_n"].get(str(n), v["by_n"].get(n, {}))
            if "time_s" not in c:
                cells.append("failed | | |")
                continue
            cells.append(f"{1e3 * c['time_s']:.2f} | {100 * c['error']['irradiance']:.3f} | "
                         f"{100 * c['error']['shadow']:.3f} | {c['time_s'] / lim['stream_from_memory_s']:.0f}×")
        lines.append(f"| {meth} | {v['implementation']} | " + " | ".join(cells) + " |")
    lines += ["", "`ours` = the sampler's default (warp " + doc["meta"]["default_warp"] + ", estimator "
              + doc["meta"]["default_estimator"] + "); `ours:pipeline` = the temporal pipeline with its run-time "
              "defaults (" + doc["meta"]["pipeline_defaults"] + "), one step on a still frame after the filter "
              "has settled. Chart: `pareto.png`; all figures per map in `pareto.json`.", ""]
    return "\n".join(lines)


def pipeline_defaults():
    keep = [f"{k}={v!r}" for k, v in temporal_sampler.TemporalSampler.option_defaults().items()
            if k not in ("n", "capacity", "use_native", "sanitize", "layout")]
    return ", ".join(keep)


def build(maps, ns, reps, skip=(), exact=None, scene=None, log=print):
    t0 = time.perf_counter()
    lim = physical_limit(next(iter(maps.values())).nbytes)
    res = run(maps, ns, reps, skip, exact, scene, log)
    m0 = next(iter(maps.values()))
    return {"meta": {"when": time.strftime("%Y-%m-%d %H:%M"), "machine": machine(), "maps": list(maps),
                     "resolution": [m0.shape[1], m0.shape[0]], "ns": list(ns), "reps": reps,
                     "skipped": list(skip), "default_warp": sampler.DEFAULT_WARP,
                     "default_estimator": sampler.DEFAULT_ESTIMATOR, "pipeline_defaults": pipeline_defaults(),
                     "seconds": time.perf_counter() - t0},
            "physical_limit": lim, "results": res}


def write(doc, out, claims=None):
    os.makedirs(out, exist_ok=True)
    write_json(os.path.join(out, "pareto.json"), doc)
    write_chart(doc, os.path.join(out, "pareto.png"), claims)
    with open(os.path.join(out, "pareto.md"), "w", encoding="utf-8") as fh:
        fh.write(markdown(doc))


def main(argv=None):
    ap = argparse.ArgumentParser(description="speed against accuracy (docs/benchmarks/pareto.*)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=DOCS)
    args = ap.parse_args(argv)
    maps, _ = bundled_maps(4)
    if args.quick:
        maps = {k: maps[k] for k in list(maps)[:3]}
    ns = (16, 64) if args.quick else (16, 64, 256)
    doc = build(maps, ns, 2 if args.quick else 3, ("kollig_keller",) if args.quick else ())
    write(doc, args.out)
    print(f"wrote {args.out}/pareto.json, pareto.md, pareto.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
