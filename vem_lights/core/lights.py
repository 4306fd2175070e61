"""A set of directional lights for one frame, in the units a Blender Sun lamp uses.

ids          (N,) int64: index in the fixed progressive point sequence (the light's identity).
directions   (N, 3) float64: unit vectors *towards* the light, Blender world frame (Z up).
rgb          (N, 3) float64: irradiance at normal incidence, W/m² per channel (Sun Strength
             × colour: strength = luminance of rgb, colour = rgb / strength).
solid_angle  (N,) float64: solid angle of the map region the light stands for, sr.
black        True when the frame carried no light (all powers are zero, never NaN).
"""
from dataclasses import dataclass, field

import numpy as np

from .envmap import LUMINANCE_REC709


def cone_angle(solid_angle):
    """Angular diameter (radians) of the cone whose solid angle is ``solid_angle`` (sr, any
    shape): Ω = 2π(1 − cos α), diameter 2α — what a Blender Sun's ``angle`` means."""
    cos_a = np.clip(1.0 - np.asarray(solid_angle) / (2.0 * np.pi), -1.0, 1.0)
    return 2.0 * np.arccos(cos_a)


@dataclass
class Lights:
    ids: np.ndarray
    directions: np.ndarray
    rgb: np.ndarray
    solid_angle: np.ndarray
    black: bool = False
    meta: dict = field(default_factory=dict)

    def __len__(self):
        return int(self.ids.shape[0])

    @property
    def strength(self):
        """Luminance of each light's irradiance, W/m² (a Sun lamp's Strength)."""
        return self.rgb @ LUMINANCE_REC709

    @property
    def colour(self):
        """RGB colour with luminance 1 (white for a zero-power light)."""
        s = self.strength
        out = np.ones_like(self.rgb)
        nz = s > 0
        out[nz] = self.rgb[nz] / s[nz, None]
        return out

    @property
    def angle(self):
        """Angular diameter (radians) of each light's cone (cone_angle of its solid angle)."""
        return cone_angle(self.solid_angle)

    def irradiance(self, normals):
        """RGB irradiance (W/m²) on surfaces with the given (M, 3) unit normals, unshadowed."""
        cos = np.clip(np.asarray(normals) @ self.directions.T, 0.0, None)
        return cos @ self.rgb
