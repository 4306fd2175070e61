"""Test-sequence generators: exact rotation, energy, ground truth (short sequences)."""
import numpy as np
import pytest

from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles
from vem_eval.sequences import camera_pan, camera_shake, changing_light_count, fluorescent_flicker, light_switched_on, setting_sun
from vem_eval.sequences import map_ops
from vem_eval.sequences.generators import flicker_gain


def power(m):
    om = pixel_solid_angles("latlong", m.shape[1], m.shape[0])
    return float(((m.astype(np.float64) @ LUMINANCE_REC709) * om[:, None]).sum())


def test_azimuth_rotation_is_exact_and_energy_preserving():
    rng = np.random.default_rng(0)
    m = rng.random((8, 16, 3), dtype=np.float32)
    np.testing.assert_array_equal(map_ops.rotate_azimuth(m, 360.0 / 16 * 3), np.roll(m, -3, axis=1))
    r = map_ops.rotate_azimuth(m, 7.3)
    np.testing.assert_allclose(r.sum(axis=1), m.sum(axis=1), rtol=1e-5)
    # Two half-pixel turns in a row equal neither blur-free one, but a full turn is identity.
    np.testing.assert_allclose(map_ops.rotate_azimuth(m, 360.0), m, atol=0)


def test_pan_crosses_the_seam_and_reports_its_rotation():
    s = camera_pan("sunset", frames=6, deg_per_frame=0.7)
    assert len(s) == 6 and s.frames[0].shape == (128, 256, 3) and s.frames[0].dtype == np.float32
    np.testing.assert_allclose(s.map_motion_deg(), 0.7, atol=1e-9)
    phi = s.truth["brightest_phi_deg"]
    assert np.any(np.abs(np.diff(phi)) > 300)   # wrapped from +180 to −180: crossed the seam
    p = [power(f) for f in s.frames]
    np.testing.assert_allclose(p, p[0], rtol=1e-4)
    # The map's own sun moves with the rotation: its direction is R_t applied to frame 0's.
    lum0 = s.frames[0] @ LUMINANCE_REC709
    lum5 = s.frames[5] @ LUMINANCE_REC709
    c0, c5 = np.argmax(lum0.max(axis=0)), np.argmax(lum5.max(axis=0))
    assert abs((((c0 - c5) % 256) * 360 / 256) - 3.5) < 360 / 256 + 1e-9   # across the seam


def test_setting_sun_adds_exactly_its_irradiance():
    s = setting_sun("courtyard", frames=4, start_elevation_deg=10, end_elevation_deg=-1,
                    sun_irradiance=50.0)
    assert s.truth["sun_irradiance"].tolist() == [50.0, 50.0, 50.0, 0.0]
    sky = power(s.frames[-1])
    for f in s.frames[:3]:
        assert power(f) - sky == pytest.approx(50.0, rel=1e-4)
    # Its own sun is clipped: no pixel of the sunless frame exceeds the clip level.
    assert (s.frames[-1] @ LUMINANCE_REC709).max() <= s.truth["clip_luminance"] * (1 + 1e-5)
    el = np.degrees(np.arcsin(s.truth["sun_direction"][:, 2]))
    np.testing.assert_allclose(el, [10, 10 - 11 / 3, 10 - 22 / 3, -1], atol=1e-9)


def test_flicker_aliasing():
    g25 = flicker_gain(50, fps=25.0, flicker_hz=100.0)
    g30 = flicker_gain(60, fps=30.0, flicker_hz=100.0)
    assert np.ptp(g25) < 1e-9                    # 100 Hz at 25 fps: every frame the same phase
    spec = np.abs(np.fft.rfft(g30 - g30.mean()))
    assert np.argmax(spec) * 30.0 / 60 == pytest.approx(10.0)   # aliased to 10 Hz
    s = fluorescent_flicker(frames=4, fps=30.0)
    assert s.truth["alias_hz"] == 10.0
    np.testing.assert_allclose([power(f) / power(s.frames[0]) for f in s.frames],
                               s.truth["gain"] / s.truth["gain"][0], rtol=1e-5)


def test_switch_on_and_light_count_schedule():
    s = light_switched_on(frames=4, on_frame=2)
    p = [power(f) for f in s.frames]
    assert p[0] == p[1] and p[2] == p[3]
    assert p[2] - p[0] == pytest.approx(s.truth["irradiance"], rel=1e-4)
    n = changing_light_count(frames=25).truth["n"]
    assert n[0] == 64 and n[12] == 65 and n[20] == 48


def test_shake_rotations_are_rotations():
    s = camera_shake(frames=2, amplitude_deg=0.5)
    for r in s.rotation:
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.all(s.map_motion_deg() < 2.0)
    assert power(s.frames[1]) == pytest.approx(power(s.frames[0]), rel=0.02)
