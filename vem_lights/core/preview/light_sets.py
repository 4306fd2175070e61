"""The light sets H and L of Sec. 4.2 from one rig frame, and the tables the shader walks.

L: every light, in progressive order (ascending id). H: the first |H| lights of L with their
power rescaled so Σ luminance(H) = Σ luminance(L) (Observation 1: a prefix of a progressive
sequence is itself a progressive sample; with equal powers the factor is |L|/|H|).
The first K lights of H own shadow maps 0…K−1; an L light uses the shadow map of the nearest
shadowed H light (5.2.1: "the most relevant shadow map").
"""
from dataclasses import dataclass

import numpy as np

from ..envmap import LUMINANCE_REC709
from . import regions as rg

LUM = LUMINANCE_REC709


@dataclass
class LightSets:
    h_dirs: np.ndarray      # (|H|, 3) unit, towards the light
    h_rgb: np.ndarray       # (|H|, 3) W/m², rescaled
    h_shadow: np.ndarray    # (|H|,) int, shadow map index or −1
    l_dirs: np.ndarray      # (|L|, 3)
    l_rgb: np.ndarray       # (|L|, 3) W/m²
    l_shadow: np.ndarray    # (|L|,) int
    h_scale: float          # Σ lum(L) / Σ lum(H)

    @property
    def shadow_dirs(self):
        """(K, 3) directions of the shadow maps, in shadow-map order."""
        return self.h_dirs[self.h_shadow >= 0]


def build_light_sets(ids, directions, rgb, high_count, shadow_count):
    """LightSets from (N,) ids, (N, 3) directions towards the lights, (N, 3) rgb W/m²."""
    ids = np.asarray(ids)
    order = np.argsort(ids, kind="stable")
    d = np.asarray(directions, dtype=np.float64)[order]
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    c = np.asarray(rgb, dtype=np.float64)[order]
    n = len(d)
    nh = min(max(int(high_count), 0), n) if n else 0
    hd, hc = d[:nh], c[:nh].copy()
    tot_l, tot_h = float((c @ LUM).sum()), float((hc @ LUM).sum())
    scale = tot_l / tot_h if tot_h > 0 else (n / nh if nh else 1.0)
    hc *= scale
    k = min(max(int(shadow_count), 0), nh)
    hs = np.full(nh, -1, dtype=np.int64)
    hs[:k] = np.arange(k)
    ls = np.full(n, -1, dtype=np.int64)
    if k:
        ls = np.argmax(d @ hd[:k].T, axis=1).astype(np.int64)
    return LightSets(hd, hc, hs, d, c, ls, scale)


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
        mh = rg.assign(th.centres, sets.h_dirs, rg.diffuse_half_angle(th))
        ml = rg.assign(tl.centres, sets.l_dirs, rg.glossy_half_angle(tl, settings.cone_half_angle))
        bh, bl = settings.budget_high, settings.budget_low
    else:
        th = tl = region_table(1, 1)
        mh = np.ones((1, len(sets.h_dirs)), bool)
        ml = np.ones((1, len(sets.l_dirs)), bool)
        bh, bl = max(len(sets.h_dirs), 1), max(len(sets.l_dirs), 1)
    tex_h, _, sc_h = rg.pack_rows(mh, sets.h_dirs, sets.h_rgb, sets.h_shadow, bh)
    if settings.use_glossy:
        tex_l, _, sc_l = rg.pack_rows(ml, sets.l_dirs, sets.l_rgb, sets.l_shadow, bl)
    else:
        tex_l, sc_l = np.zeros((1, 3, 4), np.float32), np.ones(1)
    return ShadingTables(th, tl, tex_h, tex_l, sc_h, sc_l)
