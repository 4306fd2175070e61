#!/usr/bin/env python3
"""Temporal benchmark: speed of the FIR bank, clustering and a whole 360×90 frame (one core,
min of repeats, ratios to the numpy references taken in the same run), and stability of the
light stream on the test sequences.

Writes docs/benchmarks/temporal.json and temporal.md. Usage:
  python benchmarks/bench_temporal.py [--frames 24] [--quick] [--tracked]
(--quick: the speed rows only, printed; no stability runs, no files written;
 --tracked: only the tracked estimator's kernel and frame rows, printed)
"""
import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from vem_lights.core import native  # noqa: E402
from vem_lights.core.lights import Lights  # noqa: E402
from vem_eval.metrics.irradiance import irradiance_exact  # noqa: E402
from vem_eval.metrics.normals import fibonacci_sphere  # noqa: E402
from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact  # noqa: E402
from vem_lights.core.sampling.sampler import sample_lights  # noqa: E402
from vem_eval.sequences import camera_pan, fluorescent_flicker, light_switched_on, setting_sun  # noqa: E402
from vem_eval import stability_metrics as sm  # noqa: E402
from vem_lights.core.temporal.clustering import Clusterer, cluster_radius  # noqa: E402
from vem_lights.core.temporal.filter_bank import FilterBank  # noqa: E402
from vem_lights.core.temporal.filter_bank_reference import FilterBankReference  # noqa: E402
from vem_lights.core.temporal.filter_design import load_preset  # noqa: E402
from vem_lights.core.temporal.light_filter import LightFilter  # noqa: E402
from vem_lights.core.temporal.temporal_sampler import TemporalSampler  # noqa: E402


def best_us(fn, reps=2000, rounds=1):
    """Fastest single call, µs: each call timed alone, so other jobs on the shared machine
    inflate the median but rarely the minimum (the median is printed too)."""
    t = np.empty(reps * rounds)
    clock = time.perf_counter
    for i in range(len(t)):
        t0 = clock()
        fn()
        t[i] = clock() - t0
    MEDIANS[fn] = float(np.median(t)) * 1e6
    return float(t.min()) * 1e6


MEDIANS = {}


def best_pair_us(fa, fb, reps):
    """Fastest call of fa and of fb, alternated call by call so that both see the same load:
    (wall a, wall b, thread CPU a, thread CPU b) in µs, and medians in MEDIANS."""
    t = np.empty((reps, 4))
    wall, cpu = time.perf_counter, time.thread_time
    for i in range(reps):
        for k, fn in enumerate((fa, fb)):
            c0, t0 = cpu(), wall()
            fn()
            t[i, k] = wall() - t0
            t[i, 2 + k] = cpu() - c0
    MEDIANS[fa], MEDIANS[fb] = float(np.median(t[:, 0])) * 1e6, float(np.median(t[:, 1])) * 1e6
    return tuple(float(v) * 1e6 for v in t.min(axis=0))


def random_lights(n, seed=0):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return Lights(np.arange(n), d, rng.random((n, 3)), rng.random(n))


