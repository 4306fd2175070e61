"""Random importance sampling: N i.i.d. directions drawn from the pixel PDF (luminance × solid
angle), each an equal share total/N of the luminous power, coloured by its pixel — the paper's
estimator with pseudo-random instead of quasi-random points (Pharr & Humphreys 2004, §14.6.5)."""
import numpy as np

from ..pixel_pdf import pixel_pdf_reference
from ..sampling import estimators, standard_inversion
from ._map import check_count


def random_importance(rgb, n, layout="latlong", sanitize=False, seed=0):
    """N lights (core.lights.Lights) from N uniform random points through the standard
    inversion; ``seed`` fixes the numpy Generator (PCG64), so a run is reproducible."""
    n = check_count(n)
    pdf = pixel_pdf_reference(rgb, layout, sanitize)
    pts = np.random.default_rng(seed).random((n, 2))
    dirs, rows, cols = standard_inversion.sample(pdf.weights, pts, layout)
    lights = estimators.equal_power(pdf, dirs, rows, cols, range(n), layout)
    lights.meta.update(method="random_importance", seed=seed, sanitized=pdf.sanitized)
    return lights
