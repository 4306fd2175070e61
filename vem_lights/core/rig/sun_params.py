"""Lights → the per-lamp values a Blender Sun takes, as flat arrays (no bpy).

Per light k (units as Blender means them):
  euler   (N, 3) XYZ Euler radians (0, θ, φ): rotates the lamp's local +Z onto the direction
          towards the light, so the Sun shines along −Z, towards the scene. θ is the polar angle
          from +Z, φ the azimuth atan2(y, x) plus the rotation offset about world Z.
  energy  (N,) W/m², the Sun's Strength: the largest channel of rgb × intensity scale × the
          cone factor (1 + cos a)/2, so that
  color   (N, 3) stays in [0, 1] with energy × color = rgb × scale × (1 + cos a)/2.
  angle   (N,) Sun angular diameter 2a in radians, from the light's solid angle, ≤ π.
Why the cone factor: Cycles gives a Sun of Strength S and half-angle a the radiance
S/(π sin² a) over its cone (S stays the irradiance at normal incidence whatever the angle). A
light is the power rgb of a region of solid angle Ω = 2π(1 − cos a); spread evenly over the cone
(radiance rgb/Ω) its irradiance at normal incidence is rgb · π sin² a/Ω = rgb (1 + cos a)/2. A
Strength of rgb would make each wide lamp 2/(1 + cos a) too bright (7 % for a 60° cone, the size
of a light among 16) and the rig brighter than the world it stands for.
  shadow  (N,) bool: cast shadows (all, or only the K strongest by luminous strength).
"""
from dataclasses import dataclass

import numpy as np

from ..lights import cone_angle

MAX_SUN_ANGLE = np.pi


@dataclass
class SunParams:
    ids: np.ndarray
    euler: np.ndarray
    energy: np.ndarray
    color: np.ndarray
    angle: np.ndarray
    shadow: np.ndarray

    def __len__(self):
        return int(self.ids.shape[0])


def direction_to_euler(directions, rotation_offset=0.0):
    """(N, 3) unit directions towards the lights → (N, 3) XYZ Euler (0, θ, φ + offset), radians."""
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    theta = np.arccos(np.clip(d[:, 2], -1.0, 1.0))
    phi = np.arctan2(d[:, 1], d[:, 0]) + float(rotation_offset)
    return np.stack([np.zeros_like(theta), theta, phi], axis=1)


def euler_to_direction(euler):
    """Inverse of direction_to_euler for (…, 3) Eulers of the form (x, θ, φ): R·(0, 0, 1) for
    R = Rz(φ)·Ry(θ)·Rx(x), i.e. the world direction of the lamp's local +Z."""
    e = np.asarray(euler, dtype=np.float64)
    x, t, p = e[..., 0], e[..., 1], e[..., 2]
    # Rx(x)·ẑ = (0, −sin x, cos x); then Ry(θ), then Rz(φ).
    v0, v1, v2 = np.zeros_like(x), -np.sin(x), np.cos(x)
    a0 = np.cos(t) * v0 + np.sin(t) * v2
    a2 = -np.sin(t) * v0 + np.cos(t) * v2
    return np.stack([np.cos(p) * a0 - np.sin(p) * v1, np.sin(p) * a0 + np.cos(p) * v1, a2], axis=-1)


def split_rgb(rgb, intensity_scale=1.0):
    """(N, 3) irradiance W/m² → (energy (N,), color (N, 3) in [0, 1]); zero lights are white,
    0 W/m²; NaN and negative channels count as 0."""
    rgb = np.asarray(rgb, dtype=np.float64).reshape(-1, 3)
    if not (rgb >= 0).all():            # also catches NaN; the common case skips the copies
        rgb = np.clip(np.nan_to_num(rgb, posinf=0.0), 0.0, None)
    elif not np.isfinite(rgb).all():
        rgb = np.nan_to_num(rgb, posinf=0.0)
    peak = np.maximum(np.maximum(rgb[:, 0], rgb[:, 1]), rgb[:, 2])   # faster than max(axis=1)
    zero = peak <= 0
    color = rgb / np.where(zero, 1.0, peak)[:, None]
    color += zero[:, None]              # a zero light (rgb 0) is white
    return peak * float(intensity_scale), color


def shadow_mask(strength, shadow_count=-1):
    """Which lamps cast shadows: all when shadow_count < 0, else the shadow_count strongest."""
    s = np.asarray(strength, dtype=np.float64)
    if shadow_count < 0 or shadow_count >= len(s):
        return np.ones(len(s), dtype=bool)
    mask = np.zeros(len(s), dtype=bool)
    if shadow_count > 0:
        mask[np.argsort(-s, kind="stable")[:shadow_count]] = True
    return mask


def sun_angle(solid_angle):
    """(…) Sun angular diameter (radians, ≤ π) of the cone of the given solid angle (sr)."""
    return np.minimum(np.nan_to_num(cone_angle(np.asarray(solid_angle, dtype=np.float64))), MAX_SUN_ANGLE)


def cone_factor(angle):
    """(1 + cos a)/2 for an angular diameter 2a: the Strength of a Sun that spreads a power of 1
    evenly over its cone (see the module docstring)."""
    return 0.5 * (1.0 + np.cos(0.5 * np.asarray(angle, dtype=np.float64)))


def sun_strength(rgb, solid_angle, intensity_scale=1.0):
    """(energy (…), color (…, 3), angle (…)) of Suns for lights of power rgb (…, 3) W/m² and
    solid angle (…) sr."""
    rgb = np.asarray(rgb, dtype=np.float64)
    angle = sun_angle(solid_angle)
    energy, color = split_rgb(rgb.reshape(-1, 3), intensity_scale)
    energy = energy * cone_factor(angle).reshape(-1)
    return energy.reshape(rgb.shape[:-1]), color.reshape(rgb.shape), angle


def sun_params(lights, intensity_scale=1.0, rotation_offset=0.0, shadow_count=-1):
    """SunParams for one frame of core.lights.Lights."""
    energy, color, angle = sun_strength(lights.rgb, lights.solid_angle, intensity_scale)
    n = len(energy)
    shadow = np.ones(n, dtype=bool) if shadow_count < 0 else shadow_mask(lights.strength, shadow_count)
    return SunParams(np.asarray(lights.ids, dtype=np.int64),
                     direction_to_euler(lights.directions, rotation_offset),
                     energy, color, angle, shadow)