def speed():
    mod = native.load()
    out = {"native_call_overhead_us": best_us(mod.version, 20000)}
    d = load_preset("paper")
    ids = np.arange(300)
    x = np.random.default_rng(1).random((300, 8))
    y = np.empty_like(x)
    bank = FilterBank(d, 4096, 8)
    h = bank._h
    out["fir_300_lights_8ch_us"] = best_us(lambda: mod.filter_bank_step(h, ids, x, None, y))
    ref = FilterBankReference(d, 4096, 8)
    out["fir_300_reference_us"] = best_us(lambda: ref.step(ids, x), reps=3, rounds=2)
    lights = random_lights(300)
    lf = LightFilter(d)
    out["light_filter_300_python_us"] = best_us(lambda: lf.step(lights), reps=300)
    cl = Clusterer(4096)
    eps = cluster_radius(64)
    lab = np.empty(300, np.int32)
    fi = np.empty(64, np.int32)
    cd, cr, cs = np.empty((64, 3)), np.empty((64, 3)), np.empty(64)
    dirs, rgb, sol = lights.directions, lights.rgb, lights.solid_angle
    out["cluster_300_q64_us"] = best_us(lambda: mod.cluster_lights(cl._h, dirs, rgb, sol, eps, 64, lab, fi, cd, cr, cs))
    cref = Clusterer(300, use_native=False)
    out["cluster_300_reference_us"] = best_us(lambda: cref.cluster(lights, 64), reps=3, rounds=2)
    rgb_map = frame_map()
    out["sample_360x90_300_paper_us"] = best_us(
        lambda: sample_lights(rgb_map, 300, layout="polar_hemi", estimator="paper"), reps=100)
    # The whole frame: one native call (native_frame.NativeFrame) against the Python glue around
    # the C pieces, same settings, alternated in one run; and the bare C call through the binding.
    kw = dict(n=300, filter="paper", cluster_q=64, layout="polar_hemi", estimator="paper")
    pn, pp = TemporalSampler.from_options(**kw), TemporalSampler.from_options(native_frame=False, **kw)
    def fa():
        pn.step(rgb_map)

    def fb():
        pp.step(rgb_map)
    a, b, ca, cb = best_pair_us(fa, fb, reps=300)
    out.update(whole_frame_360x90_300_us=a, whole_frame_360x90_300_python_us=b,
               whole_frame_360x90_300_cpu_us=ca, whole_frame_360x90_300_python_cpu_us=cb,
               whole_frame_360x90_300_median_us=MEDIANS[fa], whole_frame_360x90_300_python_median_us=MEDIANS[fb])
    # Alternation leaves each native step with caches the Python step filled; alone it runs warm.
    out["whole_frame_360x90_300_alone_us"] = best_us(fa, reps=1000)
    nf = pn._native
    pts = nf._points[:300]
    bufs = (np.empty(300, np.int64), np.empty((300, 3)), np.empty((300, 3)), np.empty(300),
            np.empty(300, np.int32), None, None, None)
    out["whole_frame_360x90_300_c_call_us"] = best_us(lambda: mod.frame_step(nf._ctx, rgb_map, pts, *bufs), reps=2000)
    out.update(tracked_speed(rgb_map))
    return out


def frame_map():
    """The 360×90 polar-hemisphere test frame of the speed rows (peaky random radiance)."""
    return (np.random.default_rng(2).random((90, 360, 3)) ** 8 * 50).astype(np.float32)


def _numpy_tracked_step(est, f, rgb_w, dirs):
    """The numpy reference of what vem_cells_step does in TrackedCellEstimator.step: its
    Lloyd steps, then the final assignment's cell sums and spread."""
    from vem_lights.core.envmap import LUMINANCE_REC709
    from vem_lights.core.sampling.cells_reference import cell_sums
    lum = rgb_w @ LUMINANCE_REC709
    vals = np.concatenate([lum[:, None] * f.pix, rgb_w, f.omega[:, None]], axis=1)
    for _ in range(est.iterations):
        dirs = est._relax(f, dirs, vals)
    a, b, w = est._assign(f, dirs)
    sums = cell_sums(a, b, w, vals[:, 3:], len(dirs))
    return dirs, sums, est._spread(a, b, w, vals, len(dirs), dirs)


