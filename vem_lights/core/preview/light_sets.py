"""The light sets H and L of Sec. 4.2 from one rig frame, and the tables the shader walks.

Order: lights outside the progressive sequence first (ids ≥ SOURCE_ID_FIRST: the tracked
estimator's compact-source lights, then hand-placed suns from FOREIGN_ID_BASE), by id, then the
sequence by id. L: every light in that order. H: the first |H| of L (Observation 1: a prefix of
a progressive sequence is itself a progressive sample); each sequence light of H carries the
power and colour of the sequence lights nearest to it (its Voronoi cell among H), so H's total
is L's and stays where the map has it; lights outside the sequence keep their own power (they
are single lamps, typically the sun or a key light: nothing stands in for them).
Shadows: the first K lights of H that cast shadows own maps 0…K−1; every other light that casts
shadows uses the map of the nearest such light (5.2.1: "the most relevant shadow map"), so no
lamp lights the scene through an occluder; a lamp with shadows off (Blender's Cast Shadow) has
none, as in Cycles.
"""
from dataclasses import dataclass

import numpy as np

from ..envmap import LUMINANCE_REC709
from ..sampling.estimator_tracked import DEFAULT_SOURCE_ID_BASE
from ..sampling.sun_extraction import DEFAULT_LIGHTS_PER_SOURCE, DEFAULT_MAX_SOURCES
from . import disc_parts as dp
from . import regions as rg

LUM = LUMINANCE_REC709

# Ids of the tracked estimator's compact-source lights: a block counting down from 4095 holding
# at most max_sources × lights_per_source ids at once (the pipeline keeps sequence ids below
# it). They are not part of the progressive sequence, so a prefix by id would drop the sun
# first: H and the frame budget's cut keep them ahead of the prefix.
SOURCE_ID_FIRST = DEFAULT_SOURCE_ID_BASE + 1 - DEFAULT_MAX_SOURCES * DEFAULT_LIGHTS_PER_SOURCE
# Ids the preview gives Sun lamps that are not VEM lamps (hand-placed suns), in name order:
# outside the sequence too, so they are kept like compact sources.
FOREIGN_ID_BASE = 1 << 16


def outside_sequence(ids):
    """Boolean mask of the lights that are not part of the progressive sequence."""
    return np.asarray(ids) >= SOURCE_ID_FIRST


def light_order(ids):
    """Indices of the lights in set order: outside the sequence first, then the sequence, each by id."""
    ids = np.asarray(ids, dtype=np.int64)
    return np.lexsort((ids, ~outside_sequence(ids)))


@dataclass
class Lamps:
    """The Sun lamps a frame is lit by, as the render sees them (blender/preview/extract.py)."""
    ids: np.ndarray         # (N,) int64: sequence index, compact-source id or FOREIGN_ID_BASE + k
    directions: np.ndarray  # (N, 3) unit, towards the light
    rgb: np.ndarray         # (N, 3) W/m²: Strength × 2^exposure × colour (× temperature colour)
    angle: np.ndarray       # (N,) angular diameter, radians
    casts: np.ndarray       # (N,) bool: Cast Shadow

    def __len__(self):
        return len(self.ids)

    @classmethod
    def of(cls, ids, directions, rgb, angle=None, casts=None):
        n = len(ids)
        return cls(np.asarray(ids, np.int64), np.asarray(directions, np.float64).reshape(n, 3),
                   np.asarray(rgb, np.float64).reshape(n, 3),
                   np.zeros(n) if angle is None else np.asarray(angle, np.float64),
                   np.ones(n, bool) if casts is None else np.asarray(casts, bool))

    def take(self, index, rgb=None):
        """The lamps at index (None: all), with rgb replaced when given."""
        if index is None:
            return self if rgb is None else Lamps(self.ids, self.directions, rgb, self.angle, self.casts)
        return Lamps(self.ids[index], self.directions[index],
                     self.rgb[index] if rgb is None else rgb, self.angle[index], self.casts[index])


