"""The end-to-end job (the README main job), headless on the bpy module, with the settings every
entry point uses (core/pipeline/settings.DEFAULTS):

  a sequence made on the fly from a bundled HDRI — a camera pan, a setting sun and fluorescent
  flicker, at 25 fps (vem_eval/demo/sequence.py)
  → the default light pipeline (sample → FIR → …), each frame's sampling timed
  → a bake into a .blend (the demo set lit by the rig, keys delay-compensated)
  → Cycles renders of one frame lit by the world (the map itself) and by the rig, measured
    against each other with the noise floor (world against world, another seed), and a few rig
    frames over the shot
  → the irradiance flicker of the default against the paper's configuration and the floor
  → charts, index.html, summary.md and summary.json in the output folder, whose path it prints last.
"""
import json
import os
import time
from dataclasses import replace

from .demo import flicker
from .demo import sequence as demo_sequence

# Renders: large enough to judge at a glance, denoised (about 30 s of CPU for each world render
# and 65 s for the rig's on the 2-core development machine).
COMPARE_RES, COMPARE_SAMPLES = (480, 270), 32
STRIP_RES, STRIP_SAMPLES, STRIP_FRAMES = (320, 180), 16, 4


def _timed_pipeline(maps, temporal, fps, name):
    """A MapLightStream whose every step's thread CPU time and wall time are recorded."""
    from vem_lights.core.pipeline import light_stream

    class Timed(light_stream.MapLightStream):
        def _step(self, rgb):
            t0, w0 = time.thread_time(), time.perf_counter()
            out = super()._step(rgb)
            self.cpu_s.append(time.thread_time() - t0)
            self.wall_s.append(time.perf_counter() - w0)
            return out

    p = Timed(maps, temporal.n_user, fps=fps, name=name, temporal=temporal)
    p.cpu_s, p.wall_s = [], []
    return p


def _run_stream(settings, maps):
    """(lights per frame, delay, thread CPU s per frame) of a fresh pipeline for ``settings``."""
    from vem_lights.core.pipeline.build import make_temporal

    tp = make_temporal(settings)
    out, cpu = [], []
    for m in maps:
        t0 = time.thread_time()
        out.append(tp.step(m))
        cpu.append(time.thread_time() - t0)
    return out, float(tp.delay_frames or 0.0), cpu


def _settings(lights=None, fir=None, fps=25.0):
    """DEFAULTS at the sequence's frame rate, with the job's overrides (None: the default)."""
    from vem_lights.core.pipeline.settings import DEFAULTS

    s = replace(DEFAULTS, source_fps=float(fps))
    if lights is not None:
        s = replace(s, light_count=int(lights), light_count_mode="FIXED")
    if fir is not None:
        s = replace(s, fir_preset=fir)
    return s


def _paper_settings(fps, n):
    """The paper's configuration (settings.CONFIGURATIONS['paper']) at ``n`` lights: its
    equal-power estimator has no error estimate, so it draws a fixed N — the default's."""
    from vem_lights.core.pipeline.settings import configured

    return configured("paper", source_fps=float(fps), light_count=int(n), light_count_mode="FIXED")


