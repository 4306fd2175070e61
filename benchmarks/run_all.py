#!/usr/bin/env python3
"""Regenerate docs/benchmarks/ in one run: error against N for every method (bench_accuracy),
error against time per frame with the physical limit (bench_pareto), stability per sequence and
method (bench_sequences), the claims measured in this same run (claims.{json,md,png}) — each PASS
or FAIL with its figures — and, each by its own script, the disk metric's scene rendered in Cycles
(cycles_shadow.py → report_cycles.py: cycles_shadow.{json,md}), error against N per HDRI as
Blender renders the rig with the Cycles figures beside it (bench_accuracy_disk.py:
accuracy_disk.{json,md,png}) and the error-targeted light count against the oracle N
(bench_error_target.py: error_target.{json,md,png}). The README's "## Results" block (between the
results markers) is rewritten from them whenever the output is docs/benchmarks; it says for each
part when and at which code it was measured (run_all.json), so a part not rerun shows as stale.

    bash scripts/benchmarks.sh            # full: 8 maps, N = 4 … 1024, 32-frame sequences, Cycles at
                                          # 128 spp on 8 HDRIs (hours on a shared 2-core machine)
    bash scripts/benchmarks.sh --quick    # 3 maps, N = 16, 64, 256 (Pareto 16, 64); 12 frames; no
                                          # Kollig–Keller; Cycles on 2 HDRIs at 32 spp; writes to out/benchmarks-quick/
    bash scripts/benchmarks.sh --parts disk,error_target    # those parts only; the rest read back
Options: --out DIR, --parts P,…, --frames T, --maps K, --skip-accuracy (reuse DIR/accuracy.json), --no-readme,
--replot (claims, tables, charts, README again from DIR/*.json), --tiny (the smoke test's seconds; no Cycles).
Nothing here is tuned to the data: thresholds are the issue's, methods run with their defaults.
"""
import argparse
import json
import os
import re
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, ROOT, bundled_maps, implementation, machine, write_json  # noqa: E402

import bench_accuracy  # noqa: E402
import bench_pareto  # noqa: E402
import bench_sequences  # noqa: E402
from vem_eval import metrics
from vem_lights.core import paths  # noqa: E402
from vem_eval.baselines import BASELINES  # noqa: E402
from vem_lights.core.sampling import pointset, sampler  # noqa: E402

ACC_RATIO = 0.7        # the accuracy claim: ours ≤ 0.7 × median cut at every N ≥ 16
PAN_FLICKER_RATIO = 0.4
SEQ_CLAIMS = (("irradiance_flicker_pct", "irradiance flicker", "%"),
              ("motion_excess_deg", "light-set motion beyond the map's", "°/frame"),
              ("irradiance_error_pct_mean", "per-frame irradiance error", "%"))
# Resolution of each stability figure: differences below it are measurement noise (the LP solver's
# tolerance, float32 maps), so "ours ≤ best" is read as ours ≤ best + resolution. Fixed a priori.
RESOLUTION = {"irradiance_flicker_pct": 1e-3, "motion_excess_deg": 1e-3, "irradiance_error_pct_mean": 1e-3}
README_BEGIN = "<!-- results:begin (written by benchmarks/run_all.py) -->"
README_END = "<!-- results:end -->"


# ---------------------------------------------------------------- accuracy (bench_accuracy)


def _cross_term(row):
    """A Cycles error from the two-seed cross term; a term that came out ≤ 0 is below what the
    renders resolve, not zero error."""
    v = row["rel_rms_unbiased"]
    return f"{100 * v:.2f} %" if v > 0 else "below resolution"

def accuracy(maps, sanitized, ns, quick, scene, out, log=print):
    methods = {"ours": lambda m, n: sampler.sample_lights(m, n)}        # the shipped default
    methods.update(bench_accuracy.our_methods(quick))
    methods.update({k: f for k, f in BASELINES.items() if not (quick and k == "kollig_keller")})
    res = bench_accuracy.run(ns, methods, maps, scene, log=log)
    meta = {"when": time.strftime("%Y-%m-%d %H:%M"), "maps": list(maps),
            "resolution": [next(iter(maps.values())).shape[1], next(iter(maps.values())).shape[0]],
            "sanitized": sanitized, "ns": ns, "scene": scene.__dict__, "normals": 256,
            "glossy_exponent": 32.0, "warps": list(sampler.WARPS), "estimators": list(sampler.ESTIMATORS),
            "ours": f"sampler default: warp {sampler.DEFAULT_WARP}, estimator {sampler.DEFAULT_ESTIMATOR}, "
                    "default points", "machine": machine(),
            "pointset": {k: v for k, v in pointset.load().items() if k in ("version", "sha256", "parameters")}}
    write_json(os.path.join(out, "accuracy.json"),
               {"meta": meta, "results": {k: {str(n): c for n, c in v.items()} for k, v in res.items()}})
    bench_accuracy.write_charts(res, ns, out)
    with open(os.path.join(out, "accuracy.md"), "w", encoding="utf-8") as fh:
        fh.write(bench_accuracy.markdown(res, ns, meta))
    return res


