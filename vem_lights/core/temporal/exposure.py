"""A change of exposure, told apart from the light changing: a scale of the whole map.

Why: an exposure step (a camera's or a probe's auto-exposure, a bracket switch) multiplies
every pixel by one gain g. Every light's power must follow it at once and no direction may
move. Through the FIR each light's power is smoothed over the filter's length instead, and
the edge hold (edge_hold.py) only takes steps out that persist for three frames; two steps a
few frames apart leak into each other (measured on the randomized suite's exposure kind, N = 64:
irradiance flicker 1–35 × the floor's, 0 of 8 maps within 1.5 ×).

What is measured, per frame (P pixels, numpy, no per-pixel Python): the solid-angle weighted
quantiles of log2 luminance at QUANTILES, from a histogram of 1/BINS_PER_STOP stop bins. A
rotation of the map keeps them (they are a property of the sphere's radiance distribution,
not of where it lies), a lamp switched on or a sun setting leaves the body of the
distribution where it was, sensor noise moves them by a few thousandths of a stop; an
exposure change shifts all of them by log2 g. The frame's global log gain is the median shift,
taken when AGREE of the shifts agree (within SPREAD_STOPS + SPREAD_FRACTION·|gain|); otherwise the change
is no global scale (gain 1, and no evidence either way).

What counts as an exposure change, told apart from a flicker of the whole map (mains
flicker is a global scale too, and the filter exists to remove it): an exposure change is a
step, a flicker an oscillation. A transition between frames is *still* when its gain is
within STILL_STOPS of 1, *moving* otherwise. A run of at most MAX_RUN moving transitions with
SETTLE still ones right before it, or right after it, is exposure; longer runs, and runs with
movement on both sides, are flicker and go through the filter as before. A run that may still
turn out to be exposure (its end not yet followed by SETTLE still transitions) is *pending*:
its frames are held at the level before it until it is decided, so neither a starting
flicker nor an exposure step reaches the filter's newest taps unchecked.

The filters use ``normalized(x)``: a light's history (slot 0 the newest frame) rescaled to the
exposure of the frame the output describes (t − delay) by the accepted gains, pending frames
held; the FIR and the edge hold then see one exposure, and their output is in the units of
that frame, so the step lands exactly at the delay.

State (plain lists and floats): log_gain, moving, valid (one per transition, newest last),
frames, prev (the last frame's quantiles).
"""
import numpy as np

from ..envmap import pixel_solid_angles
from .exposure_reference import MIN_EXP as HIST_MIN_EXP, log_histogram, luminance32

QUANTILES = np.linspace(0.1, 0.9, 17)
BINS_PER_STOP = 64
SPREAD_STOPS = 0.05
SPREAD_FRACTION = 0.1
STILL_STOPS = 0.02
MAX_RUN = 2
SETTLE = 2
RANGE_STOPS = 40     # below the brightest pixel: the histogram's span
AGREE = 0.75
HISTORY = 64          # transitions kept (more than any filter window)


def log_quantiles(rgb, weight):
    """(len(QUANTILES),) log2 luminance at the solid-angle weighted quantiles of a (H, W, 3)
    map (radiance, any units); NaN where a quantile falls RANGE_STOPS or more below the
    brightest pixel (black, or too dark to tell). weight (H·W,) float64: each pixel's solid
    angle (sr). The histogram is exposure_reference's (the C read's, bin for bin)."""
    hist, top = log_histogram(rgb, weight)
    q = log_quantiles_of_histogram(hist, top)
    return q if q is not None else _log_quantiles_dark(rgb, weight)


def _log_quantiles_dark(rgb, weight):
    """log_quantiles of a map whose window reaches below the absolute bins (top < 2^-86)."""
    lum = luminance32(rgb)
    lo = np.floor(np.log2(float(lum.max()))) - RANGE_STOPS
    lg = np.log2(np.maximum(lum.astype(np.float64), 2.0 ** lo)) - lo
    idx = np.minimum((lg * BINS_PER_STOP).astype(np.intp), (RANGE_STOPS + 1) * BINS_PER_STOP)
    return _quantiles(np.bincount(idx, weight, (RANGE_STOPS + 1) * BINS_PER_STOP + 1), lo)


def log_quantiles_of_histogram(hist, top):
    """log_quantiles from an absolute histogram (exposure_reference.log_histogram, or the C
    read's vem_log_histogram: each pixel's solid angle in 1/64-stop bins of its float32
    luminance, bin 0 below 2^-126) and the map's largest luminance top; None where the window
    reaches below 2^-126 (_log_quantiles_dark measures those maps)."""
    if not top > 0:
        return np.full(len(QUANTILES), np.nan)
    lo = np.floor(np.log2(top)) - RANGE_STOPS
    if lo < HIST_MIN_EXP:
        return None
    base = 1 + int(lo - HIST_MIN_EXP) * BINS_PER_STOP      # the bin of [2^lo, 2^(lo + 1/64))
    win = hist[base: base + (RANGE_STOPS + 1) * BINS_PER_STOP + 1].copy()
    win[0] += hist[:base].sum()                             # everything below 2^lo counts as 2^lo
    return _quantiles(win, lo)


def _quantiles(hist, lo):
    """The quantiles of a histogram of BINS_PER_STOP bins a stop from log2 level lo (bin 0 also
    holding everything below)."""
    cdf = np.concatenate([[0.0], np.cumsum(hist)])
    cdf /= cdf[-1]
    edges = lo + np.arange(len(cdf)) / BINS_PER_STOP
    q = np.interp(QUANTILES, cdf, edges)
    q[QUANTILES <= cdf[1]] = np.nan        # within the darkest bin: no level to compare
    return q


