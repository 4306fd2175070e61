"""Shirley–Chiu concentric map between the unit square and the unit disk (both directions).

Shirley P., Chiu K.: A Low Distortion Map Between Disk and Square. JGT 2(3), 1997.
The map is area-preserving (uniform in the square → uniform in the disk), continuous, and
sends the square's boundary onto the disk's rim. Here the disk is returned in polar form:
``area`` = r² ∈ [0, 1] (the disk's area coordinate, uniform for uniform input) and
``angle`` = φ_d / 2π ∈ [0, 1) (counter-clockwise from the +x half-axis).
"""
import numpy as np

_QUARTER = np.pi / 4.0


def square_to_disk(points):
    """(..., 2) points of [0, 1]² → (area r², angle fraction φ_d/2π), both (...) float64."""
    p = np.asarray(points, dtype=np.float64)
    a = 2.0 * p[..., 0] - 1.0
    b = 2.0 * p[..., 1] - 1.0
    horiz = np.abs(a) > np.abs(b)
    # Sector of the square: |a| > |b| uses r = a, otherwise r = b (signed; a sign flip adds π).
    safe_a = np.where(a != 0.0, a, 1.0)
    safe_b = np.where(b != 0.0, b, 1.0)
    r = np.where(horiz, a, b)
    phi = np.where(horiz, _QUARTER * (b / safe_a), 2.0 * _QUARTER - _QUARTER * (a / safe_b))
    phi = np.where(r < 0.0, phi + np.pi, phi)
    phi = np.where((a == 0.0) & (b == 0.0), 0.0, phi)
    frac = np.mod(phi / (2.0 * np.pi), 1.0)
    frac = np.where(frac >= 1.0, 0.0, frac)
    return r * r, frac


def disk_to_square(area, angle):
    """Inverse of square_to_disk: disk area coordinate r² and angle fraction φ_d/2π → (..., 2)."""
    r = np.sqrt(np.clip(np.asarray(area, dtype=np.float64), 0.0, 1.0))
    phi = 2.0 * np.pi * np.mod(np.asarray(angle, dtype=np.float64), 1.0)
    # Rotate so the four sectors start at −π/4: [−π/4, π/4) right, then top, left, bottom.
    phi = np.where(phi >= 7.0 * _QUARTER, phi - 2.0 * np.pi, phi)
    sector = np.clip(np.floor((phi + _QUARTER) / (2.0 * _QUARTER)), 0, 3).astype(np.int64)
    local = phi - sector * (2.0 * _QUARTER)         # ∈ [−π/4, π/4)
    lin = r * local / _QUARTER                       # the coordinate along the sector's edge
    a = np.choose(sector, [r, -lin, -r, lin])
    b = np.choose(sector, [lin, r, -lin, -r])
    return np.stack([0.5 * (a + 1.0), 0.5 * (b + 1.0)], axis=-1)