def load_accuracy(out):
    with open(os.path.join(out, "accuracy.json"), encoding="utf-8") as fh:
        doc = json.load(fh)
    return {k: {int(n): c for n, c in v.items()} for k, v in doc["results"].items()}, doc["meta"]["ns"]


# ---------------------------------------------------------------- claims

def _claim(group, what, value, bound, ok, detail, **kw):
    c = {"group": group, "claim": what, "value": value, "bound": bound, "pass": bool(ok), "detail": detail}
    c.update(kw)
    return c


def accuracy_claims(acc, ns):
    out = []
    for n in ns:
        if n < 16:
            continue
        for metric in ("irradiance", "shadow"):
            o = acc.get("ours", {}).get(n, {})
            mc = acc.get("median_cut", {}).get(n, {})
            if "median" not in o or "median" not in mc:
                out.append(_claim("accuracy", f"N={n} {metric}: ours ≤ {ACC_RATIO} × median cut", None, ACC_RATIO,
                                  False, "missing: " + (o.get("failed") or mc.get("failed") or "not run"),
                                  n=n, metric=metric))
                continue
            r = o["median"][metric] / mc["median"][metric]
            best_k, best_e = bench_accuracy.best_ours(acc, n, metric)
            out.append(_claim("accuracy", f"N={n} {metric}: ours ≤ {ACC_RATIO} × median cut", r, ACC_RATIO,
                              r <= ACC_RATIO,
                              f"ours {100 * o['median'][metric]:.3f} % vs median cut {100 * mc['median'][metric]:.3f} %"
                              f" (best variant of ours: {best_k} {100 * best_e:.3f} %, "
                              f"{best_e / mc['median'][metric]:.2f}×)", n=n, metric=metric))
    return out


def sequence_claims(seqdoc):
    out = []
    baselines = seqdoc["meta"]["baselines"]
    for s, v in seqdoc["sequences"].items():
        res = v["results"]
        ours = res.get(bench_sequences.OURS, {})
        for key, label, unit in SEQ_CLAIMS:
            cands = [(res[b][key], b) for b in baselines if b in res and res[b].get(key) is not None]
            if "failed" in ours or not cands:
                out.append(_claim("stability", f"{s}: {label} ≤ best baseline's", None, None, False,
                                  "ours failed: " + ours.get("failed", "no baseline"), sequence=s, metric=key,
                                  short=label))
                continue
            best, who = min(cands)
            o = ours[key]
            r = o / best if best > 0 else (0.0 if o == 0 else float("inf"))
            out.append(_claim("stability", f"{s}: {label} ≤ best baseline's", r, 1.0, o <= best + RESOLUTION[key],
                              f"ours {o:.4g} {unit} vs {who} {best:.4g} {unit}", sequence=s, metric=key,
                              short=f"{label} {r:.2f}× {who}"))
            if key == "irradiance_flicker_pct" and v["kind"] == "pan":
                out.append(_claim("stability", f"{s}: {label} ≤ {PAN_FLICKER_RATIO} × best baseline's (pan)", r,
                                  PAN_FLICKER_RATIO, o <= PAN_FLICKER_RATIO * best + RESOLUTION[key],
                                  f"ours {o:.4g} {unit} vs {who} {best:.4g} {unit}", sequence=s, metric=key,
                                  short=f"flicker {r:.2f}× {who} > {PAN_FLICKER_RATIO}×"))
    return out


