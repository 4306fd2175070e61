"""Settings: the one set of defaults every entry point reads.

The panel's Scene properties, the operators, every CLI verb and the Python API take their
defaults from ``Settings`` and nowhere else; operators and handlers copy the Scene's properties
into one (glTF-IO style, blender/settings.from_scene) and pass it to functions that never read
bpy properties themselves.
"""
from dataclasses import dataclass


@dataclass
class Settings:
    source_kind: str = "IMAGE"
    source_path: str = ""
    source_fps: float = 25.0
    projection: str = "latlong"
    calibration: str = "NONE"         # camera preset name in presets/cameras/, or NONE
    light_count: int = 64
    light_count_mode: str = "FIXED"   # FIXED | AUTO (adaptive N, up to light_count) | BUDGET
    fps_budget: float = 25.0          # BUDGET: frames per second the sampling must keep
    warp: str = "hds"
    fir_preset: str = "NONE"
    cluster_budget: int = 0
    sun_extraction: bool = False      # compact bright sources get their own lights (tracked estimator)
    cell_pixels_per_light: int = 64   # tracked cells on a block level with ≥ this many pixels a light; 0 = every pixel
    intensity_scale: float = 1.0
    rotation_offset: float = 0.0
    shadow_count: int = -1
    frame_mapping: str = "nearest"
    time_offset: float = 0.0
    compensate_delay: bool = True
    bake_blend_path: str = ""
    bake_resume: bool = True
    interpolation: str = "LINEAR"
    frame_start: int = 1
