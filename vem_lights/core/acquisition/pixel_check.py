"""Checking a decoded frame's pixels: NaN, ±Inf and negative radiance.

Radiance is finite and non-negative.  Policy 'repair' fixes a few bad pixels and says so
(NaN and negatives become 0; +Inf, a half-float overflow of something very bright, becomes the
frame's largest finite value, so a clipped sun keeps most of its power instead of vanishing);
if more than ``max_fraction`` of the pixels are bad the frame is refused.  Policy 'raise'
refuses any bad pixel.  A refused frame raises SourceError; sources count it as a skip.
"""
import numpy as np

from ..errors import SourceError

POLICIES = ("repair", "raise")


def check_pixels(rgb, name, policy="repair", max_fraction=0.01):
    """Validate (in place when repairing) an (H, W, 3) float32 frame.

    Returns (rgb, counts) with counts = {'nan': n, 'posinf': n, 'neginf': n, 'negative': n}
    (pixels, not channels).  Raises SourceError naming ``name`` when refused."""
    if policy not in POLICIES:
        raise ValueError(f"pixel policy {policy!r}; expected one of {POLICIES}")
    finite = np.isfinite(rgb)
    if finite.all() and rgb.min() >= 0.0:
        return rgb, {}
    nan = np.isnan(rgb).any(axis=2)
    posinf = np.isposinf(rgb).any(axis=2)
    neginf = np.isneginf(rgb).any(axis=2)
    negative = (np.where(finite, rgb, 0.0) < 0.0).any(axis=2)
    counts = {k: int(v.sum()) for k, v in
              (("nan", nan), ("posinf", posinf), ("neginf", neginf), ("negative", negative)) if v.any()}
    bad = int((nan | posinf | neginf | negative).sum())
    what = ", ".join(f"{v} {k}" for k, v in counts.items())
    npx = rgb.shape[0] * rgb.shape[1]
    r, c = (int(v) for v in np.argwhere(nan | posinf | neginf | negative)[0])
    first = f"first at row {r}, column {c}: {rgb[r, c].tolist()}"
    if policy == "raise":
        raise SourceError(f"{name}: {bad} bad pixels ({what}; {first})")
    if bad > max_fraction * npx:
        raise SourceError(f"{name}: {bad} of {npx} pixels are bad ({what}; {first}), more than "
                          f"{max_fraction:.1%}; frame refused")
    top = float(rgb[finite].max()) if finite.any() else 0.0
    rgb[np.isposinf(rgb)] = max(top, 0.0)
    rgb[~np.isfinite(rgb)] = 0.0
    np.maximum(rgb, 0.0, out=rgb)
    return rgb, counts
