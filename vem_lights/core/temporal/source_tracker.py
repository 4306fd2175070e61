"""Compact sources across frames: hysteresis on birth and death, a soft pixel membership, and
a fade of each source's share of the map in and out (the temporal side of the tracked
estimator's sources; the per-frame detection, map → candidate sources with their energies,
is sampling/sun_extraction.find_compact_sources).

Why: a per-frame decision on a per-pixel threshold switches. On a sub-pixel pan resampled
bilinearly, a sun's peak pixel halves and doubles from frame to frame while its energy does
not; the pixels above the threshold, hence the source's power and the sky the cells share,
alternate every frame (measured on the forest map, 0.5 px/frame, N = 64: 9 ↔ 4 pixels, the
source's power 2.24 ↔ 1.72 W/m², irradiance flicker 1.8 % against 0.034 % for frame-0 lights
turned with the map).

What holds here instead (P the map's total luminous irradiance, T = N·P/4π the detector's
pixel threshold, s = √(4π/N) the light spacing):
- Membership is soft and read from the map's energy around a source, not from one pixel: a
  pixel within s/2 of a tracked source's centroid belongs to it with weight
  clip(L/T_lo − 1, 0, 1), T_lo = T/16 (0 below T/16, whole from T/8), so a pixel crossing the
  threshold moves a sliver of energy, not a pixel's worth; a pixel within two windows is shared between them in proportion.
- Birth: a candidate (find_compact_sources) opens a pending track; it goes live once it has
  been supported ``confirm`` frames in a row. Support: a candidate within s/2, or, for a live
  track, its region holding ≥ P/(2N) at an RMS radius ≤ 0.75 s (looser than the detector's
  P/N and s/2: hysteresis).
- Death: a live track unsupported ``confirm`` frames in a row starts fading out; a fading
  track supported again fades back in.
- What the map itself does passes at once: a candidate whose window held under half its
  energy in the last frame (a lamp switched on) is born whole; a live track that no candidate matches and
  whose window energy halved since the last frame (a sun behind the horizon, a lamp off) goes.
  Both against the whole map's scale since the last frame (an exposure step halves every
  window and is no lamp going out). Its
  energy was not in the cells before (or is not after), so there is nothing to cross-fade.
- Fades: a live track's weight α steps by 1/``fade_frames`` per frame between 0 and 1. Its
  lights carry α × its region's energy; the cells get the map with its region scaled by
  (1 − α·membership), so power passes between the source and the cells as a cross-fade and the
  partition of the map's energy stays exact in every frame. A source whose region goes dark
  (a sun setting behind a hard horizon) carries that darkness at once: α scales energy, it
  does not hold it.
- Light count: fixed when the track is found, so a source never re-splits while it lives: 1
  for a point at the map's resolution, else PATTERN_LIGHTS (``budget='pattern'``, default); all
  sources together hold at most N/4 lights (a third more for a source brighter than a live one
  born beyond that). ``budget='energy'`` (an option, not the default): its share of N by energy,
  round(N · E/P) (the count median cut's equal-energy lights would give it), at least the
  pattern's and at most lights_per_source, all sources together at most N/2 (a third more as
  above). Why: a source holding most of the map's energy casts the shadow of its own shape,
  and a fixed 4 lights cannot draw it (measured, N = 256: studio's soft boxes 0.52 % shadow
  error with 4 lights each against 0.15 % for median cut's; 0.10 % with 32 parts each). Why not
  the default: on a moving sun the rim's parts trade power as the rim crosses the pixels, and
  a source that goes hands its many lights back to the cells through a cross-fade (the
  stability suite's setting sun on courtyard: 5 blinking ids, shadow error 1.6 × the static
  one; docs/evaluation.md). Up to PATTERN_LIGHTS the moment pattern
  (sun_extraction.moment_lights) of its weighted region places them; beyond,
  source_split.split_source cuts the region into that many parts of unequal power, each part
  started from its place in the last frame. A track keeps a slot of reserved ids for its
  life; a light's id is (slot, role).

State (plain arrays and ints, for a checkpoint): keys, centroids, alpha, support (frames in a
row supported; negative: unsupported), live, counts, slots, r_in, energy_prev, sudden;
next_key, frames; prev_rgb (the last frame); parts (key → (k, 2) tangent coordinates of a
split source's parts, the next frame's start).
"""
import numpy as np

