"""The panel's light-count modes reach the temporal pipeline (adaptive N, frame-rate budget)."""
import numpy as np
import pytest

from vem_lights.core.pipeline.build import make_temporal
from vem_lights.core.pipeline.settings import Settings
from vem_lights.core import envmap, paths
from vem_lights.core.acquisition.open_source import read_image


@pytest.fixture(scope="module")
def sunset():
    a = read_image(paths.bundled_hdri("sunset"))
    a[~np.isfinite(a) | (a < 0)] = 0
    return envmap.box_downsample(a, 8)   # 128×64: seconds, not minutes


def test_unfiltered_fixed_still_runs_the_default_estimator():
    """No filter and a fixed N is still the one product: the tracked estimator, unfiltered."""
    tp = make_temporal(Settings(light_count_mode="FIXED", fir_preset="NONE"))
    assert tp.filter is None and tp.tracker is not None and tp.n == Settings().light_count


def test_auto_mode_adapts_n_within_the_user_maximum(sunset):
    tp = make_temporal(Settings(light_count_mode="AUTO", light_count=24))
    assert tp.auto and tp.count.n_max == 24
    ns = []
    for _ in range(6):
        out = tp.step(sunset)
        ns.append(out.meta["n"])
    # the default error target (1 %) needs more than 24 lights on the setting sun: the user's
    # maximum holds (the controller itself: tests/core/temporal/test_error_target.py)
    assert all(4 <= n <= 24 for n in ns) and ns[-1] == 24


def test_budget_mode_shrinks_n_to_fit_an_impossible_budget(sunset):
    tp = make_temporal(Settings(light_count_mode="BUDGET", light_count=32, fps_budget=1e6))
    assert tp.budget.budget_s == pytest.approx(1e-6)
    ns = [tp.step(sunset).meta["n_next"] for _ in range(5)]
    assert ns[-1] < 32 and ns == sorted(ns, reverse=True)


def test_unknown_mode_is_a_clear_error():
    with pytest.raises(ValueError, match="light count mode"):
        make_temporal(Settings(light_count_mode="SOMETIMES"))