def tracked_speed(rgb_map):
    """The tracked estimator's kernel (iterations = 1, soft cells), numpy against C on the same
    lights, alternated call by call (thread CPU µs, one core), at 256×128 N = 64 (bundled
    sunset, lat-long) and 360×90 N = 300 (the frame rows' map, polar hemisphere); then the whole
    tracked frame TemporalSampler.from_options(300).step at 360×90, C kernel against numpy kernel."""
    from vem_lights.core.sampling.estimator_tracked import TrackedCellEstimator, _Field
    from vem_lights.core.sampling.cells import NativeCells
    from common import bundled_maps
    sunset = bundled_maps(4, ("sunset",))[0]["sunset"]
    out = {}
    for tag, layout, rgb, m, reps in (("256x128_64", "latlong", sunset, 64, 20),
                                      ("360x90_300", "polar_hemi", rgb_map, 300, 10)):
        h, w = rgb.shape[:2]
        f = _Field(layout, w, h)
        cells = NativeCells(w, h, f.pix, f.size, f.omega, m)
        rgb_w = rgb.reshape(-1, 3).astype(np.float64) * f.omega[:, None]
        d0 = np.random.default_rng(3).normal(size=(m, 3))
        if layout == "polar_hemi":
            d0[:, 2] = np.abs(d0[:, 2])
        d0 /= np.linalg.norm(d0, axis=1, keepdims=True)
        dirs = cells.step(rgb_w, d0, 32)[0]            # a converged set, as tracking keeps it
        est = TrackedCellEstimator(layout, use_native=False)
        ref, got = _numpy_tracked_step(est, f, rgb_w, dirs), cells.step(rgb_w, dirs, 1)
        err = float(np.abs(ref[0] - got[0]).max())
        # Tracking: each step starts from the lights the last one returned (as the estimator
        # does; the C context then reuses its last assignment for the first Lloyd step).
        state = {"c": got[0], "p": ref[0]}

        def fc():
            state["c"] = cells.step(rgb_w, state["c"], 1)[0]

        def fp():
            state["p"] = _numpy_tracked_step(est, f, rgb_w, state["p"])[0]
        a, b, ca, cb = best_pair_us(fc, fp, reps=reps)
        cold = best_pair_us(lambda: cells.step(rgb_w, dirs, 1), lambda: None, reps=reps)[2]
        # The estimator's call: the float32 map itself (rgb·Ω formed in C), tracking.
        rgb32 = np.ascontiguousarray(rgb, np.float32)
        state["m"] = cells.step_map(rgb32, None, state["c"], 1)[0]

        def fm():
            state["m"] = cells.step_map(rgb32, None, state["m"], 1)[0]
        out[f"tracked_step_{tag}_c_map_cpu_us"] = best_pair_us(fm, lambda: None, reps=reps)[2]
        out[f"tracked_step_{tag}_c_untracked_cpu_us"] = cold
        out[f"tracked_step_{tag}_c_cpu_us"] = ca
        out[f"tracked_step_{tag}_numpy_cpu_us"] = cb
        out[f"tracked_step_{tag}_c_wall_us"] = a
        out[f"tracked_step_{tag}_max_dir_diff"] = err
    kw = dict(n=300, filter="paper", cluster_q=64, layout="polar_hemi")
    pn = TemporalSampler.from_options(**kw)
    pp = TemporalSampler.from_options(tracked_options={"use_native": False}, **kw)
    pn.step(rgb_map), pp.step(rgb_map)                # cold starts out of the timing
    a, b, ca, cb = best_pair_us(lambda: pn.step(rgb_map), lambda: pp.step(rgb_map), reps=8)
    out.update(tracked_frame_360x90_300_c_cpu_us=ca, tracked_frame_360x90_300_numpy_cpu_us=cb,
               tracked_frame_360x90_300_c_wall_us=a)
    return out


CONFIGS = {
    "raw (no filter)": dict(filter=None),
    "paper FIR": dict(filter="paper", restart_deg=None, restart_power_ratio=np.inf),
    "paper FIR + restart on hops": dict(filter="paper"),
}


