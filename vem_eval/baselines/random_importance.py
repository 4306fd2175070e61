"""Pharr (2004) random importance light probe sampling: ``light_probe_sampling_random_importance_Pharr2004``.

Reference: Pharr, M., & Humphreys, G. (2004). Physically Based Rendering: From Theory to
Implementation, 1st ed., §14.6.5 (infinite area lights, importance sampling).

N i.i.d. directions drawn from the pixel PDF (luminance × solid
angle), each an equal share total/N of the luminous power, coloured by its pixel — the paper's
estimator with pseudo-random instead of quasi-random points through the standard inversion
(Pharr & Humphreys 2004, §14.6.5). Uses only the sampler's public entry point."""
import numpy as np

from vem_lights.core.sampling import sampler
from ._map import PixelField, check_count


def light_probe_sampling_random_importance_Pharr2004(rgb, n, layout="latlong", sanitize=False, seed=0):
    """N lights (core.lights.Lights) from N uniform random points; ``seed`` fixes the numpy
    Generator (PCG64), so a run is reproducible."""
    n = check_count(n)
    PixelField(rgb, layout, sanitize)          # the baselines' own input checks and messages
    pts = np.random.default_rng(seed).random((n, 2))
    lights = sampler.sample_lights(rgb, n, layout, warp="standard", estimator="paper",
                                   sanitize=sanitize, points=pts)
    lights.meta.update(method="random_importance", seed=seed)
    return lights
