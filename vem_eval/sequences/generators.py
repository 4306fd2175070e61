"""Sequence generators from the bundled HDRIs. Each returns a Sequence whose
frames are (128, 256, 3) float32 lat-long maps by default (``factor`` 4 of the 1024×512
originals). Operations run at twice the output resolution and the result is box-filtered
by 2 (energy-exact), so sub-pixel motion blurs a frame by at most half an output pixel.
"""
import numpy as np

from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles, uv_to_direction
from . import map_ops
from .sequence import Sequence, load_base_map

DEFAULT_FACTOR = 4   # 1024×512 → 256×128


def _work(name, factor):
    """The base map at the working resolution (twice the output's when factor ≥ 2)."""
    return load_base_map(name, factor // 2 if factor >= 2 else 1)


def _down(m, factor):
    """Working resolution → output resolution."""
    return map_ops.downsample(m, 2 if factor >= 2 else 1)


def camera_pan(name="sunset", frames=48, deg_per_frame=0.7, start_deg=None, factor=DEFAULT_FACTOR):
    """The map turning about +Z by deg_per_frame per frame (a camera pan). start_deg defaults to
    putting the map's brightest pixel deg_per_frame·frames/2 before φ = 0, so it crosses the
    φ = 0 / u = 0.5 … and, for the lat-long seam, see ``truth['brightest_phi_deg']``."""
    base = _work(name, factor)
    lum = base.astype(np.float64) @ LUMINANCE_REC709
    r, c = np.unravel_index(np.argmax(lum), lum.shape)
    phi0 = np.degrees(2 * np.pi * (0.5 - (c + 0.5) / base.shape[1]))
    if start_deg is None:   # brightest pixel sweeps across the seam φ = ±180° mid-shot
        start_deg = 180.0 - phi0 - deg_per_frame * frames / 2.0
    out, rots, phis = [], [], []
    for t in range(frames):
        a = start_deg + deg_per_frame * t
        out.append(_down(map_ops.rotate_azimuth(base, a), factor))
        rots.append(map_ops.rotation_z(a))
        phis.append((phi0 + a + 180.0) % 360.0 - 180.0)
    return Sequence(f"pan-{name}", out, np.array(rots), truth={"brightest_phi_deg": np.array(phis),
                                                               "deg_per_frame": deg_per_frame})


def camera_shake(name="courtyard", frames=48, amplitude_deg=0.5, seed=0, factor=DEFAULT_FACTOR):
    """Hand-held shake: a smooth random rotation (about all three axes) of amplitude_deg."""
    base = _work(name, factor)
    rng = np.random.default_rng(seed)
    t = np.arange(frames)
    angles = np.zeros((frames, 3))
    for k in range(3):   # two incommensurate sinusoids per axis
        f = rng.uniform(0.5, 3.0, 2)
        p = rng.uniform(0, 2 * np.pi, 2)
        angles[:, k] = amplitude_deg * 0.5 * (np.sin(2 * np.pi * f[0] * t / 25 + p[0]) +
                                               np.sin(2 * np.pi * f[1] * t / 25 + p[1]))
    out, rots = [], []
    for a in angles:
        rx, ry, rz = np.radians(a)
        cx, sx, cy, sy = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry)
        r = map_ops.rotation_z(np.degrees(rz)) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]) \
            @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        out.append(_down(map_ops.rotate_general(base, r), factor))
        rots.append(r)
    return Sequence(f"shake-{name}", out, np.array(rots), truth={"angles_deg": angles})


def setting_sun(name="courtyard", frames=48, start_elevation_deg=12.0, end_elevation_deg=-1.0,
                azimuth_deg=40.0, sun_irradiance=60.0, sun_radius_deg=0.27, clip_luminance=None,
                factor=DEFAULT_FACTOR):
    """A real map with its own sun clipped (pixels above clip_luminance, default 20× the map's
    median luminance … capped by its 99.5th percentile) and a sun of sun_irradiance W/m²
    (white) setting linearly from start to end elevation along azimuth_deg. truth: sun
    direction (T, 3) and irradiance (T,), zero once below the horizon (−radius)."""
    base = _work(name, factor)
    lum = base.astype(np.float64) @ LUMINANCE_REC709
    if clip_luminance is None:
        clip_luminance = min(20.0 * float(np.median(lum)), float(np.percentile(lum, 99.5)))
    sky = map_ops.clip_luminance(base, clip_luminance)
    out, dirs, power = [], [], []
    for t in range(frames):
        el = start_elevation_deg + (end_elevation_deg - start_elevation_deg) * t / max(frames - 1, 1)
        e, a = np.radians(el), np.radians(azimuth_deg)
        d = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        # The ground swallows the sun as it sets (a hard horizon, no atmosphere).
        p = sun_irradiance if el > -sun_radius_deg else 0.0
        m = map_ops.add_disc(sky, d, sun_radius_deg, [p, p, p]) if p > 0 else sky
        out.append(_down(m, factor))
        dirs.append(d)
        power.append(p)
    return Sequence(f"sunset-{name}", out, np.repeat(np.eye(3)[None], frames, 0),
                    truth={"sun_direction": np.array(dirs), "sun_irradiance": np.array(power),
                           "clip_luminance": clip_luminance})


