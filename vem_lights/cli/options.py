"""The light options every CLI verb shares, with their defaults read from core/pipeline/settings
(the one set the panel and the Python API use): ``add_light_options`` then ``light_settings``."""
import argparse
import math

from ..core.pipeline.settings import CONFIGURATIONS, DEFAULTS, LIMITS, configured


def limited(name, kind=int):
    """An argparse type for a Settings option within its LIMITS (the panel's): a value outside
    is a usage error (exit 2) before anything is opened or written."""
    from ..core.pipeline.settings import check_limit

    def parse(text):
        try:
            return check_limit(name, kind(text))
        except ValueError as exc:   # also a text that is no number
            raise argparse.ArgumentTypeError(str(exc).replace(f"{name} ", "", 1)) from None
    parse.__name__ = kind.__name__
    return parse


def finite(kind=float, lo=-math.inf):
    """An argparse type for a number that must be finite (and at least ``lo``): NaN or inf
    would be baked into every key."""
    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(v) or v < lo:
            raise argparse.ArgumentTypeError(f"{text}: must be a finite number" +
                                             (f" ≥ {lo:g}" if lo > -math.inf else ""))
        return v
    parse.__name__ = kind.__name__
    return parse


def add_light_options(p, fps=True):
    """--config, --lights, --layout, --warp, --estimator, --fir, --sources/--no-sources,
    --cluster, --calibration (and --fps for sequences). Left out, an option is the named configuration's."""
    d = DEFAULTS
    p.add_argument("--config", default="default", choices=sorted(CONFIGURATIONS),
                   help="named configuration the other options start from (default: default; "
                        "paper: Havran et al.'s equal-power lights and 9-tap FIR)")
    lo, hi = LIMITS["light_count"]
    p.add_argument("--lights", type=limited("light_count"),
                   help=f"number of lights N (default {d.light_count}; {lo} … {hi})")
    p.add_argument("--layout", choices=("latlong", "polar_hemi"), help=f"map projection (default {d.projection})")
    p.add_argument("--warp", choices=("hds", "standard"),
                   help=f"point warp: hds (Havran et al.) or standard (marginal/conditional); default {d.warp}")
    p.add_argument("--estimator", choices=("tracked", "cell", "paper"),
                   help=f"light estimator: tracked cells (stateful), cell (stateless) or paper (equal power); "
                        f"default {d.estimator}")
    p.add_argument("--fir", help=f"temporal filter preset (presets/fir), AUTO for the source's frame rate, "
                                 f"NONE: off; default {d.fir_preset}")
    p.add_argument("--sources", action=argparse.BooleanOptionalAction,
                   help=f"compact bright sources get their own lights (default {'on' if d.sun_extraction else 'off'})")
    p.add_argument("--cluster", type=limited("cluster_budget"), help="cluster budget Q (paper 4.3; 0: off, the default)")
    p.add_argument("--calibration", metavar="PRESET",
                   help="camera preset (presets/cameras name or a preset file) whose lens model remaps "
                        f"the images into the map (fisheye, mirror ball); default {d.calibration}: "
                        "the images are the map already")
    if fps:
        p.add_argument("--fps", type=limited("source_fps", float),
                       help=f"frame rate of an image sequence (default {d.source_fps:g}; a video file's own rate wins)")


def light_settings(args, **fixed):
    """Settings from the parsed light options: the configuration's values, the options given on
    the command line on top, then ``fixed`` (what the verb itself decides)."""
    given = {"light_count": args.lights, "projection": args.layout, "warp": args.warp,
             "estimator": args.estimator, "fir_preset": args.fir, "sun_extraction": args.sources,
             "cluster_budget": args.cluster, "source_fps": getattr(args, "fps", None),
             "calibration": args.calibration}
    s = configured(args.config, **{**{k: v for k, v in given.items() if v is not None}, **fixed})
    if s.light_count < 1:
        raise ValueError(f"--lights {s.light_count}: needs at least one light")
    return s
