"""Photometric calibration to absolute radiance: the paper's log response from six gray
patches (checked on two more), and Debevec/Robertson from bracketed 8-bit exposures of a
bundled HDRI through a known nonlinear camera."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.calibration.bracket_response import calibrate_brackets
from vem_lights.core.calibration.log_response import fit_log_response
from vem_lights.core.calibration.response import LogResponse, TableResponse, response_from_dict
from vem_lights.core.errors import MapError

LUM = envmap.LUMINANCE_REC709


def test_log_response_from_six_gray_patches_to_absolute_radiance(bundled_maps):
    """A logarithmic sensor (8 decades into 12-bit codes, channels slightly different)."""
    true = LogResponse(a=[0.50, 0.49, 0.51], b=[0.0540, 0.0545, 0.0535])
    rng = np.random.default_rng(3)

    def camera(radiance):          # radiance → 12-bit code values in [0, 1], with read noise
        v = true.to_values(np.maximum(radiance, 1e-12)) + rng.normal(0, 0.3 / 4095, np.shape(radiance))
        return np.round(np.clip(v, 0, 1) * 4095) / 4095

    patches_cd = np.array([0.5, 5.0, 50.0, 500.0, 5000.0, 50000.0])   # luminance, cd/m²
    grey = np.repeat((patches_cd / 683.0)[:, None], 3, axis=1)
    checks_cd = np.array([20.0, 2000.0])
    fit = fit_log_response(camera(np.repeat(grey[:, None, :], 400, 1)).mean(1), patches_cd,
                           camera(np.repeat(np.repeat((checks_cd / 683.0)[:, None], 3, 1)[:, None], 400, 1)).mean(1),
                           checks_cd)
    assert np.all(np.abs(fit.check_errors) < 0.005), fit.check_errors
    # A real frame through that camera, back to W/(m²·sr).
    scene = bundled_maps["sunrise"][::4, ::4].astype(np.float64)          # W/(m²·sr), 10⁻³…10⁴
    scene = np.maximum(scene, 1e-3)
    back = fit.response.to_radiance(camera(scene))
    rel = np.abs(back / scene - 1.0)
    assert np.median(rel) < 0.005 and np.percentile(rel, 99) < 0.01
    # 12-bit LUT for the video path agrees with the closed form.
    lut = fit.response.lut(4096)
    assert lut.shape == (4096, 3) and np.allclose(lut[2048], fit.response.to_radiance(np.full(3, 2048 / 4095)))
    assert np.allclose(response_from_dict(fit.response.to_dict()).to_radiance(0.3 * np.ones(3)),
                       fit.response.to_radiance(0.3 * np.ones(3)))


def test_log_fit_refuses_bad_patches():
    with pytest.raises(MapError, match="differ in luminance"):
        fit_log_response(np.ones((3, 3)) * 0.5, [10.0, 10.0, 10.0])
    with pytest.raises(MapError, match="positive"):
        fit_log_response(np.ones((2, 3)), [0.0, 1.0])


def _brackets(scene, times):
    """8-bit RGB shots of a radiance map through a known S-shaped camera curve."""
    def f(x):                          # film-like: toe, roughly gamma 1/2.2, soft shoulder
        y = x ** 0.6
        return y / (y + 0.25)
    return [np.clip(np.round(f(scene * t) * 255 * 1.25), 0, 255).astype(np.uint8) for t in times]


@pytest.mark.parametrize("method", ["debevec", "robertson"])
def test_bracketed_exposures_merge_to_absolute_radiance(bundled_maps, method):
    scene = envmap.box_downsample(bundled_maps["interior"], 4).astype(np.float64)   # 256×128
    scene = np.maximum(scene, 1e-4)
    times = 2.0 ** np.arange(-12, 3, 2)                       # 8 brackets, 1/4096 s … 4 s
    shots = _brackets(scene, times)
    cal = calibrate_brackets(shots, times, method=method)
    merged = cal.merge(shots, times)
    # A grey card of known luminance: the mean of a 16×16 block of the true scene.
    y0, x0 = 70, 40
    card_cd = float((scene[y0:y0 + 16, x0:x0 + 16] @ LUM).mean() * 683.0)
    cal.set_absolute(merged, (x0, y0, x0 + 16, y0 + 16), card_cd)
    got = cal.absolute(merged)
    # Judge where at least two brackets exposed the pixel well (codes 10..245).
    well = sum(((s >= 10) & (s <= 245)).all(axis=2).astype(int) for s in shots) >= 2
    ratio = (got @ LUM)[well] / (scene @ LUM)[well]
    err = np.abs(ratio - 1.0)
    assert well.mean() > 0.9
    assert np.median(err) < 0.05, f"{method}: median error {np.median(err):.3%}"
    # The recovered curve, as a video response at 1/60 s, maps a code back to radiance.
    resp = cal.to_response(1 / 60)
    assert isinstance(resp, TableResponse) and np.all(np.diff(resp.table[5:250, 1]) > 0)


def test_brackets_must_match():
    with pytest.raises(MapError, match="one exposure time each"):
        calibrate_brackets([np.zeros((4, 4, 3), np.uint8)] * 3, [1.0, 2.0])
    with pytest.raises(MapError, match="8-bit 3-channel"):
        calibrate_brackets([np.zeros((4, 4, 3), np.float32)] * 2, [1.0, 2.0])