def flicker_gain(frames, fps=25.0, flicker_hz=100.0, depth=0.3, exposure_s=1.0 / 1000,
                 phase=0.3, jitter_s=0.0, seed=0):
    """Per-frame gain of a lamp whose output is 1 + depth·cos(2π f t + phase), integrated over
    each frame's exposure window starting at k/fps (+ optional timing jitter). The aliased
    frequency is |f − round(f/fps)·fps|: 100 Hz at 25 fps aliases to 0 Hz (every frame sees the
    same phase), at 30 fps to 10 Hz, at 24 fps to 4 Hz."""
    rng = np.random.default_rng(seed)
    t0 = np.arange(frames) / fps + (rng.normal(0, jitter_s, frames) if jitter_s > 0 else 0.0)
    w = 2 * np.pi * flicker_hz
    # Mean of cos over [t0, t0 + T] in closed form.
    mean_cos = (np.sin(w * (t0 + exposure_s) + phase) - np.sin(w * t0 + phase)) / (w * exposure_s)
    return 1.0 + depth * mean_cos


def fluorescent_flicker(name="interior", frames=64, fps=25.0, flicker_hz=100.0, depth=0.3,
                        exposure_s=1.0 / 1000, jitter_s=0.0, seed=0, factor=DEFAULT_FACTOR):
    """Every light of an interior map modulated by flicker_gain (fluorescent tubes on mains),
    captured at fps. truth: gain (T,) and the aliased frequency (Hz)."""
    base = _down(_work(name, factor), factor)
    g = flicker_gain(frames, fps, flicker_hz, depth, exposure_s, jitter_s=jitter_s, seed=seed)
    alias = abs(flicker_hz - round(flicker_hz / fps) * fps)
    return Sequence(f"flicker-{name}-{fps:g}fps", [(base * gi).astype(np.float32) for gi in g],
                    np.repeat(np.eye(3)[None], frames, 0), fps=fps,
                    truth={"gain": g, "alias_hz": alias, "flicker_hz": flicker_hz})


def light_switched_on(name="interior", frames=32, on_frame=10, direction=(0.3, -0.5, 0.8),
                      radius_deg=4.0, irradiance=None, factor=DEFAULT_FACTOR):
    """A compact area light (disc of radius_deg) switched on at on_frame; its irradiance
    defaults to the map's own total luminous irradiance (so it doubles the light).
    truth: on (T,) bool, its direction and irradiance."""
    base = _work(name, factor)
    if irradiance is None:
        om = pixel_solid_angles("latlong", base.shape[1], base.shape[0])
        irradiance = float(((base.astype(np.float64) @ LUMINANCE_REC709) * om[:, None]).sum())
    lit = _down(map_ops.add_disc(base, direction, radius_deg, [irradiance] * 3), factor)
    dark = _down(base, factor)
    on = np.arange(frames) >= on_frame
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    return Sequence(f"switch-on-{name}", [lit if o else dark for o in on],
                    np.repeat(np.eye(3)[None], frames, 0),
                    truth={"on": on, "direction": d, "irradiance": irradiance, "on_frame": on_frame})


def changing_light_count(name="sunset", frames=40, schedule=((0, 64), (12, 65), (20, 48), (30, 96)),
                         deg_per_frame=0.0, factor=DEFAULT_FACTOR):
    """A map (static unless deg_per_frame ≠ 0) with a light-count schedule: truth['n'] (T,)
    holds N per frame, from (first_frame, N) steps."""
    seq = camera_pan(name, frames, deg_per_frame, 0.0, factor) if deg_per_frame else None
    if seq is None:
        m = _down(_work(name, factor), factor)
        seq = Sequence(f"n-change-{name}", [m] * frames, np.repeat(np.eye(3)[None], frames, 0))
    n = np.zeros(frames, dtype=np.int64)
    for start, count in schedule:
        n[start:] = count
    seq.name = f"n-change-{name}"
    seq.truth["n"] = n
    return seq


__all__ = ["camera_pan", "camera_shake", "setting_sun", "flicker_gain", "fluorescent_flicker",
           "light_switched_on", "changing_light_count", "uv_to_direction"]
