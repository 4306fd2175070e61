"""Temporal filtering of tracked lights (paper, Section 3.3, generalised to unequal powers).

Per light id, in one filter bank: power (luminance of its irradiance, W/m²), direction (the 3D
vector, normalised after filtering), colour (rgb with unit luminance) and solid angle (sr);
and, in a second bank, the frame's total power (W/m²). Filtered per-light powers are clamped
at zero (the FIR's negative taps undershoot after a drop) and scaled so that they sum to the
filtered total: with an unchanged set of ids the scale is 1 up to rounding, and when lights
appear or vanish (N changes) the total still moves smoothly.

A filtered frame lags its input by ``delay_frames`` (meta['delay_frames']): the output of
step t describes frame t − delay. New ids, ids back after an absence, and ids flagged
``restart`` (a light that changed region) start at their current values, not from a ramp.
"""
import numpy as np

from .. import native
from ..envmap import LUMINANCE_REC709
from ..lights import Lights
from .filter_bank import FilterBank
from .filter_bank_reference import FilterBankReference
from .filter_design import load_preset

CHANNELS = 8            # power, direction xyz, colour rgb, solid angle
DEFAULT_CAPACITY = 4096  # light ids (sequence indices) the bank can track


class LightFilter:
    def __init__(self, design="paper", capacity=DEFAULT_CAPACITY, use_native=True):
        self.design = load_preset(design) if isinstance(design, str) else design
        bank = FilterBank if native.wanted(use_native) else FilterBankReference
        self.capacity = int(capacity)
        self._lights = bank(self.design, self.capacity, CHANNELS)
        self._total = bank(self.design, 1, 1)
        self._zero_id = np.zeros(1, dtype=np.int64)

    @property
    def delay_frames(self):
        """Delay of the filtered lights behind their input, frames."""
        return self.design.delay_frames

    def reset(self):
        self._lights.reset()
        self._total.reset()

    def step(self, lights, restart=None):
        """Filter one frame's Lights (ids < capacity, distinct). restart: (n,) bool or None.
        Returns new Lights (same ids and order) with meta['delay_frames']."""
        n = len(lights)
        if n and int(lights.ids.max()) >= self.capacity:
            raise ValueError(f"light id {int(lights.ids.max())} exceeds the filter capacity {self.capacity}")
        power = lights.rgb @ LUMINANCE_REC709
        x = np.empty((n, CHANNELS))
        x[:, 0] = power
        x[:, 1:4] = lights.directions
        x[:, 4:7] = lights.colour
        x[:, 7] = lights.solid_angle
        y = self._lights.step(lights.ids, x, restart)
        total = float(self._total.step(self._zero_id, np.array([[power.sum()]]))[0, 0])

        p = np.clip(y[:, 0], 0.0, None)
        s = p.sum()
        if s > 0:
            p *= max(total, 0.0) / s
        d = y[:, 1:4]
        norm = np.linalg.norm(d, axis=1)
        # A direction filtered through a near-antipodal swing has no length left: keep the input.
        ok = norm > 1e-9
        d = np.where(ok[:, None], d / np.where(ok, norm, 1.0)[:, None], lights.directions)
        col = np.clip(y[:, 4:7], 0.0, None)
        lum = col @ LUMINANCE_REC709
        col = np.where(lum[:, None] > 0, col / np.where(lum > 0, lum, 1.0)[:, None], 1.0)
        out = Lights(lights.ids.copy(), d, p[:, None] * col, np.clip(y[:, 7], 0.0, None),
                     black=bool(lights.black and total <= 0.0), meta=dict(lights.meta))
        out.meta["delay_frames"] = self.delay_frames
        out.meta["filtered_total_power"] = total
        return out