def cell_sun(directions, rgb, half, centres):
    """(directions (k, 3), rgb (k, 3), half angles (k,)) of k Suns standing for lights (N, 3)
    unit directions, rgb W/m², angular radii half (N,) rad, each light in the cell of its
    nearest centre (k, 3). A cell's Sun keeps the cell's first moment, the vector Σ lum_i d_i:
    direction its unit vector, rgb Σ rgb_i (d_i·d̂), so every normal that sees the whole cell
    gets Σ E_i cos θ_i as before (exact for diffuse irradiance, not only for the total power),
    and its angular radius covers the cell's spread: a cone of half-angle a uniformly filled
    has |Σ d_i|/N = (1 + cos a)/2, so a = acos(2ρ − 1), ρ = |Σ lum_i d_i| / Σ lum_i, added in
    quadrature to the members' own (power-weighted) radii. An empty or dark cell keeps its
    centre, no power and radius 0."""
    d = np.asarray(directions, np.float64)
    c = np.asarray(rgb, np.float64)
    cen = np.asarray(centres, np.float64)
    k = len(cen)
    cell = np.argmax(d @ cen.T, axis=1) if len(d) and k else np.zeros(0, int)
    lum = np.maximum(c @ LUM, 0.0)
    mom = np.zeros((k, 3))
    np.add.at(mom, cell, lum[:, None] * d)
    tot = np.zeros(k)
    np.add.at(tot, cell, lum)
    sq = np.zeros(k)
    np.add.at(sq, cell, lum * np.asarray(half, np.float64) ** 2)
    norm = np.linalg.norm(mom, axis=1)
    ok = (tot > 0) & (norm > 1e-12 * np.maximum(tot, 1e-300))
    out_d = cen.copy()
    out_d[ok] = mom[ok] / norm[ok, None]
    proj = np.einsum("ij,ij->i", d, out_d[cell]) if len(d) else np.zeros(0)
    out_c = np.zeros((k, 3))
    np.add.at(out_c, cell, c * proj[:, None])
    rho = np.where(ok, norm / np.maximum(tot, 1e-300), 1.0)
    spread = np.arccos(np.clip(2.0 * rho - 1.0, -1.0, 1.0))
    own2 = np.where(tot > 0, sq / np.maximum(tot, 1e-300), 0.0)
    return out_d, np.maximum(out_c, 0.0), np.minimum(np.sqrt(spread ** 2 + own2), np.pi / 2)


def lamp_sets(lamps, high_count, shadow_count, fallback=True, split_half=None, slots=None):
    """build_light_sets of a Lamps."""
    return build_light_sets(lamps.ids, lamps.directions, lamps.rgb, high_count, shadow_count,
                            lamps.angle, lamps.casts, fallback, split_half, slots)


@dataclass
class LightSets:
    h_dirs: np.ndarray      # (|H|, 3) unit, towards the light
    h_rgb: np.ndarray       # (|H|, 3) W/m², rescaled
    h_shadow: np.ndarray    # (|H|,) int, shadow map index or −1
    l_dirs: np.ndarray      # (|L|, 3)
    l_rgb: np.ndarray       # (|L|, 3) W/m²
    l_shadow: np.ndarray    # (|L|,) int
    h_scale: float          # Σ lum(sequence in L) / Σ lum(sequence in H)
    h_owner: np.ndarray = None   # (K,) index into H of each shadow map's light
    h_half: np.ndarray = None    # (|H|,) a Sun's angular radius (angle / 2), radians
    l_half: np.ndarray = None    # (|L|,) the same for L

    @property
    def shadow_dirs(self):
        """(K, 3) directions of the shadow maps, in shadow-map order."""
        return self.h_dirs[self.shadow_owner]

    @property
    def shadow_owner(self):
        return self.h_owner if self.h_owner is not None else np.flatnonzero(self.h_shadow >= 0)

    @property
    def shadow_tan(self):
        """(K,) tan of the angular radius of each shadow map's light (0: a point-like sun)."""
        if self.h_half is None:
            return np.zeros(len(self.shadow_owner))
        return np.tan(self.h_half[self.shadow_owner])


def build_light_sets(ids, directions, rgb, high_count, shadow_count, angle=None, casts=None,
                     fallback=True, split_half=None, slots=None):
    """LightSets from (N,) ids, (N, 3) directions towards the lights, (N, 3) rgb W/m²;
    angle (N,) a Sun's angular diameter, radians (None: 0); casts (N,) bool, the lamp casts
    shadows (None: all). fallback: lights without a map of their own use the nearest map
    (False: only the K map owners are shadowed, the others light through occluders).
    Wide lamps: while there are fewer lamps than min(|H|, slots) (slots None: |H|), the widest
    are cut into parts of their disc (disc_parts.split_plan: a lamp gets parts while they
    are wider than split_half rad, None: PreviewSettings' split_angle, 0: no split, and the
    new parts fit in that room), each part a light of H and L with
    its own shadow map while K lasts (centre parts first): one shadow map cannot give a wide
    disc's partial shadowing, each narrower part's PCSS can. See lights_drawn."""
    ids = np.asarray(ids, dtype=np.int64)
    order = light_order(ids)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)[order]
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    c = np.asarray(rgb, dtype=np.float64).reshape(-1, 3)[order]
    n = len(d)
    ang = np.zeros(n) if angle is None else np.asarray(angle, dtype=np.float64)[order]
    cast = np.ones(n, bool) if casts is None else np.asarray(casts, dtype=bool)[order]
    seq = ~outside_sequence(ids[order])
    room = split_room(n, high_count, slots)
    if room > n:
        plan = dp.split_plan(np.clip(ang, 0.0, np.pi) / 2, room, _split_half(split_half), c @ LUM)
        if any(len(p) > 1 for p in plan):
            d, c, half_p, src = dp.split_lamps(d, c, np.clip(ang, 0.0, np.pi) / 2, plan)
            ang, cast, seq, n = 2.0 * half_p, cast[src], seq[src], len(d)
    nh = min(max(int(high_count), 0), n) if n else 0
    hd, hc = d[:nh], c[:nh].copy()
    lum = c @ LUM
    tot_l, tot_h = float(lum[seq].sum()), float(lum[:nh][seq[:nh]].sum())
    half = np.clip(ang, 0.0, np.pi) / 2
    h_half = half[:nh].copy()
    if tot_h > 0:
        # Every sequence light goes to its nearest sequence light of H (its Voronoi cell), so
        # power stays where the map has it; the cell is drawn as one Sun with its moments
        # (cell_sun): the irradiance it gives every surface that sees all of it is the cell's.
        hs_idx = np.flatnonzero(seq[:nh])
        hd = hd.copy()
        hd[hs_idx], hc[hs_idx], h_half[hs_idx] = cell_sun(d[seq], c[seq], half[seq], hd[hs_idx])
        scale = tot_l / tot_h
    else:       # no sequence light in H (or no power in it): H carries everything
        kept = float(lum[:nh].sum())
        scale = float(lum.sum()) / kept if kept > 0 else (n / nh if nh else 1.0)
        hc *= scale
    owners = np.flatnonzero(cast[:nh])[:max(int(shadow_count), 0)]
    k = len(owners)
    hs = np.full(nh, -1, dtype=np.int64)
    ls = np.full(n, -1, dtype=np.int64)
    if k:
        nearest = np.argmax(d @ hd[owners].T, axis=1).astype(np.int64)
        ls = np.where(cast, nearest, -1)
        if fallback:
            hs = ls[:nh].copy()
        else:
            ls = np.where(np.isin(np.arange(n), owners), ls, -1)
        hs[owners] = np.arange(k)
        ls[owners] = np.arange(k)
    return LightSets(hd, hc, hs, d, c, ls, scale, owners, h_half, half)


