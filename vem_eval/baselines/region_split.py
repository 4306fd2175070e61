"""Recursive rectangle splitting of a lat-long/polar map, shared by median cut and variance
minimisation. Regions are pixel rectangles [r0, r1) × [c0, c1); sums come from summed-area tables
(Crow 1984), so each split costs O(height + width) of the region.

Reference: Crow, F. C. (1984). Summed-Area Tables for Texture Mapping. SIGGRAPH 1984."""
import heapq

import numpy as np

from vem_lights.core.envmap import row_theta_edges
from ._map import rect_sum, summed_area


class RegionSplitter:
    """Holds the map's summed-area tables and evaluates regions.

    ``split(region)`` returns two sub-regions or None when the region is one pixel.
    Subclasses choose the cut (``cut``) and the priority for non-power-of-two counts
    (``priority``)."""

    def __init__(self, field):
        self.f = field
        h, w = field.shape
        self.s_e = summed_area(field.energy)
        self.s_ed = summed_area(field.energy[..., None] * field.dirs)
        self.s_p = summed_area(field.power)
        self.s_o = summed_area(field.omega)
        t = row_theta_edges(field.layout, h)
        self.dtheta = t[1] - t[0]
        self.dphi = 2.0 * np.pi / w
        self.sin_row = np.sin(0.5 * (t[:-1] + t[1:]))

    def energy(self, reg):
        return rect_sum(self.s_e, *reg)

    def longer_axis(self, reg):
        """0 to cut between rows (region taller), 1 between columns; angular extents, with the
        width scaled by sin θ at the region's middle row (Debevec 2005's cos-latitude factor)."""
        r0, r1, c0, c1 = reg
        if r1 - r0 < 2:
            return 1
        if c1 - c0 < 2:
            return 0
        mid = self.sin_row[(r0 + r1 - 1) // 2] if (r1 - r0) % 2 else \
            0.5 * (self.sin_row[(r0 + r1) // 2 - 1] + self.sin_row[(r0 + r1) // 2])
        return 0 if (r1 - r0) * self.dtheta >= (c1 - c0) * self.dphi * mid else 1

    def strips(self, table, reg, axis):
        """Sums over each row (axis 0) or column (axis 1) strip of the region, from a SAT."""
        r0, r1, c0, c1 = reg
        if axis == 0:
            r = np.arange(r0, r1)
            return table[r + 1, c1] - table[r, c1] - table[r + 1, c0] + table[r, c0]
        c = np.arange(c0, c1)
        return table[r1, c + 1] - table[r0, c + 1] - table[r1, c] + table[r0, c]

    def split(self, reg):
        r0, r1, c0, c1 = reg
        if r1 - r0 < 2 and c1 - c0 < 2:
            return None
        axis = self.longer_axis(reg)
        k = self.cut(reg, axis)        # number of strips in the first part, 1 … len − 1
        if axis == 0:
            return (r0, r0 + k, c0, c1), (r0 + k, r1, c0, c1)
        return (r0, r1, c0, c0 + k), (r0, r1, c0 + k, c1)

    def run(self, n):
        """Exactly n regions (fewer only when the map has fewer pixels): full binary levels
        while 2·count ≤ n (the classic 2^k algorithm), then the region of highest priority next."""
        h, w = self.f.shape
        regions = [(0, h, 0, w)]
        while 2 * len(regions) <= n:
            nxt = []
            for reg in regions:
                parts = self.split(reg)
                nxt.extend(parts if parts else [reg])
            if len(nxt) == len(regions):
                break
            regions = nxt
        heap = [(-self.priority(r), i, r) for i, r in enumerate(regions)]
        heapq.heapify(heap)
        tie = len(regions)
        done = []
        while heap and len(heap) + len(done) < n:
            _, _, reg = heapq.heappop(heap)
            parts = self.split(reg)
            if parts is None:
                done.append(reg)
                continue
            for p in parts:
                heapq.heappush(heap, (-self.priority(p), tie, p))
                tie += 1
        regions = done + [r for _, _, r in heap]
        return sorted(regions)

    def sums(self, regions):
        """Per-region energy-weighted direction sums, rgb power sums and solid angles."""
        ed = np.array([rect_sum(self.s_ed, *r) for r in regions])
        p = np.array([rect_sum(self.s_p, *r) for r in regions])
        o = np.array([rect_sum(self.s_o, *r) for r in regions])
        return ed, p, o

    def centre_dirs(self, regions):
        """Geometric centre direction of each region (for regions without energy)."""
        out = []
        for r0, r1, c0, c1 in regions:
            out.append(self.f.dirs[(r0 + r1 - 1) // 2, (c0 + c1 - 1) // 2])
        return np.array(out)
