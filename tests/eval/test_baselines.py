"""Baseline extractors: contracts (count, units, energy), their defining properties, bad input."""
import importlib

import numpy as np
import pytest

from vem_lights.core import envmap
from vem_eval import metrics
from vem_eval.baselines import BASELINES
from vem_lights.core.errors import MapError

# Methods whose lights carry the exact RGB power of disjoint regions covering the map.
REGION_METHODS = ("median_cut", "variance_min", "single_sun", "kollig_keller")


def _power(m):
    om = envmap.pixel_solid_angles("latlong", m.shape[1], m.shape[0])
    return (m.astype(np.float64) * om[:, None, None]).sum(axis=(0, 1))


@pytest.fixture(scope="module")
def small_map():
    rng = np.random.default_rng(7)
    m = (rng.random((32, 64, 3)) ** 6 * 20).astype(np.float32)
    m[5, 40] = (900.0, 800.0, 600.0)          # a sun
    return m


@pytest.mark.parametrize("name", sorted(BASELINES))
@pytest.mark.parametrize("n", [1, 2, 3, 7, 16, 64])
def test_contract(name, n, small_map):
    lights = BASELINES[name](small_map, n)
    assert len(lights) == n and lights.rgb.shape == (n, 3) and lights.directions.shape == (n, 3)
    np.testing.assert_allclose(np.linalg.norm(lights.directions, axis=1), 1.0, atol=1e-12)
    assert np.all(lights.rgb >= 0) and np.all(np.isfinite(lights.rgb))
    assert len(set(lights.ids.tolist())) == n
    if name in REGION_METHODS:
        np.testing.assert_allclose(lights.rgb.sum(axis=0), _power(small_map), rtol=1e-10)
        assert lights.solid_angle.sum() == pytest.approx(4 * np.pi, rel=1e-10)
    else:
        lum = envmap.LUMINANCE_REC709
        # Equal-power lights share the native sampler's total, summed from float32 pixel weights.
        assert lights.rgb.sum(axis=0) @ lum == pytest.approx(_power(small_map) @ lum, rel=1e-6)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_bad_input(name):
    m = np.ones((16, 32, 3), np.float32)
    m[3, 4, 2] = -1.0
    with pytest.raises(MapError, match="row 3, column 4"):
        BASELINES[name](m, 4)
    assert len(BASELINES[name](m, 4, sanitize=True)) == 4
    for bad_n in (0, -2, 2.5, True):
        with pytest.raises(ValueError):
            BASELINES[name](np.ones((16, 32, 3), np.float32), bad_n)
    with pytest.raises(MapError):
        BASELINES[name](np.ones((16, 32, 3)), 4)            # float64 refused


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_black_map_gives_zero_power(name):
    lights = BASELINES[name](np.zeros((16, 32, 3), np.float32), 5)
    assert lights.black and np.all(lights.rgb == 0) and np.all(np.isfinite(lights.directions))


@pytest.mark.parametrize("name", ["median_cut", "variance_min", "kollig_keller"])
def test_error_falls_with_n(name, bundled_maps):
    m = envmap.box_downsample(bundled_maps["courtyard"], 8)
    exact = metrics.irradiance_exact(m)
    errs = [metrics.irradiance_error(BASELINES[name](m, n), exact=exact) for n in (4, 32, 256)]
    assert errs[0] > errs[1] > errs[2]


def test_median_cut_halves_energy_and_splits_the_longer_angular_side():
    m = np.ones((64, 128, 3), np.float32)
    mod = importlib.import_module("vem_eval.baselines.median_cut")
    from vem_eval.baselines._map import PixelField
    mc = mod._MedianCut(PixelField(m))
    a, b = mc.split((0, 64, 0, 128))
    assert a[2:] == (0, 64) and b[2:] == (64, 128)            # 2π wide > π tall: cut columns
    a, b = mc.split((0, 4, 0, 8))                              # polar cap: 8 columns at sin θ ≈ 0.1
    assert a[2:] == (0, 8) and b[2:] == (0, 8)                 # are narrower than 4 rows: cut rows,
    assert a[:2] == (0, 3) and b[:2] == (3, 4)                 # row energies ∝ 1, 3, 5, 7: half at 3
    lights = BASELINES["median_cut"](m, 16)
    np.testing.assert_allclose(lights.strength, lights.strength.mean(), rtol=0.08)


def test_variance_cut_is_the_brute_force_optimum(small_map):
    mod = importlib.import_module("vem_eval.baselines.variance_minimisation")
    from vem_eval.baselines._map import PixelField
    f = PixelField(small_map)
    vm = mod._VarianceMin(f)

    def cost(r0, r1, c0, c1):
        e = f.energy[r0:r1, c0:c1].ravel()
        d = f.dirs[r0:r1, c0:c1].reshape(-1, 3)
        return 0.0 if e.sum() <= 0 else e.sum() - np.sum((e @ d) ** 2) / e.sum()

    reg = (4, 20, 10, 50)
    axis = vm.longer_axis(reg)
    k = vm.cut(reg, axis)
    n = (reg[3] - reg[2]) if axis else (reg[1] - reg[0])
    def parts(j):
        if axis:
            return cost(reg[0], reg[1], reg[2], reg[2] + j) + cost(reg[0], reg[1], reg[2] + j, reg[3])
        return cost(reg[0], reg[0] + j, reg[2], reg[3]) + cost(reg[0] + j, reg[1], reg[2], reg[3])
    best = min(range(1, n), key=parts)
    assert parts(k) == pytest.approx(parts(best), rel=1e-9)


def test_single_sun_finds_the_sun(small_map):
    lights = BASELINES["single_sun"](small_map, 8)
    d = envmap.uv_to_direction((40 + 0.5) / 64, (5 + 0.5) / 32)
    assert lights.directions[0] @ d > np.cos(np.radians(3))
    f_om = envmap.pixel_solid_angles("latlong", 64, 32)[:, None]
    y = small_map.astype(np.float64) @ envmap.LUMINANCE_REC709
    t = lights.meta["threshold"]
    assert t == pytest.approx(10 * (y * f_om).sum() / (4 * np.pi), rel=1e-12)
    assert lights.strength[0] == pytest.approx((np.clip(y - t, 0, None) * f_om).sum(), rel=1e-9)


def test_random_importance_is_seeded(small_map):
    a = BASELINES["random_is"](small_map, 32, seed=4)
    b = BASELINES["random_is"](small_map, 32, seed=4)
    c = BASELINES["random_is"](small_map, 32, seed=5)
    np.testing.assert_array_equal(a.directions, b.directions)
    assert not np.allclose(a.directions, c.directions)


def test_kollig_keller_lloyd_lowers_the_energy_weighted_spread(small_map):
    from vem_eval.baselines import light_probe_sampling_lloyd_relaxation_Kollig2003 as lloyd
    from vem_eval.baselines._map import PixelField
    f = PixelField(small_map)
    px, e = f.dirs.reshape(-1, 3), f.energy.ravel()

    def spread(lights):
        return float(np.sum(e * (1.0 - np.max(px @ lights.directions.T, axis=1))))
    assert spread(lloyd(small_map, 16, iterations=12)) < spread(lloyd(small_map, 16, iterations=0))
