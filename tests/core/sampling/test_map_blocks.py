"""The block level of the tracked cells (map_blocks.py, native/src/vem_blocks.c): the C reduce,
bright-pixel components and exclusion against their numpy oracles on seeded random maps (the
failing seed is in the test id), compact sources from C equal to the numpy path, bad input,
(The estimator wiring of the level and its accuracy/stability tests were measured on this branch
before main's new estimator landed; docs/temporal.md.)"""
import cv2
import numpy as np
import pytest

from vem_lights.core import native
from vem_lights.core.sampling import map_blocks as mb
from vem_lights.core.sampling import map_blocks_reference as mbr
from vem_lights.core.sampling.sun_extraction import find_compact_sources

pytestmark = pytest.mark.skipif(not native.available(), reason="native module not built")


def random_map(seed, h, w, blobs=3):
    """Heavy-tailed sky plus a few very bright blobs, some on the seam or a pole row."""
    rng = np.random.default_rng(seed)
    m = (rng.lognormal(0.0, 1.5, (h, w, 3)) * 0.1).astype(np.float32)
    for k in range(blobs):
        r, c = rng.integers(0, h), (0 if k == 0 else rng.integers(0, w))
        rr, cc = rng.integers(1, 4, 2)
        for y in range(r - rr, r + rr + 1):
            for x in range(c - cc, c + cc + 1):
                if 0 <= y < h:
                    m[y, x % w] = rng.uniform(1e3, 1e5, 3)
    return m


CASES = [(seed, h, w, f, lay) for seed, (h, w), f, lay in [
    (0, (64, 128), 4, "latlong"), (1, (37, 91), 4, "latlong"), (2, (90, 360), 8, "polar_hemi"),
    (3, (17, 5), 2, "latlong"), (4, (128, 256), 1, "latlong"), (5, (50, 300), 16, "polar_hemi"),
    (6, (1, 1), 1, "latlong"), (7, (33, 65), 3, "latlong")]]


@pytest.mark.parametrize("seed,h,w,f,layout", CASES)
def test_reduce_bright_exclude_match_numpy(seed, h, w, f, layout):
    m = random_map(seed, h, w)
    nb = mb.NativeBlocks(layout, w, h, f)
    total = nb.reduce(m)
    ref, rt = mbr.block_sums(m, layout, f)
    assert total == pytest.approx(rt, rel=1e-12)
    # Energy: exact to double rounding; the moment's partial sums are float over ≤ f rows.
    np.testing.assert_allclose(nb.sums[:, :3], ref[:, :3], rtol=1e-12, atol=1e-15 * np.abs(ref).max())
    np.testing.assert_allclose(nb.sums[:, 3:], ref[:, 3:], rtol=0, atol=1e-6 * np.abs(ref[:, 3:]).max())
    for thr in (0.0, 0.5, 1e3 * 0.2, 2e4):
        i1, c1 = nb.bright(thr)
        i2, c2 = mbr.bright_pixels(m, thr)
        np.testing.assert_array_equal(i1, i2, err_msg=f"seed {seed} threshold {thr}")
        np.testing.assert_array_equal(c1, c2, err_msg=f"seed {seed} threshold {thr}")
    idx, _ = nb.bright(1e3 * 0.2)
    nb.exclude(idx)
    ref2, _ = mbr.block_sums(m, layout, f, exclude=idx)
    np.testing.assert_allclose(nb.sums[:, :3], ref2[:, :3], rtol=1e-12, atol=1e-15 * np.abs(ref).max())
    np.testing.assert_allclose(nb.sums[:, 3:], ref2[:, 3:], rtol=0, atol=1e-6 * np.abs(ref[:, 3:]).max())


def test_block_factor_leaves_enough_pixels_per_light():
    for w, h, n in [(1024, 512, 64), (256, 128, 64), (4096, 2048, 16), (360, 90, 300), (64, 32, 1024)]:
        f = mb.block_factor(w, h, n, 64)
        assert -(-w // f) * -(-h // f) >= 64 * n or f == 1
        assert f == 1 or -(-w // (2 * f)) * -(-h // (2 * f)) < 64 * n or 2 * f > min(w, h)
    assert mb.block_factor(1024, 512, 64, 0) == 1


@pytest.mark.parametrize("name", ["sunset", "city", "sunrise", "interior"])
@pytest.mark.parametrize("n", [16, 64, 256])
def test_sources_from_c_equal_numpy(bundled_maps, name, n):
    m = np.ascontiguousarray(cv2.resize(bundled_maps[name], (512, 256), interpolation=cv2.INTER_AREA))
    nb = mb.NativeBlocks("latlong", 512, 256, 4)
    nb.reduce(m)
    a = find_compact_sources(m, n, scan=nb)
    b = find_compact_sources(m, n)
    assert len(a) == len(b)
    np.testing.assert_array_equal(a.pixels, b.pixels)
    np.testing.assert_array_equal(a.source, b.source)
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-12)
    np.testing.assert_allclose(a.directions, b.directions, rtol=0, atol=1e-12)
