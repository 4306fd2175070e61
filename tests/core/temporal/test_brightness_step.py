"""A whole map brightening ×10 at once (the studio's lights switched on together, a probe
camera changing its exposure): the lights' total power goes from the old level to the new one
without falling below the old level on the way. The default configuration takes a change of the
whole map's scale out of the filter (exposure.py); the 'cell' configuration runs the same FIR on
the raw powers, whose negative taps ring through the step."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.pipeline.build import make_temporal
from vem_lights.core.pipeline.settings import configured

STEP = 10.0


def totals(config, base, seq):
    tp = make_temporal(configured(config, light_count=16))
    y = envmap.LUMINANCE_REC709
    om = envmap.pixel_solid_angles("latlong", base.shape[1], base.shape[0])[:, None, None]
    p0 = float((base.astype(np.float64) * om).sum((0, 1)) @ y)
    return np.array([float(tp.step(np.ascontiguousarray(base * np.float32(s))).rgb.sum(0) @ y) / p0 for s in seq])


@pytest.fixture(scope="module")
def base(bundled_maps):
    return envmap.box_downsample(bundled_maps["courtyard"], 16)      # 64×32


@pytest.mark.parametrize("config", [
    "default",
    pytest.param("cell", marks=pytest.mark.xfail(strict=True, reason=(
        "defect (temporal filter, configuration 'cell'): a ×10 brightening of the whole map makes "
        "the FIR's negative taps ring the lights' total power down to 0.48× the old level, two "
        "frames after it (1 → 1.51 → 1.62 → 0.48 → 2.81 → 8.19 → 10.52 → 10): a half-dark "
        "blink as the lights come on; the default configuration's exposure normalisation "
        "(exposure.py) is not applied to the stateless estimators"))),
])
def test_a_brightness_step_never_dips_below_the_old_level(base, config):
    seq = [1.0] * 12 + [STEP] * 16
    got = totals(config, base, seq)
    assert got[:10] == pytest.approx(1.0, rel=1e-6)
    assert got[-4:] == pytest.approx(STEP, rel=1e-6)
    assert got.min() >= 0.95, f"{config}: total power per frame {np.round(got, 3).tolist()}"
