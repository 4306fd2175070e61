"""Viriyothai (2009) variance minimisation light probe sampling:
``light_probe_sampling_variance_minimisation_Viriyothai2009``.

Reference: Viriyothai, K., & Debevec, P. (2009). Variance Minimization Light Probe Sampling.
SIGGRAPH 2009 Posters.

Like median cut, but the cut along the region's longer angular dimension is placed where the
summed energy-weighted variance of the two parts is least. The variance is measured on the
sphere, solid-angle-correct and free of the lat-long distortion:
    cost(R) = Σ_R E |ω − μ|² = Σ_R E − |Σ_R E ω|² / Σ_R E,
with E = luminance × solid angle and ω the pixel directions (chord distance). Lights sit at the
energy centroids with the regions' summed RGB power. For N not a power of two the region with the
largest cost is split next.
"""
import numpy as np

from ._map import PixelField, check_count, lights_from_sums, rect_sum
from .region_split import RegionSplitter


class _VarianceMin(RegionSplitter):
    def cut(self, reg, axis):
        e = np.cumsum(self.strips(self.s_e, reg, axis))
        ed = np.cumsum(self.strips(self.s_ed, reg, axis), axis=0)
        if e[-1] <= 0:
            return len(e) // 2
        ea, eb = e[:-1], e[-1] - e[:-1]
        da, db = ed[:-1], ed[-1] - ed[:-1]
        # Maximise Σ_parts |Σ E ω|² / Σ E, i.e. minimise the summed cost; empty parts add nothing.
        ga = np.where(ea > 0, np.sum(da * da, axis=1) / np.where(ea > 0, ea, 1.0), 0.0)
        gb = np.where(eb > 0, np.sum(db * db, axis=1) / np.where(eb > 0, eb, 1.0), 0.0)
        return int(np.argmax(ga + gb)) + 1

    def priority(self, reg):
        e = rect_sum(self.s_e, *reg)
        if e <= 0:
            return 0.0
        d = rect_sum(self.s_ed, *reg)
        return max(e - float(d @ d) / e, 0.0)


def light_probe_sampling_variance_minimisation_Viriyothai2009(rgb, n, layout="latlong", sanitize=False):
    """N lights (core.lights.Lights) by variance minimisation; ids in region order."""
    n = check_count(n)
    f = PixelField(rgb, layout, sanitize)
    vm = _VarianceMin(f)
    regions = vm.run(n)
    ed, p, o = vm.sums(regions)
    lights = lights_from_sums(ed, p, o, fallback_dirs=vm.centre_dirs(regions))
    lights.meta.update(method="variance_minimisation", sanitized=f.sanitized)
    return lights