def time_claims(pdoc):
    out = []
    res, lim = pdoc["results"], pdoc["physical_limit"]["stream_from_memory_s"]
    for n in pdoc["meta"]["ns"]:
        o = res.get(bench_pareto.OURS, {}).get("by_n", {}).get(n, {})
        p = res.get(bench_pareto.PIPELINE, {}).get("by_n", {}).get(n, {})
        if "time_s" not in o:
            continue
        for b in BASELINES:
            c = res.get(b, {}).get("by_n", {}).get(n, {})
            if "time_s" not in c:
                continue
            r = o["time_s"] / c["time_s"]
            extra = f"; pipeline {1e3 * p['time_s']:.2f} ms ({p['time_s'] / c['time_s']:.2f}×)" if "time_s" in p else ""
            out.append(_claim("time", f"N={n}: ours per frame ≤ {b} ({res[b]['implementation']})", r, 1.0, r <= 1.0,
                              f"ours {1e3 * o['time_s']:.2f} ms vs {1e3 * c['time_s']:.2f} ms{extra}", n=n,
                              baseline=b))
        for name, c in (("ours", o), ("ours:pipeline", p)):
            if "time_s" in c:
                out.append(_claim("time", f"N={n}: {name} against reading the map once", c["time_s"] / lim, None,
                                  True, f"{1e3 * c['time_s']:.3f} ms vs {1e6 * lim:.0f} µs (informational: a "
                                  "ratio, no bound)", n=n, info=True))
    return out


def claims_markdown(claims, meta):
    lines = ["# Claims, measured in one run", "",
             f"Generated by `benchmarks/run_all.py` ({meta['when']}, {meta['machine']}, code {meta.get('code', '?')}"
             f"{', QUICK configuration' if meta['quick'] else ''}). "
             "`ours` is what ships: for accuracy and time the sampler's default "
             f"({sampler.DEFAULT_WARP}/{sampler.DEFAULT_ESTIMATOR}); for stability the temporal pipeline's run-time "
             "defaults. Baselines for stability: " + ", ".join(meta["baselines"]) + " (the paper's configuration "
             "counts as a baseline). Ratio = ours / comparator.", "",
             f"**{sum(c['pass'] for c in claims if not c.get('info'))} of "
             f"{sum(1 for c in claims if not c.get('info'))} claims pass.**", "",
             "| group | claim | ratio | bound | result | figures |", "|---|---|---:|---:|---|---|"]
    for c in claims:
        v = "–" if c["value"] is None else f"{c['value']:.3g}"
        b = "–" if c["bound"] is None else f"{c['bound']:g}"
        res = "info" if c.get("info") else ("PASS" if c["pass"] else "**FAIL**")
        lines.append(f"| {c['group']} | {c['claim']} | {v} | {b} | {res} | {c['detail']} |")
    lines += ["", "Charts: `claims.png` (every ratio against its bound), `pareto.png`, `sequences.png`, "
              "`accuracy_*.png`. Definitions and how to rerun: `docs/evaluation.md`.", ""]
    return "\n".join(lines)


