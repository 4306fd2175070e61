"""The shadow metric with lights rendered as Blender Suns (uniform cones of the lamp's angle)
against analytic cases and against an area source in the map, and the tracked cells' Sun cone
matched to the cell's moments."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_eval import metrics
from vem_lights.core.lights import Lights
from vem_eval.metrics import shadow_disk
from vem_lights.core.sampling.estimator_tracked import TrackedCellEstimator, cone_solid_angle


def _light(d, rgb, solid):
    d = np.asarray(d, float)[None]
    return Lights(np.zeros(1, np.int64), d / np.linalg.norm(d), np.asarray(rgb, float)[None],
                  np.asarray([solid], float))


def _cap_map(axis, half, value, shape=(128, 256)):
    """A map that is ``value`` inside the cap (axis, half-angle) and 0 outside, and the cap's
    solid angle on this grid (whole pixels, centre test)."""
    h, w = shape
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    uu, vv = np.meshgrid(u, v)
    d = envmap.uv_to_direction(uu.ravel(), vv.ravel()).reshape(h, w, 3)
    inside = d @ (np.asarray(axis) / np.linalg.norm(axis)) >= np.cos(half)
    m = np.zeros(shape + (3,), np.float32)
    m[inside] = value
    omega = (envmap.pixel_solid_angles("latlong", w, h)[:, None] * inside).sum()
    return m, float(omega)


@pytest.mark.parametrize("seed", range(4))
def test_cap_directions_tile_the_cap(seed):
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(5, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    half = rng.uniform(0.01, 1.5, 5)
    d = shadow_disk.cap_directions(axes, half, 256)
    assert d.shape == (5, 256, 3), f"seed {seed}"
    np.testing.assert_allclose(np.linalg.norm(d, axis=2), 1.0, atol=1e-12)
    cos = np.einsum("nkj,nj->nk", d, axes)
    assert np.all(cos >= np.cos(half)[:, None] - 1e-12), f"seed {seed}: a direction outside its cap"
    # Uniform in solid angle: the mean direction of a cap is (1 + cos a)/2 along its axis.
    mean = d.mean(axis=1)
    np.testing.assert_allclose(np.einsum("nj,nj->n", mean, axes), (1 + np.cos(half)) / 2, rtol=1e-4)
    off_axis = np.linalg.norm(mean - axes * np.einsum("nj,nj->n", mean, axes)[:, None], axis=1)
    assert np.all(off_axis <= 2e-2 * np.sin(half)), f"seed {seed}: mean off the axis {off_axis}"


def test_unshadowed_disk_delivers_its_power_times_cos_times_the_cone_mean():
    """The rig's Sun spreads the light's power over its cone: wholly above the horizon it gives
    rgb · cos θ · (1 + cos a)/2 (= its Strength · cos θ)."""
    far = metrics.ShadowScene(radius=1e-9)            # no occluder in effect
    for theta, a in ((0.3, 0.05), (0.8, 0.4), (0.2, 0.9)):
        light = _light([np.sin(theta), 0.0, np.cos(theta)], [2.0, 1.0, 0.5], 2 * np.pi * (1 - np.cos(a)))
        np.testing.assert_allclose(light.angle, 2 * a)
        e = shadow_disk.shadow_disk_lights(light, far, samples=256)
        np.testing.assert_allclose(e, np.cos(theta) * (1 + np.cos(a)) / 2 * light.rgb.repeat(len(e), 0),
                                   rtol=2e-3)


def test_zero_angle_is_the_point_light():
    light = _light([0.3, -0.2, 0.9], [3.0, 2.0, 1.0], 0.0)
    np.testing.assert_allclose(shadow_disk.shadow_disk_lights(light), metrics.shadow_lights(light), rtol=1e-12)


@pytest.mark.parametrize("axis,half", [((1.0, 0.4, 1.2), 0.17), ((-0.5, 0.8, 0.6), 0.3)])
def test_an_area_source_in_the_map_is_one_disk_light(axis, half):
    """A uniform cap in the map (a round area light) casts a penumbra; one light of the cap's
    power and solid angle, rendered as the rig's Sun, reproduces it to the quadrature's
    accuracy, the point light does not."""
    m, omega = _cap_map(axis, half, (10.0, 8.0, 6.0))
    exact = metrics.shadow_exact(m)
    light = _light(axis, np.asarray([10.0, 8.0, 6.0]) * omega, omega)
    disk = shadow_disk.shadow_disk_error(light, exact=exact)
    point = metrics.relative_rms(metrics.shadow_lights(light), exact)
    print(f"cap half-angle {np.degrees(half):.1f}°: disk {100 * disk:.2f} %, point {100 * point:.2f} %")
    assert disk < 0.02 and disk < point / 3


def test_disk_error_needs_map_or_exact():
    with pytest.raises(ValueError, match="needs the map"):
        shadow_disk.shadow_disk_error(_light([0, 0, 1], [1, 1, 1], 0.1))


def test_cone_solid_angle_of_a_cap_cell_is_its_area():
    """One cell holding a uniform cap: the moment-matched cone is the cap itself."""
    for half in (0.2, 0.5):
        m, omega = _cap_map((0.3, 0.2, 1.0), half, (1.0, 1.0, 1.0))
        est = TrackedCellEstimator(sources=False)
        lights = est.step(m, 1)
        assert lights.solid_angle[0] == pytest.approx(omega, rel=0.02)
        region = TrackedCellEstimator(sources=False, sun_cone="region").step(m, 1)
        assert region.solid_angle[0] == pytest.approx(4 * np.pi, rel=1e-6)   # the whole sphere


def test_cone_solid_angle_edges():
    np.testing.assert_allclose(cone_solid_angle([2.0, 0.0, 1.0], [0.5, 0.0, 2.0], [9.0, 7.0, 9.0]),
                               [np.pi, 7.0, 4 * np.pi])
    with pytest.raises(ValueError, match="sun_cone"):
        TrackedCellEstimator(sun_cone="area")


def test_fine_exact_field_agrees_with_subdivided_quadrature_and_softens_a_one_pixel_sun():
    m = np.full((32, 64, 3), 0.05, np.float32)
    m[9, 20] = (4000.0, 3000.0, 2000.0)                # a one-pixel sun, 45° up
    scene = metrics.ShadowScene(grid=32)
    fine = shadow_disk.shadow_exact_fine(m, scene, bright=4, subdivide=8)
    ref = metrics.shadow_exact(metrics.pixel_moments.MapQuadrature(m, subdivide=8), scene)
    assert metrics.relative_rms(fine, ref) < 0.01
    coarse = metrics.shadow_exact(m, scene)
    assert metrics.relative_rms(coarse, ref) > 3 * metrics.relative_rms(fine, ref)


def test_irradiance_of_disks_matches_the_cone_integral():
    """Normals that see the whole cone get rgb (1 + cos a)/2 (n·d); the mean over all normals
    is the light's energy / 4."""
    a = 0.4
    light = _light([0.0, 0.6, 0.8], [2.0, 2.0, 2.0], 2 * np.pi * (1 - np.cos(a)))
    n = metrics.fibonacci_sphere(4096)
    e = shadow_disk.irradiance_disk_lights(light, n, samples=256)[:, 0]
    cos = n @ light.directions[0]
    full = cos > np.sin(a) + 1e-9                      # sees all of the cone
    np.testing.assert_allclose(e[full], 2.0 * (1 + np.cos(a)) / 2 * cos[full], rtol=2e-3)
    assert e.mean() == pytest.approx(2.0 / 4, rel=5e-3)
