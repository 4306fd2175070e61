"""Temporal filter of compact-source lights (the sun, lamps): each source's total power and
colour through the cells' filter; its lights' directions, solid angles and shares of its power
on a pure delay.

Why not the cells' LightFilter: it primes a new id with its current value and rescales the
lights to a filtered total, so a source that vanishes (a sun setting) leaves its power, via the
total, on the remaining lights (measured: 797 % shadow error on the sunset). Why not a pure
delay: a source is exact in each frame, but a flickering lamp is exactly flickering, and a
delay passes the flicker (measured: 8.8 dB on 100 Hz fluorescent light captured at 30 fps).
Why per source and not per light: a sun spanning 2–3 pixels is split into one light per pixel,
and as it moves the power passes from pixel to pixel within a few frames; filtering each
pixel light's power distorts that exchange (the FIR's pass band is not flat) while the source's
total is steady (measured on the pan: irradiance flicker 0.031 % → 0.053 %). Filtering each
light's power-weighted direction as well follows the exchange but moves a sun near the horizon
off its pixels (sunset: shadow error 1.2 % → 28 %).

Per source (key = meta['source_group'], tracked by the estimator):
- rgb, summed over the source's lights (W/m² at normal incidence), runs through the same design
  b, a as the cells, direct form I, so with a linear-phase FIR it lags by the same ``delay``
  frames. The lights of frame c = t − delay keep their directions, solid angles and shares of
  the source exactly, per channel; their rgb = share × the filtered source rgb (a source's parts
  keep their own colours: sharing by luminance gave every part the source's mean colour, which
  doubled the shadow error of studio's soft boxes split 16 ways, 0.13 → 0.26 %).
- Edges, ``edges='hold'`` (default): a source's life is filtered as a segment held constant
  beyond its ends (what the filter bank's restart does for a light that changed region), so
  its birth and death appear exactly ``delay`` frames late, unsmoothed — a sun that sets
  behind a hard horizon is gone in the frame it is gone (fading it over the filter's length
  was measured: sunset irradiance flicker 0.006 % → 2.1 %, shadow error 1.2 % → 4.7 %), and a
  lamp switched on is at full power after exactly the delay. ``edges='fade'``: a source born
  after the first frame starts from a zero history and a vanished one is fed zeros until its
  output is zero, so births and deaths fade through the filter and the sources' total is the
  filtered sum of their raw power.
- The first frame primes every source with its value (no dimmed first frames).
- Negative output (FIR undershoot after a drop) is clamped to zero per channel.
- Offsets (``offsets=True``, FIR designs only): each light's direction is the source's energy
  centroid of frame c (exact, on the delay) plus its own offset from that centroid (3D, then
  normalised) run through the FIR per light id. Why: a source's split lights (sun_extraction)
  change their pattern as the sun crosses pixels; the centroid glides, the offsets jitter at
  up to half the frame rate, which is the FIR's stop band. Filtering whole directions instead
  lags a sun that hops between pixels of the map (the setting sun: the map's own sun moves
  1.4° in one frame, a filtered light a fraction of that, 7–28 % shadow error); a one-pixel
  source has no offsets, so it stays on its pixel. Measured on the 0.7°/frame pan of the
  sunset map, N = 64: largest step 0.97° → 0.75° (docs/benchmarks/stability.md), setting sun
  unchanged.
  An offset history starts (primed) when its id appears and is held for ``delay`` frames after
  the id leaves, like the power. With an IIR design the offsets pass on the delay.
- The restart flag is not used.

An IIR design works the same way (its delay rounded for the geometry); with 'fade' a source
retires once its last len(b) inputs are zero and its output is below float32 resolution of its
peak (the rig stores float32; below that the light is nothing).
"""
import numpy as np

from ..envmap import LUMINANCE_REC709
from ..lights import Lights
from ..sampling.sun_extraction import PATTERN_LIGHTS
from .edge_hold import held

_EPS32 = float(np.finfo(np.float32).eps)


