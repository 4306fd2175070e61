"""Filter bank (native against the numpy reference) and the light filter built on it."""
import numpy as np
import pytest

from vem_lights.core import native
from vem_lights.core.lights import Lights
from vem_lights.core.temporal.filter_bank import FilterBank
from vem_lights.core.temporal.filter_bank_reference import FilterBankReference
from vem_lights.core.temporal.filter_design import load_preset
from vem_lights.core.temporal.light_filter import LightFilter


@pytest.mark.parametrize("preset", ["paper", "fir_60fps", "iir_lowdelay_25fps"])
def test_native_matches_reference_with_churn(preset):
    """Random ids entering, leaving, returning and restarting: identical outputs."""
    d = load_preset(preset)
    rng = np.random.default_rng(7)
    nat, ref = FilterBank(d, 64, 5), FilterBankReference(d, 64, 5)
    for t in range(40):
        ids = rng.permutation(64)[: rng.integers(0, 40)]
        x = rng.normal(size=(len(ids), 5)) * 10
        rs = rng.random(len(ids)) < 0.1
        a, b = nat.step(ids, x, rs), ref.step(ids, x, rs)
        np.testing.assert_array_equal(a, b)
        if t == 25:
            nat.reset(), ref.reset()


def test_native_rejects_bad_frames_and_keeps_state():
    d = load_preset("paper")
    nat, ref = FilterBank(d, 8, 1), FilterBankReference(d, 8, 1)
    err = native.error_type()
    for bank in (nat, ref):
        bank.step([1, 2], [[1.0], [2.0]])
    with pytest.raises(err, match="index 1 is out of range or repeated"):
        nat.step([3, 3], [[1.0], [1.0]])
    with pytest.raises(err, match="out of range"):
        nat.step([8], [[1.0]])
    with pytest.raises(err, match="non-finite value for the light at index 0"):
        nat.step([1], [[np.inf]])
    with pytest.raises(err, match=r"values \(n, 1\)"):
        nat._mod.filter_bank_step(nat._h, np.array([1]), np.zeros((1, 2)), None, np.zeros((1, 2)))
    with pytest.raises(err, match="handle"):
        nat._mod.filter_bank_step(object(), np.array([1]), np.zeros((1, 1)), None, np.zeros((1, 1)))
    with pytest.raises(ValueError, match="distinct"):
        ref.step([3, 3], [[1.0], [1.0]])
    x = [[5.0], [6.0]]
    np.testing.assert_array_equal(nat.step([1, 2], x), ref.step([1, 2], x))


def _lights(ids, dirs, power, colour=(1.0, 1.0, 1.0)):
    ids = np.asarray(ids)
    dirs = np.asarray(dirs, float).reshape(len(ids), 3)
    dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    rgb = np.asarray(power, float).reshape(-1, 1) * np.asarray(colour, float)[None, :]
    return Lights(ids, dirs, rgb, np.full(len(ids), 0.1))


def test_first_frame_is_not_dimmed_or_swung():
    f = LightFilter("paper")
    l0 = _lights([0, 1, 2], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [1.0, 2.0, 3.0], (0.5, 1.2, 2.0))
    out = f.step(l0)
    np.testing.assert_allclose(out.rgb, l0.rgb, rtol=1e-12)
    np.testing.assert_allclose(out.directions, l0.directions, atol=1e-12)
    assert out.meta["delay_frames"] == 4


@pytest.mark.parametrize("use_native", [True, False])
def test_switched_on_light_reaches_90_percent_within_delay_plus_two(use_native):
    f = LightFilter("paper", use_native=use_native)
    dirs = [[1, 0, 0], [0, 1, 0]]
    hist = []
    for t in range(20):
        p = [1.0, 0.0 if t < 5 else 10.0]
        hist.append(f.step(_lights([0, 1], dirs, p)).rgb[1, 0])
    hist = np.array(hist)
    first = np.argmax(hist >= 0.9 * 10.0)
    assert hist[first] >= 9.0 and first - 5 <= 4 + 2
    assert abs(hist[-1] - 10.0) < 1e-9


def test_direction_is_filtered_as_a_vector_and_normalised():
    f = LightFilter("paper")
    out = None
    for t in range(13):   # the step at t = 4 has left the 9-tap window at t = 12
        a = np.radians(0.0 if t < 4 else 30.0)
        out = f.step(_lights([3], [[np.cos(a), np.sin(a), 0.0]], [1.0]))
        assert abs(np.linalg.norm(out.directions[0]) - 1) < 1e-12
    assert np.degrees(np.arctan2(out.directions[0, 1], out.directions[0, 0])) == pytest.approx(30.0, abs=1e-9)


def test_total_power_is_kept_when_lights_appear_and_vanish():
    """N changes: per-light powers rescale to the filtered total, which stays continuous."""
    f = LightFilter("paper")
    rng = np.random.default_rng(3)
    totals = []
    for t in range(30):
        n = 16 if t < 10 else (17 if t < 20 else 12)
        d = rng.normal(size=(n, 3))
        out = f.step(_lights(np.arange(n), d, np.full(n, 8.0 / n)))
        totals.append(out.strength.sum())
        assert np.all(out.strength >= 0)
    np.testing.assert_allclose(totals, 8.0, rtol=1e-12)


@pytest.mark.parametrize("use_native", [True, False])
def test_restart_does_not_filter_across_a_region_change(use_native):
    """A hop flagged restart: the old direction for `delay` more steps, then the new one,
    never a blend in between (the switch is delayed like everything else)."""
    f = LightFilter("paper", use_native=use_native)
    for t in range(6):
        f.step(_lights([0], [[1, 0, 0]], [1.0]))
    seen = []
    for t in range(8):
        out = f.step(_lights([0], [[0, 0, 1]], [1.0]), restart=np.array([t == 0]))
        seen.append(out.directions[0].copy())
    for t, d in enumerate(seen):
        np.testing.assert_allclose(d, [1, 0, 0] if t < 4 else [0, 0, 1], atol=1e-12)


def test_id_beyond_capacity_is_refused():
    with pytest.raises(ValueError, match="capacity"):
        LightFilter("paper", capacity=4).step(_lights([4], [[1, 0, 0]], [1.0]))


def test_power_flicker_in_the_stop_band_is_attenuated_by_the_documented_amount():
    """A sinusoid at the stop-band edge and at Nyquist loses at least the preset's attenuation."""
    d = load_preset("paper")
    for f_hz in (9.6, 11.0, 12.5):
        f = LightFilter(d)
        t = np.arange(200)
        p = 1.0 + 0.3 * np.cos(2 * np.pi * f_hz / 25.0 * t)
        out = np.array([f.step(_lights([0], [[1, 0, 0]], [v])).strength[0] for v in p])
        ripple_in = np.std(p[50:]) * np.sqrt(2)
        ripple_out = np.std(out[50:]) * np.sqrt(2)
        assert 20 * np.log10(ripple_in / ripple_out) >= d.stopband_attenuation_db - 0.05
