"""Temporal filter of the tracked cells by their total: the output holds the partition of the
frame it describes (each cell's share of the power and its colour, on a pure delay), its summed
power is the FIR-filtered total, and each cell's direction goes through the FIR per id
(``cell_filter='shares'`` of TemporalSampler, the default).

Why not a filter per cell power (LightFilter, ``cell_filter='power'``): the tracked cells
partition the map exactly in every frame, so a cell's power and its direction change together
when pixels pass between neighbouring cells. Filtering the powers smooths that exchange's power
change apart from the geometry it belongs to. Measured on the 0.7°/frame pan of the sunset map,
N = 64, cells only: irradiance flicker raw 0.022 %, pure delay 0.021 %, directions filtered
0.021 %, powers filtered 0.036 % (a 9-tap box: 0.078 %); and when N changes, per-cell filtering
blends the old partition's powers into the new one for a filter length (per-frame irradiance
error 0.5 → 3.7–4.4 % on the N-changes sequence, 1.4 % for one frame unfiltered). With shares:
pan flicker 0.031 → 0.017 %, setting sun 0.0061 → 0.0007 %, N changes 1.36 → 0.26 %, light
switched on 0.36 → 0.085 %, fluorescent flicker still 43 dB (it moves the total).
Directions through the FIR spread a cell's re-balancing after an N change over the filter
(largest step 8.2° → 5.7° on the N-changes sequence, flicker 0.31 → 0.26 %) and cost nothing on
the pans. A light that restarted (changed region) is primed afresh, as in LightFilter.
What passes: flicker confined to a region that is no compact source (it moves shares).

The output of step t describes frame t − delay (delay rounded for IIR designs); the first
frames describe frame 0 while the line fills, as the other filters prime.
"""
from collections import deque

import numpy as np

from .. import native
from ..envmap import LUMINANCE_REC709
from ..lights import Lights
from .filter_bank import FilterBank
from .filter_bank_reference import FilterBankReference
from .edge_hold import held


class CellShareFilter:
    def __init__(self, design, capacity, use_native=True):
        bank = FilterBank if native.wanted(use_native) else FilterBankReference
        self.design = design
        self.delay = int(round(design.delay_frames))
        self._total = bank(design, 1, 1)
        self._dirs = bank(design, int(capacity), 3)
        self._zero = np.zeros(1, np.int64)
        self._line = deque()
        self._fir = len(np.atleast_1d(design.a)) == 1
        self._b = np.asarray(design.b, np.float64)
        self._hist = None        # (len(b), 1) totals, slot 0 the newest (FIR designs)

    @property
    def delay_frames(self):
        return self.design.delay_frames

    def reset(self):
        self._total.reset()
        self._dirs.reset()
        self._line.clear()
        self._hist = None

    def step(self, cells, restart=None, exposure=None):
        """Filtered Lights for this frame's cells (ids < capacity); meta as LightFilter's.
        ``exposure``: the stream's exposure.ExposureTrack (stepped on this frame), whose gains
        the total's history is taken to the described frame's exposure with (FIR designs)."""
        power = float((cells.rgb @ LUMINANCE_REC709).sum())
        if self._fir:    # linear phase: a persistent step of the total passes at the delay
            h = self._hist
            if h is None:
                h = self._hist = np.full((len(self._b), 1), power)
                self._age = 0
            h[1:] = h[:-1].copy()
            h[0] = power
            self._age += 1
            x = exposure.normalized(h, self._age) if exposure is not None else h
            total = max(float(self._b @ held(x, self.delay, self._age)[:, 0]), 0.0)
        else:
            total = max(float(self._total.step(self._zero, np.array([[power]]))[0, 0]), 0.0)
        fd = self._dirs.step(cells.ids, cells.directions, restart)   # describes frame t − delay
        self._line.append((cells, power))
        while len(self._line) > self.delay + 1:
            self._line.popleft()
        c, p_c = self._line[0]
        dirs = c.directions.copy()
        # Ids of frame c still present now carry their filtered direction; an id gone since
        # keeps its own direction of frame c.
        pos = np.full(int(max(cells.ids.max(initial=-1), c.ids.max(initial=-1))) + 1, -1)
        pos[cells.ids] = np.arange(len(cells))
        k = pos[c.ids]
        have = k >= 0
        v = fd[k[have]]
        norm = np.linalg.norm(v, axis=1)
        ok = norm > 1e-9
        idx = np.flatnonzero(have)[ok]
        dirs[idx] = v[ok] / norm[ok, None]
        scale = total / p_c if p_c > 0 else 0.0
        out = Lights(c.ids.copy(), dirs, c.rgb * scale, c.solid_angle.copy(),
                     black=bool(c.black and total <= 0.0), meta=dict(c.meta))
        out.meta["delay_frames"] = self.delay_frames
        out.meta["filtered_total_power"] = total
        return out
