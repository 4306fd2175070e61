"""The tracked estimator's C kernel (cells.py / vem_cells_*) against its numpy reference
(cells_reference.soft_assign, cell_sums; estimator_tracked._relax, _spread): on the bundled HDRIs, on a pan
across the seam frame by frame, through a light-count change, and its errors on bad input."""
import numpy as np
import pytest

from vem_lights.core import envmap, native
from vem_lights.core.envmap import LUMINANCE_REC709
from vem_lights.core.sampling import cells_reference as cr
from vem_lights.core.sampling import estimator_tracked as et
from vem_eval.sequences import camera_pan, changing_light_count

pytestmark = pytest.mark.skipif(not native.available(), reason="native module not built")

MAPS = ("sunset", "studio", "night", "courtyard")


def field_and_cells(layout, w, h, cap=64):
    from vem_lights.core.sampling.cells import NativeCells
    f = et._Field(layout, w, h)
    return f, NativeCells(w, h, f.pix, f.size, f.omega, cap)


def random_dirs(m, seed, hemi=False):
    d = np.random.default_rng(seed).normal(size=(m, 3))
    if hemi:
        d[:, 2] = np.abs(d[:, 2])
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def numpy_frame(f, rgb_w, dirs, iterations, soft=True):
    """iterations × _relax, then the final sums and spread, exactly as TrackedCellEstimator.step."""
    est = et.TrackedCellEstimator(soft=soft, use_native=False)
    lum = rgb_w @ LUMINANCE_REC709
    vals = np.concatenate([lum[:, None] * f.pix, rgb_w, f.omega[:, None]], axis=1)
    for _ in range(iterations):
        dirs = est._relax(f, dirs, vals)
    a, b, w = est._assign(f, dirs)
    sums = cr.cell_sums(a, b, w, vals[:, 3:], len(dirs))
    return dirs, sums[:, :3], sums[:, 3], est._spread(a, b, w, vals, len(dirs), dirs)


def assert_assign_equal(f, dirs, ref, got):
    """Same first/second everywhere except at floating near-ties (numpy's matmul rounds its
    own way), and there the shares agree; weights to 1e-9."""
    (a0, b0, w0), (a1, b1, w1) = ref, got
    same = (a0 == a1) & (b0 == b1)
    if not same.all():
        dots = f.pix @ dirs.T
        bad = np.flatnonzero(~same)
        gap = np.abs(dots[bad, a0[bad]] - dots[bad, b0[bad]])
        swapped = (a0[bad] == b1[bad]) & (b0[bad] == a1[bad])
        assert (swapped & (gap < 1e-13)).all() or (np.abs(dots[bad, b0[bad]] - dots[bad, b1[bad]]) < 1e-13).all()
        assert np.allclose(w0[bad], 0.5, atol=1e-9) or np.allclose(w0[bad], 1.0)
    np.testing.assert_allclose(w1[same], w0[same], rtol=0, atol=1e-9)


@pytest.fixture(scope="module")
def small_maps(bundled_maps):
    return {k: envmap.box_downsample(bundled_maps[k], 4) for k in MAPS}


@pytest.mark.parametrize("m", [1, 2, 7, 64])
def test_soft_assign_matches_numpy_on_hdris(small_maps, m):
    f, cells = field_and_cells("latlong", 256, 128)
    for k, name in enumerate(MAPS):
        dirs = random_dirs(m, k)
        ref = cr.soft_assign(f.pix, f.size, dirs)
        assert_assign_equal(f, dirs, ref, cells.assign(dirs, soft=True))
        hard = cells.assign(dirs, soft=False)
        np.testing.assert_array_equal(hard[0], np.argmax(f.pix @ dirs.T, axis=1))
        np.testing.assert_array_equal(hard[1], hard[0])
        assert (hard[2] == 1.0).all()


def test_coincident_lights_and_ties():
    f, cells = field_and_cells("latlong", 64, 32)
    dirs = random_dirs(12, 3)
    dirs[5] = dirs[2]                   # coincident: weight 1 to the lower index
    dirs[7] = f.pix[100]                # on a pixel centre
    dirs[8] = f.pix[100]
    a, b, w = cells.assign(dirs)
    ref = cr.soft_assign(f.pix, f.size, dirs)
    assert_assign_equal(f, dirs, ref, (a, b, w))
    assert a[100] == 7 and b[100] == 8 and w[100] == 1.0
    assert not (a == 5).any()


