"""The HDS03 warp (Havran, Dmitriev, Seidel 2003, as recalled in Havran et al., Section 3.1):
square → concentric disk → PDF-driven disk → equal-area sphere, and its exact inverse.

Numpy reference (the native sampler is tested against it). Choices (docs/sampling.md):

* The disk is an equal-area picture of the map's domain: its area coordinate a = r² is
  a = (1 − cos θ)/2 for a full-sphere lat-long map (one Lambert azimuthal disk, zenith at the
  centre, the rim collapsing onto the nadir) and a = 1 − cos θ for the polar hemisphere map
  (rim = horizon); the disk angle is the map's u. Map rows are rings of the disk, columns are
  angle bins, so the CDFs are built on the input grid with no resampling.
* Per unit disk area the density is ∝ luminance (the disk is equal-area). To make the warp
  continuous, the density is *linearly interpolated in the ring coordinate* y ∈ [0, H] between
  ring centres (y = j + ½), and constant outside the first and last centre. For a fixed y the
  conditional over angle is then the blend ((1−t)·S_j + t·S_{j+1}) / ((1−t)·Z_j + t·Z_{j+1}) of
  the two rings' cumulative sums S (totals Z): the paper's "linear interpolation between
  neighbouring 1D CDFs", weighted so that the realised density is exactly that interpolated
  luminance. It is continuous in (y, x), so the warp is continuous and bijective wherever the
  density is positive; ``pdf`` gives it exactly.
* A ring pair with no light blends to the uniform conditional; an all-black map warps uniformly.
"""
from dataclasses import dataclass

import numpy as np

from ..envmap import row_theta_edges
from . import concentric

LAYOUT_AREA_SCALE = {"latlong": 0.5, "polar_hemi": 1.0}   # a = scale · (1 − cos θ)
LAYOUT_SOLID_ANGLE = {"latlong": 4.0 * np.pi, "polar_hemi": 2.0 * np.pi}


@dataclass
class HdsTables:
    """CDF tables of one frame on its (H, W) grid.

    ring_edges  (H+1,) disk area coordinate a of the ring boundaries.
    cum         (H, W+1) per-ring cumulative sums of the density per unit disk area (∝ luminance).
    knots       (2H+1,) marginal CDF (unnormalised) at ring edges and centres, a-ordered.
    knot_a      (2H+1,) disk area coordinate of those knots.
    knot_z      (2H+1,) density (∝ luminance integrated over angle) at those knots.
    total       knots[-1]; 0 for an all-black map (then the warp is uniform).
    """
    layout: str
    width: int
    height: int
    ring_edges: np.ndarray
    cum: np.ndarray
    knots: np.ndarray
    knot_a: np.ndarray
    knot_z: np.ndarray
    total: float

    @property
    def uniform(self):
        return not self.total > 0.0


def ring_edges(layout, height):
    """Disk area coordinate a of the H+1 ring boundaries (rows uniform in θ)."""
    t = row_theta_edges(layout, height)
    # 1 − cos θ = 2 sin²(θ/2), exact near the zenith.
    return LAYOUT_AREA_SCALE[layout] * 2.0 * np.sin(0.5 * t) ** 2


def build(weights, layout="latlong"):
    """Tables from (H, W) pixel weights (luminance × pixel solid angle, W/m² per pixel)."""
    w = np.asarray(weights, dtype=np.float64)
    h, wd = w.shape
    edges = ring_edges(layout, h)
    d_a = np.diff(edges)
    # Density per unit disk area: weight / (pixel's share of disk area = Δa / W).
    dens = w * (wd / d_a)[:, None]
    cum = np.zeros((h, wd + 1))
    np.cumsum(dens / wd, axis=1, out=cum[:, 1:])
    z = cum[:, -1]
    # Knots: ring edges and centres; density at a ring edge is the mean of its two rings.
    knot_a = np.empty(2 * h + 1)
    knot_a[0::2] = edges
    knot_a[1::2] = 0.5 * (edges[:-1] + edges[1:])
    knot_z = np.empty(2 * h + 1)
    knot_z[1::2] = z
    knot_z[2:-1:2] = 0.5 * (z[:-1] + z[1:])
    knot_z[0], knot_z[-1] = z[0], z[-1]
    seg = 0.5 * (knot_z[:-1] + knot_z[1:]) * np.diff(knot_a)   # trapezoids: density is linear
    knots = np.zeros(2 * h + 1)
    np.cumsum(seg, out=knots[1:])
    return HdsTables(layout, wd, h, edges, cum, knots, knot_a, knot_z, float(knots[-1]))


