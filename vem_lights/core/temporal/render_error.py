"""The rendered error of one frame's lights against its own map, every frame:
what the error-targeted light count (light_count.AutoLightCount) steers by.

The scene is the one the accuracy metric renders (a Lambertian plane z = 0 under a sphere of
radius 1 centred 1.5 above it, points on [−4, 4]²): diffuse shading and a shadow with its
penumbra, the two things a Sun rig must get right on a set. Each light is rendered as the Blender
Sun it becomes (its power spread evenly over a cone of its ``angle``, as sun_params makes it
and Cycles renders it; a few directions tiling the cap in equal solid angles); the map is integrated exactly at reduced resolution. The estimate is the relative RMS
over the plane points and RGB, sqrt(Σ(E_lights − E_map)²) / sqrt(Σ E_map²) — the accuracy metric's
measure (on a sunset sky most of it is colour: one light per cell carries one colour for an
orange sun's glow and blue sky alike, so luminance alone reads 3–4× lower there).

Cost control (all fixed, nothing depends on the map's content):
  points    a ``grid`` × ``grid`` tiling of the plane (32 × 32 = 1024 points: the error of a rig
            whose sun meets the target sits in that sun's penumbra, a few plane cells wide, so
            16 × 16 points read it 0.7–1.45× the 64 × 64 of the exact metric on held-out maps);
  map       box-filtered by ``factor`` (energy kept), except its ``bright`` most energetic
            pixels at full resolution, taken out before the filter and each split into
            ``subdivide``² cells: a sun or a lamp keeps its size and square pixels (a blurred sun
            would cast a softer shadow than the map's own, a pixel-centre one a harder one, and
            either would read as error);
  lights    ``samples`` directions per Sun cone (32: with 16 the cone's penumbra comes in 16
            steps, which reads as error).
Measured on held-out maps (vem_eval.error_target.held_out_map seeds 1000–1015, settled rigs at
N = 4 … 128, the 73 whose exact error is 0.5–2 %): estimate / exact median 1.01, 10–90 % 0.95–1.19
(16 × 16 points and 16 directions: 1.07, 0.85–1.36). numpy, 22–59 ms a frame at N = 16–256 on a
256 × 128 map (16 × 16 and 16: 5–7 ms; AMD EPYC, thread CPU, best of 7).
"""
import numpy as np

from ..envmap import LUMINANCE_REC709, box_downsample, pixel_solid_angles
from ..sampling.estimators import pixel_centre_directions

_GOLDEN = np.pi * (3.0 - np.sqrt(5.0))
RADIUS, CENTRE_HEIGHT, HALF_EXTENT = 1.0, 1.5, 4.0


def cone_directions(axes, half_angle, samples):
    """(N·K, 3) directions tiling each cone (axis (N, 3), half-angle (N,) rad) in K equal solid
    angles (a Fibonacci spiral in 1 − cos and azimuth)."""
    axes = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
    a = np.clip(np.asarray(half_angle, dtype=np.float64).reshape(-1), 0.0, np.pi)
    k = np.arange(samples)
    cz = 1.0 - ((k + 0.5) / samples)[None, :] * (1.0 - np.cos(a))[:, None]
    sz = np.sqrt(np.clip(1.0 - cz * cz, 0.0, None))
    phi = k * _GOLDEN
    x, y, z = axes[:, 0], axes[:, 1], axes[:, 2]
    s = np.where(z >= 0.0, 1.0, -1.0)          # orthonormal frame about each axis (Duff et al.)
    p = -1.0 / (s + z)
    q = x * y * p
    u = np.stack([1.0 + s * x * x * p, s * q, -s * x], axis=1)
    v = np.stack([q, s + y * y * p, -y], axis=1)
    d = (sz[..., None] * (np.cos(phi)[None, :, None] * u[:, None] + np.sin(phi)[None, :, None] * v[:, None])
         + cz[..., None] * axes[:, None])
    return d.reshape(-1, 3)