@pytest.mark.parametrize("iterations", [0, 1, 3])
@pytest.mark.parametrize("soft", [True, False])
def test_cell_sums_and_relax_match_numpy(small_maps, iterations, soft):
    f, cells = field_and_cells("latlong", 256, 128)
    for k, name in enumerate(MAPS):
        rgb_w = small_maps[name].reshape(-1, 3).astype(np.float64) * f.omega[:, None]
        if k == 1:
            rgb_w[: 40 * 256] = 0.0      # a removed region: empty cells up there
        dirs = random_dirs(64, 10 + k)
        d0, r0, s0, sp0 = numpy_frame(f, rgb_w, dirs, iterations, soft)
        d1, r1, s1, sp1 = cells.step(rgb_w, dirs, iterations, soft)
        np.testing.assert_allclose(d1, d0, rtol=0, atol=1e-9)
        np.testing.assert_allclose(r1, r0, rtol=1e-9, atol=1e-9 * r0.max())
        np.testing.assert_allclose(s1, s0, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(sp1, sp0, rtol=1e-9, atol=1e-9 * r0.max())
        np.testing.assert_allclose(r1.sum(0), rgb_w.sum(0), rtol=1e-12)   # exact partition
        assert (sp1 >= 0).all()


def test_polar_hemisphere_and_black_map():
    w, h = 360, 90
    f, cells = field_and_cells("polar_hemi", w, h, cap=300)
    dirs = random_dirs(300, 5, hemi=True)
    rgb_w = (np.random.default_rng(2).random((h * w, 3)) ** 8 * 50) * f.omega[:, None]
    d0, r0, s0, sp0 = numpy_frame(f, rgb_w, dirs, 1)
    d1, r1, s1, sp1 = cells.step(rgb_w, dirs, 1)
    np.testing.assert_allclose(d1, d0, atol=1e-9)
    np.testing.assert_allclose(r1, r0, rtol=1e-9, atol=1e-9 * r0.max())
    np.testing.assert_allclose(sp1, sp0, rtol=1e-9, atol=1e-9 * r0.max())
    d2, r2, s2, sp2 = cells.step(np.zeros_like(rgb_w), dirs, 2)
    np.testing.assert_array_equal(d2, dirs)          # zero energy vectors: nobody moves
    assert (r2 == 0).all() and (sp2 == 0).all()
    np.testing.assert_allclose(s2.sum(), f.omega.sum(), rtol=1e-12)


def assert_lights_close(a, b):
    np.testing.assert_array_equal(a.ids, b.ids)
    np.testing.assert_allclose(a.directions, b.directions, rtol=0, atol=1e-9)
    scale = max(b.rgb.max(), 1e-300)
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-9, atol=1e-9 * scale)
    np.testing.assert_allclose(a.solid_angle, b.solid_angle, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a.meta["spread"], b.meta["spread"], rtol=1e-9, atol=1e-9 * scale)
    np.testing.assert_array_equal(a.meta["source_group"], b.meta["source_group"])
    assert a.meta["sources"] == b.meta["sources"]
    assert a.meta["total_luminous_irradiance"] == pytest.approx(b.meta["total_luminous_irradiance"], rel=1e-12)


def test_estimator_native_matches_numpy_on_a_pan():
    seq = camera_pan("sunset", frames=8)
    nat, ref = et.TrackedCellEstimator(), et.TrackedCellEstimator(use_native=False)
    for frame in seq.frames:
        a, b = nat.step(frame, 64), ref.step(frame, 64)
        assert_lights_close(a, b)
    assert nat._field[1].cells is not None and ref._field[1].cells is None


@pytest.mark.parametrize("soft", [True, False])
def test_estimator_native_matches_numpy_on_a_polar_map(soft):
    """Polar-hemisphere layout, 300 lights, a map that brightens frame by frame (the tracked
    steps then reuse the last assignment in C), soft and hard cells."""
    rng = np.random.default_rng(4)
    base = (rng.random((90, 360, 3)) ** 8 * 50).astype(np.float32)
    kw = dict(layout="polar_hemi", soft=soft, iterations=2)
    nat, ref = et.TrackedCellEstimator(**kw), et.TrackedCellEstimator(use_native=False, **kw)
    for t in range(3):
        frame = base * np.float32(1 + 0.1 * t)
        assert_lights_close(nat.step(frame, 300), ref.step(frame, 300))


def test_estimator_native_matches_numpy_through_count_changes():
    seq = changing_light_count("sunset", frames=4, schedule=((0, 40),), deg_per_frame=0.7)
    nat, ref = et.TrackedCellEstimator(iterations=2), et.TrackedCellEstimator(iterations=2, use_native=False)
    for frame, n in zip(seq.frames, (40, 41, 30, 200)):
        assert_lights_close(nat.step(frame, n), ref.step(frame, n))


def test_estimator_falls_back_to_numpy_without_the_module(monkeypatch):
    seq = camera_pan("sunset", frames=2)
    monkeypatch.setattr(native, "available", lambda: False)
    e = et.TrackedCellEstimator()
    L = e.step(seq.frames[0], 16)
    assert e._field[1].cells is None
    monkeypatch.undo()
    assert_lights_close(L, et.TrackedCellEstimator(use_native=False).step(seq.frames[0], 16))