class _Track:
    __slots__ = ("x", "y", "peak", "zeros", "last", "geo", "age")

    def __init__(self, L, value):
        self.x = np.tile(value, (L, 1))   # inputs, slot 0 = newest
        self.y = np.tile(value, (L, 1))   # outputs
        self.peak = float(value @ LUMINANCE_REC709)
        self.zeros = 0                    # consecutive steps without input
        self.last = value                 # rgb of the last frame the source was present
        self.geo = []                     # [(frame, ids, directions, rgb, solid_angle)], ascending
        self.age = 0                      # inputs pushed (the rest of x is priming)


def _centroid(dirs, lum):
    """Unit luminance-weighted mean of unit directions (plain mean when all are black)."""
    w = lum if lum.sum() > 0 else np.ones(len(lum))
    v = w @ dirs
    n = np.linalg.norm(v)
    return v / n if n > 0 else dirs[0]


def _shares(rgb, lum):
    """(n, 3) each light's share of its source per channel (a source's parts may differ in
    colour: a soft box split into parts keeps each part's own colour); a channel the source
    holds none of, or a black source, shares by luminance."""
    w = lum / lum.sum() if lum.sum() > 0 else np.full(len(lum), 1.0 / len(lum))
    tot = rgb.sum(0)
    ok = tot > 0
    out = np.repeat(w[:, None], 3, axis=1)
    out[:, ok] = rgb[:, ok] / tot[ok]
    return out