from ..envmap import LUMINANCE_REC709, pixel_solid_angles, theta_span
from ..sampling.estimators import FULL_SOLID_ANGLE, pixel_directions_at
from ..sampling.source_split import split_source
from ..sampling.sun_extraction import PATTERN_LIGHTS, light_spacing, moment_lights

DEFAULT_CONFIRM_FRAMES = 3
DEFAULT_FADE_FRAMES = 9        # the paper FIR's length
WINDOW_RAMP_PIXELS = 1.5
WINDOW_MARGIN_PIXELS = 1.5
POINT_RADIUS_PIXELS = 0.5     # RMS radius under which a source is one light
BUDGETS = ("pattern", "energy")
# Share of N that all sources together may hold, per budget.
SOURCE_SHARE = {"pattern": 0.25, "energy": 0.5}


def _window_pixels(c, r, layout, w, h):
    """Flat indices of the pixels whose centres may lie within r (rad) of unit c: the rows of
    θ ± r and the columns of φ ± r / sin θ (all columns near a pole)."""
    span = theta_span(layout)
    th = np.arccos(np.clip(c[2], -1.0, 1.0))
    r0 = max(int(np.floor((th - r) / span * h)) - 1, 0)
    r1 = min(int(np.ceil((th + r) / span * h)) + 1, h)
    rows = np.arange(r0, r1)
    s = min(np.sin(max(th - r, 0.0)), np.sin(min(th + r, np.pi)))
    if s <= np.sin(r) or r >= np.pi / 2:
        cols = np.arange(w)
    else:
        phi = np.arctan2(c[1], c[0])
        u = 0.5 - phi / (2 * np.pi)
        half = np.arcsin(min(np.sin(r) / s, 1.0)) / (2 * np.pi) * w + 1
        cols = np.arange(int(np.floor(u * w - half)), int(np.ceil(u * w + half)) + 1) % w
        cols = np.unique(cols)
    return (rows[:, None] * w + cols[None, :]).ravel()


class TrackedSources:
    """Lights of the live sources of one frame: directions (S, 3), rgb (S, 3) W/m², solid_angle
    (S,) sr, radius (S,) rad, ids (S,), group (S,) the track key per light, and weight (H, W):
    the share of each pixel that the sources hold (the cells get 1 − weight); held_pixels (K,)
    flat indices of the pixels where weight may be nonzero and held_share (K,) its value there."""

    def __init__(self, directions, rgb, solid_angle, radius, ids, group, weight, held_pixels=None,
                 held_share=None):
        self.directions, self.rgb, self.solid_angle = directions, rgb, solid_angle
        self.radius, self.ids, self.group, self.weight = radius, ids, group, weight
        self.held_pixels = np.zeros(0, np.int64) if held_pixels is None else held_pixels
        self.held_share = np.zeros(0) if held_share is None else held_share

    def __len__(self):
        return int(len(self.ids))


