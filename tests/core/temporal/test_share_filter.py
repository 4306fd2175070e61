"""Cells filtered by their total (temporal/share_filter.py): the output is the delayed frame's
partition, scaled to the FIR-filtered total; directions are FIR-filtered per id."""
import numpy as np
import pytest

from vem_lights.core.envmap import LUMINANCE_REC709
from vem_lights.core.lights import Lights
from vem_eval import stability_metrics as sm
from vem_lights.core.temporal.filter_design import load_preset
from vem_lights.core.temporal.share_filter import CellShareFilter


def cells(t, n=6, gain=1.0):
    rng = np.random.default_rng(t)
    ids = np.arange(n, dtype=np.int64)
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False) + 0.01 * t
    d = np.stack([np.cos(ang), np.sin(ang), np.full(n, 0.3)], 1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    share = rng.uniform(0.5, 1.5, n)                  # the partition moves every frame,
    share *= n / share.sum()                          # its total does not
    rgb = gain * share[:, None] * np.array([[1.0, 0.8, 0.6]])
    return Lights(ids, d, rgb, np.full(n, 0.1))


@pytest.mark.parametrize("native", [True, False])
def test_output_is_the_delayed_partition_at_the_filtered_total(native):
    des = load_preset("fir_30fps")
    D = int(des.delay_frames)
    f = CellShareFilter(des, 64, use_native=native)
    T = 40
    gain = 1 + 0.3 * np.cos(2 * np.pi * 10.0 / 30.0 * np.arange(T))   # flicker at 10 Hz
    raw = [cells(t, gain=gain[t]) for t in range(T)]
    outs = [f.step(r) for r in raw]
    for t in range(D, T):
        o, c = outs[t], raw[t - D]
        np.testing.assert_array_equal(o.ids, c.ids)
        lum_o, lum_c = o.rgb @ LUMINANCE_REC709, c.rgb @ LUMINANCE_REC709
        np.testing.assert_allclose(lum_o / lum_o.sum(), lum_c / lum_c.sum(), rtol=1e-12)   # shares
        np.testing.assert_allclose(o.colour, c.colour, rtol=1e-12)
        assert lum_o.sum() == pytest.approx(o.meta["filtered_total_power"], rel=1e-12)
        # Directions: the per-id FIR of a uniform turn is the delayed direction, once the
        # filter's window holds only real frames (before that it holds the primed frame 0); the
        # averaged vector is shorter in the turning plane only, so normalised it sits higher by
        # ~0.002° here.
        if t >= 2 * D:
            assert sm.angle_deg(o.directions, c.directions).max() < 0.01
    tot_in = [float((r.rgb @ LUMINANCE_REC709).sum()) for r in raw]
    tot_out = [float(o.strength.sum()) for o in outs]
    assert sm.power_flicker_db(tot_in, tot_out, D, skip=2 * D) >= 20.0


def test_count_change_lands_with_the_frame_it_belongs_to_and_restart_primes():
    des = load_preset("paper")
    D = int(des.delay_frames)
    f = CellShareFilter(des, 64)
    ns = [6] * 6 + [9] * 10
    outs = [f.step(cells(t, n)) for t, n in enumerate(ns)]
    assert [len(o) for o in outs] == [ns[max(t - D, 0)] for t in range(len(ns))]
    # A restarted light takes its new direction without blending the old one.
    g = CellShareFilter(des, 64)
    for t in range(12):
        c = cells(t)
        if t >= 6:
            c.directions[0] = [0.0, 0.0, 1.0]
        out = g.step(c, restart=np.array([t == 6] + [False] * 5))
        if t >= 6 + D:
            assert sm.angle_deg(out.directions[0], [0.0, 0.0, 1.0]) < 1e-9


def test_direction_jitter_at_half_the_frame_rate_is_removed():
    des = load_preset("paper")
    D = int(des.delay_frames)
    f = CellShareFilter(des, 64)
    outs = []
    for t in range(30):
        c = cells(0)                                    # a static partition ...
        c.directions[0] = [1.0, 0.02 * (-1) ** t, 0.3]   # ... one light jittering ±1.1°
        c.directions[0] /= np.linalg.norm(c.directions[0])
        outs.append(f.step(c))
    steps = [sm.angle_deg(outs[t].directions[0], outs[t - 1].directions[0]) for t in range(3 * D, 30)]
    assert max(steps) < 0.1 * 2.3                         # ≥ 20 dB below the raw 2.3° steps
