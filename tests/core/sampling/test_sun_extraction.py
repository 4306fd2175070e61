"""Compact-source extraction: a disc added to a sky is found with its exact power and direction,
an overcast (smooth) sky yields none, the seam joins a source split across u = 0."""
import numpy as np
import pytest

from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles
from vem_lights.core.sampling.sun_extraction import find_compact_sources, light_spacing
from vem_eval.sequences.map_ops import add_disc, pixel_dirs


def sky(h=64, w=128):
    d = pixel_dirs(w, h)
    return (np.clip(d[..., 2:3], 0, None) * 0.5 + 0.1 + 0 * d).astype(np.float32)


def power(rgb):
    om = pixel_solid_angles("latlong", rgb.shape[1], rgb.shape[0])
    return float(((rgb.astype(np.float64) @ LUMINANCE_REC709) * om[:, None]).sum())


def test_smooth_sky_has_no_compact_source():
    assert len(find_compact_sources(sky(), 64)) == 0


@pytest.mark.parametrize("direction", [(0.6, 0.3, 0.5), (-1.0, 0.001, 0.3)])   # second: on the seam
def test_sun_found_with_exact_power_and_direction(direction):
    base = sky()
    d = np.asarray(direction) / np.linalg.norm(direction)
    lit = add_disc(base, d, 5.0, [30.0, 30.0, 30.0])
    src = find_compact_sources(lit, 64)
    assert len(src) >= 1 and set(src.source) == {0}
    # All its lights together: the energy of its pixels, centred on the disc.
    om = pixel_solid_angles("latlong", lit.shape[1], lit.shape[0])
    want = (lit.astype(np.float64) * om[:, None, None])[src.mask].sum(0)
    np.testing.assert_allclose(src.rgb.sum(0), want, rtol=1e-9)
    assert src.rgb.sum(0) @ LUMINANCE_REC709 > 30.0   # the disc, plus the sky under it
    c = (src.rgb @ LUMINANCE_REC709) @ src.directions
    assert np.degrees(np.arccos(np.clip(c @ d / np.linalg.norm(c), -1, 1))) < 1.0
    assert len(src) <= 4 and src.radius[0] < 0.5 * light_spacing(64)
    # One connected source even when the disc straddles the seam.
    assert src.mask[:, 0].any() == src.mask[:, -1].any()


def test_budget_limits_source_lights():
    lit = add_disc(sky(), (0.6, 0.3, 0.5), 2.0, [30.0] * 3)
    assert len(find_compact_sources(lit, 1)) == 0          # one light must sample everything
    assert len(find_compact_sources(lit, 2)) == 1


def test_moment_lights_reproduce_centroid_and_covariance():
    from vem_lights.core.sampling.sun_extraction import moment_lights, tangent_frame
    rng = np.random.default_rng(3)
    c0 = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    a, b = tangent_frame(c0)
    xy = rng.normal(size=(40, 2)) * [0.02, 0.006] @ np.array([[0.8, 0.6], [-0.6, 0.8]])
    pix = c0 + xy[:, :1] * a + xy[:, 1:] * b
    pix /= np.linalg.norm(pix, axis=1, keepdims=True)
    e = rng.uniform(0.5, 2.0, 40)
    v = e @ pix
    c = v / np.linalg.norm(v)

    def moments(d, w):
        a, b = tangent_frame(c)
        x = np.stack([d @ a, d @ b], 1) / (d @ c)[:, None]
        w = w / w.sum()
        mu = w @ x
        return mu, (w[:, None] * (x - mu)).T @ (x - mu)

    mu_p, cov_p = moments(pix, e)
    lights = moment_lights(pix, e, c, 4)
    mu_l, cov_l = moments(lights, np.ones(4))
    np.testing.assert_allclose(mu_l, mu_p, atol=1e-12)
    np.testing.assert_allclose(cov_l, cov_p, rtol=1e-9, atol=1e-15)
    two = moment_lights(pix, e, c, 2)                      # major axis only
    mu2, cov2 = moments(two, np.ones(2))
    lam = np.linalg.eigvalsh(cov_p)
    assert np.trace(cov2) == pytest.approx(lam[1], rel=1e-9)


@pytest.mark.parametrize("split", ["moments", "pixels"])
def test_source_lights_keep_power_for_both_splits(split):
    lit = add_disc(sky(), (0.6, 0.3, 0.5), 5.0, [30.0] * 3)
    src = find_compact_sources(lit, 64, split=split)
    om = pixel_solid_angles("latlong", lit.shape[1], lit.shape[0])
    want = (lit.astype(np.float64) * om[:, None, None])[src.mask].sum(0)
    np.testing.assert_allclose(src.rgb.sum(0), want, rtol=1e-9)
    assert sorted(src.role.tolist()) == list(range(len(src)))
    with pytest.raises(ValueError, match="split"):
        find_compact_sources(lit, 64, split="grid")


def test_keep_counts_holds_a_sources_light_count():
    lit = add_disc(sky(), (0.6, 0.3, 0.5), 0.5, [3000.0] * 3)     # a sub-pixel sun
    one = find_compact_sources(lit, 64)
    if len(one) != 1:
        pytest.skip("the disc spans more than one pixel at this resolution")
    held = find_compact_sources(lit, 64, keep_counts=(one.directions, np.array([4])))
    assert len(held) == 4
    np.testing.assert_allclose(held.directions, np.repeat(one.directions, 4, 0), atol=1e-12)
    far = find_compact_sources(lit, 64, keep_counts=(-one.directions, np.array([4])))
    assert len(far) == 1


def test_pixel_directions_at_equals_the_full_field():
    from vem_lights.core.sampling.estimators import pixel_centre_directions, pixel_directions_at
    for layout, w, h in (("latlong", 256, 128), ("polar_hemi", 360, 90), ("latlong", 7, 3)):
        idx = np.random.default_rng(0).integers(0, w * h, 500)
        np.testing.assert_array_equal(pixel_directions_at(layout, w, h, idx),
                                      pixel_centre_directions(layout, w, h)[idx])
