"""Shared set-up for the benchmark scripts: the bundled HDRIs at benchmark resolution."""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from vem_lights.core import envmap, image_io, paths  # noqa: E402

DOCS = os.path.join(ROOT, "docs", "benchmarks")


def bundled_maps(factor=4, names=paths.BUNDLED_HDRI_NAMES):
    """name -> (H/factor, W/factor, 3) float32 map of each bundled 1024×512 HDRI, sanitized (the
    files hold a few tiny negative pixels, zeroed here) and box-filtered keeping energy.
    Returns (maps, sanitized) with sanitized[name] = channels zeroed."""
    maps, sanitized = {}, {}
    for name in names:
        a = image_io.read_rgb(paths.bundled_hdri(name))
        bad = ~np.isfinite(a) | (a < 0)
        sanitized[name] = int(bad.sum())
        a[bad] = 0.0
        maps[name] = envmap.box_downsample(a, factor) if factor > 1 else a
    return maps, sanitized
