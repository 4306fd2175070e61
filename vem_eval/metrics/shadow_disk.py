"""The shadow scene lit by each light as a Blender Sun renders it: a uniform disk of the lamp's
``angle`` around its direction, instead of a point.

Cycles renders a Sun of Strength S and angular diameter 2a as a cone of half-angle a of uniform
radiance S / (π sin² a) (measured: a 120° Sun gives the same irradiance as a 10° one, S cos θ).
The rig makes a light of power E (rgb, W/m²) and solid angle Ω a Sun of Strength
E (1 + cos a)/2, Ω = 2π(1 − cos a) (sun_params.sun_strength): radiance E/Ω over the cone, the
light's energy spread evenly over its cone. At a plane point p with normal +Z it gives
  E(p) = E · mean over the cone of V(p, ω) max(0, ω·z),
which for an unshadowed cone above the horizon is E cos θ (1 + cos a)/2 (θ the axis' polar
angle); its penumbra is as wide as the cone. The cone integral is a quadrature over ``samples`` directions that tile the cap
in equal solid angles (a Fibonacci spiral in (1 − cos, azimuth): stratified, deterministic), each
tested against the sphere exactly (shadow.ShadowScene.visible). With 64 directions the penumbra
is resolved in 1/64 steps of the lamp's power; the unshadowed part is exact to the quadrature of
a smooth cosine (test_metrics_disk).

The exact field is the map's (shadow.shadow_exact): the disk model changes only how lights render.
"""
import numpy as np

from .error import relative_rms
from .shadow import ShadowScene, shadow_exact

DEFAULT_DISK_SAMPLES = 64
_GOLDEN = np.pi * (3.0 - np.sqrt(5.0))


def cap_directions(axes, half_angle, samples=DEFAULT_DISK_SAMPLES):
    """(N, K, 3) unit directions tiling each cap (axis (N, 3), half-angle (N,) rad) in K equal
    solid angles: z' = 1 − (k + ½)/K · (1 − cos a), azimuth k · golden angle, about each axis."""
    axes = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
    a = np.clip(np.asarray(half_angle, dtype=np.float64).reshape(-1), 0.0, np.pi)
    k = np.arange(samples)
    t = (k + 0.5) / samples
    cz = 1.0 - t[None, :] * (1.0 - np.cos(a))[:, None]               # (N, K)
    sz = np.sqrt(np.clip(1.0 - cz * cz, 0.0, None))
    phi = k * _GOLDEN
    # An orthonormal frame (u, v, axis) per light (Duff et al. 2017, branchless).
    x, y, z = axes[:, 0], axes[:, 1], axes[:, 2]
    s = np.where(z >= 0.0, 1.0, -1.0)
    p = -1.0 / (s + z)
    q = x * y * p
    u = np.stack([1.0 + s * x * x * p, s * q, -s * x], axis=1)
    v = np.stack([q, s + y * y * p, -y], axis=1)
    return (sz[..., None] * (np.cos(phi)[None, :, None] * u[:, None] + np.sin(phi)[None, :, None] * v[:, None])
            + cz[..., None] * axes[:, None])


def shadow_disk_lights(lights, scene=ShadowScene(), samples=DEFAULT_DISK_SAMPLES, angle=None, chunk=1 << 15):
    """Shadowed irradiance (P, 3) W/m² at the scene's plane points of the lights rendered as Sun
    disks of angular diameter ``angle`` (N,) rad (default: lights.angle, the rig's, capped at π
    as sun_params does). A light of zero angle is a point light (shadow.shadow_lights)."""
    d = np.asarray(lights.directions, dtype=np.float64).reshape(-1, 3)
    ang = lights.angle if angle is None else np.asarray(angle, dtype=np.float64)
    half = 0.5 * np.minimum(np.nan_to_num(np.asarray(ang, dtype=np.float64)), np.pi)
    dirs = cap_directions(d, half, samples).reshape(-1, 3)
    w = (np.repeat(np.asarray(lights.rgb, dtype=np.float64), samples, axis=0)
         * (np.clip(dirs[:, 2], 0.0, None) / samples)[:, None])
    keep = w.any(axis=1)                              # below the horizon or black: no light
    dirs, w = dirs[keep], w[keep]
    pts = scene.points()
    out = np.zeros((len(pts), 3))
    for s in range(0, len(dirs), chunk):
        out += scene.visible(pts, dirs[s:s + chunk]) @ w[s:s + chunk]
    return out


