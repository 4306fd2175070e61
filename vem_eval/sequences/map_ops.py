"""Map operations for building sequences: exact azimuth rotation, general rotation, clipping,
adding compact sources. Maps are (H, W, 3) float32 lat-long radiance, Blender convention
(u = 0.5 − φ/2π, row 0 = zenith)."""
import numpy as np

from vem_lights.core.envmap import LUMINANCE_REC709, direction_to_uv, pixel_solid_angles, uv_to_direction


def rotation_z(deg):
    """3×3 rotation by ``deg`` degrees about +Z (positive: counter-clockwise seen from above)."""
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotate_azimuth(rgb, deg):
    """The map turned by ``deg`` about +Z: a light at azimuth φ moves to φ + deg.

    Exact for the piecewise-constant map: each output pixel is the area average of the input
    over its pre-image interval (a box resample), so energy per row is preserved exactly and
    a shift by whole pixels is a pure roll."""
    w = rgb.shape[1]
    shift = -deg / 360.0 * w   # u decreases as φ grows
    k = int(np.floor(shift))
    f = np.float32(shift - k)
    a = np.roll(np.asarray(rgb, dtype=np.float32), k, axis=1)
    if f == 0.0:
        return a
    return (np.float32(1.0) - f) * a + f * np.roll(a, 1, axis=1)


def downsample(rgb, factor, layout="latlong"):
    """Energy-exact box filter by ``factor`` (rows weighted by their solid angle), float32;
    the same result as envmap.box_downsample, computed in single precision for speed."""
    if factor == 1:
        return np.asarray(rgb, dtype=np.float32)
    h, w = rgb.shape[:2]
    om = pixel_solid_angles(layout, w, h).astype(np.float32)
    blocks = (rgb * om[:, None, None]).reshape(h // factor, factor, w // factor, factor, 3).sum(axis=(1, 3))
    om_out = pixel_solid_angles(layout, w // factor, h // factor).astype(np.float32)
    return blocks / om_out[:, None, None]


def pixel_dirs(w, h, layout="latlong"):
    """Unit direction of every pixel centre, (H, W, 3)."""
    u = np.broadcast_to((np.arange(w) + 0.5)[None, :] / w, (h, w))
    f = np.broadcast_to((np.arange(h) + 0.5)[:, None] / h, (h, w))
    return uv_to_direction(u, f, layout)


def rotate_general(rgb, r, supersample=2):
    """The map turned by rotation matrix r (a light at d moves to r d): each output pixel
    averages supersample² bilinear lookups of the input at rᵀ ω (wrapping in azimuth)."""
    h, w = rgb.shape[:2]
    src = rgb.astype(np.float64)
    acc = np.zeros((h, w, 3))
    for sy in range(supersample):
        for sx in range(supersample):
            u = (np.arange(w) + (sx + 0.5) / supersample) / w
            v = (np.arange(h) + (sy + 0.5) / supersample) / h
            th = v[:, None] * np.pi
            ph = 2 * np.pi * (0.5 - u[None, :])
            d = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th) + 0 * ph], -1)
            q = d @ r   # rᵀ ω for row vectors
            uu, vv = direction_to_uv(q)
            x = uu * w - 0.5
            y = np.clip(vv * h - 0.5, 0, h - 1)
            x0 = np.floor(x).astype(int)
            y0 = np.floor(y).astype(int)
            fx, fy = (x - x0)[..., None], (y - y0)[..., None]
            y1 = np.minimum(y0 + 1, h - 1)
            x0w, x1w = x0 % w, (x0 + 1) % w
            acc += ((1 - fy) * ((1 - fx) * src[y0, x0w] + fx * src[y0, x1w])
                    + fy * ((1 - fx) * src[y1, x0w] + fx * src[y1, x1w]))
    return (acc / supersample ** 2).astype(np.float32)


def clip_luminance(rgb, max_luminance):
    """Scale down pixels whose luminance exceeds max_luminance (W/(m²·sr)) to exactly it,
    keeping their colour: removes a map's own sun."""
    lum = rgb.astype(np.float64) @ LUMINANCE_REC709
    s = np.where(lum > max_luminance, max_luminance / np.where(lum > 0, lum, 1.0), 1.0)
    return (rgb * s[..., None]).astype(np.float32)


def add_disc(rgb, direction, radius_deg, irradiance_rgb, layout="latlong"):
    """Add a uniform disc source: ``irradiance_rgb`` (W/m² at normal incidence) spread over the
    pixels whose centres lie within radius_deg of ``direction``; when no centre is that close
    (a sub-pixel sun), the energy goes into the pixel holding the direction. Returns a copy."""
    h, w = rgb.shape[:2]
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    dirs = pixel_dirs(w, h, layout)
    omega = np.broadcast_to(pixel_solid_angles(layout, w, h)[:, None], (h, w))
    inside = dirs @ d >= np.cos(np.radians(radius_deg))
    if not inside.any():
        u, f = direction_to_uv(d, layout)
        inside = np.zeros((h, w), bool)
        inside[min(int(f * h), h - 1), min(int(u * w), w - 1)] = True
    area = omega[inside].sum()
    out = rgb.astype(np.float64)
    out[inside] += np.asarray(irradiance_rgb, float)[None, :] / area
    return out.astype(np.float32)
