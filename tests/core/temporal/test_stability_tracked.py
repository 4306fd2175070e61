"""Tracked cell estimator and adaptive light count: exact energy partition, lights follow a
turning map, N changes move no existing light, sources keep their ids, controllers."""
import numpy as np
import pytest

from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles
from vem_lights.core.lights import Lights
from vem_lights.core.sampling.estimator_tracked import TrackedCellEstimator
from vem_eval.sequences import camera_pan, changing_light_count, setting_sun
from vem_eval import stability_metrics as sm
from vem_lights.core.temporal.light_count import AutoLightCount, TimeBudget
from vem_lights.core.temporal.temporal_sampler import TemporalSampler


def map_power(rgb):
    om = pixel_solid_angles("latlong", rgb.shape[1], rgb.shape[0])
    return (rgb.astype(np.float64) * om[:, None, None]).sum((0, 1))


def test_partition_is_exact_and_sun_gets_its_own_light():
    seq = setting_sun("courtyard", frames=2)
    e = TrackedCellEstimator()
    L = e.step(seq.frames[0], 32)
    assert len(L) == 32 and len(set(L.ids)) == 32
    np.testing.assert_allclose(L.rgb.sum(0), map_power(seq.frames[0]), rtol=1e-9)
    src = L.ids >= 4000
    assert src.sum() >= 1
    sun = seq.truth["sun_direction"][0]
    k = np.argmax(L.strength)
    assert src[k] and sm.angle_deg(L.directions[k], sun) < 1.0     # within a pixel (1.4°)
    # The sun's lights (one source) hold its 60 W/m² and the sky inside its window.
    g = L.meta["source_group"]
    assert L.strength[g == g[k]].sum() == pytest.approx(60.0, rel=0.01)


def test_lights_follow_a_pan_and_sources_keep_ids():
    seq = camera_pan("sunset", frames=5)
    e = TrackedCellEstimator()
    st = [e.step(f, 64) for f in seq.frames]
    step = sm.largest_step(st)[0]
    assert step < 3.0                 # map turns 0.7°/frame; a warp-driven light hops tens of °
    sid = [set(s.ids[s.ids >= 4000]) for s in st]
    assert sid[0] and all(s & sid[0] for s in sid)
    # Without warm start the relaxation re-converges from the warp each frame and hops more.
    cold = TrackedCellEstimator(warm=False)
    st_cold = [cold.step(f, 64) for f in seq.frames]
    assert sm.largest_step(st_cold)[0] > step


def test_n_change_leaves_kept_lights_bit_identical():
    """With fade_frames=1 (a switch) the kept lights are bit-identical to the run with N
    unchanged; with the default cross-fade, the set that was (N unchanged) still holds
    1 − 1/fade of the power on the change frame and the new set the rest."""
    seq = changing_light_count("sunset", frames=3, schedule=((0, 40),), deg_per_frame=0.7)
    for n_new in (41, 30):
        a, b = TrackedCellEstimator(fade_frames=1), TrackedCellEstimator(fade_frames=1)
        ra = [a.step(f, 40) for f in seq.frames]
        rb = [b.step(seq.frames[0], 40), b.step(seq.frames[1], 40), b.step(seq.frames[2], n_new)]
        for x, y in zip(ra[:2], rb[:2]):
            np.testing.assert_array_equal(x.directions, y.directions)
        ca = ra[2].ids < 4000
        cb = rb[2].ids < 4000
        k = min(ca.sum(), cb.sum())
        np.testing.assert_array_equal(ra[2].ids[ca][:k], rb[2].ids[cb][:k])
        np.testing.assert_array_equal(ra[2].directions[ca][:k], rb[2].directions[cb][:k])
        assert len(rb[2]) == n_new
        np.testing.assert_allclose(rb[2].rgb.sum(0), map_power(seq.frames[2]), rtol=1e-9)
        # Cross-fade: on the change frame the dropped ids hold (1 − 1/F) of their power in
        # the unchanged run, the added ones 1/F of theirs in the switched run.
        c = TrackedCellEstimator(change_iterations=0)     # the new set as the switch places it
        rc = [c.step(seq.frames[0], 40), c.step(seq.frames[1], 40), c.step(seq.frames[2], n_new)]
        F = c.fade_frames
        np.testing.assert_allclose(rc[2].rgb.sum(0), map_power(seq.frames[2]), rtol=1e-9)
        cells = rc[2].ids < 4000
        assert cells.sum() == max(40, n_new) - (rc[2].ids >= 4000).sum()
        extra = np.arange(min(ca.sum(), cb.sum()), max(ca.sum(), cb.sum()))
        ref = ra[2] if n_new < 40 else rb[2]
        wt = 1 - 1 / F if n_new < 40 else 1 / F
        got = rc[2].strength[np.isin(rc[2].ids, extra)]
        np.testing.assert_allclose(got, wt * ref.strength[np.isin(ref.ids, extra)], rtol=1e-9)


