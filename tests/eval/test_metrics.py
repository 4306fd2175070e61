"""Accuracy metrics against analytic cases: constant maps, a single bright pixel, a sphere's shadow."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_eval import metrics
from vem_lights.core.lights import Lights
from vem_eval.metrics.pixel_moments import MapQuadrature, vector_solid_angles


def _one_light(d, rgb):
    d = np.asarray(d, float)[None]
    return Lights(np.zeros(1, np.int64), d / np.linalg.norm(d), np.asarray(rgb, float)[None], np.ones(1))


def _hot_pixel_map(row=40, col=77, value=(50.0, 20.0, 5.0), shape=(128, 256)):
    m = np.zeros(shape + (3,), np.float32)
    m[row, col] = value
    omega = envmap.pixel_solid_angles("latlong", shape[1], shape[0])[row]
    d = envmap.uv_to_direction((col + 0.5) / shape[1], (row + 0.5) / shape[0])
    return m, d, np.asarray(value) * omega


def test_fibonacci_normals_are_unit_and_spread():
    n = metrics.fibonacci_sphere(256)
    assert n.shape == (256, 3)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    assert np.linalg.norm(n.mean(axis=0)) < 1e-2        # balanced over the sphere
    with pytest.raises(ValueError):
        metrics.fibonacci_sphere(0)


def test_vector_solid_angles_close_up_and_match_pixel_solid_angles():
    v = vector_solid_angles("latlong", 64, 32)
    np.testing.assert_allclose(v.reshape(-1, 3).sum(axis=0), 0.0, atol=1e-12)   # ∮ ω dω = 0
    om = envmap.pixel_solid_angles("latlong", 64, 32)
    # |Ω⃗| ≤ Ω, and nearly equal for small pixels
    ratio = np.linalg.norm(v, axis=2) / om[:, None]
    assert np.all(ratio <= 1 + 1e-12) and np.all(ratio > 0.998)
    # the hemisphere map's +Z moment is ∫ cos θ dω = π
    assert vector_solid_angles("polar_hemi", 36, 9)[..., 2].sum() == pytest.approx(np.pi, rel=1e-12)


@pytest.mark.parametrize("sub", [1, 2])
def test_constant_map_gives_pi_L_on_every_normal(sub):
    m = np.full((128, 256, 3), 2.5, np.float32)
    e = metrics.irradiance_exact(m, subdivide=sub)
    np.testing.assert_allclose(e, np.pi * 2.5, rtol=1e-4)


def test_constant_hemisphere_map_irradiance_by_normal():
    m = np.full((90, 360, 3), 1.0, np.float32)
    n = np.array([[0, 0, 1.0], [0, 0, -1.0], [1.0, 0, 0]])
    e = metrics.irradiance_exact(m, n, layout="polar_hemi", subdivide=2)[:, 0]
    np.testing.assert_allclose(e, [np.pi, 0.0, np.pi / 2], atol=2e-4 * np.pi)


def test_single_bright_pixel_is_a_point_light():
    m, d, power = _hot_pixel_map()
    n = metrics.fibonacci_sphere(256)
    ex = metrics.irradiance_exact(m, n)
    li = metrics.irradiance_lights(_one_light(d, power), n)
    lit = (n @ d) > 0.05                      # away from the pixel's own horizon
    np.testing.assert_allclose(li[lit], ex[lit], rtol=2e-3)
    assert metrics.irradiance_error(_one_light(d, power), m) < 5e-3
    assert metrics.irradiance_error(_one_light(-d, power), m) > 0.9   # a wrong light is caught


def test_per_pixel_lights_reproduce_the_map():
    rng = np.random.default_rng(3)
    m = (rng.random((32, 64, 3)) ** 4 * 10).astype(np.float32)
    q = MapQuadrature(m)
    lights = Lights(np.arange(len(q.dirs)), q.dirs, q.rad * q.omega[:, None], q.omega)
    assert metrics.irradiance_error(lights, m) < 2e-3
    assert metrics.shadow_error(lights, m) < 2e-3
    assert metrics.glossy_error(lights, m, exponent=8.0) < 2e-3


def test_relative_rms_definition_and_errors():
    e = np.array([[3.0, 0, 0], [4.0, 0, 0]])
    a = e + np.array([[0.5, 0, 0], [0, 0, 0]])
    assert metrics.relative_rms(a, e) == pytest.approx(0.5 / 5.0)
    assert metrics.relative_rms(np.zeros(3), np.zeros(3)) == 0.0
    assert metrics.relative_rms(np.ones(3), np.zeros(3)) == float("inf")
    with pytest.raises(ValueError, match="shapes differ"):
        metrics.relative_rms(np.zeros(3), np.zeros(4))


def test_bad_maps_are_refused():
    m = np.ones((8, 16, 3), np.float32)
    m[2, 3, 1] = np.nan
    with pytest.raises(ValueError, match="row 2, column 3"):
        metrics.irradiance_exact(m)
    with pytest.raises(ValueError, match="float32"):
        metrics.irradiance_exact(np.ones((8, 16, 3)))
    with pytest.raises(ValueError):
        metrics.irradiance_error(_one_light([0, 0, 1], [1, 1, 1]))


def test_sphere_shadow_matches_the_cap_formula():
    # A sphere of angular radius α fully above the horizon, axis at β from the normal, removes
    # π sin²α cos β of the irradiance of a constant map L: E = L π (1 − sin²α cos β).
    scene = metrics.ShadowScene(half_extent=1.5, grid=3)        # points at −1, 0, 1
    m = np.full((256, 512, 3), 1.0, np.float32)
    e = metrics.shadow_exact(m, scene, subdivide=2)[:, 0]
    c = np.array([0.0, 0.0, 1.5])
    q = c - scene.points()
    dist = np.linalg.norm(q, axis=1)
    expect = np.pi * (1.0 - (1.0 / dist) ** 2 * (q[:, 2] / dist))
    np.testing.assert_allclose(e, expect, rtol=2e-3)
    assert e[4] == pytest.approx(np.pi * 5.0 / 9.0, rel=2e-3)  # straight below: sin²α = 4/9


def test_shadow_of_lights_switches_with_visibility():
    scene = metrics.ShadowScene(half_extent=1.5, grid=3)
    up = metrics.shadow_lights(_one_light([0, 0, 1], [2, 2, 2]), scene)[:, 0]
    assert up[4] == 0.0 and up[0] == pytest.approx(2.0)        # centre blocked, corner lit
    grazing = metrics.shadow_lights(_one_light([1, 0, 0.0], [1, 1, 1]), scene)
    assert np.all(grazing == 0.0)                               # horizontal light gives nothing
    pts = scene.points()
    assert pts.shape == (9, 3) and np.all(pts[:, 2] == 0)


def test_glossy_constant_map_and_point_light():
    m = np.full((128, 256, 3), 3.0, np.float32)
    np.testing.assert_allclose(metrics.glossy_exact(m, exponent=16.0), 3.0, rtol=2e-3)
    hot, d, power = _hot_pixel_map()
    ex = metrics.glossy_exact(hot, exponent=16.0)
    li = metrics.glossy_lights(_one_light(d, power), exponent=16.0)
    assert metrics.relative_rms(li, ex) < 5e-3