def _blend(tab, y):
    """Rings (j0, j1) and weight t of ring j1 for ring coordinate y ∈ [0, H]."""
    h = tab.height
    s = np.clip(y - 0.5, 0.0, h - 1.0)
    j0 = np.minimum(np.floor(s).astype(np.int64), max(h - 2, 0))
    t = s - j0
    j1 = np.minimum(j0 + 1, h - 1)
    return j0, j1, t


def _blended_at(tab, j0, j1, t, i):
    """Blended cumulative value at column edge i (all arrays (N,))."""
    return (1.0 - t) * tab.cum[j0, i] + t * tab.cum[j1, i]


def _invert_conditional(tab, j0, j1, t, target):
    """Column i with C(i) <= target < C(i+1) of the blended cumulative C, by bisection
    (log2 W steps, never materialising the blended rows)."""
    lo = np.zeros(target.shape, dtype=np.int64)
    hi = np.full(target.shape, tab.width, dtype=np.int64)
    while np.any(hi - lo > 1):
        mid = (lo + hi) // 2
        right = _blended_at(tab, j0, j1, t, mid) <= target
        lo = np.where(right, mid, lo)
        hi = np.where(right, hi, mid)
    return lo


def _invert_marginal(tab, target):
    """Disk area coordinate a whose marginal CDF equals target (unnormalised)."""
    k = np.clip(np.searchsorted(tab.knots, target, side="right") - 1, 0, len(tab.knots) - 2)
    a0, wa = tab.knot_a[k], tab.knot_a[k + 1] - tab.knot_a[k]
    z0, z1 = tab.knot_z[k], tab.knot_z[k + 1]
    delta = np.maximum(target - tab.knots[k], 0.0)
    # Solve wa·(z0·τ + (z1 − z0)·τ²/2) = delta for τ ∈ [0, 1], written to stay stable as z1 → z0.
    q = delta / np.where(wa > 0, wa, 1.0)
    disc = np.sqrt(np.maximum(z0 * z0 + 2.0 * (z1 - z0) * q, 0.0))
    den = z0 + disc
    tau = np.where(den > 0, 2.0 * q / np.where(den > 0, den, 1.0), 0.0)
    return a0 + wa * np.clip(tau, 0.0, 1.0)


def _ring_coordinate(tab, a):
    """Ring index j and continuous ring coordinate y = j + fraction of the ring, for area a."""
    j = np.clip(np.searchsorted(tab.ring_edges, a, side="right") - 1, 0, tab.height - 1)
    lo, hi = tab.ring_edges[j], tab.ring_edges[j + 1]
    return j, j + np.clip((a - lo) / (hi - lo), 0.0, 1.0)


def _area_to_direction(layout, a, x):
    """Direction for disk area coordinate a and map u = x (both arrays)."""
    scale = LAYOUT_AREA_SCALE[layout]
    one_minus = a / scale                       # 1 − cos θ
    cos_t = 1.0 - one_minus
    sin_t = np.sqrt(np.clip(one_minus * (2.0 - one_minus), 0.0, None))
    phi = 2.0 * np.pi * (0.5 - x)
    return np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], axis=-1)


def warp_disk(tab, area, angle):
    """Uniform disk (area r², angle fraction) → (a, x, ring j, column i) following the density."""
    area = np.asarray(area, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)
    if tab.uniform:
        a, x = area, angle
    else:
        a = _invert_marginal(tab, area * tab.total)
    j, y = _ring_coordinate(tab, a)
    if not tab.uniform:
        j0, j1, t = _blend(tab, y)
        tot = _blended_at(tab, j0, j1, t, tab.width)
        zero = ~(tot > 0)
        target = angle * np.where(zero, 1.0, tot)
        i = _invert_conditional(tab, j0, j1, t, target)
        lo, hi = _blended_at(tab, j0, j1, t, i), _blended_at(tab, j0, j1, t, i + 1)
        frac = np.where(hi > lo, (target - lo) / np.where(hi > lo, hi - lo, 1.0), 0.5)
        x = np.where(zero, angle, (i + np.clip(frac, 0.0, 1.0)) / tab.width)
    x = np.clip(x, 0.0, np.nextafter(1.0, 0.0))
    i = np.minimum((x * tab.width).astype(np.int64), tab.width - 1)
    return a, x, j, i