def test_controllers_step_limits_and_hysteresis():
    c = AutoLightCount(target=0.01, n_min=4, n_max=100, max_step=4, max_rate=0.0)
    lights = Lights(np.arange(2), np.eye(3)[:2], np.ones((2, 3)), np.ones(2), meta={"render_error": 0.1})
    assert c.next_n(10, lights) == 14          # ten times the target: grow by at most 4
    lights.meta["render_error"] = 0.004        # p = log(25)/log(1.4) → clipped to 2: want ~9, but
    assert c.next_n(14, lights) == 11          # never onto 10, measured over the target
    lights.meta["render_error"] = 0.0095       # under the target, want inside the band: hold
    assert c.next_n(11, lights) == 11
    with pytest.raises(ValueError, match="render_error"):
        c.next_n(10, Lights(np.arange(1), np.eye(3)[:1], np.ones((1, 3)), np.ones(1)))
    b = TimeBudget(0.010, n_min=4, n_max=500, max_step=8, smoothing=1.0)
    assert b.next_n(100, 0.020) == 92          # over budget: shrink at once, max_step
    assert b.next_n(50, 0.0025) == 58          # well under: grow
    assert b.next_n(100, 0.0095) == 100        # just under: hold


def test_filtered_pipeline_delays_source_geometry_exactly_and_filters_power():
    seq = setting_sun("courtyard", frames=12, start_elevation_deg=2.0, end_elevation_deg=-2.0)
    p = TemporalSampler.from_options(32, filter="paper")
    d = int(p.delay_frames)
    raws, outs = [], []
    for f in seq.frames:
        o = p.step(f)
        outs.append(o)
        raws.append(o.meta["raw"])
    for t in range(d, len(outs)):
        r, o = raws[t - d], outs[t]
        rs, os_ = r.ids >= 4000, o.ids >= 4000
        np.testing.assert_array_equal(o.ids[os_], r.ids[rs])          # the sun of frame t − d,
        # there: its lights' centroid is frame t − d's (their offsets from it go through the FIR)
        def cen(L, m):
            v = L.strength[m] @ L.directions[m]
            return v / np.linalg.norm(v)
        if rs.any():
            assert sm.angle_deg(cen(o, os_), cen(r, rs)) < 0.01
        # its power is the FIR of the source's total: constant 60 W/m² but for the sky inside
        # its pixels (≤ 1e-3 W/m², see below), so equal to 1e-5, and its birth/death unsmoothed.
        np.testing.assert_allclose(o.rgb[os_], r.rgb[rs], rtol=1e-5)
    # Sun and sky power follow frame t − d through the set: no cell inherits the sun's power
    # (cells keep their own filtered total; the sky is static but for the sky inside the sun's
    # moving pixel, 6e-4 W/m², which the FIR smooths: hence abs 1e-3 W/m², not rounding; the sun alone is 60 W/m²).
    assert raws[0].strength.sum() > 10 * raws[-1].strength.sum()
    for t in range(d, len(outs)):
        # (the sun's window holds a few pixels of sky around it, 3 px: the sky moving in and out
        # of it as the sun sets is ≤ 3e-3 W/m², which the source's FIR smooths)
        assert outs[t].strength.sum() == pytest.approx(raws[t - d].strength.sum(), abs=3e-3)


# --- Source lights through the temporal filter (temporal/source_filter.py) ---

from vem_lights.core.temporal.filter_design import load_preset  # noqa: E402
from vem_lights.core.temporal.source_filter import SourceFilter  # noqa: E402


