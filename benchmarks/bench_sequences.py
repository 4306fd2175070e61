#!/usr/bin/env python3
"""Stability per sequence and method: the test sequences of vem_eval/sequences,
every method run frame by frame through the same delay-compensated metrics.

Methods
  ours                the temporal pipeline (core/temporal) with its run-time defaults
  ours:<variant>      every named variant the pipeline module exposes (``VARIANTS``, if any)
  paper               the paper's configuration through the same pipeline: HDS warp, equal
                      power, the paper's 9-tap FIR, no restarts, no clustering (the pipeline's
                      own ``VARIANTS['paper']`` when it defines one)
  ours:per-frame      the sampler's default per frame, no temporal processing (for reference)
  standard_inversion  per frame: marginal/conditional inversion, equal power (PBRT/Cycles)
  <baselines>         per frame: every method of core.baselines
Methods running a filter at another capture rate than 25 fps take the same filter family's
preset for that rate (paper / fir_25fps → fir_<fps>fps, iir_lowdelay_25fps → iir_lowdelay_<fps>fps).

Metrics (step t of a stream lagging by d frames is compared with frame t − d; d = the
pipeline's meta['delay_frames'], 0 for per-frame methods)
  irradiance flicker  core.temporal.stability_metrics.irradiance_flicker, 256 Fibonacci normals (%)
  light-set motion    exact EMD (degrees) between consecutive sets; 'excess' = mean over frames of
                      |EMD − EMD of the set turned rigidly with the map| (0 for a set that turns
                      with the map; for still maps the rigid term is 0)
  per-frame error     relative RMS irradiance error against the exact field of frame t − d, mean
                      over frames (%); shadow error on every ``shadow_every``-th frame (%)
  largest step        largest angle of any id between consecutive steps (ids mean nothing for
                      median cut and variance minimisation: their regions are renumbered)
  power flicker       attenuation (dB) of the frame-to-frame fluctuation of total power
Fluorescent flicker: the capture's mains modulation is the artefact the filter exists to remove,
so that sequence is scored against the steady light (the exact fields scaled by mean gain / gain
of the frame); its raw-capture flicker figure is kept in the JSON as 'flicker_vs_capture_pct'.
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, implementation, machine, write_json  # noqa: E402

from vem_eval import metrics  # noqa: E402
from vem_eval.baselines import BASELINES  # noqa: E402
from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles  # noqa: E402
from vem_eval.metrics.irradiance import irradiance_exact, irradiance_lights  # noqa: E402
from vem_eval.metrics.normals import fibonacci_sphere  # noqa: E402
from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact  # noqa: E402
from vem_lights.core.sampling import sampler  # noqa: E402
from vem_eval.sequences import camera_pan, camera_shake, changing_light_count, fluorescent_flicker, light_switched_on, setting_sun
from vem_eval import stability_metrics as sm  # noqa: E402
from vem_lights.core.temporal import temporal_sampler  # noqa: E402
from vem_lights.core.temporal.filter_design import preset_names  # noqa: E402

OURS = "ours"
PAPER = "paper"
PER_FRAME_OURS = "ours:per-frame"
NOT_BASELINES = (OURS, PER_FRAME_OURS)     # and every 'ours:<variant>'
# The paper's configuration where the pipeline names no 'paper' variant (parameters it lacks
# are dropped; parameters it has beyond these keep their defaults and are listed in meta).
PAPER_KWARGS = dict(filter="paper", warp="hds", estimator="paper", restart_deg=None,
                    restart_power_ratio=np.inf, cluster_q=None)


def _params():
    return temporal_sampler.TemporalSampler.option_defaults()


def pipeline_variants():
    """(variants {name: kwargs}, paper kwargs, notes): discovered at run time from the module."""
    found = {}
    for attr in ("VARIANTS", "NAMED_VARIANTS", "PRESETS"):
        v = getattr(temporal_sampler, attr, None)
        if isinstance(v, dict):
            found = {str(k): dict(kw) for k, kw in v.items() if isinstance(kw, dict)}
            break
    params = _params()
    notes = []
    if "paper" in found:
        paper = found.pop("paper")
        notes.append("paper = the pipeline's own VARIANTS['paper']")
    else:
        paper = {k: v for k, v in PAPER_KWARGS.items() if k in params}
        extra = sorted(set(params) - set(PAPER_KWARGS) - {"n", "layout", "sanitize", "capacity",
                                                           "use_native", "c_f"})
        if extra:
            notes.append("paper config keeps the pipeline defaults of: " + ", ".join(
                f"{k}={params[k]!r}" for k in extra))
    return found, paper, notes


def filter_for_fps(name, fps):
    """The same filter family's preset for capture rate fps (None when there is none)."""
    if not name or abs(fps - 25.0) < 1e-9:
        return name
    tag = f"{fps:g}fps"
    family = {"paper": f"fir_{tag}", "fir_25fps": f"fir_{tag}", "iir_lowdelay_25fps": f"iir_lowdelay_{tag}"}
    cand = family.get(name)
    return cand if cand in preset_names() else name


