"""Compact, very bright sources (the sun, a lamp) found in one frame, each to get its own light.

Why: a light sampled among N cells that also holds a sun carries the sun *and* a share of sky,
so it sits off the sun and its power moves whenever a sky pixel changes cell (the sunset
failure of issue 4). A source that one light can stand for exactly — all of its energy, at its
energy centroid — is taken out of the map first and the rest is sampled.

What counts as compact and bright, from N alone (no per-map tuning):
  pixel threshold   radiance (luminance, W/(m²·sr)) ≥ N · P / 4π, P the map's total luminous
                    irradiance: a patch of one cell's solid angle (4π/N) at this radiance would
                    hold the whole map's power, so such pixels are far brighter than any
                    cell-sized average.
  worth a light     energy ≥ P / N, the share of one equal-power light.
  compact           energy-weighted RMS angle from its centroid ≤ half the light spacing
                    √(4π/N): one light's cell would contain it, so a point light at its
                    centroid is at least as good as a sampled cell there.
Components are 8-connected on the pixel grid, joined across the lat-long seam (u = 0 ≡ 1).
Each source carries the exact RGB power Σ rgb·Ω of its pixels (W/m²), its solid angle Σ Ω (sr)
and its RMS angular radius (rad); its pixels are removed from the map the cells then share, so
the partition of the map's energy stays exact.

A source spanning several pixels is resolved into up to ``lights_per_source`` lights (one per
pixel when it has that few; else an energy-weighted Lloyd split of its pixels): one point at
the centroid of a two-pixel sun casts a hard shadow where the map's own pixels cast a penumbra
(measured on the city map at N = 64: 1.2 % shadow error from the sun alone, 0.0 % per pixel).
"""
from dataclasses import dataclass

import cv2
import numpy as np

from ..envmap import LUMINANCE_REC709, pixel_solid_angles
from .estimators import FULL_SOLID_ANGLE, pixel_centre_directions

DEFAULT_MAX_SOURCES = 4
DEFAULT_LIGHTS_PER_SOURCE = 4


@dataclass
class CompactSources:
    """Lights of the sources of one frame, brightest source first. directions (S, 3), rgb (S, 3)
    W/m², solid_angle (S,) sr, radius (S,) rad: the RMS angle of the whole source each light
    belongs to; source (S,) int: that source's index; mask (H, W) bool: pixels of any source."""
    directions: np.ndarray
    rgb: np.ndarray
    solid_angle: np.ndarray
    radius: np.ndarray
    mask: np.ndarray
    source: np.ndarray

    def __len__(self):
        return int(self.directions.shape[0])


def light_spacing(n, layout="latlong"):
    """Angular spacing (rad) of n lights spread evenly over the map's domain."""
    return float(np.sqrt(FULL_SOLID_ANGLE[layout] / max(int(n), 1)))


def _seam_joined_labels(mask):
    """8-connected component labels (H, W) int32 (0 = background), merged across the seam."""
    count, lab = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    if count <= 2:
        return count, lab
    parent = np.arange(count)

    def root(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    h = mask.shape[0]
    left, right = lab[:, 0], lab[:, -1]
    for r in range(h):   # column 0 touches column W−1 in rows r−1 … r+1
        if left[r] == 0:
            continue
        for rr in range(max(r - 1, 0), min(r + 2, h)):
            if right[rr]:
                a, b = root(left[r]), root(right[rr])
                if a != b:
                    parent[max(a, b)] = min(a, b)
    roots = np.array([root(i) for i in range(count)])
    return count, roots[lab]


def find_compact_sources(rgb, n, layout="latlong", max_sources=DEFAULT_MAX_SOURCES,
                         lights_per_source=DEFAULT_LIGHTS_PER_SOURCE):
    """Compact sources (see the module docstring) of an (H, W, 3) radiance map for a budget of
    n lights; at most min(max_sources, n − 1) of them, so at least one light samples the rest,
    and at most n − 1 source lights in all."""
    rgb = np.asarray(rgb)
    h, w = rgb.shape[:2]
    omega = pixel_solid_angles(layout, w, h)
    lum = rgb.astype(np.float64) @ LUMINANCE_REC709
    total = float((lum * omega[:, None]).sum())
    limit = min(int(max_sources), int(n) - 1)
    empty = CompactSources(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0),
                           np.zeros((h, w), bool), np.zeros(0, np.int64))
    if total <= 0 or limit < 1:
        return empty
    bright = lum >= n * total / FULL_SOLID_ANGLE[layout]
    if not bright.any():
        return empty
    _, lab = _seam_joined_labels(bright)
    idx = np.flatnonzero(lab)
    comp = lab.ravel()[idx]
    rows = idx // w
    pix = pixel_centre_directions(layout, w, h)[idx]
    e = lum.ravel()[idx] * omega[rows]
    uniq, inv = np.unique(comp, return_inverse=True)
    k = len(uniq)
    energy = np.bincount(inv, e, k)
    vec = np.stack([np.bincount(inv, e * pix[:, j], k) for j in range(3)], 1)
    norm = np.linalg.norm(vec, axis=1)
    # RMS angle from the centroid: 1 − |mean vector| ≈ σ²/2 for a small spread.
    radius = np.sqrt(2.0 * np.clip(1.0 - norm / np.where(energy > 0, energy, 1.0), 0.0, None))
    keep = (energy >= total / n) & (radius <= 0.5 * light_spacing(n, layout)) & (norm > 0)
    order = [c for c in np.argsort(-energy, kind="stable") if keep[c]][:limit]
    if not order:
        return empty
    rgb_px = rgb.reshape(-1, 3)[idx].astype(np.float64) * omega[rows][:, None]
    om_px = omega[rows]
    dirs, rgbs, sols, rads, srcs = [], [], [], [], []
    budget = int(n) - 1
    for si, c in enumerate(order):
        sel = np.flatnonzero(inv == c)
        k = max(1, min(int(lights_per_source), len(sel), budget))
        budget -= k
        part = _split(pix[sel], e[sel], k)
        for j in range(k):
            q = sel[part == j]
            v = (e[q, None] * pix[q]).sum(0)
            dirs.append(v / np.linalg.norm(v))
            rgbs.append(rgb_px[q].sum(0))
            sols.append(om_px[q].sum())
            rads.append(radius[c])
            srcs.append(si)
        if budget < 1:
            order = order[: si + 1]
            break
    mask = np.isin(lab, uniq[np.array(order)])
    return CompactSources(np.array(dirs), np.array(rgbs), np.array(sols), np.array(rads), mask,
                          np.array(srcs, np.int64))


def _split(pix, e, k, steps=8):
    """Labels (P,) splitting a source's pixels into k parts: one per pixel when k equals their
    count, else energy-weighted Lloyd steps started from the k brightest pixels."""
    if k >= len(pix):
        return np.arange(len(pix))
    centres = pix[np.argsort(-e, kind="stable")[:k]]
    lab = np.zeros(len(pix), np.int64)
    for _ in range(steps):
        lab = np.argmax(pix @ centres.T, axis=1)
        v = np.stack([np.bincount(lab, e * pix[:, j], k) for j in range(3)], 1)
        nv = np.linalg.norm(v, axis=1)
        centres = np.where(nv[:, None] > 0, v / np.where(nv > 0, nv, 1.0)[:, None], centres)
    return np.argmax(pix @ centres.T, axis=1)
