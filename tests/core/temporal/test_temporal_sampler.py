"""Stability metrics on constructed cases, and the per-frame temporal pipeline."""
import numpy as np
import pytest

from vem_lights.core.lights import Lights
from vem_eval.metrics.irradiance import irradiance_lights
from vem_eval.metrics.normals import fibonacci_sphere
from vem_eval.sequences import changing_light_count, light_switched_on
from vem_eval.sequences.map_ops import rotation_z
from vem_eval import stability_metrics as sm
from vem_lights.core.temporal.temporal_sampler import TemporalSampler


def ring(n, turn_deg=0.0, power=1.0):
    a = np.radians(np.arange(n) * 360.0 / n + turn_deg)
    d = np.stack([np.cos(a), np.sin(a), np.zeros(n)], 1)
    return Lights(np.arange(n), d, np.full((n, 3), power), np.full(n, 0.1))


def test_flicker_is_zero_for_lights_that_match_and_sees_a_jitter():
    nrm = fibonacci_sphere(64)
    stream = [ring(8, 2.0 * t) for t in range(6)]
    exact = [irradiance_lights(s, nrm) for s in stream]
    assert sm.irradiance_flicker(stream, exact, nrm) == pytest.approx(0.0, abs=1e-15)
    g = np.array([1.0 + (0.01 if t % 2 else 0.0) for t in range(6)])
    jit = [ring(8, 2.0 * t, g[t]) for t in range(6)]
    # Excess change = (g_{t+1} − 1) E_{t+1} − (g_t − 1) E_t on every normal.
    lum = np.array([e @ [0.2126, 0.7152, 0.0722] for e in exact])
    excess = (g[1:, None] - 1) * lum[1:] - (g[:-1, None] - 1) * lum[:-1]
    want = np.sqrt(np.mean(excess ** 2)) / lum.mean()
    assert sm.irradiance_flicker(jit, exact, nrm) == pytest.approx(want, rel=1e-9)
    assert 0.005 < want < 0.02
    # Delay compensation: a stream lagging by 2 matches when told so.
    lag = stream[:1] * 2 + stream[:-2]
    assert sm.irradiance_flicker(lag, exact, nrm, delay=2) == pytest.approx(0.0, abs=1e-15)


def test_light_set_motion_and_largest_step():
    stream = [ring(12, 1.5 * t) for t in range(4)]
    rot = np.array([rotation_z(1.5 * t) for t in range(4)])
    motion, rigid = sm.light_set_motion(stream, rot)
    np.testing.assert_allclose(motion, 1.5, atol=1e-6)
    np.testing.assert_allclose(rigid, 1.5, atol=1e-6)
    assert sm.largest_step(stream)[0] == pytest.approx(1.5)
    assert sm.emd_directions(stream[0].directions, np.ones(12), stream[0].directions, np.ones(12)) == pytest.approx(0, abs=1e-9)


def test_power_flicker_db():
    t = np.arange(100)
    x = 1 + 0.2 * np.cos(2 * np.pi * 0.4 * t)
    y = np.concatenate([[1.0] * 3, 1 + 0.1 * np.cos(2 * np.pi * 0.4 * t[:-3])])
    assert sm.power_flicker_db(x, y, delay=3) == pytest.approx(20 * np.log10(2), abs=0.05)


def test_changing_n_moves_no_existing_light_paper_estimator():
    seq = changing_light_count("sunset", frames=4, schedule=((0, 64), (1, 65), (2, 40), (3, 96)))
    p = TemporalSampler.from_options(64, filter=None, estimator="paper")
    outs = [p.step(f, n) for f, n in zip(seq.frames, seq.truth["n"])]
    for a, b in zip(outs[:-1], outs[1:]):
        k = min(len(a), len(b))
        np.testing.assert_array_equal(a.directions[:k], b.directions[:k])
        np.testing.assert_array_equal(a.ids[:k], b.ids[:k])


def test_filtered_pipeline_reports_delay_and_keeps_power_through_n_changes():
    seq = changing_light_count("sunset", frames=8, schedule=((0, 32), (3, 33), (5, 20)))
    p = TemporalSampler.from_options(32, filter="paper")
    tot = None
    for t, (f, n) in enumerate(zip(seq.frames, seq.truth["n"])):
        out = p.step(f, n)
        assert out.meta["delay_frames"] == 4 and out.meta["frame"] == t - 4
        tot = out.meta["raw"].strength.sum() if tot is None else tot
        assert out.strength.sum() == pytest.approx(tot, rel=1e-9)   # static map: constant
        # The output is frame t − 4's partition, so its light count is that frame's (the first
        # frames describe frame 0); the pipeline reports the count it sampled now.
        # (more while lights of an earlier count fade out: the union of both sets)
        assert len(out) >= seq.truth["n"][max(t - 4, 0)] and out.meta["n"] == n
    # The per-cell power filter keeps the current ids, each with its delayed filtered value.
    p = TemporalSampler.from_options(32, filter="paper", cell_filter="power")
    for t, (f, n) in enumerate(zip(seq.frames, seq.truth["n"])):
        out = p.step(f, n)
        assert len(out) >= n and out.strength.sum() == pytest.approx(tot, rel=1e-9)
    with pytest.raises(ValueError, match="cell_filter"):
        TemporalSampler.from_options(32, cell_filter="median")


def test_switched_on_light_reaches_90_percent_in_delay_plus_two():
    seq = light_switched_on(frames=14, on_frame=3)
    p = TemporalSampler.from_options(32, filter="paper")
    tot = [p.step(f).strength.sum() for f in seq.frames]
    before, after = tot[0], tot[-1]
    reach = next(t for t, v in enumerate(tot) if v >= before + 0.9 * (after - before))
    assert reach - 3 <= 4 + 2


def test_clustered_pipeline_bounds_the_count():
    seq = changing_light_count("sunset", frames=2)
    p = TemporalSampler.from_options(64, filter="paper", cluster_q=16)
    out = p.step(seq.frames[0])
    assert len(out) <= 16 and out.meta["delay_frames"] == 4
    assert out.strength.sum() == pytest.approx(out.meta["raw"].strength.sum(), rel=1e-9)


def test_fluorescent_flicker_is_attenuated_20db_by_the_default_pipeline():
    """100 Hz tubes captured at 30 fps alias to 10 Hz, in fir_30fps's stop band. The interior
    map's lamps are compact sources (own lights): their power must go through the filter too."""
    from vem_eval.sequences import fluorescent_flicker
    seq = fluorescent_flicker(frames=36, fps=30.0)
    p = TemporalSampler.from_options(32, filter="fir_30fps")
    st = [p.step(f) for f in seq.frames]
    raw = [s.meta["raw"].strength.sum() for s in st]
    assert all(s.meta["raw"].meta["sources"] >= 1 for s in st)      # the source path is exercised
    filt = [s.strength.sum() for s in st]
    d = int(p.delay_frames)
    assert sm.power_flicker_db(raw, filt, d, skip=2 * d) >= 20.0
    # Sources keep their measured geometry: the map does not move, so the offsets the source
    # filter smooths are constant and the directions are those of frame t − d (to rounding).
    for t in range(d, len(st)):
        r, o = st[t - d].meta["raw"], st[t]
        np.testing.assert_array_equal(o.ids[o.ids >= 4000], r.ids[r.ids >= 4000])
        np.testing.assert_allclose(o.directions[o.ids >= 4000], r.directions[r.ids >= 4000], atol=1e-12)
