"""The shipped filter presets (presets/fir/): taps, unit DC gain, and the delay and
attenuation each documents, re-measured here from the coefficients with numpy alone."""
import json
import os

import numpy as np
import pytest

from vem_lights.core import paths
from vem_lights.core.temporal import filter_design

PAPER = np.array([0.06216, 0.01296, -0.13816, 0.28315, 0.65223, 0.28315, -0.13816, 0.01296, 0.06216])


def gain(b, a, f, fs):
    z = np.exp(-2j * np.pi * np.asarray(f)[:, None] / fs)
    num = (np.asarray(b)[None, :] * z ** np.arange(len(b))).sum(axis=1)
    den = (np.asarray(a)[None, :] * z ** np.arange(len(a))).sum(axis=1)
    return np.abs(num / den)


def load_all():
    d = os.path.join(paths.presets_dir(), "fir")
    return [json.load(open(os.path.join(d, f))) for f in sorted(os.listdir(d)) if f.endswith(".json")]


def test_every_rate_and_kind_is_shipped():
    names = filter_design.preset_names()
    for fps in (24, 25, 30, 50, 60):
        assert f"fir_{fps}fps" in names and f"iir_lowdelay_{fps}fps" in names
    assert "paper" in names


def test_paper_preset_is_the_published_taps_at_unit_dc():
    p = filter_design.load_preset("paper")
    np.testing.assert_allclose(p.b, PAPER / PAPER.sum(), rtol=0, atol=1e-15)
    assert p.delay_frames == 4 and p.delay_s == pytest.approx(0.16)
    # The 25 fps remez redesign is the same filter to the published precision (5 digits).
    np.testing.assert_allclose(filter_design.load_preset("fir_25fps").b, p.b, atol=2e-5)


@pytest.mark.parametrize("p", load_all(), ids=lambda p: p["name"])
def test_documented_figures_match_the_coefficients(p):
    b, a, fs = np.array(p["b"]), np.array(p["a"]), p["fps"]
    assert b.sum() / a.sum() == pytest.approx(1.0, abs=1e-12)
    stop = np.linspace(p["stopband_hz"][0], p["stopband_hz"][1], 4001)
    att = -20 * np.log10(gain(b, a, stop, fs).max())
    assert att == pytest.approx(p["stopband_attenuation_db"], abs=0.02)
    assert att >= 20.0 - 1e-9   # designs reach 20 dB (IIR cut-offs sit on that edge)
    d = filter_design.load_preset(p["name"])
    if len(a) == 1:
        np.testing.assert_allclose(b, b[::-1], atol=1e-12)   # symmetric: linear phase
        assert p["delay_frames"] == (len(b) - 1) / 2
    else:
        assert np.all(np.abs(np.roots(a)) < 1)                # a stable IIR
        # Group delay at DC from the phase slope near 0 Hz.
        f = np.array([1e-4, 2e-4])
        z = np.exp(-2j * np.pi * f[:, None] / fs)
        h = (b * z ** np.arange(3)).sum(1) / (a * z ** np.arange(3)).sum(1)
        gd = -np.diff(np.unwrap(np.angle(h)))[0] / (2 * np.pi * (f[1] - f[0]) / fs)
        assert gd == pytest.approx(p["delay_frames"], rel=1e-3)
        assert p["delay_frames"] < 0.5 * (len(filter_design.load_preset(f"fir_{fs}fps").b) - 1)
    assert d.delay_s == pytest.approx(p["delay_s"], abs=1e-6)


def test_make_design_rejects_bad_filters():
    with pytest.raises(ValueError, match="unstable"):
        filter_design.make_design([1.0], [1.0, -1.5])
    with pytest.raises(ValueError, match="finite"):
        filter_design.make_design([np.nan, 1.0])
    with pytest.raises(ValueError, match="DC gain"):
        filter_design.make_design([1.0, -1.0])
    with pytest.raises(ValueError, match="1..64"):
        filter_design.make_design(np.ones(65))
    with pytest.raises(ValueError, match="unknown filter preset"):
        filter_design.load_preset("nope")
    d = filter_design.make_design([2.0, 2.0], [2.0])
    assert d.b == (0.5, 0.5) and d.delay_frames == 0.5


def test_preset_for_fps_picks_the_nearest_rate():
    assert filter_design.preset_for_fps(29.97).name == "fir_30fps"
    assert filter_design.preset_for_fps(23.976, low_delay=True).name == "iir_lowdelay_24fps"
