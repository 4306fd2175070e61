"""The preview's frame timing and frame-rate budget, without bpy.

``PreviewFrameStats`` holds what the engine measured of its recent frames (seconds, lights
drawn of those there are, shadow maps, drawn power) and, with a target frame rate, the
light_count.FrameBudget that picks how many lights the next frame draws (``limit``). One
object per (scene, viewport|render) in a registry (``stats_for``): the engine writes it on the
main thread, the panel reads it, and live mode's TemporalSampler reads ``limit`` from its
worker thread (``preview_budget``), so the sampled N follows what the preview can draw.

``prefix_cells`` is the cut: the first k lights by id (a prefix of the progressive sequence is
itself a well-spread sample: the paper's Observation 1, as build_light_sets does for H), each
drawn as the Sun of its Voronoi cell (light_sets.cell_sun: the cell's first moment, so the
diffuse irradiance of every surface that sees the whole cell is kept).
"""
import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..temporal.light_count import FrameBudget
from .light_sets import LUM, SOURCE_ID_FIRST, Lamps, cell_sun, outside_sequence  # noqa: F401 (SOURCE_ID_FIRST: API)


@dataclass
class FrameRecord:
    seconds: float          # shadow atlas + illumination pass + GPU completion (engine.py)
    lights_drawn: int
    lights_total: int
    shadow_maps: int
    power_drawn: float      # Σ luminance of the drawn (rescaled) lights, W/m²
    power_total: float      # Σ luminance of all the scene's lights, W/m²
    scale: float            # power factor of the drawn prefix (1: nothing cut)
    when: float             # time.monotonic()


def prefix_cells(ids, directions, rgb, k, angle=None):
    """(index, directions, rgb, angle, scale) of the lights a frame drawing at most k of them
    uses: lights outside the progressive sequence (compact sources, hand-placed suns:
    light_sets.outside_sequence) first, as they are, then the first lights by id, each drawn as
    the Sun of its Voronoi cell among the sequence lights (light_sets.cell_sun, as H does: the
    cell's first moment, so a cut to a few lights keeps the diffuse irradiance, not only the
    total power, and the Sun's angle covers the cell); scale = Σ lum(all sequence lights) /
    Σ lum(kept ones, their own power). index None: all of them, arrays unchanged (scale 1).
    angle (N,) full angles, rad (None: 0)."""
    ids = np.asarray(ids)
    n = len(ids)
    d = np.asarray(directions, dtype=np.float64).reshape(n, 3)
    ang = np.zeros(n) if angle is None else np.asarray(angle, dtype=np.float64)
    if k is None or int(k) >= n:
        return None, np.asarray(directions), np.asarray(rgb), ang, 1.0
    k = max(int(k), 0)
    rgb = np.asarray(rgb, dtype=np.float64)
    src = outside_sequence(ids)
    order = np.r_[np.flatnonzero(src)[np.argsort(ids[src], kind="stable")],
                  np.flatnonzero(~src)[np.argsort(ids[~src], kind="stable")]]
    keep = order[:k]
    seq_all = ~src
    kept_seq = ~src[keep]
    lum = rgb @ LUM
    out_d, out_c, out_a = d[keep].copy(), rgb[keep].copy(), ang[keep].copy()
    own = lum[keep[kept_seq]].sum()
    if kept_seq.any() and own > 0:
        scale = float(lum[seq_all].sum() / own)
        dn = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
        cd, cc, ch = cell_sun(dn[seq_all], rgb[seq_all], np.clip(ang[seq_all], 0.0, np.pi) / 2,
                              dn[keep[kept_seq]])
        out_d[kept_seq], out_c[kept_seq], out_a[kept_seq] = cd, cc, 2.0 * ch
    else:   # only lights outside the sequence kept (k ≤ their count): they carry everything
        kept = lum[keep].sum()
        scale = float(lum.sum() / kept) if kept > 0 else 1.0
        out_c = out_c * scale
    return keep, out_d, out_c, out_a, scale