def sample(tab, points):
    """Points (N, 2) of [0, 1)² → directions (N, 3), and the pixel (row, col) of each."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    area, angle = concentric.square_to_disk(pts)
    a, x, j, i = warp_disk(tab, area, angle)
    return _area_to_direction(tab.layout, a, x), j, i


def direction_to_disk(layout, dirs):
    """Direction → (disk area coordinate a, map u) of the equal-area picture."""
    d = np.asarray(dirs, dtype=np.float64).reshape(-1, 3)
    n = np.linalg.norm(d, axis=1)
    d = d / np.where(n > 0, n, 1.0)[:, None]
    # 1 − cos θ via |d − zenith|²/2, exact near the zenith.
    one_minus = 0.5 * (d[:, 0] ** 2 + d[:, 1] ** 2 + (1.0 - d[:, 2]) ** 2)
    a = LAYOUT_AREA_SCALE[layout] * one_minus
    if layout == "polar_hemi":
        a = np.minimum(a, 1.0)  # below the horizon: the horizon point straight under it
    x = np.mod(0.5 - np.arctan2(d[:, 1], d[:, 0]) / (2.0 * np.pi), 1.0)
    x = np.where(x >= 1.0, 0.0, x)
    return a, x


def unwarp_disk(tab, a, x):
    """Inverse of warp_disk: (a, x) → uniform disk (area r², angle fraction)."""
    if tab.uniform:
        return np.asarray(a, dtype=np.float64), np.asarray(x, dtype=np.float64)
    k = np.clip(np.searchsorted(tab.knot_a, a, side="right") - 1, 0, len(tab.knot_a) - 2)
    a0, wa = tab.knot_a[k], tab.knot_a[k + 1] - tab.knot_a[k]
    z0, z1 = tab.knot_z[k], tab.knot_z[k + 1]
    tau = np.clip((a - a0) / np.where(wa > 0, wa, 1.0), 0.0, 1.0)
    m = tab.knots[k] + wa * (z0 * tau + 0.5 * (z1 - z0) * tau * tau)
    _, y = _ring_coordinate(tab, a)
    j0, j1, t = _blend(tab, y)
    tot = _blended_at(tab, j0, j1, t, tab.width)
    i = np.minimum((x * tab.width).astype(np.int64), tab.width - 1)
    f = x * tab.width - i
    c0, c1 = _blended_at(tab, j0, j1, t, i), _blended_at(tab, j0, j1, t, i + 1)
    cx = c0 + f * (c1 - c0)
    angle = np.where(tot > 0, cx / np.where(tot > 0, tot, 1.0), x)
    return m / tab.total, angle


def invert(tab, dirs):
    """Directions (N, 3) → points (N, 2) of [0, 1]² that ``sample`` maps onto them."""
    a, x = direction_to_disk(tab.layout, dirs)
    area, angle = unwarp_disk(tab, a, x)
    return concentric.disk_to_square(area, angle)


def _pdf_at(tab, a, x):
    """Density per sr at disk area coordinate a and map u = x."""
    full = LAYOUT_SOLID_ANGLE[tab.layout]
    if tab.uniform:
        return np.full(np.shape(a), 1.0 / full)
    _, y = _ring_coordinate(tab, a)
    j0, j1, t = _blend(tab, y)
    i = np.minimum((np.asarray(x) * tab.width).astype(np.int64), tab.width - 1)
    dens = lambda j: (tab.cum[j, i + 1] - tab.cum[j, i]) * tab.width
    f = (1.0 - t) * dens(j0) + t * dens(j1)
    # Normalised density per unit (a, u) is f / total; dΩ = (2π / scale) da du.
    return f / (tab.total * full)


def pdf(tab, dirs):
    """Density of the warped points per steradian at each direction (N,)."""
    return _pdf_at(tab, *direction_to_disk(tab.layout, dirs))


def sample_pdf(tab, points):
    """Density per sr at each warped point, taken where the warp put it (well defined at the
    poles, where a direction alone does not fix the column)."""
    area, angle = concentric.square_to_disk(np.asarray(points, dtype=np.float64).reshape(-1, 2))
    a, x, _, _ = warp_disk(tab, area, angle)
    return _pdf_at(tab, a, x)


def pixel_probabilities(tab):
    """Exact probability (H, W) that a uniform point lands in each map pixel under this warp.

    The interpolated density puts (f_{j−1} + 6·f_j + f_{j+1})/8 of each ring's own mass on a
    pixel (f_j its density; the end rings keep their own density on their outer halves), so
    light leaks radially by at most half a ring: the price of continuity."""
    w = tab.width
    f = np.diff(tab.cum, axis=1) * w                      # density per unit (a, u), (H, W)
    below = np.vstack([f[:1], f[:-1]])
    above = np.vstack([f[1:], f[-1:]])
    mass = (below + 6.0 * f + above) / 8.0 * (np.diff(tab.ring_edges) / w)[:, None]
    if tab.uniform:
        mass = np.repeat((np.diff(tab.ring_edges) / w)[:, None], w, axis=1)
        return mass / mass.sum()
    return mass / tab.total
