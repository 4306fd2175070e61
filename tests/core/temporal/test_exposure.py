"""Exposure changes (temporal/exposure.py): a scale of the whole map is measured as one, an
exposure step moves every light's power at once at the delay and no direction, and a flicker
of the whole map is no exposure change (the filter still removes it). Seeded families: the
failing seed is in the message."""
import numpy as np
import pytest

from vem_eval.sequences.random_motion import random_sequence
from vem_lights.core.envmap import LUMINANCE_REC709
from vem_lights.core.temporal.exposure import ExposureTrack
from vem_lights.core.temporal.temporal_sampler import TemporalSampler


def _steps(kind, name, seed, frames):
    seq = random_sequence(kind, name, seed, frames=frames, oversample=2)
    tr = ExposureTrack(delay=4)
    for f in seq.frames:
        tr.step(f)
    return seq, tr


@pytest.mark.parametrize("name,seed", [("forest", 11), ("night", 12), ("sunrise", 13)])
def test_exposure_steps_are_measured_as_one_global_gain(name, seed):
    seq, tr = _steps("exposure", name, seed, 12)
    true = np.diff(np.log2(seq.truth["gain"]))
    acc, pending = tr._classify()
    got = np.array(tr.log_gain)
    assert pending is None
    np.testing.assert_array_equal(acc, true != 0, err_msg=f"{name} seed {seed}: {np.round(got, 3)}")
    assert np.max(np.abs(got - true)) < 0.006, f"{name} seed {seed}: {np.round(got - true, 4)}"


@pytest.mark.parametrize("kind,name,seed", [("switch", "studio", 21), ("sunset", "city", 22), ("noise", "night", 23),
                                            ("pan", "interior", 24)])
def test_a_lamp_a_sun_noise_or_a_pan_is_no_exposure_change(kind, name, seed):
    seq, tr = _steps(kind, name, seed, 12)
    acc, pending = tr._classify()
    assert not acc.any() and pending is None, f"{kind} {name} seed {seed}: {np.round(tr.log_gain, 3)}"
    assert np.max(np.abs(tr.log_gain)) < 0.02


def test_a_flicker_of_the_whole_map_is_no_exposure_change():
    from vem_eval.sequences import fluorescent_flicker
    for fps in (24.0, 30.0, 50.0):
        seq = fluorescent_flicker(frames=20, fps=fps)
        tr = ExposureTrack(delay=4)
        for f in seq.frames:
            tr.step(f)
        assert not tr._classify()[0].any(), fps
    # A steady map, then a mains flicker in phase with the frames (every third transition
    # still): runs of two moving transitions between single still ones are no steps either.
    g = np.array([1.0] * 6 + [1.25, 0.5, 1.25] * 5)
    base = random_sequence("pan", "interior", 5, frames=1, oversample=1).frames[0]
    tr = ExposureTrack(delay=4)
    for gi in g:
        tr.step(base * gi)
    acc, _ = tr._classify()
    assert not acc[8:].any(), np.round(tr.log_gain, 3)


@pytest.mark.parametrize("seed", [31, 32])
def test_an_exposure_step_scales_all_power_at_the_delay_and_moves_no_direction(seed):
    seq = random_sequence("exposure", "courtyard", seed, frames=14, oversample=2)
    g = np.asarray(seq.truth["gain"])
    flat = [(f / gi).astype(np.float32) for f, gi in zip(seq.frames, g)]
    a, b = TemporalSampler.from_options(64), TemporalSampler.from_options(64)
    d = int(a.delay_frames)
    for t, (f, u) in enumerate(zip(seq.frames, flat)):
        la, lb = a.step(f), b.step(u)
        if t < d:
            continue
        c = t - d
        pa, pb = la.rgb @ LUMINANCE_REC709, lb.rgb @ LUMINANCE_REC709
        np.testing.assert_array_equal(la.ids, lb.ids)
        # The same lights as without the steps, each scaled by the frame's exposure.
        np.testing.assert_allclose(pa, g[c] * pb, rtol=0.01, atol=1e-9 * pb.max(),
                                   err_msg=f"seed {seed} frame {c} gains {g}")
        assert np.max(np.degrees(np.arccos(np.clip(np.sum(la.directions * lb.directions, 1), -1, 1)))) < 0.05


@pytest.mark.parametrize("seed", [31, 32, 33])
def test_bad_pixels_reach_the_exposure_as_the_cells_see_them(seed):
    """The default sampler (sanitize on) takes frames with Inf, NaN and negative channels: the
    exposure measures the sanitized map, so the lights are those of the same map with the bad
    channels zeroed; with sanitize off such a frame is refused and changes no state."""
    rng = np.random.default_rng(seed)
    base = rng.uniform(0.0, 1.0, (32, 64, 3)).astype(np.float32)
    frames = [np.roll(base, k, axis=1) for k in range(8)]
    bad, clean = [f.copy() for f in frames], [f.copy() for f in frames]
    for k, value in ((2, np.inf), (3, np.nan), (5, -1.0)):
        y, x, c = rng.integers(32), rng.integers(64), rng.integers(3)
        bad[k][y, x, c], clean[k][y, x, c] = value, 0.0
    a, b = TemporalSampler(), TemporalSampler()
    for k in range(8):
        la, lb = a.step(bad[k]), b.step(clean[k])
        assert np.isfinite(la.rgb).all(), f"seed {seed} frame {k}"
        np.testing.assert_array_equal(la.rgb, lb.rgb, err_msg=f"seed {seed} frame {k}")
        np.testing.assert_array_equal(la.directions, lb.directions, err_msg=f"seed {seed} frame {k}")
    strict, ref = TemporalSampler.from_options(sanitize=False), TemporalSampler.from_options(sanitize=False)
    for k in range(8):
        if k == 3:                   # refused: the run is the one that never saw this frame
            with pytest.raises(ValueError, match="NaN"):
                strict.step(bad[3])
            continue
        ls, lr = strict.step(frames[k]), ref.step(frames[k])
        np.testing.assert_array_equal(ls.rgb, lr.rgb, err_msg=f"seed {seed} frame {k}")
