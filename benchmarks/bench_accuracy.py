#!/usr/bin/env python3
"""Accuracy of every light extractor against exact integrals over the map (the
accuracy targets and the median-cut ratio), written to docs/benchmarks/accuracy.{json,md} and accuracy_*.png.

Maps: the eight bundled HDRIs, sanitized, box-filtered to 256×128 (energy kept).
Errors (vem_eval.metrics, relative RMS normalised by the RMS of the exact field):
  irradiance — 256 spherical-Fibonacci normals, unshadowed;
  shadow     — plane z = 0 under a sphere (r 1, centre 1.5 up), 64×64 points on [−4, 4]²;
  glossy     — normalised Phong lobe, exponent 32, 256 reflection directions.
Methods: ours = every warp × estimator the sampler lists (sampling.sampler.WARPS / ESTIMATORS),
each with the raw Halton points and with the relaxed table (presets/pointsets); baselines =
vem_eval.baselines. Reported: the median over the maps. Seconds per call are recorded
too (mean over maps, this shared machine; comparable within one run only).

    .venv/bin/python benchmarks/bench_accuracy.py            # full: N = 4 … 1024
    .venv/bin/python benchmarks/bench_accuracy.py --quick    # N = 64, 256, relaxed points only,
                                                             # no Kollig–Keller, no files written
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, bundled_maps  # noqa: E402

from vem_eval import metrics  # noqa: E402
from vem_eval.baselines import BASELINES  # noqa: E402
from vem_lights.core.sampling import halton, pointset, sampler  # noqa: E402

METRICS = ("irradiance", "shadow", "glossy")
TARGETS = {64: {"irradiance": 0.006, "shadow": 0.013}, 256: {"irradiance": 0.0010, "shadow": 0.0045}}
QUOTED = {  # published figures of other methods, "for scale"
    "median_cut": {64: (0.0100, 0.0246), 256: (0.0017, 0.0060)},
    "standard inversion": {64: (0.0499, 0.0429), 256: (0.0189, 0.0151)},
}


def our_methods(quick=False):
    """name -> f(map, n): every warp × estimator × point set the sampler offers today."""
    table = pointset.load()["points"]
    sets = {"relaxed": lambda n: table[:n]}
    if not quick:
        sets["halton"] = lambda n: halton.halton_2d(n)
    out = {}
    for warp in sampler.WARPS:
        for est in sampler.ESTIMATORS:
            for pname, pts in sets.items():
                def f(m, n, warp=warp, est=est, pts=pts):
                    return sampler.sample_lights(m, n, warp=warp, estimator=est, points=pts(n))
                out[f"ours:{warp}/{est}/{pname}"] = f
    return out


def exact_fields(m, scene):
    q = metrics.pixel_moments.MapQuadrature(m)
    return {"irradiance": metrics.irradiance_exact(q),
            "shadow": metrics.shadow_exact(q, scene),
            "glossy": metrics.glossy_exact(q)}


def errors(lights, exact, scene):
    return {"irradiance": metrics.relative_rms(metrics.irradiance_lights(lights), exact["irradiance"]),
            "shadow": metrics.relative_rms(metrics.shadow_lights(lights, scene), exact["shadow"]),
            "glossy": metrics.relative_rms(metrics.glossy_lights(lights), exact["glossy"])}


def run(ns, methods, maps, scene, log=print):
    exact = {name: exact_fields(m, scene) for name, m in maps.items()}
    res = {}
    for meth, f in methods.items():
        res[meth] = {}
        for n in ns:
            per_map, secs, failure = {}, [], None
            for name, m in maps.items():
                try:
                    t0 = time.perf_counter()
                    lights = f(m, n)
                    secs.append(time.perf_counter() - t0)
                except Exception as exc:    # a method under construction must not sink the run
                    failure = f"{type(exc).__name__}: {exc}"
                    break
                per_map[name] = errors(lights, exact[name], scene)
            if failure:
                res[meth][n] = {"failed": failure}
                log(f"{meth:32s} N={n:5d} FAILED {failure}")
                continue
            med = {k: float(np.median([e[k] for e in per_map.values()])) for k in METRICS}
            res[meth][n] = {"median": med, "per_map": per_map, "seconds_mean": float(np.mean(secs))}
            log(f"{meth:32s} N={n:5d} irr {100 * med['irradiance']:7.3f}%  shadow "
                f"{100 * med['shadow']:7.3f}%  glossy {100 * med['glossy']:7.3f}%  {1e3 * np.mean(secs):8.1f} ms")
    return res


def best_ours(res, n, metric):
    """(method, median error) of the best 'ours:' entry at n for a metric."""
    cands = [(v[n]["median"][metric], k) for k, v in res.items()
             if k.startswith("ours:") and n in v and "median" in v[n]]
    if not cands:
        return None, float("nan")
    e, k = min(cands)
    return k, e


def write_charts(res, ns, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = []
    for metric in METRICS:
        fig, ax = plt.subplots(figsize=(8, 5.5))
        ax.set_prop_cycle(color=plt.cm.tab20.colors)     # more methods than tab10 has colours
        for meth, v in res.items():
            xs = [n for n in ns if n in v and "median" in v[n]]
            if not xs:
                continue
            ys = [100 * v[n]["median"][metric] for n in xs]
            style = "-o" if meth.startswith("ours:") else "--s"
            ax.loglog(xs, ys, style, ms=3, lw=1.2, label=meth)
        ax.set_xlabel("number of lights N")
        ax.set_ylabel(f"{metric} error, relative RMS (%) — median over 8 HDRIs")
        ax.set_title(f"{metric} error against N (256×128 maps)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        path = os.path.join(out_dir, f"accuracy_{metric}.png")
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


def markdown(res, ns, meta):
    lines = ["# Accuracy against exact integrals over the map", "",
             "Generated by `benchmarks/bench_accuracy.py` (" + meta["when"] + "). Maps: the eight bundled",
             "HDRIs, sanitized (" + ", ".join(f"{k} {v}" for k, v in meta["sanitized"].items()) +
             " channels zeroed), box-filtered to 256×128.",
             "Errors: relative RMS, sqrt(Σ(E_lights − E_exact)²)/sqrt(Σ E_exact²) over the evaluation",
             "points and RGB channels (`vem_eval/metrics`). Irradiance: 256 Fibonacci normals, exact",
             "per pixel via its vector solid angle. Shadow: plane z = 0 under a sphere r = 1 at height 1.5,",
             "64×64 points on [−4, 4]², visibility at pixel centres. Glossy: normalised Phong lobe, exponent 32.",
             "Each cell is the median over the eight maps; ms = mean time per call on this shared 2-core",
             "machine (numpy baselines, native or numpy sampler as it ships; compare within one run only).", ""]
    show = [n for n in (16, 64, 256, 1024) if n in ns]
    for metric in METRICS:
        lines += [f"## {metric} error (%)", "",
                  "| method | " + " | ".join(f"N={n}" for n in show) + " |",
                  "|---|" + "---:|" * len(show)]
        for meth, v in res.items():
            cells = []
            for n in show:
                c = v.get(n, {})
                cells.append(f"{100 * c['median'][metric]:.3f}" if "median" in c else "failed")
            lines.append(f"| {meth} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += ["## Targets, best of ours", "",
              "| N | metric | target | best of ours | method | met |", "|---|---|---:|---:|---|---|"]
    for n, t in TARGETS.items():
        if n not in ns:
            continue
        for metric, goal in t.items():
            k, e = best_ours(res, n, metric)
            lines.append(f"| {n} | {metric} | {100 * goal:.2f} % | {100 * e:.3f} % | {k} | "
                         f"{'yes' if e <= goal else '**no**'} |")
    lines += ["", "## Ratio best-of-ours / median cut (claim: ≤ 0.7 at every N ≥ 16)", "",
              "| N | irradiance | shadow |", "|---|---:|---:|"]
    for n in ns:
        if n < 16 or "median" not in res.get("median_cut", {}).get(n, {}):
            continue
        r = [best_ours(res, n, m)[1] / res["median_cut"][n]["median"][m] for m in ("irradiance", "shadow")]
        lines.append(f"| {n} | {r[0]:.2f}{'' if r[0] <= 0.7 else ' (fails)'} | {r[1]:.2f}{'' if r[1] <= 0.7 else ' (fails)'} |")
    lines += ["", "## Against the published figures (irradiance / shadow, %)", "",
              "| method | N | quoted | measured here |", "|---|---|---|---|"]
    ours_std = "ours:standard/paper/relaxed"
    for label, key in (("median_cut", "median_cut"), ("standard inversion", ours_std)):
        for n, (qi, qs) in QUOTED[label].items():
            c = res.get(key, {}).get(n, {})
            got = f"{100 * c['median']['irradiance']:.2f} / {100 * c['median']['shadow']:.2f}" if "median" in c else "—"
            lines.append(f"| {label} ({key}) | {n} | {100 * qi:.2f} / {100 * qs:.2f} | {got} |")
    lines += ["", "Charts: `accuracy_irradiance.png`, `accuracy_shadow.png`, `accuracy_glossy.png`; "
              "all numbers, per map, in `accuracy.json`.", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description="accuracy benchmark (docs/benchmarks/accuracy.*)")
    ap.add_argument("--quick", action="store_true", help="a sanity run in seconds; writes no files")
    ap.add_argument("--out", default=DOCS)
    ap.add_argument("--only", default="", help="comma-separated substrings of method names to run")
    ap.add_argument("--replot", action="store_true", help="redraw charts and accuracy.md from accuracy.json")
    args = ap.parse_args(argv)
    if args.replot:
        with open(os.path.join(args.out, "accuracy.json"), encoding="utf-8") as fh:
            doc = json.load(fh)
        res = {k: {int(n): c for n, c in v.items()} for k, v in doc["results"].items()}
        write_charts(res, doc["meta"]["ns"], args.out)
        with open(os.path.join(args.out, "accuracy.md"), "w", encoding="utf-8") as fh:
            fh.write(markdown(res, doc["meta"]["ns"], doc["meta"]))
        return 0
    ns = [64, 256] if args.quick else [2 ** k for k in range(2, 11)]
    t0 = time.perf_counter()
    maps, sanitized = bundled_maps(4)
    scene = metrics.ShadowScene()
    methods = dict(our_methods(args.quick))
    methods.update({k: f for k, f in BASELINES.items() if not (args.quick and k == "kollig_keller")})
    if args.only:
        keys = [s for s in args.only.split(",") if s]
        methods = {k: f for k, f in methods.items() if any(s in k for s in keys)}
    res = run(ns, methods, maps, scene)
    for n in TARGETS:
        if n in ns:
            for metric, goal in TARGETS[n].items():
                k, e = best_ours(res, n, metric)
                print(f"target N={n} {metric}: best of ours {100 * e:.3f}% ({k}) vs {100 * goal:.2f}% "
                      f"{'met' if e <= goal else 'MISSED'}")
    print(f"total {time.perf_counter() - t0:.1f} s")
    if args.quick:
        return 0
    os.makedirs(args.out, exist_ok=True)
    meta = {"when": time.strftime("%Y-%m-%d %H:%M"), "maps": list(maps), "resolution": [256, 128],
            "sanitized": sanitized, "ns": ns, "scene": scene.__dict__, "normals": 256,
            "glossy_exponent": 32.0, "warps": list(sampler.WARPS), "estimators": list(sampler.ESTIMATORS),
            "pointset": {k: v for k, v in pointset.load().items() if k in ("version", "sha256", "parameters")}}
    with open(os.path.join(args.out, "accuracy.json"), "w", encoding="utf-8") as fh:
        json.dump({"meta": meta, "results": {k: {str(n): c for n, c in v.items()} for k, v in res.items()}},
                  fh, indent=1)
    write_charts(res, ns, args.out)
    with open(os.path.join(args.out, "accuracy.md"), "w", encoding="utf-8") as fh:
        fh.write(markdown(res, ns, meta))
    print(f"wrote {args.out}/accuracy.json, accuracy.md, accuracy_*.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
