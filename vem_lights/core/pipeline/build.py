"""Sources and light pipelines made from a Settings (settings.py): the one place where an
entry point's options become core objects."""


def make_pipeline(s):
    """The light pipeline for a recording/rig source (recording.py), from Settings."""
    from . import recording as pipeline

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
    from ..temporal.temporal_pipeline import TemporalPipeline

    n_max = int(s.light_count)
    return TemporalPipeline("auto" if mode == "AUTO" else n_max, filter=fir, layout=s.projection,
                            warp=s.warp, sanitize=True, cluster_q=s.cluster_budget or None,
                            n_range=(min(4, n_max), n_max),
                            time_budget_s=1.0 / s.fps_budget if mode == "BUDGET" else None,
                            tracked_options={"sources": bool(s.sun_extraction),
                                             "pixels_per_light": int(s.cell_pixels_per_light)},
                            preview_budget=preview_budget)