def claims_chart(claims, path, quick):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [("accuracy", "accuracy: ours / median cut"), ("stability", "stability: ours / best baseline"),
              ("time", "time per frame: ours / baseline")]
    counts = [sum(1 for c in claims if c["group"] == g and not c.get("info") and c["value"] is not None)
              for g, _ in groups]
    fig, axes = plt.subplots(len(groups), 1, figsize=(12, 2.5 + 0.19 * sum(counts)),
                             gridspec_kw={"height_ratios": [max(k, 1) + 2 for k in counts]})
    for ax, (g, title) in zip(axes, groups):
        cs = [c for c in claims if c["group"] == g and not c.get("info") and c["value"] is not None]
        y = np.arange(len(cs))
        vals = [min(max(c["value"], 1e-3), 1e4) for c in cs]
        ax.barh(y, vals, color=["tab:green" if c["pass"] else "tab:red" for c in cs])
        for yi, c, v in zip(y, cs, vals):
            ax.plot([c["bound"]] * 2, [yi - 0.45, yi + 0.45], "k-", lw=1.5)
            ax.text(v, yi, f" {c['value']:.3g}× {'PASS' if c['pass'] else 'FAIL'}", va="center", fontsize=7)
        ax.set_yticks(y)
        ax.set_yticklabels([c["claim"] for c in cs], fontsize=7)
        ax.invert_yaxis()
        ax.set_xscale("log")
        ax.set_xlim(min(vals + [0.1]) / 2, max(vals + [2.0]) * 8)
        ax.set_title(title + " (ratio, log; black tick = bound; red = FAIL)", fontsize=9)
        ax.grid(True, axis="x", which="major", alpha=0.3)
    n_pass = sum(c["pass"] for c in claims if not c.get("info"))
    n_all = sum(1 for c in claims if not c.get("info"))
    fig.suptitle(f"Claims measured in one run: {n_pass}/{n_all} pass" + (" (QUICK configuration)" if quick else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------- README

def part_stamp(out, part, meta):
    """'measured DATE, code C' of a part (run_all.json), 'measured in this run' for the parts of
    this run, or 'stale: …' for a file run_all did not write from this code."""
    entry = read_manifest(out)["parts"].get(part)
    if part in meta.get("parts", ()):
        return "measured in this run"
    if entry:
        stale = "" if entry["code"] == meta.get("code") else "**stale**: "
        return f"{stale}measured {entry['when']}, code {entry['code']}"
    try:
        with open(os.path.join(out, PARTS[part]), encoding="utf-8") as fh:
            m = json.load(fh).get("meta", {})
        when = m.get("when") or m.get("date") or "an earlier run"
    except (OSError, ValueError):
        return "**not measured**"
    return f"**stale**: measured {when} outside run_all"


def disk_lines(out):
    """Headline of accuracy_disk.json (ours against median cut on the disk metric) and of the
    Cycles renders of cycles_shadow.json, or [] when there is none."""
    lines = []
    try:
        with open(os.path.join(out, "accuracy_disk.json"), encoding="utf-8") as fh:
            d = json.load(fh)
        ratios = {}
        for per in d["hdris"].values():
            for n, r in per["ours"].items():
                ratios.setdefault(int(n), []).append(r["shadow_disk"] / per["median_cut"][n]["shadow_disk"])
        n_all = sum(len(v) for v in ratios.values())
        n_ok = sum(r <= ACC_RATIO for v in ratios.values() for r in v)
        lines.append(f"On the disk metric (each light a disk of its Sun angle), ours ≤ {ACC_RATIO} × median cut's shadow "
                     f"error in **{n_ok} of {n_all}** cases ({len(d['hdris'])} HDRIs × N = "
                     f"{', '.join(str(n) for n in sorted(ratios))}); worst ratio per N: " +
                     ", ".join(f"N = {n}: {max(v):.2f}×" for n, v in sorted(ratios.items())) + ".")
    except (OSError, ValueError, KeyError, TypeError, ZeroDivisionError):
        pass
    try:
        with open(os.path.join(out, "cycles_shadow.json"), encoding="utf-8") as fh:
            c = json.load(fh)
        cells = []
        for name, per in c["hdris"].items():
            o, mc = per["methods"]["ours"], per["methods"]["median_cut"]
            n = "64" if "64" in o else sorted(o, key=int)[0]
            cells.append(f"{name} {_cross_term(o[n])} vs {_cross_term(mc[n])} "
                         f"(noise floor {100 * per['noise_floor_block']:.2f} %)")
        lines.append(f"In Cycles (the same scene rendered, world against rig, noise-free cross term), ours against median "
                     f"cut at N = {n}: " + "; ".join(cells) + ".")
    except (OSError, ValueError, KeyError, TypeError, IndexError):
        pass
    return lines


def error_target_lines(out):
    try:
        with open(os.path.join(out, "error_target.json"), encoding="utf-8") as fh:
            d = json.load(fh)
        t = d["meta"]["target"]
        st = d["still"]
        ok = sum(r["chosen"] <= 1.3 * r["oracle"] and r["true"] <= t for r in st.values())
        worst = max(r["chosen"] / r["oracle"] for r in st.values())
        seq = [r for s in d.get("sequences", {}).values() for r in s["rows"]]
        seq_ok = sum(r["chosen"] <= 1.3 * r["oracle"] and r["true"] <= t for r in seq)
        held = list(d.get("held_out", {}).values())
        held_ok = sum(r["chosen"] <= 1.3 * r["oracle"] and r["true"] <= t for r in held)
        return [f"Error-targeted light count (target {100 * t:g} %): chosen N within 1.3 × the oracle N and true error "
                f"within the target on **{ok} of {len(st)}** HDRIs (largest chosen / oracle {worst:.2f})"
                + (f", on {seq_ok} of {len(seq)} sequence frames" if seq else "")
                + (f", on {held_ok} of {len(held)} held-out maps" if held else "") + "."]
    except (OSError, ValueError, KeyError, TypeError, ZeroDivisionError):
        return []


def readme_block(claims, pdoc, seqdoc, meta, out=DOCS):
    lim = pdoc["physical_limit"]
    n0 = 64 if 64 in pdoc["meta"]["ns"] else pdoc["meta"]["ns"][0]
    rows = []
    for meth, v in pdoc["results"].items():
        c = v["by_n"].get(n0, {})
        if "time_s" in c:
            rows.append(f"| {meth} | {v['implementation']} | {1e3 * c['time_s']:.2f} | "
                        f"{100 * c['error']['irradiance']:.3f} | {100 * c['error']['shadow']:.3f} |")
    fails = [c for c in claims if not c["pass"] and not c.get("info")]
    n_all = sum(1 for c in claims if not c.get("info"))
    seq_rows = []
    for s, v in seqdoc["sequences"].items():
        o = v["results"].get(bench_sequences.OURS, {})
        cands = {k: min((v["results"][b][k], b) for b in seqdoc["meta"]["baselines"]
                        if b in v["results"] and v["results"][b].get(k) is not None)
                 for k, _, _ in SEQ_CLAIMS}
        if "failed" in o:
            continue
        seq_rows.append(f"| {s} | " + " | ".join(f"{o[k]:.3g} / {cands[k][0]:.3g} ({cands[k][1]})"
                                                  for k, _, _ in SEQ_CLAIMS) + " |")
    stamps = "; ".join(f"{part} ({SCRIPTS.get(part, 'run_all')}): {part_stamp(out, part, meta)}" for part in PARTS)
    lines = [README_BEGIN,
             f"Written by `bash scripts/benchmarks.sh` (benchmarks/run_all.py, {meta['when']}, {meta['machine']}, code "
             f"{meta.get('code', '?')}); method, metrics and how to rerun: [docs/evaluation.md](docs/evaluation.md). "
             f"Each part's figures come from one run of it: {stamps}.", "",
             "![speed against accuracy](docs/benchmarks/pareto.png)", "",
             f"Speed against accuracy at N = {n0}, {'×'.join(map(str, pdoc['meta'].get('resolution', (256, 128))))} maps, "
             f"median over {len(pdoc['meta']['maps'])} bundled HDRIs "
             f"(reading the map once from memory: {1e6 * lim['stream_from_memory_s']:.0f} µs):", "",
             "| method | implementation | ms / frame | irradiance error % | shadow error % |",
             "|---|---|---:|---:|---:|", *rows, "",
             f"Stability at N = {seqdoc['meta']['n']} (ours = the temporal pipeline's defaults / best baseline):", "",
             "| sequence | irradiance flicker % | motion beyond the map's °/frame | per-frame irradiance error % |",
             "|---|---|---|---|", *seq_rows, "",
             f"Claims: **{n_all - len(fails)} of {n_all} pass**" + fail_summary(fails) + " Table: "
             "[docs/benchmarks/claims.md](docs/benchmarks/claims.md), chart: "
             "[claims.png](docs/benchmarks/claims.png); stability per sequence: "
             "[sequences.md](docs/benchmarks/sequences.md); error against N: "
             "[accuracy.md](docs/benchmarks/accuracy.md).", "",
             "As Blender renders the rig — error against N per HDRI for ours, median cut and variance minimisation "
             "on the disk metric (solid) and in Cycles (dashed), [accuracy_disk.md](docs/benchmarks/accuracy_disk.md), "
             "Cycles renders [cycles_shadow.md](docs/benchmarks/cycles_shadow.md):", "",
             "![error against N, disk metric and Cycles](docs/benchmarks/accuracy_disk.png)", "",
             *[x for line in disk_lines(out) for x in (line, "")],
             "The error-targeted light count against the oracle N (the smallest N that meets the target, by search "
             "with the exact metric), [error_target.md](docs/benchmarks/error_target.md):", "",
             "![chosen N against oracle N](docs/benchmarks/error_target.png)", "",
             *[x for line in error_target_lines(out) for x in (line, "")],
             README_END]
    return "\n".join(lines)


def fail_summary(fails):
    """'. Failing — accuracy: …; stability: …; time: ….' in a few words per group."""
    if not fails:
        return "."
    parts = []
    acc = {}
    for c in fails:
        if c["group"] == "accuracy":
            acc.setdefault(c["metric"], []).append(str(c["n"]))
    if acc:
        parts.append("accuracy (≤ 0.7× median cut): " + ", ".join(f"{m} at N = {', '.join(ns)}" for m, ns in acc.items()))
    seq = {}
    short = {"irradiance_flicker_pct": "flicker", "motion_excess_deg": "motion", "irradiance_error_pct_mean": "error"}
    for c in fails:
        if c["group"] == "stability":
            tag = short.get(c["metric"], c["metric"])
            if "0.4" in c["claim"]:
                tag = "flicker ≤ 0.4×"
            seq.setdefault(c["sequence"], []).append(tag)
    if seq:
        parts.append("stability (≤ best baseline): " + "; ".join(f"{s} {', '.join(t)}" for s, t in seq.items()))
    tm = {}
    for c in fails:
        if c["group"] == "time":
            tm.setdefault(c["baseline"], []).append(str(c["n"]))
    if tm:
        parts.append("time (ours ≤ baseline): " + "; ".join(f"slower than {b} at N = {', '.join(ns)}" for b, ns in tm.items()))
    return ". Failing — " + ". ".join(parts) + "."


def update_readme(block, path=os.path.join(ROOT, "README.md")):
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    if README_BEGIN in text and README_END in text:
        text = re.sub(re.escape(README_BEGIN) + ".*?" + re.escape(README_END), lambda _: block, text, flags=re.S)
    else:
        text = text.rstrip("\n") + "\n\n## Results\n\n" + block + "\n"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


# ---------------------------------------------------------------- parts run as their own scripts

# What each part writes (its JSON is what a later run reuses when the part is not run again).
PARTS = {"accuracy": "accuracy.json", "pareto": "pareto.json", "sequences": "sequences.json",
         "cycles": "cycles_shadow.json", "disk": "accuracy_disk.json", "error_target": "error_target.json"}
SCRIPTS = {"cycles": "cycles_shadow.py", "disk": "bench_accuracy_disk.py", "error_target": "bench_error_target.py"}
MANIFEST = "run_all.json"


def part_sizes(tiny, quick, k):
    """Maps and counts each script part runs with: tiny (the smoke test's seconds), quick, full."""
    names = list(paths.BUNDLED_HDRI_NAMES[:k])
    if tiny:
        return {"cycles": None, "disk": (names[:1], [16]), "error_target": (names[:1], None, 0)}
    if quick:
        return {"cycles": (["courtyard", "forest"], [16, 64], 32), "disk": (names, [16, 64, 256]),
                "error_target": (names, None, 0)}
    return {"cycles": (names, [16, 64, 256], 128), "disk": (names, [16, 64, 256]),
            "error_target": (names, 48, None)}


def run_script(script, args, log=print):
    """Run a benchmark script of this folder with this Python; its output streams through."""
    import subprocess

    cmd = [sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), script), *map(str, args)]
    log("$ " + " ".join(os.path.relpath(c, ROOT) if os.path.isabs(c) else c for c in cmd[1:]))
    r = subprocess.run(cmd, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"{script} failed with exit status {r.returncode}")


