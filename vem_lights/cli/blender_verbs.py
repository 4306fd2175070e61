"""The Blender-side commands of the CLI: ``bake`` and ``render`` (they import bpy; cli/__init__.py
imports this module only for them, so ``sample`` and ``demo`` run without Blender).

Exit codes (cli/__init__.py): 0 done, 1 error (message on stderr naming the file/frame), 2 usage,
3 done but some frames were bad (``--strict``), 130 interrupted (checkpoint kept: run the
same command again to resume).
"""
import os
import sys

from .progress import Progress


def _settings(args):
    from .options import light_settings

    return light_settings(
        args, source_path=os.path.abspath(args.input),
        source_kind="RIG" if args.input.lower().endswith(".json") else "SEQUENCE",
        intensity_scale=args.intensity, rotation_offset=args.rotation, shadow_count=args.shadow_count,
        compensate_delay=not args.no_delay_compensation, time_offset=args.time_offset,
        bake_blend_path=os.path.abspath(args.out), bake_resume=not args.restart,
        interpolation=args.interpolation, world_map=args.world_map,
        world_map_remapped=args.world_map_remapped)


def cmd_bake(args):
    from .interrupts import GracefulStop

    if not args.out.lower().endswith(".blend"):
        raise ValueError(f"--out {args.out}: the output must be a .blend file")
    with GracefulStop() as stop:     # from here on Ctrl-C/SIGTERM stop at a safe point
        return _bake(args, stop)


def _bake(args, stop):
    import bpy

    from ..blender import bake, blend_file, demo_set
    from ..core.pipeline.build import make_pipeline

    s = _settings(args)
    if args.template:
        blend_file.open_blend(args.template, "--template")
    else:
        bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if not args.template and args.set == "spheres":
        demo_set.build(scene)
    if args.scene_fps:
        scene.render.fps, scene.render.fps_base = int(round(args.scene_fps)), round(args.scene_fps) / args.scene_fps
    pipe = make_pipeline(s)
    job = bake.make_job(pipe, s, checkpoint=None if s.source_kind == "RIG" else bake.checkpoint_path(s),
                        start=args.start, count=args.frames, scene=scene)
    stop.job = job
    if stop.requested:
        print(f"{stop.name}: stopped before the first frame; nothing was written", file=sys.stderr)
        return stop.exit_code
    if job.resumed_from:
        print(f"resuming from checkpoint: {job.resumed_from} of {job.total} frames already done", file=sys.stderr)
    bar = Progress("sampling" if s.source_kind != "RIG" else "reading", start=job.resumed_from)
    try:
        job.run(progress=bar)
    except KeyboardInterrupt:        # a second Ctrl-C: the last checkpoint stands
        job.cancel()
    if job.cancelled:
        print(f"\n{stop.name}: interrupted at frame {job.done} of {job.total}; checkpoint kept, "
              "run the same command to resume", file=sys.stderr)
        return stop.exit_code
    rep = bake.finish(scene, job, s, frame_start=scene.frame_start, progress=Progress("keyframing lamps"))
    for i in rep["bad_frames"][:10]:
        print(f"warning: {rep['errors'][i]} (held the previous frame)", file=sys.stderr)
    if len(rep["bad_frames"]) > 10:
        print(f"warning: … and {len(rep['bad_frames']) - 10} more bad frames", file=sys.stderr)
    for i in sorted(rep["notes"])[:10]:
        print(f"note: {rep['notes'][i]}", file=sys.stderr)
    if len(rep["notes"]) > 10:
        print(f"note: … and {len(rep['notes']) - 10} more frames with notes", file=sys.stderr)
    print(f"baked {rep['frames']} frames × {rep['lights']} lights, scene frames "
          f"{rep['frame_range'][0]}–{rep['frame_range'][1]} at {rep['scene_fps']:g} fps "
          f"(VEM {rep['vem_fps']:g} fps, delay {rep['delay_frames']:g} frames compensated: {s.compensate_delay})")
    if rep.get("world"):
        print(rep["world"])
    print(f"wrote {rep['blend']}")
    return 3 if (args.strict and rep["bad_frames"]) else 0


def parse_frames(spec):
    """'1-10', '1,5,9', '1-100:10' (step) → sorted frames; '' → None (the scene's range). The
    farm's parser (farm/frames.py), so ``render`` and ``farm render`` take the same ranges and
    refuse the same mistakes (a reversed range, a step of 0) naming them."""
    from ..farm.frames import parse_spec

    return parse_spec(spec)


