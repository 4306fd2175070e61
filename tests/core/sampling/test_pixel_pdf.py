"""Pixel weights (luminance × solid angle): native against the numpy reference, and bad input."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.errors import MapError
from vem_lights.core.pixel_pdf import pixel_pdf
from vem_lights.core.pixel_pdf_reference import pixel_pdf_reference


@pytest.mark.parametrize("layout,full", [("latlong", 4 * np.pi), ("polar_hemi", 2 * np.pi)])
def test_solid_angles_cover_the_domain(layout, full):
    for w, h in [(1, 1), (360, 90), (1024, 512), (7, 3)]:
        assert abs(envmap.pixel_solid_angles(layout, w, h).sum() * w - full) < 1e-12


@pytest.mark.parametrize("layout", ["latlong", "polar_hemi"])
def test_native_matches_reference_random_and_real(layout, bundled_maps):
    rng = np.random.default_rng(1)
    maps = [rng.random((90, 360, 3), dtype=np.float32) ** 8 * 100, bundled_maps["sunset"]]
    for m in maps:
        a, b = pixel_pdf(m, layout), pixel_pdf_reference(m, layout)
        np.testing.assert_allclose(a.weights, b.weights, rtol=1e-12, atol=0)
        assert a.total == pytest.approx(b.total, rel=1e-12)


def test_constant_map_total_is_4pi_times_luminance():
    m = np.full((64, 128, 3), 2.0, np.float32)
    assert pixel_pdf(m).total == pytest.approx(8 * np.pi, rel=1e-12)


@pytest.mark.parametrize("fn", [pixel_pdf, pixel_pdf_reference])
def test_bad_pixels_error_or_sanitize(fn):
    m = np.ones((4, 8, 3), np.float32)
    m[1, 2, 1] = np.nan
    with pytest.raises(MapError, match=r"non-finite pixel .*row 1, column 2"):
        fn(m)
    m[1, 2, 1] = 1
    m[3, 7, 0] = -0.5
    with pytest.raises(MapError, match=r"negative pixel .*row 3, column 7"):
        fn(m)
    m[0, 0, 2] = np.inf
    r = fn(m, sanitize=True)
    assert r.sanitized == 2 and np.isfinite(r.total)
    assert m[3, 7, 0] == -0.5, "sanitizing must not modify the caller's array"


@pytest.mark.parametrize("fn", [pixel_pdf, pixel_pdf_reference])
def test_bad_shapes_and_dtypes(fn):
    with pytest.raises(MapError, match="shape"):
        fn(np.ones((4, 8), np.float32))
    with pytest.raises(MapError, match="shape"):
        fn(np.ones((4, 8, 4), np.float32))
    with pytest.raises(MapError, match="float32"):
        fn(np.ones((4, 8, 3), np.float64))
    with pytest.raises(MapError, match="empty"):
        fn(np.ones((0, 8, 3), np.float32))
    with pytest.raises(MapError, match="layout"):
        fn(np.ones((4, 8, 3), np.float32), layout="cubemap")


def test_black_frame_is_flagged_not_nan():
    r = pixel_pdf(np.zeros((8, 16, 3), np.float32))
    assert r.total == 0.0 and r.is_black and np.all(r.weights == 0)


def test_non_contiguous_input_is_accepted():
    m = np.ones((8, 32, 3), np.float32)[:, ::2]
    assert pixel_pdf(m).total == pytest.approx(pixel_pdf_reference(m).total)


def test_pixel_directions_match_blender_convention():
    d = envmap.pixel_directions("latlong", 8, 4)
    assert d.shape == (4, 8, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=2), 1.0)
    # u = 0.5 − atan2(y, x)/2π: the image centre faces +X; rows go from the zenith down.
    u, f = envmap.direction_to_uv(d)
    np.testing.assert_allclose(u, np.broadcast_to((np.arange(8) + 0.5) / 8, (4, 8)))
    np.testing.assert_allclose(f, np.broadcast_to(((np.arange(4) + 0.5) / 4)[:, None], (4, 8)))
    assert envmap.direction_to_uv(np.array([1.0, 0, 0]))[0] == 0.5
