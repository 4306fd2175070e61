"""``python -m vem_lights rig SEQUENCE… --lights N --json OUT``: the per-frame lights of a
recording, with ids, delay compensated, in the rig format (docs/rig-format.md), without Blender.

SEQUENCE: an EXR folder, a pattern (frame.####.exr, a glob), a video file, or several image
files (an image list). The light options are the other verbs' (cli/options.py: --config,
--lights, --layout, --fps, --fir, …); what is not given comes from core/pipeline/settings, the
defaults every entry point shares (make_source, make_temporal). Output frame k holds the lights of capture frame k: the temporal filter's
delay is removed by reading its output ``delay`` steps later and, for the last frames, by
feeding the last map again until the filter has described every capture frame (the rig's
``delay_frames`` is then 0; the delay removed is in ``source.compensated_delay_frames``). A bad
frame is named on stderr and holds the previous map (the filter's clock runs on); the rig is
written atomically, so an interrupted run leaves no partial file.
"""
import os
import sys
import time

VIDEO_EXTENSIONS = (".mp4", ".mov", ".mkv", ".avi", ".webm", ".m4v")


def _settings(args):
    from .options import light_settings

    one = len(args.sequence) == 1
    path = args.sequence[0] if one else ""
    kind = "VIDEO" if one and path.lower().endswith(VIDEO_EXTENSIONS) else "SEQUENCE"
    fixed = dict(source_kind=kind, source_path=path)
    if args.calibration is not None:
        fixed["calibration"] = args.calibration
    return light_settings(args, **fixed)


def _source(args, s):
    from ..core.pipeline import build, recording

    if len(args.sequence) > 1:      # an image list
        src = recording.ImageSequenceSource(args.sequence, s.source_fps, s.projection)
        if s.calibration not in ("", "NONE"):
            from ..core.calibration.camera_preset import load_preset
            src = recording.CalibratedSequence(src, load_preset(s.calibration), s.projection)
        return src
    return build.make_source(s)


def cmd_rig(args):
    from ..core.pipeline import build, recording
    from ..core.rig import format as rig_format

    s = _settings(args)
    src = _source(args, s)
    temporal = build.make_temporal(s)
    pipe = recording.SampledPipeline(src, temporal)
    d = int(round(pipe.delay_frames))
    count = len(src)
    t0 = time.perf_counter()
    out, errors, last_rgb = [], 0, None
    for i, _, lights in pipe.frames():
        if "error" in lights.meta:
            errors += 1
            print(f"vem_lights rig: {lights.meta['error']}", file=sys.stderr)
        out.append(lights)
    if d:
        for i in range(count - 1, -1, -1):      # the last good map flushes the filter
            try:
                last_rgb = src.read(i)
                break
            except (ValueError, OSError):
                continue
        if last_rgb is not None:
            out.extend(temporal.step(last_rgb) for _ in range(d))
    frames = [(k, k / pipe.fps, out[k + d]) for k in range(count) if k + d < len(out)]
    for _, _, lights in frames:
        lights.meta.pop("raw", None)
    seconds = time.perf_counter() - t0
    rig_format.write_rig(args.json, frames, fps=pipe.fps, delay_frames=0,
                         source={"input": [os.path.abspath(p) for p in args.sequence], "lights": s.light_count,
                                 "layout": s.projection, "fir": s.filter_name(), "estimator": s.estimator,
                                 "sources": s.sun_extraction, "calibration": s.calibration,
                                 "compensated_delay_frames": d, "bad_frames": errors,
                                 "pipeline": pipe.signature()})
    print(f"{args.json}: {len(frames)} frames, {s.light_count} lights, delay {d} frames compensated, "
          f"{seconds / max(count, 1) * 1e3:.1f} ms/frame" + (f", {errors} bad frames" if errors else ""))
    return 0


def add_parser(sub):
    from .options import add_light_options

    r = sub.add_parser("rig", help="per-frame lights of a recording (delay compensated) as a rig JSON")
    r.add_argument("sequence", nargs="+",
                   help="EXR folder, pattern (frame.####.exr or a glob), video file, or a list of images")
    r.add_argument("--json", required=True, help="output rig file")
    add_light_options(r)
    r.add_argument("--calibration", default=None, help="camera preset (presets/cameras) or NONE")
    r.set_defaults(func=cmd_rig)
