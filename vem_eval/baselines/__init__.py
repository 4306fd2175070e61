"""Baseline light extractors the project's sampler is measured against (our own code).

Each takes an (H, W, 3) float32 radiance map and a light count N ≥ 1 and returns
core.lights.Lights (directions towards the light, rgb = irradiance at normal incidence W/m²).

Named as colour-hdri names its samplers: the method, then the first author and year of the paper
(each module's docstring gives the reference). BASELINES keys them by the short labels the
benchmarks print.

``light_probe_sampling_median_cut_Debevec2005``          median_cut.py: Debevec 2005,
    solid-angle-correct splits, any N.
``light_probe_sampling_variance_minimisation_Viriyothai2009``  variance_minimisation.py:
    Viriyothai & Debevec 2009, any N.
``light_probe_sampling_random_importance_Pharr2004``     random_importance.py: i.i.d. importance
    sampling of the pixel PDF, equal power (Pharr & Humphreys 2004).
``light_probe_sampling_single_sun_threshold``            single_sun.py: EEVEE-like sun extraction,
    one sun from the excess over a threshold, the rest as N − 1 ambient lights.
``light_probe_sampling_lloyd_relaxation_Kollig2003``     lloyd_relaxation.py: Kollig & Keller 2003,
    energy-weighted Lloyd relaxation on the sphere.
"""
from .lloyd_relaxation import light_probe_sampling_lloyd_relaxation_Kollig2003
from .median_cut import light_probe_sampling_median_cut_Debevec2005
from .random_importance import light_probe_sampling_random_importance_Pharr2004
from .single_sun import light_probe_sampling_single_sun_threshold
from .variance_minimisation import light_probe_sampling_variance_minimisation_Viriyothai2009

BASELINES = {
    "median_cut": light_probe_sampling_median_cut_Debevec2005,
    "variance_min": light_probe_sampling_variance_minimisation_Viriyothai2009,
    "random_is": light_probe_sampling_random_importance_Pharr2004,
    "single_sun": light_probe_sampling_single_sun_threshold,
    "kollig_keller": light_probe_sampling_lloyd_relaxation_Kollig2003,
}

__all__ = ["BASELINES", "light_probe_sampling_median_cut_Debevec2005",
           "light_probe_sampling_variance_minimisation_Viriyothai2009",
           "light_probe_sampling_random_importance_Pharr2004", "light_probe_sampling_single_sun_threshold",
           "light_probe_sampling_lloyd_relaxation_Kollig2003"]
