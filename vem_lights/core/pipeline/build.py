"""Sources, temporal samplers and light streams made from a Settings (settings.py): the one place where an
entry point's options become core objects."""
import os

# The sampler's map size for a calibrated camera's remapped frames, per layout.
MAP_SIZES = {"latlong": (512, 256), "polar_hemi": (360, 90)}


def make_pipeline(s):
    """The light stream for a recording/rig source (light_stream.py), from Settings."""
    from . import light_stream as pipeline

    if s.source_kind == "RIG" or s.source_path.lower().endswith(".json"):
        return pipeline.RigLightStream(s.source_path)
    src = make_source(s)
    if getattr(src, "frame_count", 1) is None:
        raise ValueError(f"{s.source_path}: a live source (camera or stream) cannot be baked; "
                         "record it, or use Live mode")
    if getattr(src, "fps", None) and src.fps != s.source_fps:
        # A video's own rate wins (its timestamps are the container's); the filter follows it.
        from dataclasses import replace

        s = replace(s, source_fps=float(src.fps))
    return pipeline.SourceLightStream(src, make_temporal(s))


def make_source(s, allow_network=False):
    """The frame source for the settings (core/acquisition's open_source: EXR parts/layers,
    numbered sequences with gaps, globs, stills, video files, pixel repair); camera images go
    through the chosen calibration preset's remap table, in the source's decode thread, into
    the sampler's map. allow_network: whether a stream URL may be opened (online access)."""
    from ..acquisition.open_source import open_source

    if not s.source_path:
        raise ValueError("no source path set: give a sequence, image, video or rig file")
    kw = {"fps": s.source_fps, "allow_network": allow_network}
    calibrated = calibration(s)
    if calibrated is not None:
        table, preset = calibrated
        kw["transform"] = table.apply
        if preset.response is not None:
            kw["response"] = preset.response
    return open_source(s.source_path, **kw)


def calibration(s):
    """(RemapTable, CameraPreset) of the settings' camera preset into the sampler's map, or None
    when the map needs none (calibration NONE)."""
    if s.calibration in ("", "NONE"):
        return None
    from ..acquisition.remap_table import RemapTable
    from ..calibration.camera_preset import load_preset

    preset = load_preset(s.calibration)
    w, h = MAP_SIZES[s.projection]
    return RemapTable(preset.model, s.projection, w, h, orientation=preset.orientation,
                      mask=preset.mask()), preset


def read_still(s, sanitize=False):
    """(map, repaired pixel counts) of the settings' one image (source_path), as the sampler
    takes it: the one pixel policy (open_source.read_image_report) and, with a camera preset,
    its remap, as a bake of the same camera's frames gets it. A still is always one image, even
    when its name ends in a number (``IMG_0042.exr``)."""
    from ..acquisition.open_source import read_image_report

    if not s.source_path:
        raise ValueError("no source path set: give an image")
    if os.path.isdir(s.source_path):
        raise ValueError(f"{s.source_path}: a folder, not one image (a sequence is baked: Source "
                         "Sequence, or the CLI's bake/rig)")
    rgb, counts = read_image_report(s.source_path, sanitize=sanitize)
    calibrated = calibration(s)
    if calibrated is not None:
        rgb = calibrated[0].apply(rgb, s.source_path)
    return rgb, counts


def make_temporal(s, preview_budget=None, sanitize=True):
    """core/temporal's TemporalSampler (sample → filter → cluster, adaptive N) for Settings:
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
    from ..temporal.temporal_sampler import (Clustering, CountControl, Filtering, Sampling,
                                             TemporalSampler, TrackedTuning)

    n_max = int(s.light_count)
    return TemporalSampler(
        Sampling(n_max, estimator=s.estimator, warp=s.warp, layout=s.projection, sanitize=sanitize),
        Filtering(design=s.filter_name()),
        CountControl(auto=mode == "AUTO", n_range=(min(4, n_max), n_max),
                     target=s.error_target_pct / 100.0 if mode == "AUTO" else None,
                     time_budget_s=1.0 / s.fps_budget if mode == "BUDGET" else None),
        TrackedTuning(sources=bool(s.sun_extraction)),
        Clustering(q=s.cluster_budget or None),
        preview_budget=preview_budget)


def sample_image(rgb, s, sanitize=True):
    """Lights of one still map with the settings' estimator: the first frame of the pipeline
    every other entry point runs (a filter primed with one frame passes it unchanged)."""
    return make_temporal(s, sanitize=sanitize).step(rgb)