def stability(seq, n=64, warp="hds", shadow_every=1):
    nrm = fibonacci_sphere(256)
    ex = [irradiance_exact(f, nrm, subdivide=1) for f in seq.frames]
    scene = ShadowScene(grid=32)
    sx = {t: shadow_exact(f, scene) for t, f in enumerate(seq.frames) if t % shadow_every == 0}
    res = {}
    for name, cfg in CONFIGS.items():
        p = TemporalSampler.from_options(n, warp=warp, **cfg)
        st = [p.step(f) for f in seq.frames]
        dly = int(round(p.delay_frames))
        live = st[dly:]
        motion, rigid = sm.light_set_motion(live, seq.rotation[: len(live)])
        step = sm.largest_step(live)
        sh = [shadow_error(st[t], exact=sx[t - dly], scene=scene) for t in range(dly, len(st)) if (t - dly) in sx]
        res[name] = {
            "irradiance_flicker_pct": 100 * sm.irradiance_flicker(st, ex, nrm, dly),
            "light_set_motion_ratio": float(motion.sum() / rigid.sum()) if rigid.sum() > 0 else None,
            "light_set_motion_deg_mean": float(motion.mean()),
            "map_motion_deg_mean": float(rigid.mean()),
            "largest_step_deg": step[0],
            "shadow_error_max_pct": 100 * max(sh),
            "restarts": int(sum(s.meta["restarted"] for s in st)),
        }
    return res


def flicker_attenuation(fps, frames):
    seq = fluorescent_flicker(frames=frames, fps=fps)
    preset = {25.0: "fir_25fps", 30.0: "fir_30fps"}[fps]
    p = TemporalSampler.from_options(32, filter=preset)
    st = [p.step(f) for f in seq.frames]
    raw = [s.meta["raw"].strength.sum() for s in st]
    filt = [s.strength.sum() for s in st]
    return {"alias_hz": seq.truth["alias_hz"], "input_ptp": float(np.ptp(raw)),
            "attenuation_db": sm.power_flicker_db(raw, filt, p.delay_frames, skip=10)}


def switch_on(frames=20, on=5):
    seq = light_switched_on(frames=frames, on_frame=on)
    p = TemporalSampler.from_options(64, filter="paper")
    tot = [p.step(f).strength.sum() for f in seq.frames]
    b, a = tot[0], tot[-1]
    reach = next(t for t, v in enumerate(tot) if v >= b + 0.9 * (a - b))
    return {"frames_to_90pct": reach - on, "delay_frames": p.delay_frames}