class PipelineMethod:
    def __init__(self, kwargs):
        self.kwargs = dict(kwargs)

    def stream(self, seq, ns):
        kw = dict(self.kwargs)
        default_filter = kw.get("filter", _params().get("filter"))
        if "filter" in _params():
            kw["filter"] = filter_for_fps(default_filter, seq.fps)
        p = temporal_sampler.TemporalSampler.from_options(int(ns[0]), **kw)
        out, secs = [], []
        for f, n in zip(seq.frames, ns):
            t0 = time.perf_counter()
            out.append(p.step(f, n=int(n)))
            secs.append(time.perf_counter() - t0)
        return out, int(round(p.delay_frames)), secs, kw.get("filter")


class PerFrameMethod:
    def __init__(self, fn):
        self.fn = fn

    def stream(self, seq, ns):
        out, secs = [], []
        for f, n in zip(seq.frames, ns):
            t0 = time.perf_counter()
            out.append(self.fn(f, int(n)))
            secs.append(time.perf_counter() - t0)
        return out, 0, secs, None


def methods(skip=()):
    variants, paper, notes = pipeline_variants()
    out = {OURS: PipelineMethod({})}
    for k, kw in variants.items():
        out[f"ours:{k}"] = PipelineMethod(kw)
    out[PAPER] = PipelineMethod(paper)
    out[PER_FRAME_OURS] = PerFrameMethod(lambda m, n: sampler.sample_lights(m, n))
    out["standard_inversion"] = PerFrameMethod(
        lambda m, n: sampler.sample_lights(m, n, warp="standard", estimator="paper"))
    out.update({k: PerFrameMethod(f) for k, f in BASELINES.items()})
    return {k: v for k, v in out.items() if k not in skip}, notes


def is_baseline(name):
    return name not in NOT_BASELINES and not name.startswith("ours:")


