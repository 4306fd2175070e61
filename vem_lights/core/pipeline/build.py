"""Sources and light pipelines made from a Settings (settings.py): the one place where an
entry point's options become core objects."""


def make_pipeline(s):
    """The light pipeline for a recording/rig source (recording.py), from Settings."""
    from . import recording as pipeline

    if s.source_kind == "RIG" or s.source_path.lower().endswith(".json"):
        return pipeline.RigPipeline(s.source_path)
    return pipeline.SampledPipeline(make_source(s), make_temporal(s))


def make_source(s):
    """A sequence source for the settings: core/acquisition's sources (EXR parts/layers,
    numbered sequences with gaps, video files, pixel repair) when present, else plain files;
    camera images go through the chosen calibration preset into the sampler's map."""
    from . import recording as pipeline

    try:
        from ..acquisition.open_source import open_source
    except ImportError:
        open_source = None
    if open_source is not None and s.source_kind != "IMAGE":   # one still image: a plain file
        src = pipeline.AcquisitionSequence(open_source(s.source_path, fps=s.source_fps), s.source_fps)
    else:
        files = [s.source_path] if s.source_kind == "IMAGE" else pipeline.expand_sequence(s.source_path)
        src = pipeline.ImageSequenceSource(files, s.source_fps, s.projection)
    if s.calibration not in ("", "NONE"):
        from ..calibration.camera_preset import load_preset

        src = pipeline.CalibratedSequence(src, load_preset(s.calibration), s.projection)
    return src


def make_temporal(s, preview_budget=None, sanitize=True):
    """core/temporal's per-frame pipeline (sample → filter → cluster, adaptive N) for Settings:
    the estimator, warp and filter preset they name (filter_name: AUTO is the FIR for the
    source's frame rate), a cluster budget Q, the light-count mode. AUTO: the smallest N (≥ 4,
    ≤ light_count) whose rendered error (the frame's own lights against its own map) is at most
    error_target_pct; BUDGET: the largest N
    (≤ light_count) whose measured sampling time fits 1 / fps_budget. preview_budget (the VEM
    Preview's frame_budget.PreviewFrameStats, live mode): N also stays within the lights the
    preview's frame budget lets it draw. sanitize=False: a non-finite or negative pixel is an
    error instead of being zeroed (and counted in meta['sanitized']). Every entry point runs
    what this returns."""
    mode = s.light_count_mode
    if mode not in ("FIXED", "AUTO", "BUDGET"):
        raise ValueError(f"unknown light count mode {mode!r}; expected FIXED, AUTO or BUDGET")
    from ..temporal.temporal_pipeline import TemporalPipeline

    n_max = int(s.light_count)
    return TemporalPipeline("auto" if mode == "AUTO" else n_max, filter=s.filter_name(),
                            layout=s.projection, warp=s.warp, estimator=s.estimator, sanitize=sanitize,
                            cluster_q=s.cluster_budget or None, n_range=(min(4, n_max), n_max),
                            time_budget_s=1.0 / s.fps_budget if mode == "BUDGET" else None,
                            auto_target=s.error_target_pct / 100.0 if mode == "AUTO" else None,
                            tracked_options={"sources": bool(s.sun_extraction)},
                            preview_budget=preview_budget)


def sample_image(rgb, s, sanitize=True):
    """Lights of one still map with the settings' estimator: the first frame of the pipeline
    every other entry point runs (a filter primed with one frame passes it unchanged)."""
    return make_temporal(s, sanitize=sanitize).step(rgb)
