"""Synthetic probe images: what a lens would see of a lat-long environment.

Test and benchmark data, made the other way round from remap tables: every probe pixel is
*unprojected* to a direction by the lens's own inverse (OpenCV's cv2.fisheye.undistortPoints
and cv2.omnidir.undistortPoints, or the closed-form inverse of the ideal lenses), and the
lat-long map is sampled there.  So a round trip probe → remap table checks our forward
projection against an independent inverse.
"""
import numpy as np

from vem_lights.core import envmap
from vem_lights.core.errors import MapError
from vem_lights.core.acquisition.orientation import Orientation


def _pixel_grid(width, height, ss):
    """Sub-pixel sample positions (OpenCV pixel-centre convention), shape (height·ss, width·ss)."""
    off = (np.arange(ss) + 0.5) / ss - 0.5
    xs = (np.arange(width)[:, None] + off[None, :]).reshape(-1)
    ys = (np.arange(height)[:, None] + off[None, :]).reshape(-1)
    return np.meshgrid(xs, ys)


def rays_kannala_brandt(K, D, width, height, ss=1, fov_deg=170.0):
    """Native directions (OpenCV camera frame) of a Kannala–Brandt fisheye's sub-pixels, and
    their validity, through cv2.fisheye.undistortPoints.  Only θ < 90° can be unprojected by
    OpenCV (it returns x/z), so fov_deg must stay below 180°."""
    import cv2

    if fov_deg >= 179.0:
        raise MapError("cv2.fisheye.undistortPoints cannot unproject rays at or beyond 90°")
    X, Y = _pixel_grid(width, height, ss)
    pts = np.stack([X, Y], axis=-1).reshape(-1, 1, 2).astype(np.float64)
    crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-12)
    und = cv2.fisheye.undistortPoints(pts, np.asarray(K, float), np.asarray(D, float), criteria=crit)
    a = und.reshape(X.shape + (2,))
    d = np.concatenate([a, np.ones(X.shape + (1,))], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    theta = np.arccos(np.clip(d[..., 2], -1, 1))
    # The polynomial is only one-to-one out to the lens's field of view.
    th_max = np.radians(fov_deg) / 2.0
    k = np.asarray(D, float)
    t2 = th_max ** 2
    rd_max = th_max * (1 + k[0] * t2 + k[1] * t2 ** 2 + k[2] * t2 ** 3 + k[3] * t2 ** 4)
    K = np.asarray(K, float)
    r_img = np.hypot((X - K[0, 2]) / K[0, 0], (Y - K[1, 2]) / K[1, 1])
    return d, (theta <= th_max) & (r_img <= rd_max)


def rays_equidistant(f, width, height, ss=1, cx=None, cy=None, fov_deg=180.0, equisolid=False):
    """Native directions of an ideal equidistant (r = fθ) or equisolid (r = 2f sin θ/2) fisheye."""
    cx = (width - 1) / 2.0 if cx is None else cx
    cy = (height - 1) / 2.0 if cy is None else cy
    X, Y = _pixel_grid(width, height, ss)
    r = np.hypot(X - cx, Y - cy) / f
    theta = 2.0 * np.arcsin(np.clip(r / 2.0, 0, 1)) if equisolid else r
    phi = np.arctan2(Y - cy, X - cx)
    d = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)
    ok = theta <= np.radians(fov_deg) / 2.0
    if equisolid:
        ok &= r <= 2.0
    return d, ok


def rays_mirror_ball(width, height, cx, cy, radius, ss=1):
    """Native directions reflected by a mirror ball seen orthographically along +z."""
    X, Y = _pixel_grid(width, height, ss)
    a, b = (X - cx) / radius, (Y - cy) / radius
    r2 = a * a + b * b
    ok = r2 < 1.0
    n = np.stack([a, b, -np.sqrt(np.clip(1.0 - r2, 0, 1))], axis=-1)
    v = np.array([0.0, 0.0, 1.0])
    d = v - 2.0 * (n @ v)[..., None] * n
    return d, ok


def rays_omnidir(K, xi, D, width, height, ss=1, fov_deg=200.0):
    """Native directions of Mei's omnidirectional model (cv2.omnidir's).  The model distorts
    m = Xs/(Zs + ξ) exactly as a pinhole camera's (k1, k2, p1, p2), so cv2.undistortPoints
    recovers m; m is then lifted back to the unit sphere (Mei & Rives 2007).
    (cv2.omnidir.undistortPoints returns x/z, which loses rays beyond 90°.)"""
    import cv2

    X, Y = _pixel_grid(width, height, ss)
    pts = np.stack([X, Y], axis=-1).reshape(-1, 1, 2).astype(np.float64)
    K, D = np.asarray(K, float), np.asarray(D, float)
    if np.any(D):
        crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 50, 1e-12)
        m = cv2.undistortPointsIter(pts, K, D, None, None, crit).reshape(X.shape + (2,))
    else:
        m = np.stack([(X - K[0, 2]) / K[0, 0], (Y - K[1, 2]) / K[1, 1]], axis=-1)
    r2 = (m ** 2).sum(-1)
    disc = 1.0 + (1.0 - xi * xi) * r2
    ok = disc >= 0.0
    fac = (xi + np.sqrt(np.clip(disc, 0.0, None))) / (r2 + 1.0)
    d = np.concatenate([fac[..., None] * m, (fac - xi)[..., None]], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    theta = np.arccos(np.clip(d[..., 2], -1, 1))
    return d, ok & (theta <= np.radians(fov_deg) / 2.0)


def sample_latlong(latlong, world_dirs):
    """Bilinear radiance of a lat-long map at (..., 3) world directions; float32 (..., 3)."""
    import cv2

    h, w = latlong.shape[:2]
    u, f = envmap.direction_to_uv(world_dirs.reshape(-1, 3), "latlong")
    mx = (u * w - 0.5).astype(np.float32).reshape(1, -1)
    my = np.clip(f * h - 0.5, 0, h - 1).astype(np.float32).reshape(1, -1)
    # Chunks keep cv2.remap's map width under its 32767 limit.
    out = np.empty((mx.shape[1], 3), np.float32)
    step = 32000
    for s in range(0, mx.shape[1], step):
        out[s:s + step] = cv2.remap(latlong, mx[:, s:s + step], my[:, s:s + step], cv2.INTER_LINEAR,
                                    borderMode=cv2.BORDER_WRAP)[0]
    return out.reshape(world_dirs.shape[:-1] + (3,))


def render_probe(latlong, rays, valid, ss=1, orientation=None):
    """A probe image (H, W, 3) float32 from a lat-long map: each pixel the mean radiance of its
    ss×ss sub-pixel rays (native frame, turned to the world by ``orientation``); 0 where the
    lens sees nothing (outside its image circle)."""
    orientation = orientation or Orientation()
    world = orientation.to_world(rays)
    rad = sample_latlong(np.ascontiguousarray(latlong, np.float32), world) * valid[..., None]
    hh, ww = rad.shape[0] // ss, rad.shape[1] // ss
    return rad.reshape(hh, ss, ww, ss, 3).mean(axis=(1, 3)).astype(np.float32)
