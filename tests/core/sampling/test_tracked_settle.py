"""The tracked estimator's cold start settles: on a still map its cells do not keep
converging for seconds afterwards (they relax one damped Lloyd step a frame, so a cold start
left short of its fixed point drifts as far a frame as a slow pan turns the map)."""
import numpy as np
import pytest

from vem_lights.core.envmap import box_downsample
from vem_lights.core.paths import BUNDLED_HDRI_NAMES
from vem_lights.core.sampling.estimator_tracked import TrackedCellEstimator
from vem_eval.stability_metrics import angle_deg


@pytest.mark.parametrize("name", BUNDLED_HDRI_NAMES)
def test_cells_on_a_still_map_do_not_drift_after_the_cold_start(name, bundled_maps):
    rgb = box_downsample(bundled_maps[name], 4)
    h = rgb.shape[0]
    est = TrackedCellEstimator()
    out = [est.step(rgb, 64) for _ in range(6)]
    for t, (a, b) in enumerate(zip(out[:-1], out[1:])):
        ka, kb = a.ids < 64, b.ids < 64          # the cells (sources' ids count down from 4095)
        common, ia, ib = np.intersect1d(a.ids[ka], b.ids[kb], return_indices=True)
        assert len(common) >= 32
        px = np.percentile(angle_deg(a.directions[ka][ia], b.directions[kb][ib]), 90) / (180.0 / h)
        # The suite's slowest pan turns the map by 0.1 px a frame; before the settle these
        # cells moved 0.03–0.13 px a frame (interior, sunrise) for seconds.
        assert px <= 0.03, f"{name}: frame {t}→{t + 1}: 90 % of cells move up to {px:.3f} px"
