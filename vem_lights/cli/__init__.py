"""Command line: ``python -m vem_lights sample|demo|rig|bake|render|farm …``.

Exit codes: 0 ok, 1 error, 2 usage, 3 bake done with bad frames (--strict), 130 interrupted
(Ctrl-C), 143 stopped by SIGTERM (a bake keeps its checkpoint either way).
Under ``blender -b -P vem_lights/__main__.py -- bake …`` the arguments after ``--`` are used.
"""
import argparse
import os
import sys
import time


def _cmd_sample(args):
    from ..core.pipeline.bake_job import check_output_file
    from ..core.pipeline.build import read_still, sample_image
    from ..core.rig import format as rig_format
    from .options import light_settings

    s = light_settings(args, source_kind="IMAGE", source_path=os.path.abspath(args.input))
    check_output_file(args.json, "rig file")
    # The one pixel policy of every source: a few bad pixels (the tiny negatives of lossy EXR
    # compression) are repaired and counted; more are refused unless --sanitize. A camera
    # preset remaps the image as it would a bake's frames.
    rgb, counts = read_still(s, sanitize=args.sanitize)
    if counts:
        print(f"{args.input}: repaired {', '.join(f'{v} {k}' for k, v in counts.items())} pixels "
              "(set to 0; +Inf to the largest finite value)", file=sys.stderr)
    lights = sample_image(rgb, s)
    rig_format.write_rig(args.json, [(0, 0.0, lights)],
                         source={"input": s.source_path, "layout": s.projection, "warp": s.warp,
                                 "estimator": s.estimator, "sources": s.sun_extraction,
                                 "calibration": s.calibration, "lights": s.light_count, "configuration": args.config,
                                 "total_luminous_irradiance": lights.meta.get("total_luminous_irradiance")})
    print(args.json)
    return 0


def _cmd_demo(args):
    """The README's main job: bundled HDRI → lights → rig JSON + PNG of lights over the map."""
    import numpy as np

    from ..core import light_plot, paths
    from ..core.acquisition.open_source import read_image_report
    from ..core.pipeline.build import sample_image
    from ..core.rig import format as rig_format
    from .options import light_settings

    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    src = paths.bundled_hdri(args.hdri)
    # The bundled HDRIs hold a few tiny negative values (lossy EXR compression): zero and count them.
    s = light_settings(args, source_kind="IMAGE", source_path=src)
    rgb, counts = read_image_report(src)
    t0 = time.perf_counter()
    lights = sample_image(rgb, s)
    dt = time.perf_counter() - t0
    rig_path = os.path.join(out, "lights.json")
    rig_format.write_rig(rig_path, [(0, 0.0, lights)],
                         source={"input": src, "layout": s.projection, "lights": s.light_count,
                                 "configuration": args.config})
    img = light_plot.draw_lights(light_plot.tonemap_srgb(rgb), lights)
    png_path = os.path.join(out, "lights.png")
    light_plot.write_png(png_path, img)
    total = float(np.sum(lights.strength))
    print(f"{args.hdri}: {len(lights)} lights, total {total:.4g} W/m^2 luminous irradiance, "
          f"sampled in {dt * 1e3:.2f} ms; {sum(counts.values())} negative/non-finite pixels repaired")
    print(f"wrote {rig_path}\nwrote {png_path}")
    print(f"output folder: {out}")
    return 0


def build_parser():
    from .options import add_light_options

    p = argparse.ArgumentParser(prog="python -m vem_lights",
                                description="Directional light rigs from HDR environment maps.")
    sub = p.add_subparsers(dest="command", required=True)
    from . import blender_verbs   # bake, render (they import bpy when run, not when parsed)

    s = sub.add_parser("sample", help="lights for one HDR image, written as a rig JSON")
    s.add_argument("input", help="HDR image (EXR, HDR, float TIFF)")
    add_light_options(s, fps=False)
    s.add_argument("--sanitize", action="store_true",
                   help="repair any number of NaN/Inf/negative pixels (without it, more than 1%% are refused)")
    s.add_argument("--json", required=True, help="output rig file")
    s.set_defaults(func=_cmd_sample)

    d = sub.add_parser("demo", help="the main job on a bundled HDRI (README)")
    d.add_argument("--hdri", default="sunrise", help="bundled HDRI name (default sunrise)")
    add_light_options(d, fps=False)
    d.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    d.set_defaults(func=_cmd_demo)

    from . import rig_verb

    rig_verb.add_parser(sub)
    blender_verbs.add_parsers(sub)
    from . import farm_verbs     # farm render | submit-flamenco (Dask/HTTP imported when run)

    farm_verbs.add_parsers(sub)
    return p


def _argv():
    """sys.argv[1:], or what follows ``--`` when Blender itself runs us (blender -b -P …)."""
    if "--" in sys.argv:
        head = sys.argv[: sys.argv.index("--")]
        if any(a in ("-P", "--python", "-b", "--background") for a in head):
            return sys.argv[sys.argv.index("--") + 1:]
    return sys.argv[1:]


def main(argv=None):
    args = build_parser().parse_args(_argv() if argv is None else argv)
    try:
        return args.func(args)
    except (ValueError, OSError, ImportError) as exc:
        print(f"vem_lights {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"\nvem_lights {args.command}: interrupted; nothing half-written was left (outputs are "
              "written whole or not at all)", file=sys.stderr)
        return 130
    except Exception as exc:       # a defect of ours, or a library failing in a way it does not document
        if os.environ.get("VEM_LIGHTS_DEBUG"):
            raise
        print(f"vem_lights {args.command}: internal error: {type(exc).__name__}: {exc} (please report "
              "it with the command; VEM_LIGHTS_DEBUG=1 shows where it happened)", file=sys.stderr)
        return 1
