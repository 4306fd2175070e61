"""Compact-source extraction: a disc added to a sky is found with its exact power and direction,
an overcast (smooth) sky yields none, the seam joins a source split across u = 0."""
import numpy as np
import pytest

from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles
from vem_lights.core.sampling.sun_extraction import find_compact_sources, light_spacing
from vem_lights.core.sequences.map_ops import add_disc, pixel_dirs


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