def write_md(r, path):
    s = r["speed"]
    lines = ["# Temporal pipeline benchmark", "",
             f"Machine: {r['machine']}. One core, min of repeats; µs per call through the binding "
             f"(native call overhead {s['native_call_overhead_us']:.2f} µs).", "",
             "| what | measured | target | numpy reference | ratio |", "|---|---|---|---|---|",
             f"| FIR bank, 300 lights × 8 channels (paper 9 taps) | {s['fir_300_lights_8ch_us']:.1f} µs | ≤ 10 µs | "
             f"{s['fir_300_reference_us']:.0f} µs | {s['fir_300_reference_us'] / s['fir_300_lights_8ch_us']:.0f}× |",
             f"| LightFilter.step (Python around it), 300 lights | {s['light_filter_300_python_us']:.1f} µs | | | |",
             f"| clustering 300 lights, Q = 64 | {s['cluster_300_q64_us']:.1f} µs | ≤ 20 µs | "
             f"{s['cluster_300_reference_us']:.0f} µs | {s['cluster_300_reference_us'] / s['cluster_300_q64_us']:.0f}× |",
             f"| sample_lights 360×90, 300 lights (paper estimator) | {s['sample_360x90_300_paper_us']:.0f} µs | | | |",
             f"| whole frame 360×90: sample 300 + FIR + cluster Q 64 (TemporalSampler.step, one native call) "
             f"| {s['whole_frame_360x90_300_us']:.0f} µs (thread CPU {s['whole_frame_360x90_300_cpu_us']:.0f} µs) | ≤ 100 µs "
             f"| Python glue around the C pieces: {s['whole_frame_360x90_300_python_us']:.0f} µs "
             f"| {s['whole_frame_360x90_300_python_us'] / s['whole_frame_360x90_300_us']:.1f}× |",
             f"| the same native pipeline step run alone (warm caches) | {s['whole_frame_360x90_300_alone_us']:.0f} µs | ≤ 100 µs | | |",
             f"| the same frame, bare vem_frame_step through the binding | {s['whole_frame_360x90_300_c_call_us']:.0f} µs | | | |",
             ]
    for tag, what in (("256x128_64", "256×128, N = 64 (sunset)"), ("360x90_300", "360×90 polar, N = 300")):
        c, p = s[f"tracked_step_{tag}_c_cpu_us"], s[f"tracked_step_{tag}_numpy_cpu_us"]
        u = s[f"tracked_step_{tag}_c_untracked_cpu_us"]
        lines.append(f"| tracked cells kernel {what}: 1 Lloyd step + final sums and spread (vem_cells_step, "
                     f"from last frame's lights; {u:.0f} µs from other lights) "
                     f"| {c:.0f} µs thread CPU | | {p:.0f} µs | {p / c:.0f}× |")
    c, p = s["tracked_frame_360x90_300_c_cpu_us"], s["tracked_frame_360x90_300_numpy_cpu_us"]
    lines += [f"| whole tracked frame 360×90, N = 300 (TemporalSampler.step, estimator 'tracked', C kernel) "
              f"| {c:.0f} µs thread CPU | ≤ 100 µs | numpy kernel: {p:.0f} µs | {p / c:.1f}× |", ""]
    for seq_name, res in r["stability"].items():
        lines += [f"## {seq_name}", "", "| config | irradiance flicker % | set motion / map motion | "
                  "largest step ° | shadow error max % | restarts |", "|---|---|---|---|---|---|"]
        for cfg, m in res.items():
            ratio = "–" if m["light_set_motion_ratio"] is None else f"{m['light_set_motion_ratio']:.2f}"
            lines.append(f"| {cfg} | {m['irradiance_flicker_pct']:.4f} | {ratio} | {m['largest_step_deg']:.2f} | "
                         f"{m['shadow_error_max_pct']:.3f} | {m['restarts']} |")
        lines.append("")
    lines += ["## Fluorescent flicker (total power)", "", "| capture | alias | attenuation |", "|---|---|---|"]
    for k, v in r["flicker"].items():
        lines.append(f"| {k} | {v['alias_hz']:.1f} Hz | {v['attenuation_db']:.1f} dB (input peak-to-peak {v['input_ptp']:.3g} W/m²) |")
    so = r["switch_on"]
    lines += ["", f"Switched-on light: 90 % of its power {so['frames_to_90pct']} frames after the switch "
              f"(filter delay {so['delay_frames']:.0f}; target ≤ delay + 2).", ""]
    with open(path, "w") as f:
        f.write("\n".join(lines))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--quick", action="store_true", help="the speed rows only, printed; no files written")
    ap.add_argument("--tracked", action="store_true", help="the tracked-kernel rows only, printed")
    args = ap.parse_args()
    if args.tracked:
        print(json.dumps(tracked_speed(frame_map()), indent=1), flush=True)
        return
    import platform
    r = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared)",
         "frames": args.frames, "n": args.n}
    r["speed"] = speed()
    print(json.dumps(r["speed"], indent=1), flush=True)
    if args.quick:
        return
    r["stability"] = {
        f"Pan 0.7°/frame across the seam (sunset, N = {args.n}, {args.frames} frames)":
            stability(camera_pan("sunset", args.frames), args.n),
        f"Setting sun on courtyard (N = {args.n}, {args.frames} frames)":
            stability(setting_sun("courtyard", args.frames), args.n),
    }
    print(json.dumps(r["stability"], indent=1), flush=True)
    r["flicker"] = {"100 Hz at 30 fps (fir_30fps)": flicker_attenuation(30.0, 80),
                    "100 Hz at 25 fps (fir_25fps)": flicker_attenuation(25.0, 80)}
    r["switch_on"] = switch_on()
    out = os.path.join(ROOT, "docs", "benchmarks")
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "temporal.json"), "w") as f:
        json.dump(r, f, indent=1, default=float)
    write_md(r, os.path.join(out, "temporal.md"))
    print(open(os.path.join(out, "temporal.md")).read())


if __name__ == "__main__":
    main()
