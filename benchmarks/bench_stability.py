#!/usr/bin/env python3
"""Stability beyond the paper: every estimator / filter variant on the
test sequences, with the stability metrics (delay compensated) and the per-frame shadow error.

Writes docs/benchmarks/stability.json, stability.md and stability.png. Usage:
  python benchmarks/bench_stability.py [--frames 24] [--n 64]
"""
import argparse
import json
import os
import platform
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from vem_eval.metrics.irradiance import irradiance_exact  # noqa: E402
from vem_eval.metrics.normals import fibonacci_sphere  # noqa: E402
from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact  # noqa: E402
from vem_eval.sequences import camera_pan, changing_light_count, fluorescent_flicker, light_switched_on, setting_sun
from vem_eval import stability_metrics as sm  # noqa: E402
from vem_lights.core.temporal.temporal_sampler import TemporalSampler  # noqa: E402

VARIANTS = {
    "paper estimator + paper FIR (old default)": dict(estimator="paper", filter="paper"),
    "paper estimator raw": dict(estimator="paper", filter=None),
    "cell (stateless) raw": dict(estimator="cell", filter=None),
    "cell (stateless) + paper FIR": dict(estimator="cell", filter="paper"),
    "tracked raw": dict(filter=None),
    "tracked + paper FIR, per-source FIR (default)": dict(filter="paper"),
    "tracked + paper FIR, pixel-centre source split (session 1 default)":
        dict(filter="paper", tracked_options=dict(source_split="pixels")),
    "tracked + paper FIR, source offsets on the delay": dict(filter="paper", source_offsets=False),
    "tracked + paper FIR, sources delayed": dict(filter="paper", source_filter="delay"),
    "tracked + paper FIR, sources fade in/out": dict(filter="paper", source_filter="fade"),
    "tracked + paper FIR, sources in the cells' filter": dict(filter="paper", source_filter="joint"),
    "tracked, no source lights, raw": dict(filter=None, tracked_options=dict(sources=False)),
    "tracked, hard cell boundaries, raw": dict(filter=None, tracked_options=dict(soft=False)),
    "tracked, 2 steps/frame, raw": dict(filter=None, tracked_options=dict(iterations=2)),
    "tracked, no warm start, raw": dict(filter=None, tracked_options=dict(warm=False)),
}
DEFAULT_VARIANT = "tracked + paper FIR, per-source FIR (default)"


def stability(seq, n):
    nrm = fibonacci_sphere(256)
    ex = [irradiance_exact(f, nrm, subdivide=1) for f in seq.frames]
    scene = ShadowScene(grid=32)
    sx = [shadow_exact(f, scene) for f in seq.frames]
    rigid_map = seq.map_motion_deg().sum() > 0
    res = {}
    for name, cfg in VARIANTS.items():
        p = TemporalSampler.from_options(n, **cfg)
        t0 = time.perf_counter()
        st = [p.step(f) for f in seq.frames]
        sec = (time.perf_counter() - t0) / len(st)
        dly = int(round(p.delay_frames))
        live = st[dly:]
        motion, rigid = sm.light_set_motion(live, seq.rotation[: len(live)])
        sh = [shadow_error(st[t], exact=sx[t - dly], scene=scene) for t in range(dly, len(st))]
        res[name] = {
            "irradiance_flicker_pct": 100 * sm.irradiance_flicker(st, ex, nrm, dly),
            "light_set_motion_ratio": float(motion.sum() / rigid.sum()) if rigid_map else None,
            "light_set_motion_deg_mean": float(motion.mean()),
            "map_motion_deg_mean": float(rigid.mean()),
            "largest_step_deg": sm.largest_step(live)[0],
            "shadow_error_max_pct": 100 * max(sh),
            "shadow_error_mean_pct": 100 * float(np.mean(sh)),
            "restarts": int(sum(s.meta["restarted"] for s in st)),
            "seconds_per_frame": sec,
        }
        print(seq.name, name, json.dumps({k: round(v, 5) if isinstance(v, float) else v
                                          for k, v in res[name].items()}), flush=True)
    return res


def flicker_attenuation(fps, frames=80, **cfg):
    seq = fluorescent_flicker(frames=frames, fps=fps)
    preset = {25.0: "fir_25fps", 30.0: "fir_30fps"}[fps]
    p = TemporalSampler.from_options(32, filter=preset, **cfg)
    st = [p.step(f) for f in seq.frames]
    raw = [s.meta["raw"].strength.sum() for s in st]
    filt = [s.strength.sum() for s in st]
    return {"alias_hz": seq.truth["alias_hz"], "input_ptp": float(np.ptp(raw)),
            "sources": int(st[-1].meta["raw"].meta["sources"]),
            "attenuation_db": sm.power_flicker_db(raw, filt, p.delay_frames, skip=10)}


def switch_on(frames=20, on=5):
    seq = light_switched_on(frames=frames, on_frame=on)
    p = TemporalSampler.from_options(64, filter="paper")
    tot = [p.step(f).strength.sum() for f in seq.frames]
    b, a = tot[0], tot[-1]
    reach = next(t for t, v in enumerate(tot) if v >= b + 0.9 * (a - b))
    return {"frames_to_90pct": reach - on, "delay_frames": p.delay_frames}


