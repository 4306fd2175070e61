"""Shared set-up for the benchmark scripts: the bundled HDRIs at benchmark resolution."""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from vem_lights.core import envmap, paths  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402

DOCS = os.path.join(ROOT, "docs", "benchmarks")


def bundled_maps(factor=4, names=paths.BUNDLED_HDRI_NAMES):
    """name -> (H/factor, W/factor, 3) float32 map of each bundled 1024×512 HDRI, sanitized (the
    files hold a few tiny negative pixels, zeroed here) and box-filtered keeping energy.
    Returns (maps, sanitized) with sanitized[name] = channels zeroed."""
    maps, sanitized = {}, {}
    for name in names:
        a = read_image(paths.bundled_hdri(name))
        bad = ~np.isfinite(a) | (a < 0)
        sanitized[name] = int(bad.sum())
        a[bad] = 0.0
        maps[name] = envmap.box_downsample(a, factor) if factor > 1 else a
    return maps, sanitized


# --- shared by run_all / bench_pareto / bench_sequences -------------------------------------

import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

# How each method is implemented (said in every chart and table next to its time).
IMPLEMENTATION = {
    "median_cut": "numpy (summed-area tables, Python heap)",
    "variance_min": "numpy (summed-area tables, Python heap)",
    "random_is": "C sampler (standard warp, equal power), numpy RNG",
    "single_sun": "numpy",
    "kollig_keller": "numpy Lloyd steps (C sampler for the start)",
    "standard_inversion": "C sampler (standard warp, equal power)",
}


NATIVE_ESTIMATORS = ("cell", "paper")     # what native/src/vem_sampler_lights.c implements


def pipeline_implementation(kwargs=None):
    """Label of a TemporalSampler built with kwargs (its run-time defaults for the rest): one
    native call per frame for the stateless estimators the native module has; otherwise the C
    FIR bank with the C sampler, the tracked estimator (its cells in C) or a numpy estimator, in
    Python glue."""
    from vem_lights.core.temporal import temporal_sampler
    params = temporal_sampler.TemporalSampler.option_defaults()
    params.update(kwargs or {})
    est = params.get("estimator")
    if est in NATIVE_ESTIMATORS and params.get("use_native") and params.get("native_frame", True):
        return "C frame: sampler, restarts, FIR bank, clustering in one native call (vem_frame)"
    if est == "tracked" and params.get("use_native", True):
        where = "estimator 'tracked' (C cells kernel, numpy source extraction)"
    else:
        where = "C sampler" if est in NATIVE_ESTIMATORS else f"numpy estimator {est!r}"
    return f"{where} + C FIR bank, Python glue"


def implementation(method, kwargs=None):
    """A short 'how it is implemented' label for a method name used by the benchmarks
    (pipeline methods: pass the kwargs they are built with)."""
    if method in IMPLEMENTATION:
        return IMPLEMENTATION[method]
    if method.startswith("ours:pipeline") or kwargs is not None:
        return pipeline_implementation(kwargs)
    if method.startswith("ours:") and "/" in method:
        est = method.split("/")[-1]
        return "C sampler (native module)" if est in NATIVE_ESTIMATORS else f"numpy ({est})"
    if method in ("ours", "ours:per-frame"):      # the sampler's default
        from vem_lights.core.sampling import sampler
        return "C sampler (native module)" if sampler.DEFAULT_ESTIMATOR in NATIVE_ESTIMATORS else "numpy"
    return "?"


def min_time(fn, reps=3, budget_s=None):
    """Fastest of ``reps`` calls of fn() in CPU seconds of this process (every thread: numpy's
    BLAS may use two), each call timed alone — other jobs on a shared machine inflate wall time
    many times over, CPU time and the minimum far less; stops early once ``budget_s`` is spent
    after the first call. Returns (seconds, last result)."""
    best, out, spent = math.inf, None, 0.0
    for i in range(max(1, int(reps))):
        t0 = time.process_time()
        out = fn()
        dt = time.process_time() - t0
        best, spent = min(best, dt), spent + dt
        if budget_s is not None and spent > budget_s:
            break
    return best, out


def _clean(x):
    """JSON-safe copy: numpy scalars/arrays to Python, non-finite floats to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_json(path, obj):
    """Strict JSON (no NaN/Infinity: they become null), UTF-8, indented."""
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(_clean(obj), fh, indent=1, allow_nan=False)
    return path


def machine():
    import platform
    return f"{platform.machine()}, {os.cpu_count()} cores (shared), Python {platform.python_version()}"
