"""Settings: the one set of defaults every entry point reads.

The panel's Scene properties, the operators, every CLI verb, live mode and the Python API take
their defaults from ``Settings`` and nowhere else (``DEFAULTS``); operators and handlers copy the
Scene's properties into one (glTF-IO style, blender/settings.from_scene) and pass it to functions
that never read bpy properties themselves; the CLI's option defaults are these fields.

The default is the configuration measured most stable *and* accurate on the stability suite
(docs/benchmarks/stability.md): tracked cells with compact sources (each bright source its own
lights), the HDS warp, and the FIR designed for the source's frame rate. Other configurations
stay selectable by name (``CONFIGURATIONS``, ``configured``), the paper's among them.
"""
import math
from dataclasses import dataclass, fields, replace

# Frame rates the shipped FIR presets are designed for (presets/fir/fir_<r>fps.json).
FIR_RATES = (24, 25, 30, 50, 60)

# Bounds every entry point enforces (the panel's min/max, the CLI's argument checks): beyond
# them a bake runs for hours or a rig no longer fits the filter's id range.
LIMITS = {
    # What every configuration samples: the pipeline's 4096 light ids, less the 32 the tracked
    # estimator keeps for source lights, less one (TemporalSampler.step).
    "light_count": (1, 4063),
    "cluster_budget": (0, 4096),
    "shadow_count": (-1, 4096),
    "eevee_shadow_count": (0, 4096),
    "source_fps": (0.1, 1000.0),
    "scene_fps": (1.0, 1000.0),          # Blender keeps a scene's rate as an integer ≥ 1 over a base
    "intensity_scale": (0.0, math.inf),  # the panel's minimum; a negative Strength is no light
}


def check_limit(name, value, flag=None):
    """``value`` if it lies within LIMITS[name]; else ValueError naming the option and the range."""
    lo, hi = LIMITS[name]
    if not lo <= value <= hi:     # NaN fails this too
        raise ValueError(f"{flag or name} {value}: must be " + (f"{lo} … {hi}" if hi < math.inf else
                                                                 f"a finite number ≥ {lo}"))
    if not math.isfinite(value):
        raise ValueError(f"{flag or name} {value}: must be a finite number")
    return value


@dataclass
class Settings:
    # --- source ------------------------------------------------------------------------------
    source_kind: str = "IMAGE"        # IMAGE | SEQUENCE | RIG | LIVE
    source_path: str = ""
    source_fps: float = 25.0          # frames per second of the recording / probe
    projection: str = "latlong"       # latlong | polar_hemi
    calibration: str = "NONE"         # camera preset name in presets/cameras/, or NONE
    # --- lights ------------------------------------------------------------------------------
    light_count: int = 64
    light_count_mode: str = "FIXED"   # FIXED | AUTO (adaptive N, up to light_count) | BUDGET
    fps_budget: float = 25.0          # BUDGET: frames per second the sampling must keep
    error_target_pct: float = 1.0     # AUTO: rendered error (% RMS) the count keeps under: 1 % is
                                      # about the eye's threshold for smooth luminance differences
    estimator: str = "tracked"        # tracked (stateful cells) | cell (stateless) | paper (equal power)
    warp: str = "hds"                 # hds (Havran et al.) | standard (marginal/conditional)
    fir_preset: str = "AUTO"          # AUTO: the FIR for source_fps; NONE: off; or a presets/fir name
    cluster_budget: int = 0           # paper 4.3 clustering to at most Q lights; 0: off
    sun_extraction: bool = True       # compact bright sources get their own lights (tracked)
    block_pixels_per_light: int = 1024  # tracked cells on f × f blocks of the map keeping ≥ this many
                                        # blocks per light (0: every pixel; 1024×512 at N = 64: 2 × 2);
                                        # sources stay per pixel. Stability suite at 1024×512 within
                                        # 0.6 % of every pixel (docs/benchmarks/frame_cost.md)
    # --- lamps -------------------------------------------------------------------------------
    intensity_scale: float = 1.0
    rotation_offset: float = 0.0
    shadow_count: int = -1            # only the K strongest lamps cast shadows; -1: all (EEVEE: below)
    eevee_shadow_count: int = 16      # with shadow_count -1 under EEVEE: the K strongest (its shadow
                                      # buffer fills with dozens of shadowed suns; benchmarks/bench_eevee_shadows.py)
    world_reflections: bool = False   # the world lights glossy rays only, the lamps the rest
    world_map: bool = True            # live and bakes: the world shows the map the lamps describe
                                      # (camera rays; glossy too with world_reflections; never diffuse)
    world_map_remapped: bool = True   # bakes of camera-calibrated or polar recordings write the maps the
                                      # world shows (half EXR beside the .blend: ~0.5 MB a frame at the
                                      # sampler's 512×256, ~2 MB at 1024×512; core/pipeline/world_cache.py)
    # --- playback / bake ---------------------------------------------------------------------
    frame_mapping: str = "nearest"    # nearest | hold | linear
    time_offset: float = 0.0
    compensate_delay: bool = True
    bake_blend_path: str = ""
    bake_resume: bool = True
    interpolation: str = "LINEAR"     # LINEAR | CONSTANT
    frame_start: int = 1
    live_loop: bool = True            # a recording used as the live probe starts again at its end
    # --- render farm (vem_lights/farm) -------------------------------------------------------
    farm_address: str = ""            # tcp://HOST:8786 (Dask scheduler), http://HOST:8080 (Flamenco); "": none
    farm_chunk: int = 10              # frames per chunk: one .blend load per chunk
    farm_samples: int = 16            # Cycles samples of a farm render
    farm_output: str = "//frames/"    # output folder (blend-relative in the add-on)

    def shadow_lamps(self, engine):
        """The shadow budget in effect for a render engine: Shadow Lamps when set (≥ 0); −1 is
        every lamp, except under EEVEE, where it is the eevee_shadow_count strongest."""
        if self.shadow_count < 0 and str(engine).startswith("BLENDER_EEVEE"):
            return int(self.eevee_shadow_count)
        return int(self.shadow_count)

    def filter_name(self):
        """The temporal filter preset these settings run (None: unfiltered). AUTO picks the FIR
        designed for the nearest shipped frame rate, so 30 fps footage is not filtered with a
        25 fps design."""
        name = self.fir_preset or "NONE"
        if name == "NONE":
            return None
        if name == "AUTO":
            r = min(FIR_RATES, key=lambda x: abs(x - float(self.source_fps)))
            return f"fir_{r}fps"
        return name


DEFAULTS = Settings()

# Named configurations: what differs from the defaults. The paper's is Havran et al.'s system
# (equal-power lights from the fixed sequence, its 9-tap FIR, no source lights).
CONFIGURATIONS = {
    "default": {},
    "paper": {"estimator": "paper", "fir_preset": "paper", "sun_extraction": False},
    "cell": {"estimator": "cell", "sun_extraction": False},
    "unfiltered": {"fir_preset": "NONE"},
}


def configured(name="default", **overrides):
    """Settings of a named configuration with ``overrides`` on top; a clear error for an unknown
    name or field."""
    if name not in CONFIGURATIONS:
        raise ValueError(f"unknown configuration {name!r}; available: {', '.join(CONFIGURATIONS)}")
    known = {f.name for f in fields(Settings)}
    bad = sorted(set(overrides) - known)
    if bad:
        raise ValueError(f"unknown setting(s) {', '.join(bad)}")
    return replace(DEFAULTS, **{**CONFIGURATIONS[name], **overrides})
