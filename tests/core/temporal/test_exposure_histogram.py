"""The exposure's log-luminance histogram in C (native/src/vem_loghist.c, read through
map_blocks.NativeBlocks.log_quantiles) against its numpy reference (exposure_reference.py):
exact bins, the same histogram and top bit for bit on seeded random families of maps, the same
quantiles as exposure.log_quantiles, and bad input refused."""
import numpy as np
import pytest

from vem_lights.core import native
from vem_lights.core.envmap import pixel_solid_angles
from vem_lights.core.temporal import exposure, exposure_reference as ref

needs_native = pytest.mark.skipif(not native.available(), reason="native module not built")


def test_bins_are_exact_floor_of_64_log2():
    rng = np.random.default_rng(7)
    e = rng.integers(-126, 128, 200000)
    lum = (rng.uniform(1.0, 2.0, e.size) * 2.0 ** e.astype(np.float64)).astype(np.float32)
    # bin edges themselves and one float either side of them
    k = np.arange(ref.BINS_PER_STOP + 1)
    edge = (2.0 ** (k / ref.BINS_PER_STOP)).astype(np.float32)
    edges = np.concatenate([edge, np.nextafter(edge, np.float32(0)), np.nextafter(edge, np.float32(3))]) * np.float32(2.0 ** -20)
    lum = np.concatenate([lum, edges, 2.0 ** np.arange(-126, 128, dtype=np.float64).astype(np.float32)])
    lum = lum[np.isfinite(lum) & (lum > 0)]
    want = 1 + np.floor(ref.BINS_PER_STOP * (np.log2(lum.astype(np.float64)) - ref.MIN_EXP)).astype(np.int64)
    np.testing.assert_array_equal(ref.log_bins(lum), want)
    tiny = np.array([0.0, 1e-45, np.nextafter(np.float32(2.0 ** -126), np.float32(0))], np.float32)
    np.testing.assert_array_equal(ref.log_bins(tiny), 0)


def random_map(seed):
    rng = np.random.default_rng(seed)
    w, h = int(rng.integers(1, 300)), int(rng.integers(1, 160))
    rgb = np.exp(rng.normal(0.0, rng.uniform(0.1, 5.0), (h, w, 3))) * 10.0 ** rng.uniform(-25, 30)
    if seed % 3 == 0:
        rgb[rng.random((h, w)) < 0.3] = 0.0                       # black pixels
    if seed % 5 == 0:
        rgb[rng.random((h, w)) < 0.1] = 1e-40                     # subnormal channels
    if seed % 4 == 1:
        y, x = int(rng.integers(h)), int(rng.integers(w))
        rgb[y, x] *= 1e6                                           # a sun
    return ("latlong", "polar_hemi")[seed % 2], np.ascontiguousarray(rgb, np.float32)


@needs_native
@pytest.mark.parametrize("seed", range(24))
def test_c_histogram_matches_numpy_bit_for_bit(seed):
    layout, rgb = random_map(seed)
    h, w = rgb.shape[:2]
    om = pixel_solid_angles(layout, w, h)
    mod = native.load()
    hist = np.zeros(mod.LOG_HIST_BINS)
    top = mod.log_histogram(rgb, om, hist)
    want, want_top = ref.log_histogram(rgb, np.repeat(om, w))
    assert mod.LOG_HIST_BINS == ref.BINS
    assert top == want_top, f"seed {seed}: top {top} vs {want_top}"
    np.testing.assert_array_equal(hist, want, err_msg=f"seed {seed}: {layout} {w}x{h}")


@needs_native
@pytest.mark.parametrize("seed", range(24))
def test_read_quantiles_match_log_quantiles(seed):
    from vem_lights.core.sampling.map_blocks import NativeBlocks
    layout, rgb = random_map(seed)
    h, w = rgb.shape[:2]
    b = NativeBlocks(layout, w, h, (1, 2, 8)[seed % 3])
    b.reduce(rgb)
    got = b.log_quantiles()
    want = exposure.log_quantiles(rgb, np.repeat(pixel_solid_angles(layout, w, h), w))
    if got is None:                          # too dark for the absolute bins: numpy measures it
        assert float(ref.luminance32(rgb).max()) < 2.0 ** (ref.MIN_EXP + exposure.RANGE_STOPS)
        return
    np.testing.assert_array_equal(got, want, err_msg=f"seed {seed}")


