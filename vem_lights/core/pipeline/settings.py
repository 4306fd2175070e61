"""Settings: the one set of defaults every entry point reads.

The panel's Scene properties, the operators, every CLI verb and the Python API take their
defaults from ``Settings`` and nowhere else; operators and handlers copy the Scene's properties
into one (glTF-IO style, blender/settings.from_scene) and pass it to functions that never read
bpy properties themselves.
"""
from dataclasses import dataclass

# Bounds every entry point enforces (the panel's min/max, the CLI's argument checks): beyond
# them a bake runs for hours or a rig no longer fits the filter's id range.
LIMITS = {
    "light_count": (1, 4096),
    "cluster_budget": (0, 4096),
    "shadow_count": (-1, 4096),
    "source_fps": (0.1, 1000.0),
}


def check_limit(name, value, flag=None):
    """``value`` if it lies within LIMITS[name]; else ValueError naming the option and the range."""
    lo, hi = LIMITS[name]
    if not lo <= value <= hi:
        raise ValueError(f"{flag or name} {value}: must be {lo} … {hi}")
    return value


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
    live_loop: bool = True            # a recording used as the live probe starts again at its end