def global_log_gain(q_prev, q_now):
    """(log2 gain, valid): the median shift of the quantiles when at least AGREE of them lie
    within SPREAD_STOPS + SPREAD_FRACTION·|median| of it (a quantile in a gap of the
    distribution moves on its own; module doc)."""
    d = np.asarray(q_now) - np.asarray(q_prev)
    d = d[np.isfinite(d)]
    if len(d) < 5:
        return 0.0, False
    med = float(np.median(d))
    near = np.abs(d - med) <= SPREAD_STOPS + SPREAD_FRACTION * abs(med)
    if near.mean() < AGREE:
        return 0.0, False
    return float(np.median(d[near])), True


class ExposureTrack:
    """Per-stream exposure: ``step(rgb)`` once per input frame, then ``normalized`` for any
    light's history of that step. layout: the map's projection (pixel solid angles)."""

    def __init__(self, layout="latlong", delay=0):
        self.layout = layout
        self.delay = int(delay)
        self._omega = None
        self.reset()

    def reset(self):
        self.log_gain = []     # per transition (frame k−1 → k), log2
        self.moving = []
        self.valid = []
        self.frames = 0
        self.prev = None
        self._cache = None

    def step(self, rgb):
        """Measure this frame and take it; returns its global gain against the last frame (1.0
        on the first frame and where the change is no global scale)."""
        m = self.measure(rgb)
        self.push(m)
        return m[1]

    def measure(self, rgb, read=None):
        """(quantiles, gain) of a frame against the last one taken, changing nothing: a frame
        the estimator then refuses is not part of the stream (push only what it took). read:
        the C read of this rgb (map_blocks.NativeBlocks, after reduce), whose histogram gives
        the quantiles without a numpy pass."""
        q = read.log_quantiles() if read is not None else None
        if q is None:
            h, w = rgb.shape[:2]
            if self._omega is None or self._omega[0] != (w, h):
                self._omega = ((w, h), np.repeat(pixel_solid_angles(self.layout, w, h), w))
            q = log_quantiles(np.asarray(rgb, np.float32), self._omega[1])
        g = global_log_gain(self.prev, q)[0] if self.prev is not None else 0.0
        return q, float(2.0 ** g)

    def push(self, measured):
        """Take a frame measured by ``measure`` into the stream."""
        q = measured[0]
        g = 0.0
        if self.prev is not None:
            g, ok = global_log_gain(self.prev, q)
            self.log_gain.append(g)
            self.valid.append(ok)
            self.moving.append(not ok or abs(g) > STILL_STOPS)
            if len(self.log_gain) > HISTORY:
                del self.log_gain[0], self.valid[0], self.moving[0]
        self.prev = q
        self.frames += 1
        self._cache = None

    def _classify(self):
        """(accepted (n,) bool, pending_from): per stored transition whether it is an exposure
        change, and the index of the first transition of a pending run (None if none)."""
        n = len(self.moving)
        acc = np.zeros(n, bool)
        pending = None
        k = 0
        while k < n:
            if not self.moving[k]:
                k += 1
                continue
            a = k
            while k < n and self.moving[k]:
                k += 1
            b = k - 1                            # run a … b
            length = b - a + 1
            before = a >= SETTLE and not any(self.moving[a - SETTLE:a])    # what came before is unknown: not still
            after = b + SETTLE < n and not any(self.moving[b + 1:b + 1 + SETTLE])
            clean = all(self.valid[a:b + 1])
            if length <= MAX_RUN and clean and (before or after):
                acc[a:b + 1] = True
                continue
            # Undecided: short so far, valid, and what follows it is still (or nothing yet).
            open_end = b + SETTLE >= n and not any(self.moving[b + 1:])
            if length <= MAX_RUN and clean and open_end:
                pending = a
        return acc, pending

    def window(self, length):
        """(factors (length,), held): for a history of ``length`` slots, slot 0 this frame, the
        factor taking each slot's frame to the exposure of frame t − delay, and how many of
        the newest slots are pending (held at the slot after them)."""
        if self._cache is not None and self._cache[0] == length:
            return self._cache[1], self._cache[2]
        acc, pending = self._classify()
        n = len(self.moving)
        # log exposure of frame t − k relative to frame t (transition j is frame j+off−1 → j+off).
        lg = np.where(acc, np.asarray(self.log_gain, float), 0.0)
        tail = np.concatenate([[0.0], np.cumsum(lg[::-1])])      # tail[k]: log E_t − log E_{t−k}
        k = np.arange(length)
        rel = tail[np.minimum(k, n)]
        c = min(self.delay, length - 1)
        factors = 2.0 ** (rel - rel[c])                           # E_{t−delay} / E_{t−k}
        held = 0
        if pending is not None:
            held = n - pending                  # frames since the run's first transition
            if held > c:                        # the centre itself is inside: nothing to hold
                held = 0
        self._cache = (length, factors, held)
        return factors, held

    def normalized(self, x, age=None):
        """x (L, C) history, slot 0 the newest, as the frame t − delay's exposure sees it;
        ``age``: slots 0 … age−1 are real samples, the rest priming (they take the oldest real
        one's value)."""
        x = np.array(x, float)
        L = len(x)
        f, held = self.window(L)
        real = L if age is None else max(min(int(age), L), 1)
        x[:real] *= f[:real, None]
        if real < L:
            x[real:] = x[real - 1]
        if 0 < held < real:
            x[:held] = x[held]
        return x