class SourceFilter:
    """step(lights, groups) → filtered Lights. ``design``: a FilterDesign (b, a,
    delay_frames); ``edges``: 'hold' or 'fade' (module docstring); groups (n,) int: the source
    key of each light."""

    def __init__(self, design, edges="hold", offsets=True):
        if edges not in ("hold", "fade"):
            raise ValueError(f"edges must be 'hold' or 'fade', got {edges!r}")
        self.edges = edges
        self.b = np.asarray(design.b, np.float64)
        self.a = np.asarray(design.a, np.float64)
        self.L = max(len(self.b), len(self.a))
        self.delay = int(round(design.delay_frames))
        self.offsets = bool(offsets) and len(self.a) == 1
        self.reset()

    def reset(self):
        self._tracks = {}
        self._offsets = {}        # id -> [(len(b), 3) offsets, slot 0 = newest; frames absent]
        self.t = 0

    def step(self, lights, groups, exposure=None):
        """Filtered Lights of this frame's source lights; groups (n,) their source keys;
        ``exposure`` as CellShareFilter.step's (each source's power history is taken to the
        described frame's exposure before the FIR)."""
        # c: the frame the output describes (frame 0 while the filter primes, as for the cells)
        t, c = self.t, max(self.t - self.delay, 0)
        hold = self.edges == "hold"
        groups = np.asarray(groups, np.int64)
        present = {}
        for g in np.unique(groups):
            sel = groups == g
            rgb = lights.rgb[sel]
            present[int(g)] = rgb.sum(0)
            if int(g) not in self._tracks:
                # hold: primed with the value (the segment is held constant before its start);
                # fade: primed only on the first frame, later a zero history.
                start = present[int(g)] if (hold or t == 0) else np.zeros(3)
                self._tracks[int(g)] = _Track(self.L, start)
            self._tracks[int(g)].geo.append((t, lights.ids[sel].copy(), lights.directions[sel].copy(),
                                             rgb.copy(), lights.solid_angle[sel].copy()))
        if self.offsets:
            self._push_offsets(lights, groups)
        parts = []
        for g in sorted(self._tracks):
            tr = self._tracks[g]
            if g in present:
                x = tr.last = present[g]
                tr.zeros = 0
            else:
                x = tr.last if hold else np.zeros(3)
                tr.zeros += 1
            tr.peak = max(tr.peak, float(x @ LUMINANCE_REC709))
            tr.x = np.roll(tr.x, 1, axis=0)
            tr.x[0] = x
            tr.y = np.roll(tr.y, 1, axis=0)
            # A persistent step in the window (a lamp or sun going out, an exposure change)
            # is held out of the FIR, so it lands exactly at the delay (edge_hold.py).
            # ('fade' edges smooth them on purpose.)
            tr.age += 1
            x = tr.x[: len(self.b)]
            if exposure is not None and hold and len(self.a) == 1:
                x = exposure.normalized(x, tr.age)
            y = self.b @ (held(x, self.delay, tr.age) if hold and len(self.a) == 1 else x)
            if len(self.a) > 1:
                y = y - self.a[1:] @ tr.y[1: len(self.a)]
            tr.y[0] = y
            rec = tr.geo
            if hold:
                if tr.zeros > self.delay:          # c is past the source's last frame
                    del self._tracks[g]
                    continue
                if not any(r[0] == c for r in rec):  # not yet born (or absent) in frame c
                    continue
            elif tr.zeros >= len(self.b) and np.all(np.abs(tr.y[: len(self.a)]) <= _EPS32 * tr.peak):
                del self._tracks[g]
                continue
            # Geometry of frame c: the latest record at or before c, else the first one.
            j = max((n for n, r in enumerate(rec) if r[0] <= c), default=0)
            del rec[:j]                            # older records are never read again
            _, ids, dirs, rgb, solid = rec[0]
            lum = rgb @ LUMINANCE_REC709
            if self.offsets and len(ids) > 1:
                cen = _centroid(dirs, lum)
                # An id without a history (a faded source's last geometry, older than the
                # delay) keeps the offset of its record.
                hist = [self.b @ self._offsets[i][0] if i in self._offsets else None for i in ids.tolist()]
                off = np.array([h[:3] if h is not None else d - cen for h, d in zip(hist, dirs)])
                dirs = cen[None, :] + off
                dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
            share = _shares(rgb, lum)
            if self.offsets and len(ids) > PATTERN_LIGHTS:
                # A source cut into parts (source_split): the parts' shares through the FIR
                # too, then renormalised (the source's total stays the filtered one). A part
                # on the rim of a moving sun trades power with its neighbour as the rim crosses
                # the pixels, at up to half the frame rate: the FIR's stop band.
                filt = np.array([h[3:] if h is not None else sh for h, sh in zip(hist, share)])
                filt = np.clip(filt, 0.0, None)
                tot = filt.sum(0)
                share = np.where(tot > 0, filt / np.where(tot > 0, tot, 1.0), share)
            parts.append((ids, dirs, share * np.clip(y, 0.0, None), solid))
        self.t += 1
        if parts:
            ids, dirs, rgb, solid = (np.concatenate(v) for v in zip(*parts))
        else:
            ids, dirs, rgb, solid = np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        out = Lights(ids.astype(np.int64), dirs, rgb, solid, black=bool(len(ids) == 0 or rgb.sum() <= 0.0))
        out.meta["delay_frames"] = self.delay
        return out

    def _push_offsets(self, lights, groups):
        """This frame's offset of every source light from its source's centroid, and its share
        of the source per channel, into its id's history ((len(b), 6), primed on a new id);
        absent ids hold their last values for ``delay`` frames."""
        seen = set()
        lum = lights.rgb @ LUMINANCE_REC709
        for g in np.unique(groups):
            sel = np.flatnonzero(groups == g)
            cen = _centroid(lights.directions[sel], lum[sel])
            share = _shares(lights.rgb[sel], lum[sel])
            for q, j in enumerate(sel):
                i = int(lights.ids[j])
                o = np.concatenate([lights.directions[j] - cen, share[q]])
                h = self._offsets.get(i)
                if h is None or h[1] > 0:
                    self._offsets[i] = [np.tile(o, (len(self.b), 1)), 0]
                else:
                    h[0] = np.roll(h[0], 1, axis=0)
                    h[0][0] = o
                seen.add(i)
        for i in list(self._offsets):
            if i in seen:
                continue
            h = self._offsets[i]
            h[1] += 1
            if h[1] > self.delay:
                del self._offsets[i]
            else:
                h[0] = np.roll(h[0], 1, axis=0)
                h[0][0] = h[0][1]
