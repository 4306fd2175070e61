"""Baseline light extractors the project's sampler is measured against (our own code).

Each takes an (H, W, 3) float32 radiance map and a light count N ≥ 1 and returns
core.lights.Lights (directions towards the light, rgb = irradiance at normal incidence W/m²).

``median_cut``            Debevec 2005, solid-angle-correct splits, any N.
``variance_minimisation`` Viriyothai & Debevec 2009, any N.
``random_importance``     i.i.d. importance sampling of the pixel PDF, equal power.
``single_sun``            EEVEE-like sun extraction: one sun from the excess over a threshold,
                          the rest as N − 1 ambient lights.
``kollig_keller``         Kollig & Keller 2003: energy-weighted Lloyd relaxation on the sphere.
"""
from .kollig_keller import kollig_keller
from .median_cut import median_cut
from .random_importance import random_importance
from .single_sun import single_sun
from .variance_minimisation import variance_minimisation

BASELINES = {
    "median_cut": median_cut,
    "variance_min": variance_minimisation,
    "random_is": random_importance,
    "single_sun": single_sun,
    "kollig_keller": kollig_keller,
}

__all__ = ["BASELINES", "median_cut", "variance_minimisation", "random_importance",
           "single_sun", "kollig_keller"]
