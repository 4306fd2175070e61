"""One entry point from a map to lights: validate, weigh pixels, warp points, estimate power.

``sample_lights`` picks the warp (``hds``: Havran et al.'s continuous warp, the default;
``standard``: marginal/conditional inversion) and the estimator (``cell``: exact power of
compact cells, the default — it measures far more accurate, docs/benchmarks/sampling.md;
``paper``: equal power). Points are the first N of the fixed progressive sequence (or any
(N, 2) array passed as ``points``), so light i is the same light for every N and every frame.
"""
import numpy as np

from .. import native
from . import estimators, halton
from .estimators import DEFAULT_CELL_ITERATIONS, ESTIMATORS
from .warp import WARPS, check_points, check_warp

DEFAULT_WARP = "hds"
DEFAULT_ESTIMATOR = "cell"

__all__ = ["sample_lights", "default_points", "WARPS", "ESTIMATORS"]


def default_points(n):
    """The first n points (n, 2) of the progressive sequence (2D Halton, bases 2 and 3)."""
    return halton.halton_2d(int(n))


def _check(n, warp, estimator, points):
    check_warp(warp)
    estimators.check_estimator(estimator)
    if points is None:
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise ValueError(f"light count must be a positive integer, got {n!r}")
        return default_points(int(n))
    pts = check_points(points)
    if len(pts) < 1:
        raise ValueError("points must hold at least one point")
    return pts


def sample_lights(rgb, n, layout="latlong", warp=DEFAULT_WARP, estimator=DEFAULT_ESTIMATOR,
                  sanitize=False, use_native=True, points=None, iterations=DEFAULT_CELL_ITERATIONS):
    """Lights for one (H, W, 3) float32 radiance map (W/(m²·sr)).

    n: light count ≥ 1 (the first n points of the sequence) unless ``points`` (N, 2) in [0, 1]²
    is given. warp: 'hds' | 'standard'; estimator: 'cell' | 'paper'; iterations: Lloyd steps of
    the cell estimator. Non-finite or negative pixels raise MapError unless sanitize=True.
    Returns core.lights.Lights (rgb W/m² at normal incidence, solid angle sr, ids = point
    indices) with meta['sanitized'] = channels zeroed and meta['total_luminous_irradiance']."""
    if not native.wanted(use_native):
        from .sampler_reference import sample_lights_reference
        return sample_lights_reference(rgb, n, layout, warp, estimator, sanitize, points, iterations)
    from .native_sampler import thread_sampler

    pts = _check(n, warp, estimator, points)
    s = thread_sampler()
    total, changed = s.build(rgb, layout, warp, sanitize)
    lights = s.lights(pts, np.arange(len(pts)), estimator, iterations)
    lights.meta.update(sanitized=changed, total_luminous_irradiance=total, warp=warp, estimator=estimator)
    return lights
