"""Debevec (2005) median cut light probe sampling: ``light_probe_sampling_median_cut_Debevec2005``.

Reference: Debevec, P. (2005). A Median Cut Algorithm for Light Probe Sampling. SIGGRAPH 2005
Posters.

Regions are split along their longer *angular* dimension (width scaled by sin θ, so a strip near
the pole is not mistaken for a wide one) at the pixel boundary that best halves the region's
energy (luminance × solid angle). Each light sits at its region's energy centroid (the normalised
energy-weighted mean of pixel directions) and carries the region's summed RGB power Σ L·Ω (W/m²).
For N not a power of two the region with the largest energy is split next.
"""
import numpy as np

from ._map import PixelField, check_count, lights_from_sums
from .region_split import RegionSplitter


class _MedianCut(RegionSplitter):
    def cut(self, reg, axis):
        e = np.cumsum(self.strips(self.s_e, reg, axis))
        if e[-1] <= 0:
            return len(e) // 2
        # Boundary k (1 … len−1) whose prefix energy is closest to half.
        k = int(np.argmin(np.abs(e[:-1] - 0.5 * e[-1]))) + 1
        return k

    def priority(self, reg):
        return self.energy(reg)


def light_probe_sampling_median_cut_Debevec2005(rgb, n, layout="latlong", sanitize=False):
    """N lights (core.lights.Lights) by median cut; ids 0 … N−1 in region order (top-left first)."""
    n = check_count(n)
    f = PixelField(rgb, layout, sanitize)
    mc = _MedianCut(f)
    regions = mc.run(n)
    ed, p, o = mc.sums(regions)
    lights = lights_from_sums(ed, p, o, fallback_dirs=mc.centre_dirs(regions))
    lights.meta.update(method="median_cut", sanitized=f.sanitized)
    return lights
