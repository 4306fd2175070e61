"""Compact, very bright sources (the sun, a lamp) found in one frame, each to get its own light.

Why: a light sampled among N cells that also holds a sun carries the sun *and* a share of sky,
so it sits off the sun and its power moves whenever a sky pixel changes cell. A source that
one light can stand for exactly — all of its energy, at its energy centroid — is taken out of
the map first and the rest is sampled.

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

A source spanning several pixels is resolved into up to ``lights_per_source`` lights: one point at
the centroid of a two-pixel sun casts a hard shadow where the map's own pixels cast a penumbra
(measured on the city map at N = 64: 1.2 % shadow error from the sun alone, 0.0 % per pixel).
Two ways (``split``):
  'moments' (default)  lights that match the source's first and second moments: with its
      energy centroid c and the energy-weighted covariance Σ of its pixels in the tangent plane
      at c (gnomonic coordinates, axes a = east, b = c × a), four lights of a quarter of the
      power each at c ± √2·S·a and c ± √2·S·b, S = Σ^½ (symmetric root), reproduce Σ exactly;
      two lights stand at c ± √λ₁·e₁ (major axis). Centroid and covariance are smooth in the
      pixel energies, and Σ^½ stays smooth where a round sun's eigenvectors are undefined, so
      the lights glide with a moving sun.
  'pixels'  one light per pixel when the source has that few, else an energy-weighted Lloyd
      split of its pixels: exact on a static map (it is the map's own quadrature), but the
      lights sit on pixel centres, so a sun sliding across the grid moves them in whole-pixel
      steps (1.4° at 256 columns every other frame of a 0.7°/frame pan) and re-pairs them.
Measured (8 HDRIs at 256×128, tracked estimator, first frame; pan of the sunset map at
0.7°/frame): shadow error median 1.51 / 0.51 % at N = 64 / 256 with 'pixels', 1.56 / 0.57 %
with 'moments'; largest step of a source light on the pan 2.81° with 'pixels', 1.69° with
'moments' without held counts and role ids (0.75° with them and the source filter's offset
FIR, temporal/source_filter.py).
"""
from dataclasses import dataclass

import cv2
import numpy as np

from ..envmap import LUMINANCE_REC709, pixel_solid_angles
from .estimators import FULL_SOLID_ANGLE, pixel_directions_at

DEFAULT_MAX_SOURCES = 8        # sources tracked at once (reserved id slots)
DEFAULT_CANDIDATES = 4         # sources the detector proposes per frame (the tracker keeps more)
DEFAULT_LIGHTS_PER_SOURCE = 4   # most lights one source holds (its slot of reserved ids)
PATTERN_LIGHTS = 4             # lights of the moment pattern: a source's split in one frame


@dataclass
class CompactSources:
    """Lights of the sources of one frame, brightest source first. directions (S, 3), rgb (S, 3)
    W/m², solid_angle (S,) sr, radius (S,) rad: the RMS angle of the whole source each light
    belongs to; source (S,) int: that source's index; role (S,) int: the light's place in its
    source's split (0 … k−1); pixels (K,) int: flat indices (row · W + column, ascending) of
    the pixels of any source; shape (H, W) of the map. ``mask`` is the (H, W) bool image of
    those pixels, built when asked for (a frame needs only the indices)."""
    directions: np.ndarray
    rgb: np.ndarray
    solid_angle: np.ndarray
    radius: np.ndarray
    pixels: np.ndarray
    shape: tuple
    source: np.ndarray
    role: np.ndarray

    @property
    def mask(self):
        m = np.zeros(self.shape, bool)
        m.ravel()[self.pixels] = True
        return m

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


SPLITS = ("moments", "pixels")


