"""The main job's sequence and what is known about it exactly.

A bundled HDRI with its own sun clipped and a white sun setting across it (sequences.setting_sun),
turned by a camera pan of ``pan_deg_per_frame`` about +Z, times the per-frame gain of 100 Hz
fluorescent light captured at ``fps`` with 1 ms timing jitter (sequences.flicker_gain). The gain
is an artefact of the capture — the light in the room is steady — so the truth the lights are
scored against is the steady map: frame t without its gain (at the gain's mean level).
"""
from dataclasses import dataclass

import numpy as np

from vem_lights.core.lights import Lights

from ..sequences import generators, map_ops


@dataclass
class DemoSequence:
    maps: list               # (H, W, 3) float32 captured frames, W/(m²·sr)
    gain: np.ndarray         # (T,) capture gain of each frame
    rotation: np.ndarray     # (T, 3, 3) frame-0 directions → frame t (the pan)
    sun_direction: np.ndarray   # (T, 3) in frame t's world
    sun_irradiance: np.ndarray  # (T,) W/m² at normal incidence, 0 once set
    sun_radius_deg: float
    sky: np.ndarray          # the frame-0 map without its sun and without gain
    fps: float
    name: str

    def __len__(self):
        return len(self.maps)

    def steady_scale(self):
        """(T,) factor that takes a frame's capture to the steady light: mean gain / gain."""
        return float(np.mean(self.gain)) / self.gain


def make(hdri="courtyard", frames=75, fps=25.0, pan_deg_per_frame=0.6, seed=0, sun_radius_deg=0.27):
    """The main job's sequence (module docstring)."""
    sun = generators.setting_sun(hdri, frames=frames, start_elevation_deg=14.0, end_elevation_deg=-1.0,
                                 sun_radius_deg=sun_radius_deg)
    sky = generators.setting_sun(hdri, frames=1, sun_irradiance=0.0).frames[0]
    gain = generators.flicker_gain(frames, fps, 100.0, depth=0.3, jitter_s=1e-3, seed=seed)
    rot = np.array([map_ops.rotation_z(pan_deg_per_frame * t) for t in range(frames)])
    maps = [np.ascontiguousarray(map_ops.rotate_azimuth(m, pan_deg_per_frame * t) * g, dtype=np.float32)
            for t, (m, g) in enumerate(zip(sun.frames, gain))]
    dirs = np.einsum("tij,tj->ti", rot, sun.truth["sun_direction"])
    return DemoSequence(maps, np.asarray(gain, float), rot, dirs, np.asarray(sun.truth["sun_irradiance"], float),
                        sun_radius_deg, np.asarray(sky, np.float32), float(fps),
                        f"pan {pan_deg_per_frame:g}°/frame + setting sun + 100 Hz flicker at {fps:g} fps: {hdri}")


def floor_stream(seq, static_lights, n):
    """The floor: lights no temporal method could beat on this sequence — the static answer of
    the estimator on the sun-free sky at the steady level (``static_lights(map, n − 1)``), turned
    rigidly with the pan, plus the sun exactly as the truth has it (one light). Per frame, a
    Lights in that frame's world."""
    level = float(np.mean(seq.gain))
    base = static_lights(np.ascontiguousarray(seq.sky * np.float32(level)), max(int(n) - 1, 1))
    sun_sa = 2.0 * np.pi * (1.0 - np.cos(np.radians(seq.sun_radius_deg)))
    out = []
    for r, d, p in zip(seq.rotation, seq.sun_direction, seq.sun_irradiance):
        dirs, rgb, sa, ids = base.directions @ r.T, base.rgb, base.solid_angle, base.ids
        if p > 0:
            dirs = np.vstack([dirs, d])
            rgb = np.vstack([rgb, np.full((1, 3), p * level)])
            sa = np.append(sa, sun_sa)
            ids = np.append(ids, -1)
        out.append(Lights(ids, dirs, rgb, sa))
    return out
