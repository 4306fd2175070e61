"""Accuracy and stability metrics of a light set against the exact integrals over its map.

``pixel_moments``  per-pixel vector solid angles (exact ∫ω dω over a pixel) and sub-pixel quadrature.
``normals``        well-spread direction sets (spherical Fibonacci).
``irradiance``     unshadowed irradiance on M normals: exact vs lights, relative RMS error.
``shadow``         a plane shadowed by a sphere: exact visibility integral vs point lights.
``shadow_disk``    the same plane with each light as the Blender Sun it becomes (a cone of its angle).
``glossy``         a normalised Phong lobe: exact vs lights.
``temporal``       flicker, light-set motion (EMD), tracked-light steps, power-flicker spectrum.

Every error is a *relative RMS*: sqrt(Σ |E_lights − E_exact|²) / sqrt(Σ |E_exact|²), the sums over
the evaluation points and the three RGB channels (see ``relative_rms``).
"""
from .error import relative_rms
from .glossy import glossy_error, glossy_exact, glossy_lights
from .irradiance import irradiance_error, irradiance_exact, irradiance_lights
from .normals import fibonacci_sphere
from .shadow import ShadowScene, shadow_error, shadow_exact, shadow_lights
from .shadow_disk import (irradiance_disk_lights, shadow_disk_error, shadow_disk_lights,
                          shadow_exact_fine)
from .temporal import (emd_sphere, irradiance_flicker, largest_tracked_step, light_set_motion,
                       power_flicker_spectrum)

__all__ = [
    "relative_rms", "fibonacci_sphere",
    "irradiance_exact", "irradiance_lights", "irradiance_error",
    "ShadowScene", "shadow_exact", "shadow_lights", "shadow_error",
    "shadow_disk_lights", "shadow_disk_error", "shadow_exact_fine", "irradiance_disk_lights",
    "glossy_exact", "glossy_lights", "glossy_error",
    "irradiance_flicker", "emd_sphere", "light_set_motion", "largest_tracked_step",
    "power_flicker_spectrum",
]
