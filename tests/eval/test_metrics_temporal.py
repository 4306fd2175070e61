"""Stability metrics: flicker with delay compensation, EMD on the sphere, tracked steps, spectrum."""
import itertools

import numpy as np
import pytest

from vem_eval import metrics
from vem_lights.core.lights import Lights


def _lights(dirs, power, ids=None):
    d = np.asarray(dirs, float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    p = np.asarray(power, float)
    ids = np.arange(len(d)) if ids is None else np.asarray(ids)
    return Lights(ids, d, np.repeat(p[:, None], 3, axis=1), np.ones(len(d)))


def test_flicker_zero_for_exact_and_for_a_delayed_copy():
    rng = np.random.default_rng(0)
    t = np.arange(40)
    exact = (2 + np.sin(t / 5.0))[:, None, None] * rng.random((1, 16, 3))
    assert metrics.irradiance_flicker(exact, exact) == (0.0, 0)
    delayed = np.concatenate([exact[:3], exact[:-3]])          # a filter lagging 3 frames
    f, k = metrics.irradiance_flicker(delayed, exact)
    assert k == 3 and f < 1e-12


def test_flicker_grows_with_frame_noise():
    rng = np.random.default_rng(1)
    exact = np.ones((50, 16, 3))
    noise = rng.standard_normal((50, 1, 1))
    fs = metrics.irradiance_flicker(exact * (1 + 0.01 * noise), exact)[0]
    fb = metrics.irradiance_flicker(exact * (1 + 0.05 * noise), exact)[0]
    # white noise of σ per frame: frame differences have RMS σ√2 (50 frames: ±25 %)
    assert fs == pytest.approx(0.01 * np.sqrt(2), rel=0.25) and fb == pytest.approx(5 * fs, rel=1e-9)
    with pytest.raises(ValueError):
        metrics.irradiance_flicker(exact[:2], exact[:2])


def test_emd_of_point_masses_is_their_angle():
    a = [[0, 0, 1.0]]
    b = [[np.sin(0.3), 0, np.cos(0.3)]]
    assert metrics.emd_sphere(a, [1], b, [2]) == pytest.approx(0.3, abs=1e-6)
    assert metrics.emd_sphere(a, [1], a, [1]) == pytest.approx(0.0, abs=1e-9)
    assert metrics.emd_sphere(a, [0], b, [1]) == 0.0


def test_emd_matches_brute_force_assignment_for_equal_weights():
    rng = np.random.default_rng(2)
    a = rng.standard_normal((5, 3)); a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = rng.standard_normal((5, 3)); b /= np.linalg.norm(b, axis=1, keepdims=True)
    c = np.arccos(np.clip(a @ b.T, -1, 1))
    best = min(sum(c[i, p[i]] for i in range(5)) for p in itertools.permutations(range(5))) / 5
    assert metrics.emd_sphere(a, np.ones(5), b, np.ones(5), eps=0.005, iterations=2000) == pytest.approx(best, abs=0.02)


def test_light_set_motion_and_tracked_step():
    base = [[0, 0, 1.0], [1, 0, 0.0]]
    rot = [[np.sin(0.1), 0, np.cos(0.1)], [1, 0, 0.0]]
    seq = [_lights(base, [1, 1]), _lights(rot, [1, 1]), _lights(rot, [1, 1])]
    m = metrics.light_set_motion(seq)["lights"]
    np.testing.assert_allclose(m, [0.05, 0.0], atol=1e-4)       # half the weight moved 0.1 rad
    ang, frame, lid = metrics.largest_tracked_step(seq)
    assert ang == pytest.approx(0.1) and frame == 1 and lid == 0
    swapped = [seq[0], _lights(base[::-1], [1, 1])]              # same set, ids exchanged
    assert metrics.light_set_motion(swapped)["lights"][0] == pytest.approx(0.0, abs=1e-6)
    assert metrics.largest_tracked_step(swapped)[0] == pytest.approx(np.pi / 2)


def test_power_flicker_spectrum_separates_fast_from_slow():
    fps, t = 60.0, np.arange(240) / 60.0
    fast = metrics.power_flicker_spectrum(10 + np.sin(2 * np.pi * 25 * t), fps)
    slow = metrics.power_flicker_spectrum(10 + np.sin(2 * np.pi * 2 * t), fps)
    assert fast["fraction"] > 0.99 and slow["fraction"] < 0.01
    assert fast["relative_rms"] == pytest.approx(np.sqrt(0.5) / 10, rel=0.02)
    assert metrics.power_flicker_spectrum(np.full(30, 3.0), fps) == {"fraction": 0.0, "relative_rms": 0.0}
    with pytest.raises(ValueError):
        metrics.power_flicker_spectrum(np.ones(3), fps)
