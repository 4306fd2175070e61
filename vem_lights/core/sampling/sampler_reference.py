"""Numpy reference of sampler.sample_lights (native/src/vem_sampler*.c; the tests' oracle):
pixel_pdf_reference → warp_reference.WarpReference → estimators_reference, same contract."""
import numpy as np

from ..pixel_pdf_reference import pixel_pdf_reference
from . import estimators_reference
from .estimators import DEFAULT_CELL_ITERATIONS
from .sampler import DEFAULT_ESTIMATOR, DEFAULT_WARP, _check
from .warp_reference import WarpReference


def sample_lights_reference(rgb, n, layout="latlong", warp=DEFAULT_WARP, estimator=DEFAULT_ESTIMATOR,
                            sanitize=False, points=None, iterations=DEFAULT_CELL_ITERATIONS):
    """Numpy reference of sample_lights (same contract); the tests' oracle."""
    pts = _check(n, warp, estimator, points)
    pdf = pixel_pdf_reference(rgb, layout, sanitize)
    ref = WarpReference(pdf.weights, layout, warp)
    ids = np.arange(len(pts))
    if estimator == "paper":
        lights = estimators_reference.paper(pdf, ref, pts, ids)
    else:
        lights = estimators_reference.cell(pdf, ref, pts, ids, iterations)
    lights.meta.update(sanitized=pdf.sanitized, total_luminous_irradiance=pdf.total,
                       warp=warp, estimator=estimator)
    return lights