def run(out, hdri="courtyard", frames=75, lights=None, fir=None, compare_frame=None, res=COMPARE_RES,
        samples=COMPARE_SAMPLES, strip_frames=STRIP_FRAMES, strip_res=STRIP_RES, strip_samples=STRIP_SAMPLES,
        log=print):
    import bpy
    import numpy as np

    from vem_lights.blender import bake, demo_set
    from vem_lights.cli.progress import Progress
    from vem_lights.core.pipeline.bake_job import BakeJob
    from vem_lights.core.pipeline.build import make_temporal
    from vem_lights.core.pipeline.settings import Settings

    from .demo import compare, report
    from .metrics import shadow_disk

    wall0, cpu0 = time.perf_counter(), time.process_time()
    out = os.path.abspath(out)
    os.makedirs(out, exist_ok=True)
    seconds, cpu = {}, {}
    clock = {}

    def phase(name):
        """Wall and process CPU seconds (every thread: Cycles renders on all cores) since the last call."""
        now = (time.perf_counter(), time.process_time())
        last = clock.get("last", (wall0, cpu0))
        seconds[name], cpu[name] = now[0] - last[0], now[1] - last[1]
        clock["last"] = now

    seq = demo_sequence.make(hdri, frames)
    phase("sequence")

    # The default pipeline, as the bake operator runs it.
    s = _settings(lights, fir, seq.fps)
    temporal = make_temporal(s)
    pipe = _timed_pipeline(seq.maps, temporal, seq.fps, seq.name)
    job = BakeJob(pipe)
    job.run(progress=Progress("sampling"))
    phase("sample_filter")
    stream = [l for _, _, l in job.frames]
    delay = float(pipe.delay_frames)
    counts = [int(l.meta.get("n", len(l))) for l in stream]
    lamps = [len(l) for l in stream]
    estimates = [l.meta.get("raw", l).meta.get("render_error") for l in stream]

    # The paper's configuration on the same frames, and the floor.
    n_paper = int(np.median(counts))
    paper, paper_delay, paper_cpu = _run_stream(_paper_settings(seq.fps, n_paper), seq.maps)
    static = replace(s, fir_preset="NONE", light_count_mode="FIXED")
    floor = demo_sequence.floor_stream(seq, lambda m, n: make_temporal(replace(static, light_count=n)).step(m),
                                       counts[0])
    flick = flicker.score({"default": (stream, delay), "paper": (paper, paper_delay), "floor": (floor, 0.0)}, seq)
    phase("flicker")

    # Bake into the demo set.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = int(round(seq.fps)), 1.0
    demo_set.build(scene)
    blend = os.path.join(out, "rig.blend")
    rep = bake.finish(scene, job, replace(Settings(), bake_blend_path=blend), frame_start=1)
    phase("bake_and_save")
    fs = int(scene.frame_start)
    last = len(seq) - 1 - int(np.ceil(delay))       # the last map a scene frame shows
    f = int(compare_frame) if compare_frame is not None else int(round(last / 3))
    if not 0 <= f <= last:
        raise ValueError(f"--compare-frame {f}: must be 0 … {last} (the frames the baked rig shows)")

    # World against rig at map frame f (scene frame fs + f: the bake compensated the delay).
    compare.configure(scene, res, samples)
    steady = np.ascontiguousarray(seq.maps[f] * np.float32(seq.steady_scale()[f]))
    cmp_measures, cmp_images, cmp_paths = compare.compare_frame(scene, steady, fs + f, out, f"frame{f:03d}")
    phase("render_compare")
    rig_f = stream[f + int(round(delay))]
    disk = {"rig": shadow_disk.shadow_disk_error(rig_f, rgb=steady)}

    # A few rig frames over the shot.
    strip = []
    if strip_frames > 0:
        compare.configure(scene, strip_res, strip_samples)
        bar = Progress("rendering")
        picks = np.unique(np.linspace(0, last, strip_frames).round().astype(int))
        for k, g in enumerate(picks):
            stem = os.path.join(out, f"rig_frame{int(g):03d}")
            scene.frame_set(fs + int(g))
            compare.render(scene, stem, 1)
            os.unlink(stem + ".exr")
            strip.append({"frame": int(g), "png": stem + ".png",
                          "sun_elevation_deg": float(np.degrees(np.arcsin(np.clip(seq.sun_direction[g][2], -1, 1)))),
                          "sun_irradiance": float(seq.sun_irradiance[g])})
            bar(k + 1, len(picks))
    phase("render_strip")

    summary = {
        "sequence": {"name": seq.name, "hdri": hdri, "frames": len(seq), "fps": seq.fps,
                     "map": list(seq.maps[0].shape[1::-1])},
        "settings": {k: getattr(s, k) for k in ("light_count_mode", "light_count", "error_target_pct", "estimator",
                                                "warp", "fir_preset", "sun_extraction", "cluster_budget")},
        "filter": temporal.config.get("filter"), "delay_frames": delay,
        "lights": {"n_per_frame": counts, "lamps_per_frame": lamps, "estimated_error": estimates,
                   "n_median": int(np.median(counts)), "n_min": int(min(counts)), "n_max": int(max(counts)),
                   "lamps_in_rig": int(rep["lights"])},
        "time_per_frame": {"default_cpu_ms": [1e3 * v for v in pipe.cpu_s],
                           "default_wall_ms": [1e3 * v for v in pipe.wall_s],
                           "paper_cpu_ms": [1e3 * v for v in paper_cpu]},
        "flicker": flick,
        "paper": {"settings": "CONFIGURATIONS['paper']", "n": n_paper, "delay_frames": paper_delay},
        "compare": {"map_frame": f, "scene_frame": fs + f, "resolution": list(res), "samples": samples,
                    "denoised": True, "bounces": 4, "seeds": [1, 2], "measures": cmp_measures,
                    "capture_gain_vs_steady": float(seq.gain[f] / np.mean(seq.gain)),
                    "sun_elevation_deg": float(np.degrees(np.arcsin(np.clip(seq.sun_direction[f][2], -1, 1)))),
                    "disk_metric": disk, "lights": len(rig_f),
                    "files": {k: os.path.basename(v) + ("" if k == "map" else ".png") for k, v in cmp_paths.items()}},
        "strip": strip, "blend": blend, "bad_frames": rep["bad_frames"],
        "machine": report.machine(), "seconds": seconds, "cpu_seconds": cpu}
    files = report.write(out, summary, cmp_images, pipe.cpu_s)
    phase("report")
    seconds["total"], cpu["total"] = time.perf_counter() - wall0, time.process_time() - cpu0
    report.write_summary(out, summary, files)

    c = cmp_measures.get("set", {})
    log(f"{len(seq)} frames, N = {summary['lights']['n_median']} ({s.light_count_mode}), {summary['filter']}, "
        f"delay {delay:g} frames compensated; sampling {np.median(summary['time_per_frame']['default_cpu_ms']):.2f} "
        f"ms/frame (thread CPU, median)")
    log(f"frame {f}: rig against world {100 * c.get('rig_vs_world', float('nan')):.2f} % "
        f"(Cycles noise floor {100 * c.get('floor', float('nan')):.2f} %), disk metric {100 * disk['rig']:.2f} %")
    log("irradiance flicker against the steady light (the capture): " + ", ".join(
        f"{k} {flick[k]['flicker_pct']:.3f} % ({flick[k]['capture_flicker_pct']:.3f} %)" for k in ("default", "paper", "floor")))
    log(f"wall time {seconds['total']:.0f} s, process CPU {cpu['total']:.0f} s (renders "
        f"{cpu['render_compare'] + cpu['render_strip']:.0f} s)")
    for p in [blend, *files.values(), *(os.path.join(out, n) for n in ("summary.json", "summary.md", "index.html"))]:
        log(f"wrote {p}")
    log(f"output folder: {out}")
    return summary


