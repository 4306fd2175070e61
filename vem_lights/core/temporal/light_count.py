"""Adaptive light count (issue 4 item 3): 'auto' N from the frame's own error estimate, and a
controller that holds a time budget. Both only propose the next frame's N; with the tracked
estimator a change of N moves no existing light (ids 0 … N−1 stay, the newest go or come).

Error estimate (from the frame itself, no exact integral): the tracked estimator reports per
cell E_i (1 − |c_i|) (meta['spread'], W/m²), E_i its energy and c_i its energy-weighted mean
direction; 1 − |c| ≈ σ²/2 for RMS angular radius σ. It is the light's irradiance error on any
normal that sees its whole cell (the cell gives n·Σ L ω⃗ Ω = |E c| (n·ĉ), the light E (n·ĉ)).
``relative_spread`` = Σ spread / total power. Compact sources with their own lights add power
and no spread, so a sunny sky needs the sun plus few cells; a sky without one needs cells small
enough on their own (the estimate measures cell size, so smooth and busy skies without a sun
need similar N).
For cells of equal area on a smooth map σ² ∝ 1/N, so the N that meets a target is ≈
N · estimate / target; the controller moves towards it by at most ``max_step`` per frame with
a 25 % hysteresis band (no oscillation between neighbouring N on a static map).
"""
import math

import numpy as np

from ..envmap import LUMINANCE_REC709

DEFAULT_TARGET = 2e-3
HYSTERESIS = 1.25


def relative_spread(lights):
    """Σ spread / total luminous power of a tracked frame (dimensionless, ≈ mean σ²/2)."""
    total = float((lights.rgb @ LUMINANCE_REC709).sum())
    spread = np.asarray(lights.meta.get("spread", ()), float)
    return float(spread.sum() / total) if total > 0 and spread.size else 0.0


def _towards(n, want, max_step, n_min, n_max):
    want = min(max(int(want), n_min), n_max)
    if want > n:
        return min(n + max_step, want)
    if want * HYSTERESIS < n:
        return max(n - max_step, want)
    return n


class AutoLightCount:
    """Smallest N whose estimate is below ``target``, approached max_step lights per frame."""

    def __init__(self, target=DEFAULT_TARGET, n_min=4, n_max=256, max_step=4):
        if not target > 0:
            raise ValueError(f"auto light count needs a positive target, got {target!r}")
        self.target, self.n_min, self.n_max, self.max_step = float(target), int(n_min), int(n_max), int(max_step)

    def next_n(self, n, lights):
        est = relative_spread(lights)
        return _towards(n, math.ceil(n * est / self.target), self.max_step, self.n_min, self.n_max)


class TimeBudget:
    """Largest N whose frame time (EWMA of measured seconds, cost ∝ N: the assignment visits
    every pixel for every light) fits ``budget_s``."""

    def __init__(self, budget_s, n_min=4, n_max=256, max_step=4, smoothing=0.25):
        if not budget_s > 0:
            raise ValueError(f"time budget must be positive seconds, got {budget_s!r}")
        self.budget_s, self.n_min, self.n_max = float(budget_s), int(n_min), int(n_max)
        self.max_step, self.smoothing = int(max_step), float(smoothing)
        self.per_light_s = None

    def next_n(self, n, seconds):
        per = float(seconds) / max(int(n), 1)
        self.per_light_s = per if self.per_light_s is None else (
            (1 - self.smoothing) * self.per_light_s + self.smoothing * per)
        want = min(max(math.floor(self.budget_s / self.per_light_s), self.n_min), self.n_max)
        # Over budget: shrink at once; under it: grow only past the hysteresis band.
        if want < n:
            return max(n - self.max_step, want)
        room = max(math.floor(want / HYSTERESIS), self.n_min)
        return min(n + self.max_step, room) if room > n else n
