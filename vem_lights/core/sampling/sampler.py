"""One entry point from a map to lights: validate, weigh pixels, warp points, estimate power.

``sample_lights`` picks the warp (``standard``: marginal/conditional inversion) and the
estimator (``paper``: equal power). Points are the first N of the fixed progressive
sequence, so light i is the same light for every N and every frame.
"""
from ..pixel_pdf import pixel_pdf, pixel_pdf_reference
from . import estimators, halton, standard_inversion

WARPS = ("standard",)
ESTIMATORS = ("paper",)


def sample_lights(rgb, n, layout="latlong", warp="standard", estimator="paper",
                  sanitize=False, use_native=True):
    """Lights for one (H, W, 3) float32 radiance map; n ≥ 1 lights. Returns core.lights.Lights
    with meta['sanitized'] = channels zeroed by sanitizing."""
    if warp not in WARPS:
        raise ValueError(f"unknown warp {warp!r}; expected one of {WARPS}")
    if estimator not in ESTIMATORS:
        raise ValueError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
    if int(n) != n or n < 1:
        raise ValueError(f"light count must be a positive integer, got {n!r}")
    pdf = (pixel_pdf if use_native else pixel_pdf_reference)(rgb, layout, sanitize)
    pts = halton.halton_2d(int(n))
    dirs, rows, cols = standard_inversion.sample(pdf.weights, pts, layout)
    lights = estimators.equal_power(pdf, dirs, rows, cols, range(int(n)), layout)
    lights.meta["sanitized"] = pdf.sanitized
    lights.meta["total_luminous_irradiance"] = pdf.total
    return lights
