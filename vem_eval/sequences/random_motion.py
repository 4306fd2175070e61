"""Seeded random sequences for the stability suite: what a hand-held or rigged probe does to a
map that no one tuned on. Every frame is resampled from one base map at the output resolution
(256×128 by default) with the interpolation a camera pipeline or a compositor applies, bilinear
or bicubic, so a compact source's peak pixel changes from frame to frame by up to 2× while its
energy does not. Each Sequence carries its rotation R_t (frame-0 directions → frame t), the
per-frame exposure gain and what its floor needs (``truth``).

Kinds (``random_sequence(kind, map_name, seed)``):
  pan        rotation about a random axis (azimuth, tilt or roll alike) at a fractional rate of
             0.1 … 3 output pixels per frame
  shake      smooth random 3-axis rotation (two incommensurate sines per axis, 0.3 … 1.5 px)
  exposure   a slow pan with the exposure stepping by ×2^±k (k ∈ {0.5, 1}) twice in the shot
  noise      a slow pan with sensor noise (noise())
  sunset     the map's own bright pixels clipped, a 0.27° sun setting through the horizon
  switch     a compact lamp switched on and off again
  n_change   a slow pan while N changes twice (truth['n'])
"""
import cv2
import numpy as np

from vem_lights.core.envmap import LUMINANCE_REC709, direction_to_uv, pixel_directions, pixel_solid_angles
from . import map_ops
from .sequence import Sequence, load_base_map

KINDS = ("pan", "shake", "exposure", "noise", "sunset", "switch", "n_change")
INTERPOLATIONS = {"bilinear": cv2.INTER_LINEAR, "bicubic": cv2.INTER_CUBIC}
PAD = 4


