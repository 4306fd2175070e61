"""``python -m vem_lights rig SEQUENCE… --lights N --json OUT``: the per-frame lights of a
recording, with ids, delay compensated, in the rig format (docs/rig-format.md), without Blender.

SEQUENCE: an EXR folder, a pattern (frame.####.exr, a glob), a video file, or an image list
(several files, or one .txt/.lst file of paths, relative to it). The light options are the other verbs' (cli/options.py: --config,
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


LIST_EXTENSIONS = (".txt", ".lst")


class ImageList:
    """A recording given as a list of image files (one frame each, at fps): the frames()
    interface of core/acquisition's sources, through its pixel policy (read_image_report); an
    unreadable file is a skipped frame naming the file."""

    def __init__(self, paths, fps, transform=None):
        self.paths = [os.path.abspath(p) for p in paths]
        self.fps = float(fps)
        self.frame_count = len(self.paths)
        self.transform = transform      # a camera preset's remap, as every other source runs it

    def __len__(self):
        return len(self.paths)

    def describe(self):
        return {"kind": "image list", "first": self.paths[0], "count": len(self.paths), "fps": self.fps}

    def frames(self, start=0):
        from ..core.acquisition.frame import Frame
        from ..core.acquisition.open_source import read_image_report

        for i in range(int(start), len(self.paths)):
            try:
                rgb, counts = read_image_report(self.paths[i])
                if self.transform is not None:
                    rgb = self.transform(rgb, self.paths[i])
                yield Frame(i, i / self.fps, rgb, {"path": self.paths[i], "repaired_pixels": counts})
            except (ValueError, OSError) as exc:
                yield Frame(i, i / self.fps, None, {"path": self.paths[i]}, ("unreadable", f"frame {i}: {exc}"))


def _image_list(args):
    """The files of an image list (several arguments, or one .txt/.lst file of paths), else None."""
    if len(args.sequence) > 1:
        return list(args.sequence)
    one = args.sequence[0]
    if one.lower().endswith(LIST_EXTENSIONS):
        base = os.path.dirname(os.path.abspath(one))
        with open(one) as f:
            paths = [ln.strip() for ln in f if ln.strip() and not ln.lstrip().startswith("#")]
        if not paths:
            raise ValueError(f"{one}: the image list is empty")
        return [p if os.path.isabs(p) else os.path.join(base, p) for p in paths]
    return None


def _pipeline(args):
    from ..core.pipeline import build, light_stream
    from .options import light_settings

    files = _image_list(args)
    if files is not None:
        s = light_settings(args)
        calibrated = build.calibration(s)
        images = ImageList(files, s.source_fps, calibrated[0].apply if calibrated else None)
        return s, light_stream.SourceLightStream(images, build.make_temporal(s))
    path = args.sequence[0]
    kind = "VIDEO" if path.lower().endswith(VIDEO_EXTENSIONS) else "SEQUENCE"
    s = light_settings(args, source_kind=kind, source_path=path)
    if path.lower().endswith(".json"):
        raise ValueError(f"{path}: a rig file already holds lights (give the recording)")
    return s, build.make_pipeline(s)


def cmd_rig(args):
    from ..core.pipeline.bake_job import check_output_file
    from ..core.rig import format as rig_format

    s, pipe = _pipeline(args)
    check_output_file(args.json, "rig file")   # before the first frame: no work lost to it
    d = int(round(pipe.delay_frames))
    t0 = time.perf_counter()
    out, times, errors = [], [], []
    for _, ts, lights in pipe.frames():
        if "error" in lights.meta:
            errors.append(lights.meta["error"])
            print(f"vem_lights rig: {lights.meta['error']}", file=sys.stderr)
        out.append(lights)
        times.append(ts)
    count = len(out)
    if count == 0:
        raise ValueError(f"{' '.join(args.sequence)}: no frames")
    if len(errors) == count:     # the bake's rule: a rig of held black frames is no result
        raise ValueError(f"every one of the {count} frames failed, so no rig was written (first: {errors[0]})")
    # The last good map flushes the filter, so every capture frame is described.
    last = getattr(pipe, "_last_rgb", None)
    if d and last is not None:
        out.extend(pipe.temporal.step(last) for _ in range(d))
    frames = [(k, times[k], out[k + d]) for k in range(count) if k + d < len(out)]
    for _, _, lights in frames:
        lights.meta.pop("raw", None)
    seconds = time.perf_counter() - t0
    rig_format.write_rig(args.json, frames, fps=pipe.fps, delay_frames=0,
                         source={"input": [os.path.abspath(p) for p in args.sequence], "lights": s.light_count,
                                 "layout": s.projection, "fir": s.filter_name(), "estimator": s.estimator,
                                 "sources": s.sun_extraction, "compensated_delay_frames": d,
                                 "bad_frames": len(errors), "pipeline": pipe.signature()})
    print(f"{args.json}: {len(frames)} frames, {s.light_count} lights, delay {d} frames compensated, "
          f"{seconds / max(count, 1) * 1e3:.1f} ms/frame" + (f", {len(errors)} bad frames" if errors else ""))
    return 0


def add_parser(sub):
    from .options import add_light_options

    r = sub.add_parser("rig", help="per-frame lights of a recording (delay compensated) as a rig JSON")
    r.add_argument("sequence", nargs="+",
                   help="EXR folder, pattern (frame.####.exr or a glob), video file, or a list of images")
    r.add_argument("--json", required=True, help="output rig file")
    add_light_options(r)
    r.set_defaults(func=cmd_rig)