def run_cycles(out, sizes, log=print):
    """benchmarks/cycles_shadow.py (the disk metric's scene in Cycles), merged by report_cycles.py
    into OUT/cycles_shadow.{json,md}."""
    names, counts, samples = sizes
    raw = os.path.join(out, "cycles_shadow.run.json")
    run_script("cycles_shadow.py", ["--hdri", *names, "--lights", *counts, "--samples", samples, "--json", raw], log)
    run_script("report_cycles.py", ["--shadow", raw, "--out", out], log)
    os.unlink(raw)


def run_disk(out, sizes, log=print):
    """benchmarks/bench_accuracy_disk.py: error against N per HDRI on the disk metric, with the
    Cycles figures of OUT/cycles_shadow.json beside it when there are any."""
    names, counts = sizes
    cyc = os.path.join(out, "cycles_shadow.json")
    run_script("bench_accuracy_disk.py", ["--maps", *names, "--lights", *counts, "--out", out,
                                          *(["--cycles", cyc] if os.path.exists(cyc) else [])], log)


def run_error_target(out, sizes, log=print):
    """benchmarks/bench_error_target.py: chosen N against the oracle N (stills; sequences of
    ``frames`` frames unless None; ``held_out`` held-out maps, None: the script's default, where
    the script has them)."""
    names, frames, held_out = sizes
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "bench_error_target.py")
    with open(script, encoding="utf-8") as fh:
        has_held_out = "--held-out" in fh.read()
    run_script("bench_error_target.py", ["--maps", *names, "--out", out,
                                         *(["--frames", frames] if frames else ["--no-sequences"]),
                                         *(["--held-out", held_out] if has_held_out and held_out is not None else [])],
               log)