def main(argv=None):
    """``python -m vem_eval.demo_job [--hdri …]`` — what scripts/main.sh runs."""
    import argparse
    import sys

    p = argparse.ArgumentParser(prog="bash scripts/main.sh",
                                description="end to end with the add-on's defaults: synthetic VEM sequence → "
                                "rig → .blend → Cycles world against rig, flicker against the paper's "
                                "configuration → index.html in the output folder")
    p.add_argument("--hdri", default="courtyard", help="bundled HDRI the sequence is made from (default courtyard)")
    p.add_argument("--frames", type=int, default=75, help="sequence length at 25 fps (default 75)")
    p.add_argument("--lights", type=int, default=None,
                   help="a fixed light count instead of the default's (settings.DEFAULTS)")
    p.add_argument("--fir", default=None, help="temporal filter preset instead of the default's (NONE: off)")
    p.add_argument("--compare-frame", type=int, default=None,
                   help="map frame rendered world against rig (default: a third into the shot)")
    p.add_argument("--res", default="%dx%d" % COMPARE_RES, help="resolution of the world/rig renders")
    p.add_argument("--samples", type=int, default=COMPARE_SAMPLES, help="Cycles samples of those (denoised)")
    p.add_argument("--render-frames", type=int, default=STRIP_FRAMES, help="rig frames rendered over the shot")
    p.add_argument("--strip-res", default="%dx%d" % STRIP_RES)
    p.add_argument("--strip-samples", type=int, default=STRIP_SAMPLES)
    p.add_argument("--out", default="out/pipeline")
    args = p.parse_args(argv)

    def size(flag, v):
        try:
            w, h = (int(x) for x in v.lower().split("x"))
        except ValueError:
            p.error(f"{flag} {v!r}: expected WIDTHxHEIGHT")
        if w < 8 or h < 8:
            p.error(f"{flag} {v!r}: at least 8x8")
        return w, h

    res, strip_res = size("--res", args.res), size("--strip-res", args.strip_res)
    if args.frames < 8:
        p.error(f"--frames {args.frames}: at least 8 (the filter's delay and a flicker figure need them)")
    try:
        run(args.out, args.hdri, args.frames, args.lights, args.fir, args.compare_frame, res, args.samples,
            args.render_frames, strip_res, args.strip_samples)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