def test_dark_maps_fall_back_to_numpy():
    rgb = np.full((4, 8, 3), 1e-30, np.float32)
    rgb[1, 2] = 1e-27
    q = exposure.log_quantiles(rgb, np.ones(32))
    assert np.isfinite(q).any() and np.all(q[np.isfinite(q)] < -80)


@needs_native
def test_bad_input_is_refused():
    mod = native.load()
    err = native.error_type()
    rgb = np.ones((4, 8, 3), np.float32)
    hist = np.zeros(mod.LOG_HIST_BINS)
    with pytest.raises(err, match="row_weight"):
        mod.log_histogram(rgb, np.ones(3), hist)
    with pytest.raises(err, match="hist must have"):
        mod.log_histogram(rgb, np.ones(4), np.zeros(10))
    rgb[2, 3, 1] = np.nan
    with pytest.raises(err, match="NaN"):
        mod.log_histogram(rgb, np.ones(4), hist)
    rgb[2, 3, 1] = -1.0
    with pytest.raises(err, match="NaN, negative"):
        mod.log_histogram(rgb, np.ones(4), hist)


@needs_native
@pytest.mark.parametrize("seed", range(12))
def test_histogram_in_the_read_is_the_histogram_of_its_own_pass(seed):
    """blocks_read: the same block sums and total as blocks_reduce, the same histogram and top
    as log_histogram, and an exact copy of the map, bit for bit."""
    from vem_lights.core.sampling.map_blocks import NativeBlocks
    layout, rgb = random_map(seed + 100)
    h, w = rgb.shape[:2]
    f = (1, 2, 3, 8)[seed % 4]
    fused, plain = NativeBlocks(layout, w, h, f), NativeBlocks(layout, w, h, f)
    copy = np.full_like(rgb, np.nan)
    assert fused.reduce(rgb, histogram=True, copy=copy) == plain.reduce(rgb)
    np.testing.assert_array_equal(copy, rgb)
    np.testing.assert_array_equal(fused.sums, plain.sums)
    q = fused.log_quantiles()
    own = plain.log_quantiles()          # its own pass over the map
    np.testing.assert_array_equal(fused._hist, plain._hist)
    assert fused._top == plain._top
    if q is not None:
        np.testing.assert_array_equal(q, own)


@needs_native
def test_read_with_histogram_names_a_bad_pixel():
    mod = native.load()
    from vem_lights.core.sampling.map_blocks import NativeBlocks
    b = NativeBlocks("latlong", 16, 8, 2)
    rgb = np.ones((8, 16, 3), np.float32)
    rgb[3, 7, 2] = np.inf
    with pytest.raises(native.error_type(), match="row 3, column 7"):
        mod.blocks_read(b._ctx, rgb, b.sums, b.row_omega, np.zeros(mod.LOG_HIST_BINS), None)
    with pytest.raises(native.error_type(), match="hist must have"):
        mod.blocks_read(b._ctx, np.ones((8, 16, 3), np.float32), b.sums, b.row_omega, np.zeros(5), None)
    with pytest.raises(native.error_type(), match="row_weight must have"):
        mod.blocks_read(b._ctx, np.ones((8, 16, 3), np.float32), b.sums, np.ones(7),
                        np.zeros(mod.LOG_HIST_BINS), None)
    ok = np.ones((8, 16, 3), np.float32)
    with pytest.raises(native.error_type(), match="copy must not be rgb"):
        mod.blocks_read(b._ctx, ok, b.sums, None, None, ok)
    with pytest.raises(native.error_type(), match="copy must be 8 × 16"):
        mod.blocks_read(b._ctx, ok, b.sums, None, None, np.ones((8, 15, 3), np.float32))
    with pytest.raises(native.error_type(), match="needs row_weight"):
        mod.blocks_read(b._ctx, ok, b.sums, None, np.zeros(mod.LOG_HIST_BINS), None)
