"""The default path's faster frame against its references: the cells kernel that skips the
per-pixel search for tiles inside one cell and reads the sources' held share in C
(vem_cells_step_shared) against the numpy cells on seeded random families of maps, lights,
layouts and shares; the reuse of a frame's read; bad shares; and the static errors of the
default estimator at N = 16 … 1024 against its numpy reference (within 2 %)."""
import numpy as np
import pytest

from vem_lights.core import envmap, native
from vem_lights.core.sampling import estimator_tracked as et

from test_tracked_native import field_and_cells, numpy_frame, random_dirs

pytestmark = pytest.mark.skipif(not native.available(), reason="native module not built")

SHAPES = (("latlong", 128, 64), ("latlong", 96, 40), ("polar_hemi", 90, 24), ("latlong", 200, 100))


def random_case(seed, bundled_maps):
    """(layout, w, h, rgb float32, held (h, w), dirs, iterations, soft) drawn from the seed."""
    rng = np.random.default_rng(seed)
    layout, w, h = SHAPES[seed % len(SHAPES)]
    if seed % 2 and layout == "latlong" and w == 128:
        rgb = envmap.box_downsample(bundled_maps[("sunset", "forest", "night", "studio")[seed // 2 % 4]], 8)
    else:
        rgb = np.exp(rng.normal(0.0, 1.5, (h, w, 3)))
        for _ in range(int(rng.integers(1, 4))):          # a few small hot spots
            y, x = int(rng.integers(h)), int(rng.integers(w))
            rgb[max(y - 1, 0): y + 2, max(x - 1, 0): x + 2] *= 10.0 ** rng.uniform(2, 5)
    rgb = np.ascontiguousarray(rgb, np.float32)
    held = np.zeros((h, w))
    for _ in range(int(rng.integers(0, 4))):               # source windows: shares ramping to 1
        y, x, r = int(rng.integers(h)), int(rng.integers(w)), int(rng.integers(1, 6))
        yy, xx = np.mgrid[0:h, 0:w]
        d = np.hypot(yy - y, np.minimum(np.abs(xx - x), w - np.abs(xx - x)))
        held = np.maximum(held, np.clip(1.5 - d / r, 0.0, 1.0) * rng.uniform(0.2, 1.0))
    m = int(rng.choice([1, 2, 3, 17, 64, 250]))
    dirs = random_dirs(m, seed + 100, hemi=layout == "polar_hemi")
    return layout, w, h, rgb, held, dirs, int(rng.integers(0, 3)), bool(rng.integers(2))


@pytest.mark.parametrize("seed", range(12))
def test_shared_step_matches_numpy_on_random_families(seed, bundled_maps):
    layout, w, h, rgb, held, dirs, iters, soft = random_case(seed, bundled_maps)
    f, cells = field_and_cells(layout, w, h, cap=len(dirs))
    cell_map = (rgb * (1.0 - held)[..., None]).astype(np.float32)   # what the numpy estimator shares
    rgb_w = cell_map.reshape(-1, 3).astype(np.float64) * f.omega[:, None]
    ref = numpy_frame(f, rgb_w, dirs, iters, soft)
    got = cells.step_shared(rgb, held, dirs, iters, soft)
    what = f"seed {seed}: {layout} {w}x{h}, m={len(dirs)}, iterations={iters}, soft={soft}"
    scale = max(ref[1].max(), 1e-300)
    np.testing.assert_allclose(got[0], ref[0], rtol=0, atol=1e-9, err_msg=what)
    np.testing.assert_allclose(got[1], ref[1], rtol=1e-9, atol=1e-9 * scale, err_msg=what)
    np.testing.assert_allclose(got[2], ref[2], rtol=1e-9, atol=1e-12, err_msg=what)
    np.testing.assert_allclose(got[3], ref[3], rtol=1e-9, atol=1e-9 * scale, err_msg=what)
    np.testing.assert_allclose(got[1].sum(0), rgb_w.sum(0), rtol=1e-12, err_msg=what)   # exact partition
    # The same numbers as the float32 cell map handed over whole (step_map), bit for bit.
    _, other = field_and_cells(layout, w, h, cap=len(dirs))
    for x, y in zip(got, other.step_map(cell_map, None, dirs, iters, soft)):
        np.testing.assert_array_equal(x, y, err_msg=what)


@pytest.mark.parametrize("soft", [True, False])
def test_same_frame_reuses_the_read_bit_for_bit(bundled_maps, soft):
    rgb = np.ascontiguousarray(envmap.box_downsample(bundled_maps["courtyard"], 8), np.float32)
    held = np.zeros(rgb.shape[:2])
    held[10:14, 30:37] = 0.75
    f, a = field_and_cells("latlong", 128, 64)
    _, b = field_and_cells("latlong", 128, 64)
    d = random_dirs(64, 3)
    first_a = a.step_shared(rgb, held, d, 1, soft)
    first_b = b.step_shared(rgb, held, d, 1, soft)
    moved = first_a[0] @ et.rotation_from_vector(np.array([0.0, 0.01, 0.02])).T
    again = a.step_shared(rgb, held, moved, 0, soft, same_frame=True)
    fresh = b.step_shared(rgb, held, moved, 0, soft, same_frame=False)
    for x, y in zip(first_a + again, first_b + fresh):
        np.testing.assert_array_equal(x, y)


def test_shared_step_bad_share_names_the_pixel():
    err = native.error_type()
    f, cells = field_and_cells("latlong", 16, 8, cap=4)
    rgb = np.ones((8, 16, 3), np.float32)
    held = np.zeros((8, 16))
    held[2, 5] = 1.5
    with pytest.raises(err, match="row 2, column 5"):
        cells.step_shared(rgb, held, random_dirs(3, 0), 1)
    held[2, 5] = np.nan
    with pytest.raises(err, match="row 2, column 5"):
        cells.step_shared(rgb, held, random_dirs(3, 0), 1)
    with pytest.raises(err, match="held must be 8 × 16"):
        cells.step_shared(rgb, np.zeros((8, 15)), random_dirs(3, 0), 1)


@pytest.mark.parametrize("name", ["sunset", "courtyard"])
def test_static_errors_match_the_numpy_reference_for_n_16_to_1024(bundled_maps, name):
    """The default estimator's shadow and irradiance errors (one frame, unfiltered) with the
    C kernels within 2 % of the numpy reference path at every N."""
    from vem_eval.metrics.irradiance import irradiance_error, irradiance_exact
    from vem_eval.metrics.normals import fibonacci_sphere
    from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler
    rgb = np.ascontiguousarray(envmap.box_downsample(bundled_maps[name], 4), np.float32)   # 256×128
    scene = ShadowScene(grid=12)
    sx = shadow_exact(rgb, scene)
    nrm = fibonacci_sphere(128)
    ix = irradiance_exact(rgb, nrm, subdivide=1)
    for n in (16, 64, 256, 1024):
        fast = TemporalSampler.from_options(n, filter=None, capacity=4096).step(rgb)
        ref = TemporalSampler.from_options(n, filter=None, capacity=4096, tracked_options={"use_native": False}).step(rgb)
        for metric, a, b in (("shadow", shadow_error(fast, exact=sx, scene=scene), shadow_error(ref, exact=sx, scene=scene)),
                             ("irradiance", irradiance_error(fast, exact=ix, normals=nrm),
                              irradiance_error(ref, exact=ix, normals=nrm))):
            assert abs(a - b) <= 0.02 * b + 1e-12, f"{name} N={n} {metric}: C {a:.5f} vs numpy {b:.5f}"


def test_block_level_keeps_static_errors_and_pan_stability_of_every_pixel(bundled_maps):
    """At 1024×512 the default block level (Settings.block_pixels_per_light: 4 × 4 blocks at
    N = 16, 2 × 2 at N = 64) against the cells on every pixel: the static shadow and irradiance
    errors, and a seeded pan's flicker and light-set motion, no more than 2 % above (lower is
    no regression: on courtyard at N = 64 the level's shadow error is 5 % below)."""
    from vem_eval.metrics.irradiance import irradiance_error, irradiance_exact
    from vem_eval.metrics.normals import fibonacci_sphere
    from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact
    from vem_eval.stability_suite import describe, run_case
    from vem_lights.core.pipeline.settings import DEFAULTS
    from vem_lights.core.sampling.map_blocks import block_factor
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler
    assert DEFAULTS.block_pixels_per_light > 0
    rgb = np.ascontiguousarray(bundled_maps["courtyard"], np.float32)
    scene = ShadowScene(grid=8)
    sx = shadow_exact(rgb, scene)
    nrm = fibonacci_sphere(128)
    ix = irradiance_exact(rgb, nrm, subdivide=1)
    for n in (16, 64):
        assert block_factor(1024, 512, n, DEFAULTS.block_pixels_per_light) >= 2
        level = TemporalSampler.from_options(n, filter=None).step(rgb)
        every = TemporalSampler.from_options(n, filter=None, tracked_options={"pixels_per_light": 0}).step(rgb)
        for metric, a, b in (("shadow", shadow_error(level, exact=sx, scene=scene), shadow_error(every, exact=sx, scene=scene)),
                             ("irradiance", irradiance_error(level, exact=ix, normals=nrm),
                              irradiance_error(every, exact=ix, normals=nrm))):
            assert a <= 1.02 * b, f"courtyard N={n} {metric}: level {a:.5f} vs every pixel {b:.5f}"
    kw = dict(frames=8, shadow_every=8, grid=8, oversample=1, factor=1)
    lv = run_case("pan", "forest", 21, **kw)
    ev = run_case("pan", "forest", 21, pipeline={"tracked_options": {"pixels_per_light": 0}}, **kw)
    print(describe(lv), describe(ev), sep="\n")
    assert lv["flicker_pct"] <= 1.02 * ev["flicker_pct"], (describe(lv), describe(ev))
    assert lv["motion_ratio"] <= 1.02 * ev["motion_ratio"], (describe(lv), describe(ev))
    assert lv["blinks"] <= ev["blinks"], (describe(lv), describe(ev))


@pytest.mark.parametrize("soft", [True, False])
def test_block_level_same_frame_reuses_the_read_bit_for_bit(bundled_maps, soft):
    """step_frame's same_frame (the damping's second step on the block level) gives what a fresh
    read of the same sums gives."""
    from vem_lights.core.sampling.cells import NativeCells
    from vem_lights.core.sampling.map_blocks import NativeBlocks, block_field
    rgb = np.ascontiguousarray(envmap.box_downsample(bundled_maps["forest"], 4), np.float32)
    h, w = rgb.shape[:2]
    blocks = NativeBlocks("latlong", w, h, 2)
    blocks.reduce(rgb)
    pix, size, omega = block_field("latlong", w, h, 2)
    a, b = (NativeCells(-(-w // 2), -(-h // 2), pix, size, omega) for _ in range(2))
    d = random_dirs(48, 5)
    first_a = a.step_frame(blocks.sums, d, 1, soft)
    first_b = b.step_frame(blocks.sums, d, 1, soft)
    moved = first_a[0] @ et.rotation_from_vector(np.array([0.02, -0.01, 0.03])).T
    again = a.step_frame(blocks.sums, moved, 0, soft, same_frame=True)
    fresh = b.step_frame(blocks.sums, moved, 0, soft, same_frame=False)
    for x, y in zip(first_a + again, first_b + fresh):
        np.testing.assert_array_equal(x, y)
    # Other sums than the last call's are read again even when same_frame is asked.
    other = blocks.sums.copy()
    other[:, :3] *= 2.0
    other[:, 3:] *= 2.0
    twice = a.step_frame(other, moved, 0, soft, same_frame=True)
    np.testing.assert_allclose(twice[1], 2.0 * fresh[1], rtol=1e-12)


@pytest.mark.parametrize("kind", ["switch", "pan"])
def test_read_copy_of_the_frame_keeps_the_tracker_bit_for_bit(kind, monkeypatch):
    """The tracker's last frame copied by the C read (two rooms alternating) gives the outputs its
    own copy gives, on a lamp switched on and off (sudden births read the last frame) and a pan."""
    from vem_eval.sequences.random_motion import random_sequence
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler
    seq = random_sequence(kind, "studio", 11, frames=14, n=64)
    fast = TemporalSampler.from_options(64)
    outs = [fast.step(f) for f in seq.frames]
    assert fast.tracker._tracker.prev_rgb is not seq.frames[-1]
    np.testing.assert_array_equal(fast.tracker._tracker.prev_rgb, seq.frames[-1])
    monkeypatch.setattr(et.TrackedCellEstimator, "_spare_copy", lambda self, w, h: None)
    own = TemporalSampler.from_options(64)
    for f, a in zip(seq.frames, outs):
        b = own.step(f)
        np.testing.assert_array_equal(a.ids, b.ids)
        np.testing.assert_array_equal(a.directions, b.directions)
        np.testing.assert_array_equal(a.rgb, b.rgb)