def _src(ids, dirs, lum, group):
    ids = np.asarray(ids, np.int64)
    d = np.asarray(dirs, float).reshape(len(ids), 3)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    rgb = np.asarray(lum, float).reshape(-1, 1) * np.array([[1.0, 0.5, 0.25]]) / (np.array([1.0, 0.5, 0.25]) @ LUMINANCE_REC709)
    return Lights(ids, d, rgb, np.full(len(ids), 1e-4)), np.asarray(group, np.int64)


def _fir_ref(x, b, t):
    """Σ_k b_k x[t − k] with x held at x[0] before the start."""
    return sum(bk * x[max(t - k, 0)] for k, bk in enumerate(b))


def test_source_power_is_fir_filtered_and_its_geometry_delayed():
    des = load_preset("fir_30fps")
    D, b = int(des.delay_frames), np.asarray(des.b)
    f = SourceFilter(des, offsets=False)     # geometry on the pure delay (offsets: next test)
    T = 40
    p = 5.0 * (1 + 0.3 * np.cos(2 * np.pi * 10.0 / 30.0 * np.arange(T)))   # 10 Hz at 30 fps
    # Two pixel lights of one source exchange power (the sun moving across pixels), total p.
    share = np.clip(np.arange(T) / 7.0 % 2.0, 0, 1)
    dirs = [np.array([[1, 0.01 * t, 0.2], [1, 0.01 * t + 0.02, 0.2]]) for t in range(T)]
    outs = [f.step(*_src([4095, 4094], dirs[t], [p[t] * share[t], p[t] * (1 - share[t])], [0, 0]))
            for t in range(T)]
    for t in range(D, T):
        o, c = outs[t], t - D
        assert list(o.ids) == [4095, 4094]
        np.testing.assert_allclose(o.directions, dirs[c] / np.linalg.norm(dirs[c], axis=1, keepdims=True), rtol=0, atol=0)
        # Power: the source's FIR-filtered total, split as in frame c; colour kept.
        assert o.strength.sum() == pytest.approx(_fir_ref(p, b, t), rel=1e-12)
        np.testing.assert_allclose(o.strength, _fir_ref(p, b, t) * np.array([share[c], 1 - share[c]]), rtol=1e-12, atol=1e-12)
        lit = o.strength > 0
        np.testing.assert_allclose(o.colour[lit], np.tile([[1.0, 0.5, 0.25]], (lit.sum(), 1)) /
                                   (np.array([1.0, 0.5, 0.25]) @ LUMINANCE_REC709), rtol=1e-12)
    filt = np.array([o.strength.sum() for o in outs])
    assert sm.power_flicker_db(p, filt, D, skip=2 * D) >= 20.0


def test_source_offsets_are_fir_filtered_around_the_exact_centroid():
    """Four lights around a source centre gliding along the equator, their pattern jittering
    at half the frame rate (a sun's split as it crosses pixels): the output centroid is frame
    c's exactly, the jitter is in the FIR's stop band and is removed, the glide passes."""
    des = load_preset("paper")
    D = int(des.delay_frames)
    f = SourceFilter(des)
    T = 30
    ids = [4095, 4094, 4093, 4092]

    def frame(t):
        c = np.array([np.cos(0.01 * t), np.sin(0.01 * t), 0.0])
        a = np.array([-np.sin(0.01 * t), np.cos(0.01 * t), 0.0])
        r = 0.01 * (1.0 + 0.5 * (-1) ** t)                      # pattern radius 0.005 / 0.015
        z = np.array([0.0, 0.0, 1.0])
        d = np.array([c + r * a, c - r * a, c + r * z, c - r * z])
        return c, d / np.linalg.norm(d, axis=1, keepdims=True)

    outs = [f.step(*_src(ids, frame(t)[1], [1.0] * 4, [0] * 4)) for t in range(T)]
    for t in range(2 * D, T):
        c, raw = frame(t - D)
        o = outs[t]
        assert list(o.ids) == ids
        cen = o.directions.sum(0)
        assert sm.angle_deg(cen, c) < 1e-6                        # centroid exact at the delay
        # Offsets: the 12.5 Hz jitter of the radius is attenuated ≥ 20 dB, so
        # the pattern's radius is its mean 0.01 within 10 % of the jitter amplitude.
        rad = np.linalg.norm(o.directions[0] - o.directions[1]) / 2
        assert abs(rad - 0.01) < 0.1 * 0.005
    # Without offsets the raw jitter passes unchanged.
    g = SourceFilter(des, offsets=False)
    outs = [g.step(*_src(ids, frame(t)[1], [1.0] * 4, [0] * 4)) for t in range(T)]
    rad = np.linalg.norm(outs[T - 1].directions[0] - outs[T - 1].directions[1]) / 2
    assert abs(rad - 0.01) > 0.004


