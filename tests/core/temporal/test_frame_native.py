"""The one-call native frame (native_frame.NativeFrame, C vem_frame_*) against the Python glue
of TemporalSampler around the C pieces (native_frame=False), which stays the reference."""
import numpy as np
import pytest

from vem_lights.core import native
from vem_lights.core.errors import MapError
from vem_eval.sequences import camera_pan, setting_sun
from vem_lights.core.temporal.temporal_sampler import TemporalSampler

TOL = 1e-9
META_VALUES = ("restarted", "n", "n_next", "delay_frames", "frame", "sanitized",
               "total_luminous_irradiance", "filtered_total_power", "eps_rad", "warp", "estimator")


@pytest.fixture(scope="module")
def sequences():
    return {"pan": camera_pan("sunset", frames=12).frames, "sun": setting_sun("courtyard", frames=12).frames}


def close(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= TOL * (1.0 + np.abs(b))))


def same_lights(x, y):
    assert np.array_equal(x.ids, y.ids) and x.ids.dtype == y.ids.dtype == np.int64
    assert close(x.directions, y.directions) and close(x.rgb, y.rgb) and close(x.solid_angle, y.solid_angle)
    assert x.black == y.black


def same_frame(x, y):
    same_lights(x, y)
    assert set(x.meta) == set(y.meta), set(x.meta) ^ set(y.meta)
    for k in META_VALUES:
        if k in y.meta:
            assert x.meta[k] == pytest.approx(y.meta[k], rel=TOL, abs=TOL) if isinstance(y.meta[k], float) \
                else x.meta[k] == y.meta[k], k
    if "labels" in y.meta:
        assert np.array_equal(x.meta["labels"], y.meta["labels"]) and x.meta["labels"].dtype == np.int64
    same_lights(x.meta["raw"], y.meta["raw"])
    assert set(x.meta["raw"].meta) == set(y.meta["raw"].meta)


def run_pair(frames, counts, **kw):
    a = TemporalSampler.from_options(**kw)
    b = TemporalSampler.from_options(native_frame=False, **kw)
    assert a._native is not None and b._native is None
    restarts = 0
    for f, n in zip(frames, counts):
        x, y = a.step(f, n), b.step(f, n)
        same_frame(x, y)
        restarts += y.meta["restarted"]
    return restarts


@pytest.mark.parametrize("seq", ["pan", "sun"])
@pytest.mark.parametrize("estimator", ["paper", "cell"])
@pytest.mark.parametrize("filt,q", [(None, None), ("paper", None), (None, 16), ("paper", 16)])
def test_native_frame_matches_python_pipeline(sequences, seq, estimator, filt, q):
    # N changes mid-shot both ways (new ids primed, dropped ids forgotten).
    counts = [64] * 4 + [80] * 4 + [48] * 4
    restarts = run_pair(sequences[seq], counts, filter=filt, cluster_q=q, estimator=estimator)
    if seq == "pan":
        assert restarts > 0   # the case exercises the restart path, not just steady lights


