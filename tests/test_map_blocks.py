"""The block level of the tracked cells (map_blocks.py, native/src/vem_blocks.c): the C reduce,
bright-pixel components and exclusion against their numpy oracles on seeded random maps (the
failing seed is in the test id), compact sources from C equal to the numpy path, bad input,
and the static accuracy and stability of the default level within 2 % of the full-resolution
field."""
import cv2
import numpy as np
import pytest

from vem_lights.core import native
from vem_lights.core.errors import MapError
from vem_eval.metrics.error import relative_rms
from vem_eval.metrics.irradiance import irradiance_exact, irradiance_lights
from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact
from vem_eval.metrics.normals import fibonacci_sphere
from vem_lights.core.sampling import map_blocks as mb
from vem_lights.core.sampling.estimator_tracked import TrackedCellEstimator
from vem_lights.core.sampling.sun_extraction import find_compact_sources
from vem_lights.core.temporal.temporal_pipeline import TemporalPipeline
from vem_eval import stability_metrics as sm
from vem_eval.sequences import camera_pan, setting_sun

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
    ref, rt = mb.block_sums(m, layout, f)
    assert total == pytest.approx(rt, rel=1e-12)
    # Energy: exact to double rounding; the moment's partial sums are float over ≤ f rows.
    np.testing.assert_allclose(nb.sums[:, :3], ref[:, :3], rtol=1e-12, atol=1e-15 * np.abs(ref).max())
    np.testing.assert_allclose(nb.sums[:, 3:], ref[:, 3:], rtol=0, atol=1e-6 * np.abs(ref[:, 3:]).max())
    for thr in (0.0, 0.5, 1e3 * 0.2, 2e4):
        i1, c1 = nb.bright(thr)
        i2, c2 = mb.bright_pixels(m, thr)
        np.testing.assert_array_equal(i1, i2, err_msg=f"seed {seed} threshold {thr}")
        np.testing.assert_array_equal(c1, c2, err_msg=f"seed {seed} threshold {thr}")
    idx, _ = nb.bright(1e3 * 0.2)
    nb.exclude(idx)
    ref2, _ = mb.block_sums(m, layout, f, exclude=idx)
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


def test_bad_pixel_named_on_the_block_path():
    m = random_map(9, 64, 128)
    m[5, 7, 1] = np.nan
    est = TrackedCellEstimator()
    with pytest.raises(MapError, match="row 5.*column 7|5.*7"):
        est.step(m, 64)
    m[5, 7, 1] = -1.0
    with pytest.raises(MapError):
        est.step(m, 64)


def test_level_keeps_energy_exact(bundled_maps):
    m = np.ascontiguousarray(cv2.resize(bundled_maps["sunset"], (512, 256), interpolation=cv2.INTER_AREA))
    est = TrackedCellEstimator()
    lights = est.step(m, 64)
    _, total = mb.block_sums(m, "latlong", 1)
    assert lights.meta["total_luminous_irradiance"] == pytest.approx(total, rel=1e-9)


def test_static_accuracy_within_2_percent_of_full_resolution(bundled_maps):
    """Median over four bundled maps at 1024×512 of the irradiance (256 normals) and shadow
    (32² plane) errors at N = 16 and 64, where the default level is coarser than the map (block
    factor 4 and 2; from N = 256 on it is the full field at this size): within 2 % of the
    full-resolution field."""
    normals = fibonacci_sphere(256)
    scene = ShadowScene(grid=32)
    ns = (16, 64)
    assert all(mb.block_factor(1024, 512, n) > 1 for n in ns)   # the level is in use
    errs = {}
    for name in ("sunset", "city", "sunrise", "interior"):
        m = bundled_maps[name]
        ei, es = irradiance_exact(m, normals, subdivide=1), shadow_exact(m, scene)
        for n in ns:
            for ppl in (0, mb.DEFAULT_PIXELS_PER_LIGHT):
                est = TrackedCellEstimator(pixels_per_light=ppl)
                for _ in range(2):
                    lights = est.step(m, n)
                errs.setdefault((n, ppl), []).append(
                    (relative_rms(irradiance_lights(lights, normals), ei), shadow_error(lights, exact=es, scene=scene)))
    for n in ns:
        full = np.median(errs[(n, 0)], axis=0)
        lev = np.median(errs[(n, mb.DEFAULT_PIXELS_PER_LIGHT)], axis=0)
        assert np.all(lev <= 1.02 * full), (n, full, lev)


@pytest.mark.parametrize("make", [lambda: camera_pan("sunset", 12, factor=1),
                                  lambda: setting_sun("courtyard", 12, factor=1)], ids=["pan", "setting_sun"])
def test_stability_within_2_percent_of_full_resolution(make):
    """The default pipeline at 1024×512, N = 64 (block factor 2): irradiance flicker, light-set
    motion and shadow error within 2 % of the same pipeline on every pixel."""
    seq = make()
    h, w = seq.frames[0].shape[:2]
    assert mb.block_factor(w, h, 64) > 1
    nrm = fibonacci_sphere(256)
    ex = [irradiance_exact(f, nrm, subdivide=1) for f in seq.frames]
    fig = {}
    for ppl in (0, mb.DEFAULT_PIXELS_PER_LIGHT):
        p = TemporalPipeline(64, tracked_options=dict(pixels_per_light=ppl))
        st = [p.step(f) for f in seq.frames]
        d = int(round(p.delay_frames))
        motion, _ = sm.light_set_motion(st[d:], seq.rotation[: len(st) - d])
        fig[ppl] = np.array([sm.irradiance_flicker(st, ex, nrm, d), motion.mean(),
                             np.mean([relative_rms(irradiance_lights(st[t], nrm), ex[t - d]) for t in range(d, len(st))])])
    assert np.all(fig[mb.DEFAULT_PIXELS_PER_LIGHT] <= 1.02 * fig[0] + 1e-12), fig