def test_source_birth_and_death_are_exact_at_the_delay_with_hold_edges():
    des = load_preset("paper")
    D = int(des.delay_frames)
    f = SourceFilter(des)          # edges='hold'
    life = range(6, 15)
    outs = []
    for t in range(24):
        on = t in life
        outs.append(f.step(*_src([4095] if on else [], [[0, 1, 0.1]] if on else np.zeros((0, 3)),
                                 [60.0] if on else [], [7] if on else [])))
    for t, o in enumerate(outs):
        c = t - D
        if c in life:
            assert len(o) == 1 and o.strength[0] == pytest.approx(60.0, rel=1e-12)
        else:
            assert len(o) == 0


def test_source_fade_edges_conserve_the_filtered_total_and_fade():
    des = load_preset("paper")
    b, D = np.asarray(des.b), int(des.delay_frames)
    f = SourceFilter(des, edges="fade")
    T = 30
    # Source A (group 0) throughout; B (group 1) exists on frames 8 … 15 only.
    pa = np.full(T, 10.0)
    pb = np.where((np.arange(T) >= 8) & (np.arange(T) < 16), 30.0, 0.0)
    outs = []
    for t in range(T):
        ids, dirs, lum, grp = [4095], [[1, 0, 0]], [pa[t]], [0]
        if pb[t] > 0:
            ids, dirs, lum, grp = ids + [4090], dirs + [[0, 0, 1]], lum + [pb[t]], grp + [1]
        outs.append(f.step(*_src(ids, dirs, lum, grp)))
    total = pa + pb
    for t in range(T):
        got_a = outs[t].strength[outs[t].ids == 4095].sum()
        got_b = outs[t].strength[outs[t].ids == 4090].sum()
        assert got_a == pytest.approx(10.0, rel=1e-12)     # A does not inherit B's power
        fb = _fir_ref(pb, b, t)
        # The sources' total is the filtered raw total (linear), but for the clamp of B's
        # undershoot (the FIR's negative taps) at its edges.
        assert got_a + got_b == pytest.approx(_fir_ref(total, b, t) if fb >= 0 else 10.0, rel=1e-12)
    sb = np.array([o.strength[o.ids == 4090].sum() for o in outs])
    # Fades in and out through the filter: intermediate values, gone len(b) − 1 frames after.
    assert 0 < sb[8 + D - 1] < 30 and 0 < sb[16 + D] < 30
    assert np.all(sb[:8] == 0) and np.all(sb[16 + len(b) - 1:] == 0)
    assert all(4090 not in o.ids for o in outs[16 + len(b) - 1:])
    # Its direction never moves while it fades.
    for o in outs:
        np.testing.assert_array_equal(o.directions[o.ids == 4090], np.array([[0, 0, 1.0]])[: (o.ids == 4090).sum()])


def test_faded_source_keeps_its_last_geometry_after_its_offsets_expire():
    """'fade' edges read a vanished source's last record for many frames after its lights left;
    their offset histories are gone by then, and the record's own offsets are used."""
    des = load_preset("paper")
    f = SourceFilter(des, edges="fade")
    ids, dirs = [4095, 4094], [[1, 0.0, 0.2], [1, 0.02, 0.2]]
    outs = []
    for t in range(30):
        if t < 6:
            outs.append(f.step(*_src(ids, dirs, [3.0, 2.0], [0, 0])))
        else:
            outs.append(f.step(*_src([], np.zeros((0, 3)), [], [])))
    want = np.asarray(dirs, float) / np.linalg.norm(dirs, axis=1, keepdims=True)
    for o in outs[6 + int(des.delay_frames) + 2:]:
        if len(o):
            np.testing.assert_allclose(o.directions, want, atol=1e-12)