def cmd_render(args):
    import bpy

    from ..blender import blend_file, render_frames
    from ..core.pipeline.bake_job import check_writable

    frames = parse_frames(args.frames)          # a bad range is named before the file is opened
    if not os.path.isfile(args.blend):
        raise ValueError(f"{args.blend}: no such file")
    scene = blend_file.open_blend(args.blend)
    check_writable(os.path.abspath(args.out), "rendered frames")
    if frames is None:
        frames = list(range(scene.frame_start, scene.frame_end + 1))
    if args.engine == "vem_preview" and not hasattr(bpy.types, "VEM_RE_preview"):
        from .. import register

        register()                     # the engine is the add-on's: enable it in this process
    render_frames.configure(scene, args.engine, args.samples, args.res, blend=args.blend)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    bar = Progress("rendering")
    written = []
    for k, f in enumerate(frames):
        written.append(render_frames.render_frame(scene, f, out))
        bar(k + 1, len(frames))
    for p in written:
        print(f"wrote {p}")
    return 0


def add_parsers(sub):
    import argparse

    from ..core.pipeline.settings import DEFAULTS
    from .options import add_light_options, finite, limited

    b = sub.add_parser("bake", help="bake a recording (or rig JSON) into sun-lamp keyframes in a .blend")
    b.add_argument("input", help="sequence (folder, glob, frame.####.exr), single HDR image, or rig .json")
    b.add_argument("--out", required=True, help="output .blend (saved atomically)")
    add_light_options(b)
    b.add_argument("--scene-fps", type=limited("scene_fps", float),
                   help="scene frame rate (default: the template's, 24 for a new scene)")
    b.add_argument("--intensity", type=limited("intensity_scale", float), default=DEFAULTS.intensity_scale,
                   help="strength multiplier")
    b.add_argument("--rotation", type=finite(), default=DEFAULTS.rotation_offset, help="azimuth offset about Z, radians")
    b.add_argument("--shadow-count", type=limited("shadow_count"), default=DEFAULTS.shadow_count,
                   help="only the K strongest lamps cast shadows")
    b.add_argument("--time-offset", type=finite(), default=DEFAULTS.time_offset,
                   help="recording time (s) at the scene's first frame")
    b.add_argument("--no-delay-compensation", action="store_true")
    b.add_argument("--world-map", action=argparse.BooleanOptionalAction, default=DEFAULTS.world_map,
                   help="the world plays the recording, frame-matched to the lamps (--no-world-map: leave "
                        "the world alone; default %(default)s)")
    b.add_argument("--world-map-remapped", action=argparse.BooleanOptionalAction,
                   default=DEFAULTS.world_map_remapped,
                   help="for camera-calibrated or polar recordings, write the remapped maps as an EXR "
                        "sequence beside the .blend for the world to play (default %(default)s)")
    b.add_argument("--interpolation", choices=("LINEAR", "CONSTANT"), default=DEFAULTS.interpolation)
    b.add_argument("--start", type=finite(int, 0), default=0, help="first recording frame (0: its first)")
    b.add_argument("--frames", type=finite(int, 1), help="number of frames (default: all)")
    b.add_argument("--template", help="a .blend to bake into (default: a new scene)")
    b.add_argument("--set", choices=("spheres", "none"), default="spheres",
                   help="without --template: add the test set (spheres on a plane, camera) or nothing")
    b.add_argument("--restart", action="store_true", help="ignore a checkpoint of an earlier, stopped bake")
    b.add_argument("--strict", action="store_true", help="exit 3 when some frames were bad")
    b.set_defaults(func=cmd_bake)

    r = sub.add_parser("render", help="render frames of a .blend headless to PNGs")
    r.add_argument("blend", help="the .blend to render (e.g. from bake)")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--frames", default="", help="1-10, 1,5,9 or 1-100:10 (default: the scene range)")
    r.add_argument("--engine", choices=("cycles", "workbench", "eevee", "vem_preview"), default="cycles",
                   help="render engine (vem_preview: the add-on's realtime GLSL preview)")
    r.add_argument("--samples", type=int, default=16, help="Cycles samples (default 16)")
    r.add_argument("--res", help="WIDTHxHEIGHT (default: the file's)")
    r.set_defaults(func=cmd_render)
