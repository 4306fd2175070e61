"""A plain copy of the Scene's VEM Lights settings (glTF-IO style): operators, handlers and the
command line build one and pass it to functions that never read bpy properties themselves."""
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
    farm_address: str = ""            # Dask scheduler (tcp://HOST:8786) or Flamenco manager (http://…)
    farm_chunk: int = 10              # frames per farm chunk (one .blend load each)
    farm_samples: int = 16            # Cycles samples of a farm render
    farm_output: str = "//frames/"    # farm render output folder (blend-relative in the add-on)


def from_scene(scene):
    import bpy

    p = scene.vem_lights
    s = Settings()
    for name in Settings.__dataclass_fields__:
        if hasattr(p, name):
            setattr(s, name, getattr(p, name))
    s.source_path = bpy.path.abspath(s.source_path) if s.source_path else ""
    s.bake_blend_path = bpy.path.abspath(s.bake_blend_path) if s.bake_blend_path else ""
    return s


def scene_fps(scene):
    r = scene.render
    return r.fps / (r.fps_base or 1.0)


def make_pipeline(s):
    """The light pipeline for a recording/rig source (core/pipeline.py), from Settings."""
    from ..core import pipeline

    if s.source_kind == "RIG" or s.source_path.lower().endswith(".json"):
        return pipeline.RigPipeline(s.source_path)
    temporal = make_temporal(s)
    src = make_source(s)
    return pipeline.SampledPipeline(src, s.light_count, layout=s.projection, warp=s.warp,
                                    sanitize=True, temporal=temporal)


def make_source(s):
    """A sequence source for the settings: core/acquisition's sources (EXR parts/layers,
    numbered sequences with gaps, video files, pixel repair) when present, else plain files;
    camera images go through the chosen calibration preset into the sampler's map."""
    from ..core import pipeline

    try:
        from ..core.acquisition.open_source import open_source
    except ImportError:
        open_source = None
    if open_source is not None and s.source_kind != "IMAGE":   # one still image: a plain file
        src = pipeline.AcquisitionSequence(open_source(s.source_path, fps=s.source_fps), s.source_fps)
    else:
        files = [s.source_path] if s.source_kind == "IMAGE" else pipeline.expand_sequence(s.source_path)
        src = pipeline.ImageSequenceSource(files, s.source_fps, s.projection)
    if s.calibration not in ("", "NONE"):
        from ..core.calibration.camera_preset import load_preset

        src = pipeline.CalibratedSequence(src, load_preset(s.calibration), s.projection)
    return src


def make_temporal(s, preview_budget=None):
    """core/temporal's per-frame pipeline (sample → filter → cluster, adaptive N) for a filter
    preset, a cluster budget Q, an adaptive light count or a preview budget; None when none of
    them is asked for. AUTO: the smallest N (≥ 4, ≤ light_count) whose per-frame error estimate
    meets the target; BUDGET: the largest N (≤ light_count) whose measured sampling time fits
    1 / fps_budget. preview_budget (the VEM Preview's frame_budget.PreviewFrameStats, live mode):
    N also stays within the lights the preview's frame budget lets it draw."""
    fir = None if s.fir_preset in ("", "NONE") else s.fir_preset
    mode = s.light_count_mode
    if mode not in ("FIXED", "AUTO", "BUDGET"):
        raise ValueError(f"unknown light count mode {mode!r}; expected FIXED, AUTO or BUDGET")
    if fir is None and not s.cluster_budget and mode == "FIXED" and not s.sun_extraction \
            and preview_budget is None:
        return None
    from ..core.temporal.temporal_pipeline import TemporalPipeline

    n_max = int(s.light_count)
    return TemporalPipeline("auto" if mode == "AUTO" else n_max, filter=fir, layout=s.projection,
                            warp=s.warp, sanitize=True, cluster_q=s.cluster_budget or None,
                            n_range=(min(4, n_max), n_max),
                            time_budget_s=1.0 / s.fps_budget if mode == "BUDGET" else None,
                            tracked_options={"sources": bool(s.sun_extraction)},
                            preview_budget=preview_budget)