def rotation_axis_angle(axis, deg):
    """3×3 rotation by ``deg`` about unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    a = np.radians(deg)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * (kx @ kx)


def _padded(rgb):
    """The map with PAD pixels on every side: columns wrap in azimuth, rows continue over the
    pole (the row above row 0 is row 0 half a turn away), so interpolation near the edges reads
    the right neighbours."""
    h, w = rgb.shape[:2]
    wide = np.concatenate([rgb[:, -PAD:], rgb, rgb[:, :PAD]], axis=1)
    top = np.roll(wide[:PAD][::-1], w // 2, axis=1)
    bottom = np.roll(wide[-PAD:][::-1], w // 2, axis=1)
    return np.ascontiguousarray(np.concatenate([top, wide, bottom], axis=0), np.float32)


class Resampler:
    """frame(R) = base(Rᵀ ω) at every pixel centre ω, interpolated with cv2.remap (the
    interpolation a camera or compositor applies), then box-filtered by ``reduce`` (energy
    exact: a sensor's pixels integrate). Negative lobes of bicubic are clipped at 0 (a radiance
    map holds no negative light). Why reduce: point-sampling a lat-long map turned off its
    rows changes a sub-pixel source's energy by the ratio of the rows' solid angles (a lamp
    near a pole doubles or halves), which no camera does; at 4× the output resolution that
    error is a sixteenth as large, while the output's peak pixels still change by up to 2× as
    a source slides across them. Azimuth turns keep every row and are exact at reduce 1.
    The grid must also be finer than the base: the interpolant of a lamp a few base pixels
    wide, read once per base pixel along rows the turn has bent, sums to its energy only
    roughly (interior at 256×128 from the 1024×512 base, a 4× grid: 1–2 % a frame, an
    irradiance flicker of 3.7 % in the map itself; 2 samples a base pixel: ≤ 0.3 %), so
    random_sequence reads every base pixel at least twice each way."""

    def __init__(self, base, interpolation="bilinear", reduce=1, size=None):
        self.reduce = int(reduce)
        self.base = np.asarray(base, np.float32)
        self.h, self.w = self.base.shape[:2]
        # The sample grid is reduce × the output (default: the base's own size / reduce): a
        # base smaller than the grid is read between its pixels by the same interpolation, so
        # an output as large as the base is still integrated over reduce² samples a pixel.
        ow, oh = (self.w // self.reduce, self.h // self.reduce) if size is None else map(int, size)
        self.pad = _padded(self.base)
        self.pix = pixel_directions("latlong", ow * self.reduce, oh * self.reduce).astype(np.float32)
        self.flag = INTERPOLATIONS[interpolation]

    def frame(self, r):
        q = self.pix @ np.asarray(r, np.float32)     # Rᵀ ω for row vectors (float32: speed)
        u = np.float32(0.5) - np.arctan2(q[..., 1], q[..., 0]) * np.float32(1.0 / (2.0 * np.pi))
        u -= np.floor(u)
        f = np.arccos(np.clip(q[..., 2], -1.0, 1.0)) * np.float32(1.0 / np.pi)
        x = u * np.float32(self.w) + np.float32(PAD - 0.5)
        y = f * np.float32(self.h) + np.float32(PAD - 0.5)
        out = cv2.remap(self.pad, x, y, self.flag, borderMode=cv2.BORDER_REPLICATE)
        return map_ops.downsample(np.clip(out, 0.0, None).astype(np.float32), self.reduce)


def noise(rgb, rng, photon=0.02, floor=0.005):
    """Sensor noise of a bracketed HDR capture: Gaussian with variance photon²·s·L + (floor·s)²
    per channel, s the map's median luminance, L the pixel's value: 2 % relative at the median
    level (photon noise), falling as 1/√L above it, and a read-noise floor of 0.5 % of the
    median in the dark. Clipped at 0."""
    s = max(float(np.median(rgb.astype(np.float64) @ LUMINANCE_REC709)), 1e-12)
    sigma = np.sqrt(photon ** 2 * s * np.clip(rgb, 0, None) + (floor * s) ** 2)
    return np.clip(rgb + sigma * rng.standard_normal(rgb.shape), 0.0, None).astype(np.float32)


def _base(name, factor):
    return load_base_map(name, factor)


def _random_axis(rng):
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


def _pan_rotations(rng, frames, px_per_frame, w, axis=None):
    axis = _random_axis(rng) if axis is None else axis
    deg = px_per_frame * 360.0 / w
    start = rng.uniform(0, 360)
    return np.array([rotation_axis_angle(axis, start + deg * t) for t in range(frames)]), axis, deg


def random_sequence(kind, name, seed, frames=32, factor=4, interpolation=None, n=64, oversample=4,
                    axis=None, px_per_frame=None):
    """One seeded sequence of ``kind`` (KINDS) on bundled map ``name``, 1024/factor wide;
    interpolation None picks bilinear or bicubic from the seed; the turn is interpolated at
    ``oversample`` × the output resolution and at least twice the base's (Resampler); ``axis`` / ``px_per_frame`` fix the
    pan's axis and rate instead of drawing them. Output 1024/factor × 512/factor at any
    factor: where the base is no larger than the grid, the grid reads it between pixels. truth: 'kind', 'seed', 'interpolation',
    'gain' (T,) exposure gain, 'px_per_frame', and per kind what its floor needs."""
    if kind not in KINDS:
        raise ValueError(f"sequence kind must be one of {KINDS}, got {kind!r}")
    rng = np.random.default_rng(seed)
    interpolation = interpolation or ("bilinear", "bicubic")[int(rng.integers(2))]
    over = max(int(oversample), 1)
    base = _base(name, max(factor // over, 1))
    full = _base(name, 1).shape
    h, w = full[0] // factor, full[1] // factor
    over = max(over, -(-2 * base.shape[1] // w))      # ≥ 2 samples a base pixel (Resampler)
    truth = {"kind": kind, "seed": seed, "interpolation": interpolation, "map": name,
             "gain": np.ones(frames)}
    rate = float(rng.uniform(0.1, 3.0)) if kind == "pan" else float(rng.uniform(0.1, 0.6))
    rate = rate if px_per_frame is None else float(px_per_frame)
    if kind == "shake":
        t = np.arange(frames)
        amp = rng.uniform(0.3, 1.5) * 360.0 / w
        ang = np.zeros((frames, 3))
        for k in range(3):
            fq, ph = rng.uniform(0.5, 3.0, 2), rng.uniform(0, 2 * np.pi, 2)
            ang[:, k] = 0.5 * amp * (np.sin(2 * np.pi * fq[0] * t / 25 + ph[0]) + np.sin(2 * np.pi * fq[1] * t / 25 + ph[1]))
        rots = np.array([rotation_axis_angle((1, 0, 0), a[0]) @ rotation_axis_angle((0, 1, 0), a[1])
                         @ rotation_axis_angle((0, 0, 1), a[2]) for a in ang])
        truth["amplitude_deg"] = amp
    else:
        rots, axis, _ = _pan_rotations(rng, frames, rate, w, axis)
        truth["axis"] = axis
    truth["px_per_frame"] = rate if kind != "shake" else 0.0
    scene = base
    if kind == "sunset":
        lum = base.astype(np.float64) @ LUMINANCE_REC709
        scene = map_ops.clip_luminance(base, min(20.0 * float(np.median(lum)), float(np.percentile(lum, 99.5))))
        rots = np.repeat(np.eye(3)[None], frames, 0)
        truth["px_per_frame"] = 0.0
    res = Resampler(scene, interpolation, over, (w, h))
    out = [res.frame(r) for r in rots]
    if kind == "sunset":
        az = np.radians(rng.uniform(0, 360))
        e0, e1 = rng.uniform(4.0, 12.0), rng.uniform(-2.0, -0.5)
        power = float(rng.uniform(20.0, 100.0))
        dirs, pw = [], []
        for t in range(frames):
            el = np.radians(e0 + (e1 - e0) * t / max(frames - 1, 1))
            d = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
            p = power if np.degrees(el) > -0.27 else 0.0
            out[t] = _add_sun(out[t], d, p, rng_sub=t)
            dirs.append(d)
            pw.append(p)
        truth.update(sun_direction=np.array(dirs), sun_irradiance=np.array(pw), sky=res.frame(np.eye(3)))
    elif kind == "switch":
        d = _random_axis(rng)
        d[2] = abs(d[2])
        d /= np.linalg.norm(d)
        om = pixel_solid_angles("latlong", base.shape[1], base.shape[0])
        total = float(((base.astype(np.float64) @ LUMINANCE_REC709) * om[:, None]).sum())
        p = total * float(rng.uniform(0.3, 1.5))
        on = np.zeros(frames, bool)
        # On for at least a third of the shot (a lamp a person switches, not a flicker).
        span = max(frames // 3, 6)
        a = int(rng.integers(frames // 6, max(frames - span - frames // 6, frames // 6 + 1)))
        b = int(rng.integers(a + span, frames + 1))
        on[a:b] = True
        lamp = map_ops.add_disc(np.zeros_like(base), d, float(rng.uniform(1.0, 4.0)), [p] * 3)
        lamp_r = [Resampler(lamp, interpolation, over, (w, h)).frame(r) for r in rots]
        out = [o + lr if k else o for o, lr, k in zip(out, lamp_r, on)]
        # The lamp's energy as the frames hold it, not the p asked of add_disc: the disc's
        # pixel-centre raster differs from its cap by a few %, and the resampled cap shows
        # that difference (studio at 1024×512: +3 %), a step the floor must not take.
        om_out = pixel_solid_angles("latlong", w, h)[:, None]
        held = float(np.mean([((lr.astype(np.float64) @ LUMINANCE_REC709) * om_out).sum() for lr in lamp_r]))
        truth.update(on=on, lamp_direction=d, lamp_irradiance=held, lamp_requested_irradiance=p)
    elif kind == "exposure":
        g = np.ones(frames)
        for start in sorted(rng.choice(np.arange(4, frames - 4), 2, replace=False)):
            g[start:] *= 2.0 ** (rng.choice([-1, 1]) * rng.choice([0.5, 1.0]))
        out = [(o * gi).astype(np.float32) for o, gi in zip(out, g)]
        truth["gain"] = g
    elif kind == "noise":
        out = [noise(o, rng) for o in out]
    elif kind == "n_change":
        ns = np.full(frames, int(n))
        a, b = sorted(rng.choice(np.arange(3, frames - 3), 2, replace=False))
        ns[a:] = max(8, int(round(n * rng.uniform(0.6, 0.9))))
        ns[b:] = int(round(n * rng.uniform(1.1, 1.6)))
        truth["n"] = ns
    seq = Sequence(f"{kind}-{name}-{interpolation}-s{seed}", out, rots, truth=truth)
    return seq


def _add_sun(rgb, d, p, rng_sub=0):
    """A 0.27° sun of p W/m² (white) added to a frame, spread bilinearly over the four pixels
    around its direction (what a resampled capture of a sub-pixel sun looks like)."""
    if p <= 0:
        return rgb
    h, w = rgb.shape[:2]
    u, f = direction_to_uv(d)
    x, y = u * w - 0.5, f * h - 0.5
    x0, y0 = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - x0, y - y0
    om = pixel_solid_angles("latlong", w, h)
    out = rgb.astype(np.float64)
    for dy, wy in ((0, 1 - fy), (1, fy)):
        for dx, wx in ((0, 1 - fx), (1, fx)):
            r = min(max(y0 + dy, 0), h - 1)
            out[r, (x0 + dx) % w] += p * wx * wy / om[r]
    return out.astype(np.float32)


def seeds(count, base_seed=0):
    """``count`` independent seeds (SeedSequence spawn) from base_seed."""
    return [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(base_seed).spawn(count)]