def sequences(frames, n=64, factor=4):
    """[(kind, Sequence, per-frame N)] — the issue's sequences, all from the bundled HDRIs, at
    1024/factor × 512/factor (factor 4: 256×128)."""
    t, k = frames, dict(factor=factor)
    sched = ((0, n), (int(0.3 * t), n + 1), (int(0.5 * t), (3 * n) // 4), (int(0.75 * t), (3 * n) // 2))
    seqs = [("pan", camera_pan("sunset", t, **k)),
            ("pan", camera_pan("courtyard", t, **k)),
            ("shake", camera_shake("courtyard", t, **k)),
            ("setting sun", setting_sun("courtyard", t, **k)),
            ("fluorescent flicker", fluorescent_flicker("interior", t, fps=30.0, **k)),
            ("switch-on", light_switched_on("interior", t, on_frame=t // 3, **k)),
            ("N changes", changing_light_count("sunset", t, schedule=sched, **k))]
    out = []
    for kind, s in seqs:
        ns = s.truth["n"] if "n" in s.truth else np.full(len(s), n)
        out.append((kind, s, np.asarray(ns)))
    return out


def _lum(x):
    return np.asarray(x) @ LUMINANCE_REC709


def evaluate(kind, seq, ns, meths, shadow_every=4, log=print):
    nrm = fibonacci_sphere(256)
    ex_capture = [irradiance_exact(f, nrm, subdivide=1) for f in seq.frames]
    ex = ex_capture
    if kind == "fluorescent flicker":
        g = np.asarray(seq.truth["gain"], float)
        ex = [e * (g.mean() / gi) for e, gi in zip(ex_capture, g)]
    scene = ShadowScene(grid=32)
    shadow_frames = [t for t in range(len(seq)) if t % shadow_every == 0]
    sx = {t: shadow_exact(seq.frames[t], scene) for t in shadow_frames}
    steady = kind == "fluorescent flicker"
    if steady:
        sx = {t: v * (g.mean() / g[t]) for t, v in sx.items()}
    h, w = seq.frames[0].shape[:2]
    om = pixel_solid_angles(seq.layout, w, h)[:, None]
    exact_power = np.array([float((_lum(f.astype(np.float64)) * om).sum()) for f in seq.frames])  # W/m²
    res = {}
    for name, meth in meths.items():
        try:
            res[name] = _score(name, meth, seq, ns, nrm, ex, ex_capture, scene, sx, steady, exact_power)
        except Exception as exc:     # a method under construction must not sink the run
            res[name] = {"failed": f"{type(exc).__name__}: {exc}"}
            log(f"  {name:20s} FAILED {res[name]['failed']}")
            continue
        r = res[name]
        log(f"  {name:20s} flicker {r['irradiance_flicker_pct']:8.4f}%  excess motion "
            f"{r['motion_excess_deg']:7.3f}°  err {r['irradiance_error_pct_mean']:7.3f}%  shadow "
            f"{r['shadow_error_pct_mean'] or float('nan'):7.3f}%  step {r['largest_step_deg']:6.2f}°  "
            f"{r['time_ms_median']:8.2f} ms")
    return res


def _score(name, meth, seq, ns, nrm, ex, ex_capture, scene, sx, steady, exact_power):
    st, d, secs, filt = meth.stream(seq, ns)
    pairs = [(t, t - d) for t in range(len(st)) if t - d >= 0]
    irr = [metrics.relative_rms(irradiance_lights(st[t], nrm), ex[f]) for t, f in pairs]
    sh = [shadow_error(st[t], exact=sx[f], scene=scene) for t, f in pairs if f in sx]
    motion, rigid = sm.light_set_motion(st, seq.rotation, d)
    step = sm.largest_step(st[d:])
    r = {"implementation": implementation(name, getattr(meth, "kwargs", None)), "delay_frames": d, "filter": filt,
         "irradiance_flicker_pct": 100 * sm.irradiance_flicker(st, ex, nrm, d),
         "motion_excess_deg": float(np.mean(np.abs(motion - rigid))),
         "motion_deg_mean": float(motion.mean()), "map_motion_deg_mean": float(rigid.mean()),
         "motion_ratio": float(motion.sum() / rigid.sum()) if rigid.sum() > 1e-9 else None,
         "irradiance_error_pct_mean": 100 * float(np.mean(irr)),
         "irradiance_error_pct_max": 100 * float(np.max(irr)),
         "shadow_error_pct_mean": 100 * float(np.mean(sh)) if sh else None,
         "shadow_error_pct_max": 100 * float(np.max(sh)) if sh else None,
         "largest_step_deg": step[0],
         "time_ms_median": 1e3 * float(np.median(secs))}
    if steady:
        r["flicker_vs_capture_pct"] = 100 * sm.irradiance_flicker(st, ex_capture, nrm, d)
        out_power = [float(s.strength.sum()) for s in st]
        r["power_flicker_attenuation_db"] = sm.power_flicker_db(exact_power, out_power, d, skip=d)
    return r


def build(frames=32, n=64, skip=(), shadow_every=4, factor=4, kinds=None, log=print):
    """Every sequence (or those of the given kinds) scored for every method."""
    t0 = time.perf_counter()
    meths, notes = methods(skip)
    out = {}
    for kind, seq, ns in sequences(frames, n, factor):
        if kinds and kind not in kinds:
            continue
        log(f"sequence {seq.name} ({kind}, {len(seq)} frames, {seq.fps:g} fps)")
        out[seq.name] = {"kind": kind, "frames": len(seq), "fps": seq.fps,
                         "n": sorted(set(int(x) for x in ns)), "results": evaluate(kind, seq, ns, meths,
                                                                                   shadow_every, log)}
    return {"meta": {"when": time.strftime("%Y-%m-%d %H:%M"), "machine": machine(), "frames": frames, "n": n,
                     "resolution": [1024 // factor, 512 // factor], "shadow_every": shadow_every, "skipped": list(skip),
                     "methods": list(meths), "baselines": [k for k in meths if is_baseline(k)],
                     "notes": notes, "seconds": time.perf_counter() - t0},
            "sequences": out}


CHART_METRICS = (("irradiance_flicker_pct", "irradiance flicker (%)"),
                 ("motion_excess_deg", "light-set motion beyond the map's (°/frame)"),
                 ("irradiance_error_pct_mean", "per-frame irradiance error (%)"))


def write_chart(doc, path, claims=None):
    """Grouped bars (log): one group per sequence, one bar per method, one panel per metric.
    Failed claims are written over the group they belong to."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    seqs = list(doc["sequences"])
    meths = doc["meta"]["methods"]
    fig, axes = plt.subplots(len(CHART_METRICS), 1, figsize=(15, 12))
    colours = plt.cm.tab20.colors
    w = 0.8 / len(meths)
    for ax, (key, label) in zip(axes, CHART_METRICS):
        for i, m in enumerate(meths):
            ys = [doc["sequences"][s]["results"].get(m, {}).get(key) for s in seqs]
            ys = [np.nan if y is None else max(y, 1e-5) for y in ys]
            ax.bar(np.arange(len(seqs)) + (i - len(meths) / 2 + 0.5) * w, ys, w,
                   color=colours[i % len(colours)], label=m, edgecolor="k" if m == OURS else "none",
                   linewidth=1.5 if m == OURS else 0)
        ax.set_yscale("log")
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi * 30)                  # head room for the FAIL notes
        ax.set_xticks(np.arange(len(seqs)))
        ax.set_xticklabels([f"{s}\n({doc['sequences'][s]['kind']})" for s in seqs], fontsize=8)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, axis="y", which="both", alpha=0.3)
        ax.set_axisbelow(True)
        if claims:
            for j, s in enumerate(seqs):
                bad = [c for c in claims if c.get("sequence") == s and c["metric"] == key and not c["pass"]]
                if bad:
                    ax.text(j, 0.98, "\n".join("FAIL " + (f"{c['value']:.2g}× (bound {c['bound']:g}×)"
                                                         if c["value"] is not None else c["claim"]) for c in bad),
                            ha="center", va="top", fontsize=6.5, color="red", transform=ax.get_xaxis_transform())
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, ncol=len(labels), loc="upper center", bbox_to_anchor=(0.5, 0.975))
    fig.suptitle(f"Stability per sequence (N = {doc['meta']['n']}, {doc['meta']['frames']} frames, "
                 f"{doc['meta']['resolution'][0]}×{doc['meta']['resolution'][1]}); "
                 "black edge = ours (temporal pipeline defaults); red = failed claims", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def markdown(doc):
    m = doc["meta"]
    lines = ["# Stability per sequence and method", "",
             f"Generated by `benchmarks/bench_sequences.py` via `scripts/benchmarks.sh` ({m['when']}, {m['machine']}). "
             f"N = {m['n']} (the N-changes sequence follows its schedule), {m['frames']} frames of "
             f"{m['resolution'][0]}×{m['resolution'][1]} per "
             f"sequence, shadow error on every {m['shadow_every']}th frame. Every metric is delay compensated "
             "(step t against frame t − delay). Definitions: `docs/evaluation.md`."
             + (f" Skipped: {', '.join(m['skipped'])}." if m["skipped"] else ""), ""]
    for note in m["notes"]:
        lines.append(f"Note: {note}.")
    for s, v in doc["sequences"].items():
        lines += ["", f"## {s} ({v['kind']}, {v['fps']:g} fps, N {', '.join(map(str, v['n']))})", "",
                  "| method | implementation | flicker % | excess motion °/frame | motion / map's | irr error % mean | "
                  "max | shadow % mean | max | largest step ° | delay | ms/frame |",
                  "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for k, r in v["results"].items():
            if "failed" in r:
                lines.append(f"| {k} | failed: {r['failed']} |" + " |" * 10)
                continue

            def f(x, fmt):
                return "–" if x is None else format(x, fmt)
            lines.append(f"| {'**' + k + '**' if k == OURS else k} | {r['implementation']} | "
                         f"{r['irradiance_flicker_pct']:.4f} | {r['motion_excess_deg']:.3f} | "
                         f"{f(r['motion_ratio'], '.2f')} | {r['irradiance_error_pct_mean']:.3f} | "
                         f"{r['irradiance_error_pct_max']:.3f} | {f(r['shadow_error_pct_mean'], '.3f')} | "
                         f"{f(r['shadow_error_pct_max'], '.3f')} | {r['largest_step_deg']:.2f} | "
                         f"{r['delay_frames']} | {r['time_ms_median']:.2f} |")
        extra = {k: r for k, r in v["results"].items() if "power_flicker_attenuation_db" in r}
        if extra:
            lines += ["", "Power flicker attenuation (dB) / flicker against the raw capture (%): " + "; ".join(
                f"{k} {r['power_flicker_attenuation_db']:.1f} dB / {r['flicker_vs_capture_pct']:.3f} %"
                if r["power_flicker_attenuation_db"] is not None else f"{k} ∞ dB" for k, r in extra.items())]
    lines += ["", "Chart: `sequences.png`; every figure in `sequences.json`.", ""]
    return "\n".join(lines)


def write(doc, out, claims=None):
    os.makedirs(out, exist_ok=True)
    write_json(os.path.join(out, "sequences.json"), doc)
    write_chart(doc, os.path.join(out, "sequences.png"), claims)
    with open(os.path.join(out, "sequences.md"), "w", encoding="utf-8") as fh:
        fh.write(markdown(doc))


def main(argv=None):
    ap = argparse.ArgumentParser(description="stability per sequence (docs/benchmarks/sequences.*)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--frames", type=int, default=None)
    ap.add_argument("--out", default=DOCS)
    args = ap.parse_args(argv)
    frames = args.frames or (12 if args.quick else 32)
    doc = build(frames, 64, ("kollig_keller",) if args.quick else ())
    write(doc, args.out)
    print(f"wrote {args.out}/sequences.json, sequences.md, sequences.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