def read_manifest(out):
    try:
        with open(os.path.join(out, MANIFEST), encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {"parts": {}}


# ---------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="minutes, not the full run; writes out/benchmarks-quick")
    ap.add_argument("--out", default=None)
    ap.add_argument("--parts", default=",".join(PARTS),
                    help="comma-separated parts to measure (default all: " + ", ".join(PARTS) + "); the others are "
                    "read back from OUT/*.json and marked with the date they were measured")
    ap.add_argument("--frames", type=int, default=None, help="frames per sequence (32; quick 12; tiny 10)")
    ap.add_argument("--maps", type=int, default=None, help="use the first K bundled maps (8; quick 3)")
    ap.add_argument("--tiny", action="store_true", help="seconds: 1 map and sequences at 64×32, N 16, "
                    "10 frames, no Cycles (the smoke test's configuration; figures mean nothing)")
    ap.add_argument("--skip-accuracy", action="store_true", help="reuse OUT/accuracy.json (= --parts without accuracy)")
    ap.add_argument("--no-readme", action="store_true")
    ap.add_argument("--replot", action="store_true", help="recompute claims, tables, charts and the README "
                    "block from OUT/*.json without measuring anything")
    args = ap.parse_args(argv)
    tiny = args.tiny
    q = args.quick or tiny
    out = args.out or (os.path.join(ROOT, "out", "benchmarks-tiny" if tiny else "benchmarks-quick") if q else DOCS)
    os.makedirs(out, exist_ok=True)
    if args.replot:
        return replot(out, args.no_readme)
    parts = [p.strip() for p in args.parts.split(",") if p.strip()]
    bad = sorted(set(parts) - set(PARTS))
    if bad:
        ap.error(f"--parts: unknown {', '.join(bad)}; choose from {', '.join(PARTS)}")
    if args.skip_accuracy:
        parts = [p for p in parts if p != "accuracy"]
    code = describe_code()          # before measuring: the tree may change while the run goes on
    t0 = time.perf_counter()
    timings = {}
    manifest = read_manifest(out)

    def log(msg):
        print(f"[{time.perf_counter() - t0:7.1f} s] {msg}", flush=True)

    ran = []

    def done(part, t_start):
        ran.append(part)
        timings[f"{part}_s"] = time.perf_counter() - t_start
        manifest["parts"][part] = {"when": time.strftime("%Y-%m-%d %H:%M"), "code": code, "quick": q, "tiny": tiny,
                                   "seconds": round(timings[f"{part}_s"], 1)}

    factor = 16 if tiny else 4
    k = args.maps or (1 if tiny else 3 if q else len(paths.BUNDLED_HDRI_NAMES))
    maps, sanitized = bundled_maps(factor, paths.BUNDLED_HDRI_NAMES[:k])
    scene = metrics.ShadowScene()
    skip = ("kollig_keller",) if q else ()
    need = lambda part: part in parts or not os.path.exists(os.path.join(out, PARTS[part]))  # noqa: E731

    acc_ns = [16] if tiny else [16, 64, 256] if q else [2 ** j for j in range(2, 11)]
    if need("accuracy"):
        t1 = time.perf_counter()
        log(f"accuracy: {len(maps)} maps")
        acc = accuracy(maps, sanitized, acc_ns, q, scene, out, log)
        done("accuracy", t1)
    else:
        acc, acc_ns = load_accuracy(out)

    if need("pareto"):
        log("pareto: speed against accuracy")
        t1 = time.perf_counter()
        exact = {n: bench_accuracy.exact_fields(m, scene) for n, m in maps.items()}
        pdoc = bench_pareto.build(maps, (16,) if tiny else (16, 64) if q else (16, 64, 256), 1 if tiny else 2 if q else 3,
                                  skip, exact, scene, log=log)
        done("pareto", t1)
    else:
        pdoc = load_pareto(out)

    if need("sequences"):
        log("sequences: stability")
        t1 = time.perf_counter()
        seqdoc = bench_sequences.build(args.frames or (10 if tiny else 12 if q else 32), n=16 if tiny else 64,
                                       skip=skip, factor=factor, log=log,
                                       kinds=("pan", "fluorescent flicker") if tiny else None)
        done("sequences", t1)
    else:
        seqdoc = load_sequences(out)

    sizes = part_sizes(tiny, q, k)
    for part, func in (("cycles", run_cycles), ("disk", run_disk), ("error_target", run_error_target)):
        if part not in parts or sizes[part] is None:
            continue
        log(f"{part}: benchmarks/{SCRIPTS[part]}")
        t1 = time.perf_counter()
        func(out, sizes[part], log)
        done(part, t1)
    write_json(os.path.join(out, MANIFEST), manifest)

    meta = {"when": time.strftime("%Y-%m-%d %H:%M"), "machine": machine(), "quick": q, "tiny": tiny,
            "baselines": seqdoc["meta"]["baselines"], "timings": timings, "code": code, "parts": ran}
    return finish(out, acc, acc_ns, pdoc, seqdoc, meta, write_readme=not q and not args.no_readme, log=log)


def load_pareto(out):
    with open(os.path.join(out, "pareto.json"), encoding="utf-8") as fh:
        pdoc = json.load(fh)
    for k, v in pdoc["results"].items():
        v["by_n"] = {int(n): c for n, c in v["by_n"].items()}
        if k.startswith("ours:pipeline"):    # its label follows the code (the same code was measured)
            v["implementation"] = implementation(k)
    return pdoc


def load_sequences(out):
    with open(os.path.join(out, "sequences.json"), encoding="utf-8") as fh:
        seqdoc = json.load(fh)
    for v in seqdoc["sequences"].values():     # labels of per-frame methods follow the code
        for k, r in v["results"].items():
            if "failed" not in r and r.get("filter") is None and r.get("delay_frames") == 0:
                r["implementation"] = implementation(k)
    return seqdoc


def describe_code():
    """Which code was measured: $VEM_BENCH_CODE if set (e.g. a snapshot's commit), else the git
    commit of this checkout, marked '+ uncommitted changes' when core/native/presets differ."""
    if os.environ.get("VEM_BENCH_CODE"):
        return os.environ["VEM_BENCH_CODE"]
    import subprocess
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "vem_lights", "native", "presets"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"
    return head + (" + uncommitted changes" if dirty else "")


def replot(out, no_readme):
    """Claims, tables, charts and README block again from the JSON of the last run in out."""
    acc, acc_ns = load_accuracy(out)
    pdoc, seqdoc = load_pareto(out), load_sequences(out)
    with open(os.path.join(out, "claims.json"), encoding="utf-8") as fh:
        meta = json.load(fh)["meta"]
    if "code" not in meta or os.environ.get("VEM_BENCH_CODE"):
        meta["code"] = describe_code()
    meta["parts"] = []
    return finish(out, acc, acc_ns, pdoc, seqdoc, meta, write_readme=not meta["quick"] and not no_readme)


def finish(out, acc, acc_ns, pdoc, seqdoc, meta, write_readme, log=print):
    """Claims from the three results, then every file that shows them."""
    claims = accuracy_claims(acc, acc_ns) + sequence_claims(seqdoc) + time_claims(pdoc)
    bench_pareto.write(pdoc, out, claims)
    bench_sequences.write(seqdoc, out, claims)
    write_json(os.path.join(out, "claims.json"), {"meta": meta, "claims": claims})
    with open(os.path.join(out, "claims.md"), "w", encoding="utf-8") as fh:
        fh.write(claims_markdown(claims, meta))
    claims_chart(claims, os.path.join(out, "claims.png"), meta["quick"])
    if write_readme and os.path.abspath(out) == os.path.abspath(DOCS):
        update_readme(readme_block(claims, pdoc, seqdoc, meta, out))
        log("README.md: Results block rewritten")
    n_pass = sum(c["pass"] for c in claims if not c.get("info"))
    n_all = sum(1 for c in claims if not c.get("info"))
    for c in claims:
        if not c.get("info"):
            print(f"{'PASS' if c['pass'] else 'FAIL'}  {c['claim']}: {c['detail']}")
    log(f"claims: {n_pass}/{n_all} pass; wrote {out}/ (accuracy, pareto, sequences, claims)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
