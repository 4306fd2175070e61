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
    import bpy

    from ..blender import bake, demo_set
    from ..core.pipeline.build import make_pipeline

    if not args.out.lower().endswith(".blend"):
        raise ValueError(f"--out {args.out}: the output must be a .blend file")
    s = _settings(args)
    if args.template:
        if not os.path.isfile(args.template):
            raise ValueError(f"--template {args.template}: no such file")
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.template))
    else:
        bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if not args.template and args.set == "spheres":
        demo_set.build(scene)
    if args.scene_fps:
        scene.render.fps, scene.render.fps_base = int(round(args.scene_fps)), round(args.scene_fps) / args.scene_fps
    pipe = make_pipeline(s)
    job = bake.make_job(pipe, s, checkpoint=None if s.source_kind == "RIG" else bake.checkpoint_path(s),
                        start=args.start, count=args.frames)
    if job.resumed_from:
        print(f"resuming from checkpoint: {job.resumed_from} of {job.total} frames already done", file=sys.stderr)
    bar = Progress("sampling" if s.source_kind != "RIG" else "reading", start=job.resumed_from)
    # Ctrl-C stops after the frame being sampled, so the checkpoint holds a consistent filter
    # state (a second Ctrl-C interrupts at once; the last periodic checkpoint then stands).
    import signal

    def _cancel(*_a):
        job.cancel()
        signal.signal(signal.SIGINT, signal.default_int_handler)
    old = signal.signal(signal.SIGINT, _cancel)
    try:
        job.run(progress=bar)
    except KeyboardInterrupt:
        job.cancel()
    finally:
        signal.signal(signal.SIGINT, old)
    if job.cancelled:
        print(f"\ninterrupted at frame {job.done} of {job.total}; checkpoint kept, run the same command to resume",
              file=sys.stderr)
        return 130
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


def parse_frames(spec, scene):
    """'1-10', '1,5,9', '1-100:10' (step) or '' (the scene's range) → list of ints."""
    if not spec:
        return list(range(scene.frame_start, scene.frame_end + 1))
    out = []
    for part in spec.split(","):
        step = 1
        if ":" in part:
            part, st = part.split(":")
            step = int(st)
        if "-" in part[1:]:
            a, b = part.split("-", 1) if not part.startswith("-") else ("-" + part[1:].split("-")[0], part[1:].split("-", 1)[1])
            out += list(range(int(a), int(b) + 1, step))
        else:
            out.append(int(part))
    return out


def cmd_render(args):
    import bpy

    from ..blender import render_frames
    from ..core.pipeline.bake_job import check_writable

    if not os.path.isfile(args.blend):
        raise ValueError(f"{args.blend}: no such file")
    check_writable(os.path.abspath(args.out), "rendered frames")
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
    scene = bpy.context.scene
    try:
        frames = parse_frames(args.frames, scene)
    except ValueError:
        raise ValueError(f"--frames {args.frames!r}: expected e.g. 1-10, 1,5,9 or 1-100:10") from None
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
    from .options import add_light_options, limited

    b = sub.add_parser("bake", help="bake a recording (or rig JSON) into sun-lamp keyframes in a .blend")
    b.add_argument("input", help="sequence (folder, glob, frame.####.exr), single HDR image, or rig .json")
    b.add_argument("--out", required=True, help="output .blend (saved atomically)")
    add_light_options(b)
    b.add_argument("--scene-fps", type=float, help="scene frame rate (default: the template's, 24 for a new scene)")
    b.add_argument("--intensity", type=float, default=1.0, help="strength multiplier")
    b.add_argument("--rotation", type=float, default=0.0, help="azimuth offset about Z, radians")
    b.add_argument("--shadow-count", type=limited("shadow_count"), default=-1,
                   help="only the K strongest lamps cast shadows")
    b.add_argument("--time-offset", type=float, default=0.0, help="recording time (s) at the scene's first frame")
    b.add_argument("--no-delay-compensation", action="store_true")
    b.add_argument("--world-map", action=argparse.BooleanOptionalAction, default=DEFAULTS.world_map,
                   help="the world plays the recording, frame-matched to the lamps (--no-world-map: leave "
                        "the world alone; default %(default)s)")
    b.add_argument("--world-map-remapped", action=argparse.BooleanOptionalAction,
                   default=DEFAULTS.world_map_remapped,
                   help="for camera-calibrated or polar recordings, write the remapped maps as an EXR "
                        "sequence beside the .blend for the world to play (default %(default)s)")
    b.add_argument("--interpolation", choices=("LINEAR", "CONSTANT"), default="LINEAR")
    b.add_argument("--start", type=int, default=0, help="first recording frame")
    b.add_argument("--frames", type=int, help="number of frames (default: all)")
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