def shadow_disk_error(lights, rgb=None, scene=ShadowScene(), layout="latlong", exact=None,
                      samples=DEFAULT_DISK_SAMPLES, angle=None):
    """Relative RMS error over the plane points of the lights rendered as Sun disks against the
    exact shadowed irradiance of the map (pass ``exact`` from shadow_exact to reuse it)."""
    if exact is None:
        if rgb is None:
            raise ValueError("shadow_disk_error needs the map (rgb) or a precomputed exact field")
        exact = shadow_exact(rgb, scene, layout)
    return relative_rms(shadow_disk_lights(lights, scene, samples, angle), exact)


def shadow_exact_fine(rgb, scene=ShadowScene(), layout="latlong", bright=1024, subdivide=8):
    """shadow_exact with the ``bright`` most energetic pixels (L·Ω by luminance) each split into
    subdivide × subdivide cells, visibility at every cell's centre: a sun a pixel or two wide
    then casts the penumbra of its square pixels (as Cycles renders an Environment Texture with
    closest lookup) instead of the hard shadow of its pixel centres. The rest as shadow_exact."""
    from vem_lights.core.envmap import LUMINANCE_REC709, check_map, pixel_solid_angles, row_theta_edges

    rgb = np.asarray(check_map(rgb), dtype=np.float64)
    h, w = rgb.shape[:2]
    lum = rgb @ LUMINANCE_REC709
    energy = (lum * pixel_solid_angles(layout, w, h)[:, None]).ravel()
    k = min(int(bright), int((energy > 0).sum()))
    if k == 0:
        return shadow_exact(rgb.astype(np.float32), scene, layout)
    top = np.argpartition(-energy, k - 1)[:k]
    rows, cols = top // w, top % w
    rest = rgb.copy()
    rest[rows, cols] = 0.0
    out = shadow_exact(rest.astype(np.float32), scene, layout)
    s = int(subdivide)
    t = row_theta_edges(layout, h)
    f = (np.arange(s) + 0.5) / s
    fe = np.arange(s + 1) / s
    th = t[rows][:, None] + f[None, :] * (t[rows + 1] - t[rows])[:, None]               # (k, s)
    te = t[rows][:, None] + fe[None, :] * (t[rows + 1] - t[rows])[:, None]
    om_row = (np.cos(te[:, :-1]) - np.cos(te[:, 1:])) * (2.0 * np.pi / (w * s))         # (k, s) sr
    u = (cols[:, None] + f[None, :]) / w
    phi = 2.0 * np.pi * (0.5 - u)                                                        # (k, s)
    st, ct = np.sin(th)[:, :, None], np.cos(th)[:, :, None]
    dirs = np.stack([st * np.cos(phi)[:, None, :], st * np.sin(phi)[:, None, :],
                     np.broadcast_to(ct, (k, s, s))], axis=-1).reshape(-1, 3)
    weight = (np.repeat(rgb[rows, cols], s * s, axis=0)
              * (np.repeat(om_row, s, axis=1).reshape(-1) * np.clip(dirs[:, 2], 0.0, None))[:, None])
    up = dirs[:, 2] > 0
    pts = scene.points()
    for c in range(0, int(up.sum()), 1 << 15):
        out += scene.visible(pts, dirs[up][c:c + (1 << 15)]) @ weight[up][c:c + (1 << 15)]
    return out


def irradiance_disk_lights(lights, normals=None, samples=DEFAULT_DISK_SAMPLES, angle=None):
    """Unshadowed irradiance (M, 3) W/m² on unit normals of the lights rendered as the rig's Sun
    cones (radiance rgb/Ω over the cone; default normals: the 256 Fibonacci normals of
    metrics.irradiance)."""
    from .normals import fibonacci_sphere

    n = fibonacci_sphere(256) if normals is None else np.asarray(normals, dtype=np.float64)
    d = np.asarray(lights.directions, dtype=np.float64).reshape(-1, 3)
    ang = lights.angle if angle is None else np.asarray(angle, dtype=np.float64)
    half = 0.5 * np.minimum(np.nan_to_num(np.asarray(ang, dtype=np.float64)), np.pi)
    dirs = cap_directions(d, half, samples)                                  # (N, K, 3)
    cos = np.clip(np.einsum("mj,nkj->mnk", n, dirs), 0.0, None).mean(axis=2)  # (M, N)
    return cos @ np.asarray(lights.rgb, dtype=np.float64)