class SourceTracker:
    def __init__(self, layout="latlong", max_sources=8, lights_per_source=4, id_base=4095,
                 confirm=DEFAULT_CONFIRM_FRAMES, fade_frames=DEFAULT_FADE_FRAMES, budget="pattern"):
        if budget not in BUDGETS:
            raise ValueError(f"source budget must be one of {BUDGETS}, got {budget!r}")
        self.budget = budget
        self.layout = layout
        self.max_sources = int(max_sources)
        self.lights_per_source = int(lights_per_source)
        self.id_base = int(id_base)
        self.confirm = max(int(confirm), 1)
        self.fade_frames = max(int(fade_frames), 1)
        self.reset()

    def reset(self):
        self.keys = np.zeros(0, np.int64)
        self.centroids = np.zeros((0, 3))
        self.alpha = np.zeros(0)
        self.support = np.zeros(0, np.int64)
        self.live = np.zeros(0, bool)
        self.counts = np.zeros(0, np.int64)
        self.slots = np.zeros(0, np.int64)
        self.r_in = np.zeros(0)           # window radius (rad), fixed at the track's start
        self.energy_prev = np.zeros(0)    # window energy of the last frame (W/m²)
        self.sudden = np.zeros(0, bool)   # born of a light that came on: whole at once, no fade
        self.prev_rgb = None              # the last frame (H, W, 3) float32
        self.parts = {}                   # key -> a split source's parts (source_split's start)
        self.next_key = 0
        self.frames = 0           # steps since reset: the first frame has no history to fade from

    def __getstate__(self):
        # The held-share buffer is scratch of the frame being made (rebuilt on the next step).
        return {k: v for k, v in self.__dict__.items() if k not in ("_weight", "_weight_set")}

    def __setstate__(self, st):
        self.__dict__.update(st)
        self.__dict__.setdefault("parts", {})          # a checkpoint from before the split
        self.__dict__.setdefault("budget", "pattern")

    def _keep(self, sel):
        for name in ("keys", "centroids", "alpha", "support", "live", "counts", "slots", "r_in", "energy_prev", "sudden"):
            setattr(self, name, getattr(self, name)[sel])

    def _regions(self, rgb, centres, r_in):
        """(flat pixel indices, their luminous energy e·w (W/m²), rgb·Ω·w (K, 3), Ω·w, owner
        track index, directions) of each track's window, one entry per (pixel, track): every
        pixel within r_in of its centre belongs wholly, the weight w falls smoothly to 0 over
        WINDOW_RAMP_PIXELS pixel heights beyond, and a pixel in several windows is shared in
        proportion to them (scaled to sum to 1 at most). A smooth window's sum moves smoothly
        with a resampled map; a radiance threshold's does not. Why shared, not the nearest
        centre's: two sources a few pixels apart (a sun and its glare) move their centres with
        what they hold, and the pixels about their bisector would change owner every frame
        (measured: their powers alternating 0.19/0.13 ↔ 0.23/0.09 W/m² on a 1.4 px/frame pan
        of the forest map, irradiance flicker 3.4 × the floor's)."""
        h, w = rgb.shape[:2]
        empty = (np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64),
                 np.zeros((0, 3)))
        if len(centres) == 0:
            return empty
        dtheta = theta_span(self.layout) / h
        r_out = r_in + WINDOW_RAMP_PIXELS * dtheta
        idx = np.unique(np.concatenate([_window_pixels(c, r, self.layout, w, h) for c, r in zip(centres, r_out)]))
        pix = pixel_directions_at(self.layout, w, h, idx)
        dots = pix @ np.asarray(centres).T
        ang = np.arccos(np.clip(dots, -1.0, 1.0))
        t = np.clip((r_out[None, :] - ang) / (r_out - r_in)[None, :], 0.0, 1.0)
        memb = t * t * (3.0 - 2.0 * t)                       # smoothstep, (pixels, tracks)
        memb /= np.maximum(memb.sum(axis=1, keepdims=True), 1.0)
        p_i, owner = np.nonzero(memb > 0)
        idx, pix, memb = idx[p_i], pix[p_i], memb[p_i, owner]
        om = pixel_solid_angles(self.layout, w, h)
        omega = om[idx // w] * memb
        col = rgb.reshape(-1, 3)[idx].astype(np.float64) * omega[:, None]
        e = col @ LUMINANCE_REC709
        return idx, e, col, omega, owner, pix

    def step(self, rgb, n, candidates, gain=1.0, total=None):
        """TrackedSources of this frame. candidates: sun_extraction.CompactSources of the frame
        (the detector's output: its lights, grouped by ``source``); gain: the whole map's
        scale since the last frame (exposure.ExposureTrack), which a light coming on or going
        out is judged against; total: the map's luminous irradiance Σ L·Ω (W/m²) when the
        caller has read it (map_blocks.NativeBlocks.reduce)."""
        h, w = rgb.shape[:2]
        n = int(n)
        if total is None:
            om = pixel_solid_angles(self.layout, w, h)
            total = float(((rgb.astype(np.float64) @ LUMINANCE_REC709) * om[:, None]).sum())
        spacing = light_spacing(n, self.layout)
        lim = np.cos(0.5 * spacing)
        dtheta = theta_span(self.layout) / h
        # Candidates' energy centroids and RMS radii, brightest first.
        cand, cand_r = np.zeros((0, 3)), np.zeros(0)
        if candidates is not None and len(candidates):
            lum = candidates.rgb @ LUMINANCE_REC709
            k = int(candidates.source.max()) + 1
            v = np.stack([np.bincount(candidates.source, lum * candidates.directions[:, j], k) for j in range(3)], 1)
            nv = np.linalg.norm(v, axis=1)
            rad = np.zeros(k)
            rad[candidates.source] = candidates.radius
            cand, cand_r = v[nv > 0] / nv[nv > 0, None], rad[nv > 0]
        matched = np.zeros(len(self.keys), bool)
        centres = self.centroids.copy()
        new, new_r, new_k = [], [], []
        for c, r in zip(cand, cand_r):
            if len(self.keys):
                d = self.centroids @ c
                d[matched] = -2.0
                # Live tracks claim candidates before pending ones (a fast source's pending
                # echo must not take it from its live track).
                for pool in (self.live, ~self.live):
                    dp = np.where(pool, d, -2.0)
                    j = int(np.argmax(dp))
                    if dp[j] >= lim:
                        break
                if dp[j] >= lim:
                    matched[j] = True
                    centres[j] = c
                    continue
            new.append(c)
            new_r.append(2.0 * r + WINDOW_MARGIN_PIXELS * dtheta)
            pattern = min(PATTERN_LIGHTS, self.lights_per_source)
            new_k.append(1 if r < POINT_RADIUS_PIXELS * dtheta else pattern)
        # A candidate whose window held less than half its energy in the last frame is a light
        # that came on (the map changed, not the detector's mind): it is born now, whole.
        sudden = []
        for c, r in zip(new, new_r):
            if self.prev_rgb is None or self.prev_rgb.shape != rgb.shape:
                sudden.append(False)
                continue
            e_now = self._regions(rgb, np.array([c]), np.array([r]))[1].sum()
            e_was = self._regions(self.prev_rgb, np.array([c]), np.array([r]))[1].sum()
            sudden.append(bool(gain * e_was < 0.5 * e_now))
        if self.prev_rgb is None or self.prev_rgb.shape != rgb.shape:
            self.prev_rgb = np.array(rgb, np.float32)
        else:                   # the last frame's room, reused
            np.copyto(self.prev_rgb, rgb)
        if new:
            m = len(new)
            self.keys = np.concatenate([self.keys, self.next_key + np.arange(m)])
            self.next_key += m
            self.centroids = np.concatenate([self.centroids, np.array(new)])
            centres = np.concatenate([centres, np.array(new)])
            self.alpha = np.concatenate([self.alpha, np.zeros(m)])
            self.support = np.concatenate([self.support, np.where(sudden, self.confirm - 1, 0).astype(np.int64)])
            self.sudden = np.concatenate([self.sudden, np.array(sudden, bool)])
            self.live = np.concatenate([self.live, np.zeros(m, bool)])
            self.counts = np.concatenate([self.counts, np.array(new_k, np.int64)])
            self.slots = np.concatenate([self.slots, np.full(m, -1, np.int64)])
            self.r_in = np.concatenate([self.r_in, np.array(new_r)])
            self.energy_prev = np.concatenate([self.energy_prev, np.zeros(m)])
            matched = np.concatenate([matched, np.ones(m, bool)])
        k = len(self.keys)
        # One mean-shift step: the window at the candidate (or last centroid), then at the
        # centroid of what it holds.
        for _ in range(2):
            idx, e, col, omega, owner, pix = self._regions(rgb, centres, self.r_in)
            energy = np.bincount(owner, e, k) if k else np.zeros(0)
            vec = np.stack([np.bincount(owner, e * pix[:, j], k) for j in range(3)], 1) if k else np.zeros((0, 3))
            norm = np.linalg.norm(vec, axis=1)
            has = norm > 0
            centres[has] = vec[has] / norm[has, None]
        self.centroids = centres
        # A pending track whose centre lies inside a live track's window is that source again.
        if k and self.live.any():
            r_out = self.r_in + WINDOW_RAMP_PIXELS * dtheta
            dots = centres @ centres[self.live].T
            inside = (dots >= np.cos(r_out[self.live])[None, :]).any(axis=1) & ~self.live
            matched &= ~inside
            self.support[inside] = -1
        held = self.live & (energy >= 0.5 * total / max(n, 1))
        ok = matched | held
        self.support = np.where(ok, np.maximum(self.support, 0) + 1, np.minimum(self.support, 0) - 1)
        # Pending tracks need `confirm` supported frames in a row; one miss drops them.
        keep = self.live | (self.support > 0)
        energy = energy[keep]
        self._keep(keep)
        ok = self.support > 0
        first = self.frames == 0
        self.frames += 1
        born = ~self.live & ((self.support >= self.confirm) | first)
        # Budget of new sources: SOURCE_SHARE of N (a quarter; a half by energy; at least one
        # light, and one left for the cells), brightest first. Live sources keep their lights
        # while N − 1 holds them (a lowered N takes lights from the dimmest only beyond that).
        # A source's count is set
        # when it is found (1 for a point at the map's resolution, RMS radius under half a
        # pixel, else PATTERN_LIGHTS; by energy at least its share of N) and held for its life.
        cap = min(max(int(SOURCE_SHARE[self.budget] * n), 1), n - 1)
        for j in np.flatnonzero(self.live)[np.argsort(energy[self.live], kind="stable")]:
            over = int(self.counts[self.live].sum()) - (n - 1)     # only what N no longer holds
            if over <= 0:
                break
            self.counts[j] = max(int(self.counts[j]) - over, 0)
        self.live &= self.counts > 0
        # Beyond the budget, a source brighter than a live one still gets its lights, up to a
        # third more: a lamp switched on in a studio whose softboxes hold the budget would
        # otherwise stay in the cells, which cannot follow it (measured: flicker 47 × the
        # floor's, a blinking cell).
        hard = min(n // 3 if self.budget == "pattern" else cap * 4 // 3, n - 1)
        for j in np.flatnonzero(born)[np.argsort(-energy[born], kind="stable")]:
            if int(self.live.sum()) >= self.max_sources:
                break
            used = int(self.counts[self.live].sum())
            room = cap - used
            if room < 1 and self.live.any() and energy[j] > energy[self.live].min():
                room = hard - used
            if room < 1:
                continue
            self.live[j] = True
            want = int(self.counts[j])
            if self.budget == "energy" and total > 0:
                want = max(want, min(int(round(n * energy[j] / total)), self.lights_per_source))
            self.counts[j] = min(max(want, 1), room)
            used = set(self.slots[self.slots >= 0].tolist())
            self.slots[j] = next(s for s in range(len(used) + 1) if s not in used)
        step = 1.0 / self.fade_frames
        fading_out = self.live & (self.support <= -self.confirm)
        self.alpha = np.where(self.live, np.clip(self.alpha + np.where(fading_out, -step, step), 0.0, 1.0), 0.0)
        if first:
            self.alpha[self.live] = 1.0
        self.alpha[self.live & self.sudden] = 1.0
        self.sudden[:] = False
        dead = self.live & fading_out & (self.alpha <= 0.0)
        # The map's light there went out (a sun behind the horizon, a lamp off): the energy is
        # gone, not passed to the cells, so the source goes at once (the filter holds the edge).
        prev = self.energy_prev
        dark = self.live & ~matched[keep] & (energy < 0.5 * gain * prev)
        self.energy_prev = energy
        self._keep(~(dead | dark))
        live = set(self.keys.tolist())
        self.parts = {k: v for k, v in self.parts.items() if k in live}
        return self._lights(rgb)

    def _lights(self, rgb):
        h, w = rgb.shape[:2]
        # The held shares live in one buffer per shape, cleared where the last frame set them
        # (a frame's TrackedSources.weight holds until the next step).
        weight = getattr(self, "_weight", None)
        if weight is None or weight.size != h * w:
            weight = self._weight = np.zeros(h * w)
        else:
            weight[self._weight_set] = 0.0
        on = np.flatnonzero(self.live & (self.alpha > 0))
        # The lit tracks share the map among themselves (a pending one holds nothing yet).
        idx, e, col, omega, owner, pix = self._regions(rgb, self.centroids[on], self.r_in[on])
        om = pixel_solid_angles(self.layout, w, h)
        lights, held = [], []
        for k, j in enumerate(on):
            sel = owner == k
            if not sel.any() or e[sel].sum() <= 0:
                continue
            a = float(self.alpha[j])
            weight[idx[sel]] += a * omega[sel] / om[idx[sel] // w]
            held.append(idx[sel])      # a pixel in two windows is listed twice here (made unique below)
            cnt = int(self.counts[j])
            v = e[sel] @ pix[sel]
            c = v / np.linalg.norm(v)
            ids = self.id_base - int(self.slots[j]) * self.lights_per_source - np.arange(cnt)
            spread = max(1.0 - float(np.linalg.norm(v)) / float(e[sel].sum()), 0.0)
            if cnt > PATTERN_LIGHTS:    # parts of their own power, colour and cone
                key = int(self.keys[j])
                dirs, part_rgb, cones, self.parts[key] = split_source(
                    pix[sel], e[sel], col[sel], om[idx[sel] // w], c, cnt, theta_span(self.layout) / h,
                    self.parts.get(key))
                lights.append((dirs, a * part_rgb, cones, np.full(cnt, np.sqrt(2.0 * spread)), ids,
                               np.full(cnt, key)))
                continue
            dirs = moment_lights(pix[sel], e[sel], c, 4 if cnt >= 4 else (2 if cnt >= 2 else 1))
            if len(dirs) < cnt:         # a count of 3 (budget) repeats the centroid
                dirs = np.concatenate([dirs, np.repeat(c[None], cnt - len(dirs), 0)])
            r = np.sqrt(2.0 * spread)
            # The lamps' cone is the source's own, from its energy moments (a uniform cone whose
            # mean direction is as long as the source's: Ω = 4π(1 − |v|/E)), each pixel counted
            # with its own extent (a uniform square pixel of Ω_p shortens the mean by Ω_p/12), not
            # the window's area: the smooth window reaches well past a small sun and would soften
            # its shadow.
            within = float(e[sel] @ om[idx[sel] // w]) / (12.0 * float(e[sel].sum()))
            cone = min(4.0 * np.pi * (spread + within), float(omega[sel].sum()))
            lights.append((dirs, np.tile(a * col[sel].sum(0) / cnt, (cnt, 1)),
                           np.full(cnt, cone / cnt), np.full(cnt, r), ids,
                           np.full(cnt, int(self.keys[j]))))
        # Each pixel once (a pixel may lie in more than one window), sorted.
        self._weight_set = np.unique(np.concatenate(held)).astype(np.int64) if held else np.zeros(0, np.int64)
        if not lights:
            return TrackedSources(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0),
                                  np.zeros(0, np.int64), np.zeros(0, np.int64), weight.reshape(h, w))
        d, c, s, r, i, g = (np.concatenate(v) for v in zip(*lights))
        hp = self._weight_set
        weight[hp] = np.minimum(weight[hp], 1.0)      # shared pixels: rounding
        return TrackedSources(d, c, s, r, i.astype(np.int64), g.astype(np.int64), weight.reshape(h, w),
                              hp, weight[hp])
