"""Greedy clustering (paper 4.3): native grid search against the brute-force numpy reference."""
import numpy as np
import pytest

from vem_lights.core import native
from vem_lights.core.lights import Lights
from vem_lights.core.temporal.clustering import Clusterer, cluster_lights, cluster_radius


def random_lights(n, seed, clumped=True):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    if clumped:   # bunches on the φ = ±π seam, at the zenith and off-axis
        centres = np.array([[-1, 1e-9, 0], [-1, -1e-9, 0], [0, 0, 1], [0.6, 0, 0.8]])
        m = rng.random(n) < 0.6
        d[m] = centres[rng.integers(0, 4, m.sum())] + 0.05 * d[m] / np.linalg.norm(d[m], axis=1, keepdims=True)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    ids = rng.permutation(4 * n)[:n]
    return Lights(ids, d, rng.random((n, 3)), rng.random(n))


@pytest.mark.parametrize("q", [1, 8, 64, 200])
@pytest.mark.parametrize("seed", [0, 1])
def test_native_equals_reference(q, seed):
    lights = random_lights(300, seed)
    a = cluster_lights(lights, q)
    b = cluster_lights(lights, q, use_native=False)
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_array_equal(a.meta["labels"], b.meta["labels"])
    np.testing.assert_allclose(a.directions, b.directions, atol=1e-12)
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-12)
    np.testing.assert_allclose(a.solid_angle, b.solid_angle, rtol=1e-12)
    assert len(a) <= q
    np.testing.assert_allclose(a.rgb.sum(0), lights.rgb.sum(0), rtol=1e-12)


def test_radius_formula():
    assert cluster_radius(64) == pytest.approx(1.85 * np.arcsin(np.sqrt(2 / 64)))
    assert cluster_radius(64, domain="sphere") == pytest.approx(1.85 * np.arcsin(np.sqrt(4 / 64)))
    assert cluster_radius(1) == pytest.approx(min(np.pi, 1.85 * np.pi / 2))
    with pytest.raises(ValueError, match="positive integer"):
        cluster_radius(0)
    with pytest.raises(ValueError, match="domain"):
        cluster_radius(4, domain="torus")


def test_identity_is_the_first_member_and_survives_unrelated_changes():
    lights = random_lights(200, 5)
    c = Clusterer(256)
    a = c.cluster(lights, 32)
    order = np.argsort(lights.ids)
    assert np.all(np.diff(a.ids) > 0)
    sorted_ids = lights.ids[order]
    labels = a.meta["labels"]
    for k, cid in enumerate(a.ids):
        assert sorted_ids[np.argmax(labels == k)] == cid
    # Same lights shuffled: same clusters (the order that counts is the id order).
    perm = np.random.default_rng(0).permutation(200)
    b = c.cluster(Lights(lights.ids[perm], lights.directions[perm], lights.rgb[perm],
                         lights.solid_angle[perm]), 32)
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_allclose(a.directions, b.directions, atol=1e-12)


@pytest.mark.needs_native   # the native binding's own argument checks
def test_bad_input():
    err = native.error_type()
    lights = random_lights(10, 2)
    lights.rgb[3, 1] = np.nan
    with pytest.raises(err, match="NaN or Inf"):
        cluster_lights(lights, 4)
    with pytest.raises(ValueError, match="capacity"):
        Clusterer(4).cluster(random_lights(10, 2), 4)
    with pytest.raises(err, match="eps"):
        Clusterer(16).cluster(random_lights(10, 2), 4, eps=4.0)
