"""The end-to-end job (the README main job), headless on the bpy module:

  a default sequence made on the fly from a bundled HDRI — a camera pan, a setting sun and
  fluorescent flicker, at 25 fps (vem_eval/sequences)
  → core/temporal's pipeline (sample → FIR → …) → a bake into a .blend (the test set lit by
    the rig, keys delay-compensated)
  → a few frames rendered headless with Cycles
  → images and a chart (raw vs filtered total power, sun lamp elevation) in the output folder,
    whose path it prints last.
"""
import json
import os
import time


def make_sequence(hdri="courtyard", frames=75, fps=25.0, pan_deg_per_frame=0.6, seed=0):
    """(maps, truth): setting sun on ``hdri``, turned by a pan, times a 100 Hz flicker gain
    captured at ``fps`` with 1 ms timing jitter."""
    import numpy as np

    from .sequences import generators, map_ops

    sun = generators.setting_sun(hdri, frames=frames, start_elevation_deg=14.0, end_elevation_deg=-1.0)
    gain = generators.flicker_gain(frames, fps, 100.0, depth=0.3, jitter_s=1e-3, seed=seed)
    maps = [np.ascontiguousarray(map_ops.rotate_azimuth(m, pan_deg_per_frame * t) * g, dtype=np.float32)
            for t, (m, g) in enumerate(zip(sun.frames, gain))]
    return maps, {"gain": gain, "sun_irradiance": sun.truth["sun_irradiance"]}


def run(out, hdri="courtyard", frames=75, lights=64, fir="AUTO", render_frames=4, res=(200, 150),
        samples=16, log=print):
    import bpy
    import numpy as np

    from vem_lights.blender import bake, demo_set
    from vem_lights.cli.progress import Progress
    from vem_lights.core.pipeline import light_stream as pipeline
    from vem_lights.core.pipeline.bake_job import BakeJob
    from vem_lights.core.pipeline.build import make_temporal
    from vem_lights.core.pipeline.settings import Settings, configured

    out = os.path.abspath(out)
    os.makedirs(out, exist_ok=True)
    t0 = time.perf_counter()
    maps, truth = make_sequence(hdri, frames)
    t_seq = time.perf_counter() - t0
    temporal = make_temporal(configured(light_count=lights, fir_preset=fir or "NONE"))
    pipe = pipeline.MapLightStream(maps, lights, fps=25.0, name=f"pan+sunset+flicker:{hdri}", temporal=temporal)
    job = BakeJob(pipe)
    t0 = time.perf_counter()
    job.run(progress=Progress("sampling"))
    t_sample = time.perf_counter() - t0

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 25, 1.0
    demo_set.build(scene)
    blend = os.path.join(out, "rig.blend")
    s = Settings(bake_blend_path=blend)
    t0 = time.perf_counter()
    rep = bake.finish(scene, job, s, frame_start=1)
    t_bake = time.perf_counter() - t0

    # Renders: a few frames spread over the shot.
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = res
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    picks = np.unique(np.linspace(scene.frame_start, scene.frame_end, render_frames).round().astype(int))
    images = []
    bar = Progress("rendering")
    t0 = time.perf_counter()
    for k, f in enumerate(picks):
        scene.frame_set(int(f))
        scene.render.filepath = os.path.join(out, f"render_{int(f):04d}.png")
        bpy.ops.render.render(write_still=True)
        images.append(scene.render.filepath)
        bar(k + 1, len(picks))
    t_render = time.perf_counter() - t0

    chart = os.path.join(out, "power.png")
    _chart(chart, job, truth, pipe.delay_frames)
    summary = {"hdri": hdri, "frames": frames, "lights": lights, "filter": temporal.config["filter"],
               "delay_frames": pipe.delay_frames, "blend": blend, "renders": images, "chart": chart,
               "bad_frames": rep["bad_frames"], "seconds": {"sequence": t_seq, "sample_filter": t_sample,
                                                            "bake_and_save": t_bake, "render": t_render}}
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    log(f"{frames} frames × {lights} lights ({summary['filter']}, delay {pipe.delay_frames:g} frames compensated), "
        f"sampled+filtered in {t_sample:.1f} s, baked+saved in {t_bake:.2f} s, "
        f"{len(images)} frames rendered in {t_render:.1f} s")
    for p in [blend, *images, chart]:
        log(f"wrote {p}")
    log(f"output folder: {out}")
    return summary


def _chart(path, job, truth, delay):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from vem_lights.core.envmap import LUMINANCE_REC709

    lum = LUMINANCE_REC709
    filt = np.array([float((l.rgb @ lum).sum()) for _, _, l in job.frames])
    raw = np.array([float((l.meta.get("raw", l).rgb @ lum).sum()) for _, _, l in job.frames])
    t = np.arange(len(filt))
    fig, ax = plt.subplots(figsize=(7, 3.2), dpi=110)
    ax.plot(t, raw, lw=1, label="raw lights (per frame)")
    ax.plot(t - delay, filt, lw=1.6, label=f"filtered, shifted back {delay:g} frames")
    ax.set_xlabel("frame (25 fps)")
    ax.set_ylabel("total luminous irradiance, W/m²")
    ax.set_title("pan + setting sun + 100 Hz flicker")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv=None):
    """``python -m vem_eval.demo_job [--hdri …]`` — what scripts/main.sh runs."""
    import argparse
    import sys

    p = argparse.ArgumentParser(prog="bash scripts/main.sh",
                                description="end to end: synthetic VEM sequence → filtered rig → .blend → renders + chart")
    p.add_argument("--hdri", default="courtyard", help="bundled HDRI the sequence is made from (default courtyard)")
    p.add_argument("--frames", type=int, default=75, help="sequence length at 25 fps (default 75)")
    p.add_argument("--lights", type=int, default=64)
    p.add_argument("--fir", default="AUTO", help="temporal filter preset (default AUTO: the FIR for 25 fps; NONE: off)")
    p.add_argument("--render-frames", type=int, default=4)
    p.add_argument("--res", default="200x150")
    p.add_argument("--samples", type=int, default=16)
    p.add_argument("--out", default="out/pipeline")
    args = p.parse_args(argv)
    try:
        w, h = (int(v) for v in args.res.lower().split("x"))
    except ValueError:
        p.error(f"--res {args.res!r}: expected WIDTHxHEIGHT")
    try:
        run(args.out, args.hdri, args.frames, args.lights, args.fir, args.render_frames, (w, h), args.samples)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