class RenderErrorEstimate:
    """``estimate(rgb, lights)`` → the relative RMS rendered error (dimensionless) of the lights
    on the frame's own (H, W, 3) map (see the module docstring)."""

    def __init__(self, layout="latlong", grid=32, factor=4, bright=256, subdivide=3, samples=32):
        if layout != "latlong":
            # The polar hemisphere maps' pixel directions differ; the estimate needs its grid.
            raise ValueError(f"the rendered error estimate supports the latlong layout, got {layout!r}")
        self.layout, self.factor, self.bright, self.samples = layout, int(factor), int(bright), int(samples)
        self.subdivide = int(subdivide)
        e = HALF_EXTENT
        c = -e + (np.arange(grid) + 0.5) * (2.0 * e / grid)
        x, y = np.meshgrid(c, c, indexing="xy")
        self.q = np.stack([-x.ravel(), -y.ravel(), np.full(x.size, CENTRE_HEIGHT)], axis=1)  # point → centre
        self.c2 = np.sum(self.q * self.q, axis=1)[:, None] - RADIUS ** 2
        self._fields = {}

    def _visible(self, dirs):
        b = self.q @ dirs.T
        return ~((b > 0.0) & (b * b > self.c2))

    def _field(self, w, h):
        key = (w, h)
        if key not in self._fields:
            f = self.factor if (w % self.factor == 0 and h % self.factor == 0) else 1
            self._fields[key] = (f, pixel_centre_directions(self.layout, w, h),
                                 np.repeat(pixel_solid_angles(self.layout, w, h), w),
                                 pixel_centre_directions(self.layout, w // f, h // f),
                                 np.repeat(pixel_solid_angles(self.layout, w // f, h // f), w // f))
        return self._fields[key]

    def map_field(self, rgb):
        """(P, 3) exact irradiance W/m² of the map at the plane points."""
        h, w = rgb.shape[:2]
        f, pix, om, cpix, com = self._field(w, h)
        rad = np.asarray(rgb, dtype=np.float64).reshape(-1, 3)
        energy = (rad @ LUMINANCE_REC709) * om
        k = min(self.bright, energy.size)
        top = np.argpartition(-energy, k - 1)[:k] if k else np.zeros(0, np.int64)
        top = top[(energy[top] > 0) & (pix[top, 2] > 0)]
        rest = rad.copy()
        rest[top] = 0.0
        coarse = box_downsample(rest.reshape(h, w, 3), f, self.layout).reshape(-1, 3) if f > 1 else rest
        sd, share = self._split(top, w, h)
        dirs = np.concatenate([sd, cpix])
        wt = np.concatenate([np.repeat(rad[top] * om[top, None], self.subdivide ** 2, axis=0) * share[:, None],
                             coarse * com[:, None]]) * np.clip(dirs[:, 2:3], 0.0, None)
        keep = wt.any(axis=1)
        return self._visible(dirs[keep]) @ wt[keep]

    def _split(self, idx, w, h):
        """Directions (k·s², 3) of the s × s cells of pixels idx and each cell's share of its
        pixel's solid angle."""
        s = self.subdivide
        rows, cols = idx // w, idx % w
        f = (np.arange(s) + 0.5) / s
        dt = np.pi / h
        t0 = rows * dt
        th = t0[:, None] + f[None, :] * dt                                   # (k, s)
        fe = np.arange(s + 1) / s
        cz = np.cos(t0[:, None] + fe[None, :] * dt)
        share = (cz[:, :-1] - cz[:, 1:]) / (cz[:, :1] - cz[:, -1:])         # (k, s) of the pixel's Ω
        phi = 2.0 * np.pi * (0.5 - (cols[:, None] + f[None, :]) / w)         # (k, s)
        st, ct = np.sin(th)[:, :, None], np.cos(th)[:, :, None]
        d = np.stack([st * np.cos(phi)[:, None, :], st * np.sin(phi)[:, None, :],
                      np.broadcast_to(ct, (len(idx), s, s))], axis=-1).reshape(-1, 3)
        return d, (share[:, :, None] / s * np.ones((1, 1, s))).reshape(-1)

    def lights_field(self, lights):
        """(P, 3) irradiance W/m² of the lights rendered as Sun cones."""
        d = np.asarray(lights.directions, dtype=np.float64).reshape(-1, 3)
        if len(d) == 0:
            return np.zeros((len(self.q), 3))
        half = 0.5 * np.minimum(np.nan_to_num(lights.angle), np.pi)
        dirs = cone_directions(d, half, self.samples)
        # The rig's Sun spreads rgb evenly over its cone (sun_params.sun_strength): a cone mean.
        f = np.clip(dirs[:, 2], 0.0, None) / self.samples
        wt = np.repeat(np.asarray(lights.rgb, dtype=np.float64), self.samples, axis=0) * f[:, None]
        keep = wt.any(axis=1)
        return self._visible(dirs[keep]) @ wt[keep]

    def estimate(self, rgb, lights, exact=None):
        """Relative RMS rendered error; ``exact`` (map_field of this map) reuses the map's part."""
        ex = self.map_field(rgb) if exact is None else exact
        den = float(np.sqrt(np.sum(ex * ex)))
        if den == 0.0:
            return 0.0
        return float(np.sqrt(np.sum((self.lights_field(lights) - ex) ** 2)) / den)