def test_other_layouts_warps_and_restart_settings(sequences):
    frames = sequences["pan"][:8]
    polar = [np.ascontiguousarray(f[: f.shape[0] // 2]) for f in frames]
    run_pair(polar, [40] * 8, layout="polar_hemi", filter="fir_25fps", cluster_q=8, estimator="paper")
    run_pair(frames, [40] * 8, warp="standard", filter="iir_lowdelay_30fps", estimator="cell")
    run_pair(frames, [40] * 8, restart_deg=None, estimator="paper")
    run_pair(frames, [40] * 8, restart_deg=2.0, restart_power_ratio=np.inf, estimator="paper")
    run_pair(frames, [40] * 8, restart_deg=0.3, restart_power_ratio=1.5, estimator="cell", cluster_q=64, c_f=1.2)


def test_reset_and_growing_map_keep_matching(sequences):
    frames = sequences["sun"]
    a, b = TemporalSampler.from_options(estimator="paper", cluster_q=16), TemporalSampler.from_options(estimator="paper", cluster_q=16, native_frame=False)
    big = [np.repeat(np.repeat(f, 2, axis=0), 2, axis=1) for f in frames[6:]]
    for t, f in enumerate(list(frames[:6]) + big):   # the map doubles mid-shot: the context grows
        if t == 3:
            a.reset(), b.reset()
        same_frame(a.step(f, 300 if t >= 8 else 64), b.step(f, 300 if t >= 8 else 64))


def test_sanitize_and_bad_frames(sequences):
    frames = [f.copy() for f in sequences["pan"][:6]]
    frames[2][5, 7, 1] = np.nan
    frames[3][1, 2, 0] = -1.0
    keep = frames[2].copy()
    run_pair(frames, [32] * 6, sanitize=True, estimator="cell")
    assert np.array_equal(frames[2], keep, equal_nan=True)   # the caller's map is not written
    a = TemporalSampler.from_options(estimator="paper", sanitize=False)
    b = TemporalSampler.from_options(estimator="paper", sanitize=False, native_frame=False)
    for t, f in enumerate(frames):
        if t in (2, 3):
            with pytest.raises(MapError) as ea:
                a.step(f, 32)
            with pytest.raises(MapError) as eb:
                b.step(f, 32)
            assert str(ea.value) == str(eb.value)
            assert ("row 5, column 7" if t == 2 else "row 1, column 2") in str(ea.value)
            continue
        same_frame(a.step(f, 32), b.step(f, 32))   # a bad frame changed nothing


def test_bad_input_is_named():
    p = TemporalSampler.from_options(estimator="paper", capacity=128)
    good = np.ones((16, 32, 3), np.float32)
    with pytest.raises(MapError, match="float32"):
        p.step(good.astype(np.float64), 8)
    with pytest.raises(MapError, match=r"shape \(H, W, 3\)"):
        p.step(np.ones((16, 32), np.float32), 8)
    with pytest.raises(ValueError, match="capacity"):
        p.step(good, 128)
    with pytest.raises(ValueError, match="positive integer"):
        p.step(good, 0)
    assert len(p.step(good, 8)) == 8


def test_binding_names_bad_arrays():
    mod = native.load()
    ctx = mod.frame_alloc(32, 16, 8, 16, None, None, 0.0)
    rgb = np.ones((16, 32, 3), np.float32)
    pts = np.full((8, 2), 0.5)
    outs = [np.empty(8, np.int64), np.empty((8, 3)), np.empty((8, 3)), np.empty(8)]
    assert mod.frame_step(ctx, rgb, pts, *outs, None, None, None, None)[0] == 8
    with pytest.raises(mod.VemError, match="dirs_out must have one row per point"):
        mod.frame_step(ctx, rgb, pts, outs[0], np.empty((7, 3)), outs[2], outs[3], None, None, None, None)
    with pytest.raises(mod.VemError, match="ids_out must have dtype int64"):
        mod.frame_step(ctx, rgb, pts, np.empty(8), *outs[1:], None, None, None, None)
    with pytest.raises(mod.VemError, match="larger than the frame context"):
        mod.frame_step(ctx, np.ones((16, 33, 3), np.float32), pts, *outs, None, None, None, None)
    with pytest.raises(mod.VemError, match="above the frame context's maximum"):
        mod.frame_step(ctx, rgb, np.full((9, 2), 0.5), np.empty(9, np.int64), np.empty((9, 3)),
                       np.empty((9, 3)), np.empty(9), None, None, None, None)
    with pytest.raises(mod.VemError, match="points hold NaN"):
        mod.frame_step(ctx, rgb, np.full((8, 2), np.nan), *outs, None, None, None, None)
    with pytest.raises(mod.VemError, match="unknown restart mode"):
        mod.frame_configure(ctx, 0, 0, 0, False, 4, 9, 0.0, 4.0, 0, 1.85)
    with pytest.raises(mod.VemError, match="max_lights"):
        mod.frame_alloc(32, 16, 17, 16, None, None, 0.0)
    with pytest.raises(mod.VemError, match="must be a context from frame_alloc"):
        mod.frame_reset(object())


def test_tracked_estimator_keeps_the_python_path():
    assert TemporalSampler()._native is None
    assert TemporalSampler.from_options(estimator="paper", use_native=False)._native is None


def test_growing_light_count_reserves_geometrically():
    p = TemporalSampler.from_options(estimator="paper", capacity=1000)
    m = np.ones((8, 16, 3), np.float32)
    rooms = set()
    for n in range(1, 300, 3):
        assert len(p.step(m, n)) == n
        rooms.add(p._native._cap[2])
    assert sorted(rooms) == [64, 128, 256, 512]
