"""Environment-map geometry: layouts, pixel directions and exact pixel solid angles.

Layouts (DESIGN.md conventions; the native header states the same):
  ``latlong``     full sphere, Blender's equirectangular mapping: u = 0.5 − atan2(y, x)/2π,
                  v = 1 − acos(z)/π, with row 0 the top row of the image (the zenith).
  ``polar_hemi``  the paper's hemisphere map (e.g. 360×90): the same azimuth per column,
                  rows uniform in polar angle θ ∈ [0, π/2] from the zenith to the horizon.
Arrays are (H, W, 3) float32 linear RGB radiance in W/(m²·sr).
"""
import numpy as np

from .errors import MapError

LAYOUTS = {"latlong": 0, "polar_hemi": 1}
LUMINANCE_REC709 = np.array([0.2126, 0.7152, 0.0722])


def layout_code(layout):
    """Integer code of a layout name (as the native module numbers them)."""
    try:
        return LAYOUTS[layout]
    except KeyError:
        raise MapError(f"unknown map layout {layout!r}; expected one of {sorted(LAYOUTS)}") from None


def theta_span(layout):
    """Polar angle covered by the map's rows, radians."""
    layout_code(layout)
    return np.pi / 2 if layout == "polar_hemi" else np.pi


def row_theta_edges(layout, height):
    """Polar angles (radians from +Z) of the H+1 row boundaries."""
    return np.linspace(0.0, theta_span(layout), height + 1)


def pixel_solid_angles(layout, width, height):
    """Exact solid angle (sr) of one pixel in each row, shape (H,). Sums to 4π or 2π over the map."""
    t = row_theta_edges(layout, height)
    t0, t1 = t[:-1], t[1:]
    # 2π(cos t0 − cos t1)/W, written with sines for precision near the poles.
    return 4.0 * np.pi * np.sin(0.5 * (t1 - t0)) * np.sin(0.5 * (t1 + t0)) / width


def uv_to_direction(u, v_theta_frac, layout="latlong"):
    """Direction for map coordinates: u ∈ [0,1) Blender azimuth, and the fraction of the θ span
    from the top row (0 = zenith). Returns (..., 3) unit vectors in Blender's world frame."""
    phi = 2.0 * np.pi * (0.5 - np.asarray(u, dtype=np.float64))
    theta = np.asarray(v_theta_frac, dtype=np.float64) * theta_span(layout)
    phi, theta = np.broadcast_arrays(phi, theta)
    st = np.sin(theta)
    return np.stack([st * np.cos(phi), st * np.sin(phi), np.cos(theta)], axis=-1)


def direction_to_uv(d, layout="latlong"):
    """Inverse of uv_to_direction: (u, θ fraction from the top) for (..., 3) directions."""
    d = np.asarray(d, dtype=np.float64)
    u = np.mod(0.5 - np.arctan2(d[..., 1], d[..., 0]) / (2.0 * np.pi), 1.0)
    theta = np.arccos(np.clip(d[..., 2], -1.0, 1.0))
    return u, theta / theta_span(layout)


def pixel_directions(layout, width, height):
    """Unit direction of every pixel centre, shape (H, W, 3)."""
    u = (np.arange(width) + 0.5) / width
    f = (np.arange(height) + 0.5) / height
    return uv_to_direction(u[None, :], f[:, None], layout)


def check_map(rgb, name="map"):
    """Validate shape and dtype of an (H, W, 3) float32 map; returns it C-contiguous."""
    arr = np.asarray(rgb)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise MapError(f"{name} must have shape (H, W, 3), got {arr.shape}")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise MapError(f"{name} is empty: shape {arr.shape}")
    if arr.dtype != np.float32:
        raise MapError(f"{name} must be float32 linear RGB, got dtype {arr.dtype}")
    return np.ascontiguousarray(arr)


def box_downsample(rgb, factor, layout="latlong"):
    """Average factor×factor blocks of an (H, W, 3) map (radiance-preserving box filter).

    In a lat-long map a plain mean is not energy-exact because pixel solid angles differ per
    row, so rows are weighted by their solid angle: the result has the same total power."""
    rgb = np.asarray(rgb, dtype=np.float64)
    h, w = rgb.shape[:2]
    if h % factor or w % factor:
        raise MapError(f"map shape {rgb.shape[:2]} is not divisible by {factor}")
    omega = pixel_solid_angles(layout, w, h)
    weighted = rgb * omega[:, None, None]
    blocks = weighted.reshape(h // factor, factor, w // factor, factor, 3).sum(axis=(1, 3))
    omega_out = pixel_solid_angles(layout, w // factor, h // factor)
    # Each output pixel's solid angle is exactly the sum of its block's.
    return (blocks / omega_out[:, None, None]).astype(np.float32)