def _split_half(split_half):
    if split_half is None:
        from .settings import PreviewSettings
        return PreviewSettings.split_angle
    return float(split_half)


def split_room(n, high_count, slots=None):
    """Lights the wide-lamp split may make of n lamps: min(|H|, slots) when that is more than n
    (every lamp then is in H), else n (no split)."""
    room = max(int(high_count), 0) if slots is None else min(max(int(high_count), 0), max(int(slots), 0))
    return room if room > n else n


def lights_drawn(angle, rgb, high_count, split_half=None, slots=None):
    """|L| of build_light_sets for lamps of full angles angle (N,), rgb (N, 3): the lights a
    frame draws after the wide-lamp split (what the frame budget counts)."""
    n = len(angle)
    room = split_room(n, high_count, slots)
    if room <= n:
        return n
    plan = dp.split_plan(np.clip(np.asarray(angle, np.float64), 0.0, np.pi) / 2, room,
                         _split_half(split_half), np.asarray(rgb, np.float64).reshape(n, 3) @ LUM)
    return int(sum(sum(p) for p in plan))


@dataclass
class ShadingTables:
    """What the shader reads: LUT images, TexL rows for S_H and S_L, their region tables."""
    table_h: rg.RegionTable
    table_l: rg.RegionTable
    tex_h: np.ndarray        # (M_H, 1 + 2W, 4) float32
    tex_l: np.ndarray        # (M_L, 1 + 2W, 4) float32
    scale_h: np.ndarray      # Observation-1 factors per row
    scale_l: np.ndarray


_TABLE_CACHE = {}


def region_table(n, res):
    """RegionTable(n, res), cached (the centres and LUT are fixed before rendering)."""
    key = (int(n), int(res))
    if key not in _TABLE_CACHE:
        _TABLE_CACHE[key] = rg.RegionTable(*key)
    return _TABLE_CACHE[key]


def build_tables(sets, settings):
    """ShadingTables for LightSets under PreviewSettings. With culling off S_H is one region
    holding every H light (brute force); S_L likewise holds every L light."""
    if settings.use_culling:
        th = region_table(settings.regions_high, settings.lut_resolution)
        tl = region_table(settings.regions_low, settings.lut_resolution)
        mh = rg.assign(th.centres, sets.h_dirs, rg.diffuse_half_angle(th), extra=sets.h_half)
        ml = rg.assign(tl.centres, sets.l_dirs, rg.glossy_half_angle(tl, settings.cone_half_angle))
        bh, bl = settings.budget_high, settings.budget_low
    else:
        th = tl = region_table(1, 1)
        mh = np.ones((1, len(sets.h_dirs)), bool)
        ml = np.ones((1, len(sets.l_dirs)), bool)
        bh, bl = max(len(sets.h_dirs), 1), max(len(sets.l_dirs), 1)
    s2h = None if sets.h_half is None else np.sin(sets.h_half) ** 2
    s2l = None if sets.l_half is None else np.sin(sets.l_half) ** 2
    tex_h, _, sc_h = rg.pack_rows(mh, sets.h_dirs, sets.h_rgb, sets.h_shadow, bh, s2h)
    if settings.use_glossy:
        tex_l, _, sc_l = rg.pack_rows(ml, sets.l_dirs, sets.l_rgb, sets.l_shadow, bl, s2l)
    else:
        tex_l, sc_l = np.zeros((1, 3, 4), np.float32), np.ones(1)
    return ShadingTables(th, tl, tex_h, tex_l, sc_h, sc_l)