def prefix_index(ids, rgb, k, directions=None):
    """(index, rgb, scale) of prefix_cells; without directions every kept sequence light's rgb
    × scale instead (the uniform rescale: the total luminous power kept)."""
    if directions is not None:
        keep, _, out, _, scale = prefix_cells(ids, directions, rgb, k)
        return keep, out, scale
    n = len(ids)
    keep, _, out, _, scale = prefix_cells(ids, np.tile([0.0, 0.0, 1.0], (n, 1)), rgb, k)
    if keep is None:
        return keep, out, scale
    seq = ~outside_sequence(np.asarray(ids)[keep])
    out = np.asarray(rgb, np.float64)[keep] * np.where(seq.any(), np.where(seq, scale, 1.0), scale)[:, None]
    return keep, out, scale


def draw_prefix(ids, directions, rgb, k, angle=None):
    """(ids, directions, rgb, scale) of prefix_cells' lights; k None or ≥ the count: the very
    same arrays (scale 1)."""
    keep, d, out, _, scale = prefix_cells(ids, directions, rgb, k, angle)
    if keep is None:
        return np.asarray(ids), np.asarray(directions), out, scale
    return np.asarray(ids)[keep], d, out, scale


def cut_lamps(lamps, k):
    """(Lamps drawn, scale): prefix_cells of a light_sets.Lamps (the cells' directions, rgb
    and angles; Cast Shadow of the kept light)."""
    keep, d, out, ang, scale = prefix_cells(lamps.ids, lamps.directions, lamps.rgb, k, lamps.angle)
    if keep is None:
        return lamps, scale
    return Lamps(lamps.ids[keep], d, out, ang, lamps.casts[keep]), scale


class PreviewFrameStats:
    """Recent frames of one preview (thread-safe) and its frame-rate budget."""

    def __init__(self, keep=120):
        self._lock = threading.Lock()
        self.frames = deque(maxlen=int(keep))
        self.budget = None        # FrameBudget while a target fps is set
        self._limit = None        # lights the next frame may draw (None: all)

    @property
    def last(self):
        with self._lock:
            return self.frames[-1] if self.frames else None

    @property
    def limit(self):
        """Lights the preview's budget lets the next frame draw; None without a budget."""
        with self._lock:
            return self._limit

    def mean_ms(self, frames=10):
        with self._lock:
            recent = list(self.frames)[-frames:]
        return 1e3 * float(np.mean([f.seconds for f in recent])) if recent else 0.0

    def configure(self, target_fps, shadow_cap, n_min=4):
        """Budget of 1/target_fps s (0 or None: off, every light drawn); kept across frames
        while the target and the shadow cap (min(K, |H|)) stay the same."""
        with self._lock:
            if not target_fps or target_fps <= 0:
                self.budget, self._limit = None, None
                return None
            b = self.budget
            if b is None or b.budget_s != 1.0 / target_fps or b.shadow_cap != int(shadow_cap):
                self.budget = FrameBudget(1.0 / target_fps, n_min=n_min, n_max=4096,
                                          shadow_cap=int(shadow_cap))
                self._limit = None
            return self.budget

    def record(self, seconds, lights_drawn, lights_total, shadow_maps, power_drawn, power_total, scale):
        """Add one measured frame; with a budget, update ``limit`` for the next frame."""
        rec = FrameRecord(float(seconds), int(lights_drawn), int(lights_total), int(shadow_maps),
                          float(power_drawn), float(power_total), float(scale), time.monotonic())
        with self._lock:
            self.frames.append(rec)
            if self.budget is not None and lights_drawn > 0:
                # Growth is capped at the lights there are plus one step, so the limit never
                # runs away from what was measured (and a sampler following it grows by steps).
                self._limit = self.budget.next_n(lights_drawn, seconds, k=shadow_maps,
                                                 n_max=lights_total + self.budget.max_step)
        return rec


_REGISTRY = {}
_REG_LOCK = threading.Lock()


def stats_key(scene_name, mode="viewport"):
    """Registry key of a scene's viewport ("viewport") or final-render ("render") preview."""
    return f"{scene_name}/{mode}"


def stats_for(key):
    """The PreviewFrameStats of key (created on first use)."""
    with _REG_LOCK:
        st = _REGISTRY.get(key)
        if st is None:
            st = _REGISTRY[key] = PreviewFrameStats()
        return st


def forget(key=None):
    """Drop one key's stats (all with None)."""
    with _REG_LOCK:
        if key is None:
            _REGISTRY.clear()
        else:
            _REGISTRY.pop(key, None)