def test_bad_input_names_what_is_wrong():
    err = native.error_type()
    f, cells = field_and_cells("latlong", 16, 8, cap=4)
    rgb_w = np.ones((128, 3)) * f.omega[:, None]
    dirs = random_dirs(3, 0)
    with pytest.raises(err, match="light count must be 1"):
        cells.step(rgb_w, np.zeros((0, 3)), 1)
    with pytest.raises(err, match="dirs_in must have 2 dimensions with last size 3"):
        cells.step(rgb_w, dirs[:, :2], 1)
    with pytest.raises(err, match="rgb_w must have one row per pixel of the 16 × 8 field"):
        cells.step(rgb_w[:100], dirs, 1)
    mod = native.load()
    outs = (dirs.copy(), dirs.copy(), np.empty(3), np.empty(3))
    with pytest.raises(err, match="rgb_w must have dtype float64"):
        mod.cells_step(cells._ctx, rgb_w.astype(np.float32), dirs, 1, True, *outs)
    with pytest.raises(err, match="spread_out need"):
        mod.cells_step(cells._ctx, rgb_w, dirs, 1, True, *outs[:3], np.empty(2))
    bad = dirs.copy()
    bad[2, 1] = np.nan
    with pytest.raises(err, match="light direction 2 is NaN or Inf"):
        cells.step(rgb_w, bad, 1)
    with pytest.raises(err, match="light direction 1 is not a unit vector"):
        cells.assign(dirs * np.array([[1], [1.1], [1]]))
    px = rgb_w.copy()
    px[16 * 3 + 5, 2] = np.nan
    with pytest.raises(err, match=r"row 3, column 5"):
        cells.step(px, dirs, 1)
    px[16 * 3 + 5, 2] = -1.0
    with pytest.raises(err, match=r"negative.*row 3, column 5"):
        cells.step(px, dirs, 0)
    with pytest.raises(err, match="iterations must be 0"):
        cells.step(rgb_w, dirs, 10 ** 6)
    with pytest.raises(err, match="pix, size and omega need width × height = 128 rows"):
        mod.cells_new(16, 8, f.pix[:100], f.size, f.omega, 4)
    pix = f.pix.copy()
    pix[20] *= 2
    with pytest.raises(err, match=r"pixel 20 \(row 1, column 4\)"):
        mod.cells_new(16, 8, pix, f.size, f.omega, 4)
    with pytest.raises(err, match="light capacity"):
        mod.cells_new(16, 8, f.pix, f.size, f.omega, 0)
    with pytest.raises(err, match="cells must be a context"):
        mod.cells_step(object(), rgb_w, dirs, 1, True, dirs.copy(), dirs.copy(), np.empty(3), np.empty(3))


@pytest.mark.parametrize("soft", [True, False])
def test_step_map_equals_step_on_rgb_omega(small_maps, soft):
    """cells_step_map (float32 map + source mask, rgb·Ω in C) gives the bits of cells_step on
    numpy's float64(rgb)·Ω with the masked pixels zeroed, frame after frame (tracking), and the
    masked pixels are not read (a NaN there is ignored)."""
    f, a = field_and_cells("latlong", 256, 128)
    _, b = field_and_cells("latlong", 256, 128)
    da = db = random_dirs(64, 7)
    for k, name in enumerate(MAPS):
        rgb = np.ascontiguousarray(small_maps[name], np.float32)
        mask = rgb @ LUMINANCE_REC709.astype(np.float32) > np.quantile(rgb[..., 1], 0.999)
        rgb_w = rgb.reshape(-1, 3).astype(np.float64) * f.omega[:, None]
        assert 0 < mask.sum() < mask.size
        rgb_w[mask.ravel()] = 0.0
        holed = rgb.copy()
        holed[mask] = np.nan
        ra, rb = a.step_map(holed, mask, da, 1, soft), b.step(rgb_w, db, 1, soft)
        for x, y in zip(ra, rb):
            np.testing.assert_array_equal(x, y)
        da, db = ra[0], rb[0]
    np.testing.assert_array_equal(a.step_map(small_maps["night"], None, da, 1, soft)[1],
                                  b.step(small_maps["night"].reshape(-1, 3).astype(np.float64) * f.omega[:, None], db, 1, soft)[1])


def test_step_map_bad_input():
    err = native.error_type()
    f, cells = field_and_cells("latlong", 16, 8, cap=4)
    dirs = random_dirs(3, 0)
    rgb = np.ones((8, 16, 3), np.float32)
    with pytest.raises(err, match="rgb must be 8 × 16 × 3"):
        cells.step_map(np.ones((16, 8, 3), np.float32), None, dirs)
    with pytest.raises(err, match="mask must be 8 × 16"):
        cells.step_map(rgb, np.zeros((8, 15), bool), dirs)
    mod = native.load()
    outs = (dirs.copy(), dirs.copy(), np.empty(3), np.empty(3))
    with pytest.raises(err, match="rgb must have dtype float32"):
        mod.cells_step_map(cells._ctx, rgb.astype(np.float64), None, dirs, 1, True, *outs)
    with pytest.raises(err, match="mask must have dtype bool"):
        mod.cells_step_map(cells._ctx, rgb, np.zeros((8, 16), np.uint8), dirs, 1, True, *outs)
    px = rgb.copy()
    px[3, 5, 1] = -1.0
    with pytest.raises(err, match=r"row 3, column 5"):
        cells.step_map(px, None, dirs)
    m = np.zeros((8, 16), bool)
    m[3, 5] = True
    cells.step_map(px, m, dirs)          # the masked pixel is not read
