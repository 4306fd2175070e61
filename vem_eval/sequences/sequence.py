"""A test sequence: frames plus the ground truth a stability metric needs.

frames     list of (H, W, 3) float32 lat-long radiance maps, W/(m²·sr).
rotation   (T, 3, 3): the rotation R_t taking frame-0 world directions to frame t
           (a light that turns rigidly with the map has direction R_t d_0).
fps        capture rate, frames per second.
truth      per-frame arrays specific to the sequence (sun direction, gain, light count …).
"""
import functools
from dataclasses import dataclass, field

import numpy as np

from vem_lights.core import paths
from vem_lights.core.acquisition.open_source import read_image
from vem_lights.core.envmap import box_downsample


@dataclass
class Sequence:
    name: str
    frames: list
    rotation: np.ndarray
    fps: float = 25.0
    layout: str = "latlong"
    truth: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.frames)

    def map_motion_deg(self):
        """(T−1,) angle of R_{t+1} R_tᵀ, degrees: how far the map itself turns per frame."""
        r = self.rotation
        rel = np.einsum("tij,tkj->tik", r[1:], r[:-1])
        c = np.clip((np.trace(rel, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
        return np.degrees(np.arccos(c))


@functools.lru_cache(maxsize=16)
def load_base_map(name, factor=1):
    """A bundled HDRI (1024×512) with its tiny negative / non-finite pixels zeroed, optionally
    box-filtered by ``factor`` (energy-exact, envmap.box_downsample). float32 (H, W, 3),
    cached and read-only (operations return new arrays)."""
    if factor == 1:
        a = read_image(paths.bundled_hdri(name))
        a[~np.isfinite(a) | (a < 0)] = 0.0
    else:
        a = box_downsample(load_base_map(name, 1), factor)
    a.flags.writeable = False
    return a