def n_change(frames=12):
    """Largest move of a kept light (deg) between the run with N changing and the run with N
    constant, on the frame N changes (tracked raw lights, the pan map so lights are moving)."""
    sched = ((0, 64), (4, 65), (7, 48), (10, 96))
    seq = changing_light_count("sunset", frames=frames, schedule=sched, deg_per_frame=0.7)
    ns = seq.truth["n"]
    worst = 0.0
    for t0 in (4, 7, 10):
        a, b = TemporalSampler.from_options(64, filter=None), TemporalSampler.from_options(64, filter=None)
        for t in range(t0 + 1):
            la = a.step(seq.frames[t], ns[t - 1] if t == t0 else ns[t])
            lb = b.step(seq.frames[t], ns[t])
        common, ia, ib = np.intersect1d(la.ids[la.ids < 4000], lb.ids[lb.ids < 4000], return_indices=True)
        worst = max(worst, float(sm.angle_deg(la.directions[la.ids < 4000][ia],
                                              lb.directions[lb.ids < 4000][ib]).max()))
    return {"schedule": [list(s) for s in sched], "largest_kept_light_move_deg": worst}


def auto_n(frames=24):
    """'auto' N on the two sequences (default target), N per frame."""
    out = {}
    for label, seq in (("pan sunset", camera_pan("sunset", frames)), ("setting sun", setting_sun("courtyard", frames))):
        p = TemporalSampler.from_options("auto", filter="paper")
        out[label] = [int(p.step(f).meta["n"]) for f in seq.frames]
    return out


def chart(r, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(VARIANTS)
    fig, axes = plt.subplots(1, 3, figsize=(15, 6))
    for ax, key, title in zip(axes, ["irradiance_flicker_pct", "shadow_error_max_pct", "largest_step_deg"],
                              ["irradiance flicker %", "shadow error max %", "largest tracked step °"]):
        y = np.arange(len(names))
        for k, (seq, res) in enumerate(r["stability"].items()):
            ax.barh(y + 0.4 * k, [max(res[v][key], 1e-6) for v in names], 0.4, label=seq.split(" (")[0])
        ax.set_xscale("log")
        ax.set_yticks(y + 0.2)
        ax.set_yticklabels(names if ax is axes[0] else [], fontsize=8)
        ax.set_title(title)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def write_md(r, path):
    lines = ["# Stability beyond the paper", "",
             f"Machine: {r['machine']}. N = {r['n']}, {r['frames']} frames per sequence, 256×128 maps. "
             "Metrics delay compensated (vem_eval/stability_metrics.py); shadow error = "
             "vem_eval/metrics/shadow.py, 32×32 plane grid, every aligned frame. Written by "
             "benchmarks/bench_stability.py; chart stability.png.", ""]
    for seq_name, res in r["stability"].items():
        lines += [f"## {seq_name}", "", "| variant | irradiance flicker % | set motion / map | largest step ° | "
                  "shadow max % | shadow mean % | restarts | s/frame |", "|---|---|---|---|---|---|---|---|"]
        for cfg, m in res.items():
            ratio = "–" if m["light_set_motion_ratio"] is None else f"{m['light_set_motion_ratio']:.3f}"
            lines.append(f"| {cfg} | {m['irradiance_flicker_pct']:.4f} | {ratio} | {m['largest_step_deg']:.2f} | "
                         f"{m['shadow_error_max_pct']:.3f} | {m['shadow_error_mean_pct']:.3f} | {m['restarts']} | "
                         f"{m['seconds_per_frame']:.3f} |")
        lines.append("")
    lines += ["## Fluorescent flicker (total power, tracked + FIR, N = 32)", "",
              "| capture | alias | source lights | attenuation |", "|---|---|---|---|"]
    for k, v in r["flicker"].items():
        lines.append(f"| {k} | {v['alias_hz']:.1f} Hz | {v['sources']} | {v['attenuation_db']:.1f} dB "
                     f"(input peak-to-peak {v['input_ptp']:.3g} W/m²) |")
    so, nc = r["switch_on"], r["n_change"]
    lines += ["", f"Switched-on light (tracked + paper FIR): 90 % of its power {so['frames_to_90pct']} frames after the "
              f"switch (filter delay {so['delay_frames']:.0f}; target ≤ delay + 2).", "",
              f"Changing N ({nc['schedule']}, pan): largest move of a kept light against the run with N unchanged "
              f"on the change frame: {nc['largest_kept_light_move_deg']:.3g}°.", "",
              "'auto' N (default target 2e-3 relative spread, ±4 per frame from 4):", ""]
    for k, v in r["auto_n"].items():
        lines.append(f"- {k}: N per frame {v}")
    lines.append("")
    with open(path, "w") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--n", type=int, default=64)
    args = ap.parse_args()
    r = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared)",
         "frames": args.frames, "n": args.n}
    r["stability"] = {
        f"Pan 0.7°/frame across the seam (sunset, N = {args.n})": stability(camera_pan("sunset", args.frames), args.n),
        f"Setting sun on courtyard (N = {args.n})": stability(setting_sun("courtyard", args.frames), args.n),
    }
    r["flicker"] = {"100 Hz at 30 fps (fir_30fps)": flicker_attenuation(30.0),
                    "100 Hz at 30 fps (fir_30fps), sources delayed": flicker_attenuation(30.0, source_filter="delay"),
                    "100 Hz at 25 fps (fir_25fps)": flicker_attenuation(25.0)}
    r["switch_on"] = switch_on()
    r["n_change"] = n_change()
    r["auto_n"] = auto_n()
    out = os.path.join(ROOT, "docs", "benchmarks")
    with open(os.path.join(out, "stability.json"), "w") as f:
        json.dump(r, f, indent=1, default=float)
    write_md(r, os.path.join(out, "stability.md"))
    chart(r, os.path.join(out, "stability.png"))
    print(open(os.path.join(out, "stability.md")).read())


if __name__ == "__main__":
    main()