def find_compact_sources(rgb, n, layout="latlong", max_sources=DEFAULT_MAX_SOURCES,
                         lights_per_source=DEFAULT_LIGHTS_PER_SOURCE, split="moments", keep_counts=None,
                         scan=None):
    """Compact sources (see the module docstring) of an (H, W, 3) radiance map for a budget of
    n lights; at most min(max_sources, n − 1) of them, so at least one light samples the rest,
    and at most n − 1 source lights in all. ``keep_counts`` ((K, 3) centroids, (K,) counts),
    moments split only: a source whose centroid lies within half a light spacing of one of
    them gets at least that many lights (a tracker passes last frame's sources, so a source
    keeps its light count for its life instead of following its pixel count). ``scan``: a
    map_blocks.NativeBlocks that has just reduced this map; the total and the bright pixels
    then come from C (the same numbers; this numpy path is its oracle)."""
    if split not in SPLITS:
        raise ValueError(f"source split must be one of {SPLITS}, got {split!r}")
    rgb = np.asarray(rgb)
    h, w = rgb.shape[:2]
    omega = scan.row_omega if scan is not None else pixel_solid_angles(layout, w, h)
    limit = min(int(max_sources), int(n) - 1)
    empty = CompactSources(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0),
                           np.zeros(0, np.int64), (h, w), np.zeros(0, np.int64), np.zeros(0, np.int64))
    if scan is not None:
        total = scan.total
    else:
        lum = rgb.astype(np.float64) @ LUMINANCE_REC709
        total = float((lum * omega[:, None]).sum())
    if total <= 0 or limit < 1:
        return empty
    threshold = n * total / FULL_SOLID_ANGLE[layout]
    if scan is not None:
        idx, inv = scan.bright(threshold)
    else:
        from .map_blocks_reference import bright_pixels
        idx, inv = bright_pixels(rgb, threshold)
    if not len(idx):
        return empty
    rows = idx // w
    pix = pixel_directions_at(layout, w, h, idx)   # only the bright pixels' directions
    rgb_px = rgb.reshape(-1, 3)[idx].astype(np.float64)
    e = (rgb_px @ LUMINANCE_REC709) * omega[rows]
    k = int(inv.max()) + 1
    energy = np.bincount(inv, e, k)
    vec = np.stack([np.bincount(inv, e * pix[:, j], k) for j in range(3)], 1)
    norm = np.linalg.norm(vec, axis=1)
    # RMS angle from the centroid: 1 − |mean vector| ≈ σ²/2 for a small spread.
    radius = np.sqrt(2.0 * np.clip(1.0 - norm / np.where(energy > 0, energy, 1.0), 0.0, None))
    keep = (energy >= total / n) & (radius <= 0.5 * light_spacing(n, layout)) & (norm > 0)
    order = [c for c in np.argsort(-energy, kind="stable") if keep[c]][:limit]
    if not order:
        return empty
    rgb_px = rgb_px * omega[rows][:, None]
    om_px = omega[rows]
    dirs, rgbs, sols, rads, srcs, roles = [], [], [], [], [], []
    budget = int(n) - 1
    for si, c in enumerate(order):
        sel = np.flatnonzero(inv == c)
        cap = min(int(lights_per_source), PATTERN_LIGHTS, budget)
        if split == "pixels":
            k = max(1, min(cap, len(sel)))
            part = _split(pix[sel], e[sel], k)
            groups = [sel[part == j] for j in range(k)]
            parts = [(_centroid(pix[q], e[q]), rgb_px[q].sum(0), om_px[q].sum()) for q in groups]
        else:
            k = _lights_for(len(sel), cap)
            if keep_counts is not None and len(keep_counts[1]):
                near = keep_counts[0] @ (vec[c] / norm[c]) >= np.cos(0.5 * light_spacing(n, layout))
                if near.any():
                    k = max(k, min(int(keep_counts[1][near].max()), cap))
            dirs_k = moment_lights(pix[sel], e[sel], vec[c] / norm[c], k)
            parts = [(d, rgb_px[sel].sum(0) / k, om_px[sel].sum() / k) for d in dirs_k]
        budget -= k
        for r, (d, col, sol) in enumerate(parts):
            roles.append(r)
            dirs.append(d)
            rgbs.append(col)
            sols.append(sol)
            rads.append(radius[c])
            srcs.append(si)
        if budget < 1:
            order = order[: si + 1]
            break
    pixels = idx[np.isin(inv, np.array(order))]
    return CompactSources(np.array(dirs), np.array(rgbs), np.array(sols), np.array(rads), pixels,
                          (h, w), np.array(srcs, np.int64), np.array(roles, np.int64))


def _centroid(pix, e):
    v = (e[:, None] * pix).sum(0)
    return v / np.linalg.norm(v)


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


def _lights_for(pixels, cap):
    """Lights for a source of ``pixels`` pixels with room for ``cap``: 1, 2 or 4 (the moment
    patterns below); a single pixel is a point already. (Always 4 was measured too: a
    one-pixel sun then holds 4 coincident lights and the cells 3 fewer; on the setting sun its
    4 lights hand their budget back to 4 new cells when it sets, irradiance flicker 0.006 →
    0.016 %, and the static shadow error rose 1.56 → 1.62 % at N = 64.)"""
    if pixels <= 1 or cap < 2:
        return 1
    return 4 if cap >= 4 else 2


def tangent_frame(c):
    """Orthonormal (a, b) spanning the tangent plane at unit c: a = east (ẑ × c), b = c × a;
    x̂ stands in for ẑ within 1e-9 of the poles."""
    a = np.cross([0.0, 0.0, 1.0], c)
    if np.linalg.norm(a) < 1e-9:
        a = np.cross([1.0, 0.0, 0.0], c)
    a /= np.linalg.norm(a)
    return a, np.cross(c, a)


def sqrt_spd2(m):
    """Symmetric square root of a 2×2 symmetric positive semi-definite matrix (closed form
    (M + √det·I)/√(tr + 2√det), continuous where the eigenvectors are not)."""
    det = max(float(m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]), 0.0)
    sd = np.sqrt(det)
    t = float(m[0, 0] + m[1, 1]) + 2.0 * sd
    if t <= 0.0:
        return np.zeros((2, 2))
    return (m + sd * np.eye(2)) / np.sqrt(t)


def moment_lights(pix, e, centre, k):
    """(k, 3) unit directions of k ∈ {1, 2, 4} equal-power lights with the energy centroid
    ``centre`` and the tangent-plane covariance of the pixels ``pix`` weighted by ``e``."""
    if k == 1:
        return centre[None, :]
    a, b = tangent_frame(centre)
    x = np.stack([pix @ a, pix @ b], axis=1) / (pix @ centre)[:, None]   # gnomonic coordinates
    w = e / e.sum()
    mu = w @ x
    d = x - mu
    cov = (w[:, None] * d).T @ d
    if k == 2:
        lam, vec = np.linalg.eigh(cov)
        u = vec[:, 1] * np.sqrt(max(lam[1], 0.0))
        u = -u if (u[0] < 0 or (u[0] == 0 and u[1] < 0)) else u   # a fixed sign for the major axis
        offs = np.array([u, -u])
    else:
        s = np.sqrt(2.0) * sqrt_spd2(cov)
        offs = np.array([s[:, 0], -s[:, 0], s[:, 1], -s[:, 1]])
    pts = mu + offs
    out = centre[None, :] + pts[:, :1] * a + pts[:, 1:] * b
    return out / np.linalg.norm(out, axis=1, keepdims=True)
