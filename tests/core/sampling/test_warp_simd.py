"""The HDS warp's AVX2 build (and the AVX2 block sums of its tables) against the generic build
(vem_sampler_set_simd), on seeded families of random maps and on degenerate ones: one bright
pixel, zero rows, a constant map, a black map, narrow and one-row maps, widths that end in a
partial block, points on and outside the square's edges. Both builds run the same
double-precision operations, so pixels must agree exactly and directions, densities and lights
far inside float32 rounding (the numpy reference is checked against the native sampler, in its
best build, in test_warp.py and test_sampling.py)."""
import numpy as np
import pytest

from vem_lights.core import envmap, native
from vem_lights.core.sampling import halton

mod = native.load()
GENERIC, AVX2 = 0, 1
pytestmark = pytest.mark.skipif(mod.simd_best() != AVX2, reason="this CPU or build has no AVX2 warp")

TOL = 1e-12   # float32 rounding is 6e-8: both builds must agree far inside it


def random_map(rng, h, w):
    """Heavy-tailed HDR-like radiance with a few hot spots."""
    rgb = (rng.random((h, w, 3)) ** 10 * 50).astype(np.float32)
    for _ in range(rng.integers(0, 4)):
        rgb[rng.integers(h), rng.integers(w)] *= 1e5
    return rgb


def degenerate_maps(rng):
    one = np.zeros((40, 80, 3), np.float32)
    one[17, 33] = 1e6                      # a single bright pixel
    rows = random_map(rng, 50, 120)
    rows[rng.random(50) < 0.5] = 0.0       # zero rows (zero-weight marginal knots)
    rows[:3] = 0.0
    cols = random_map(rng, 30, 64)
    cols[:, 8:40] = 0.0                    # zero blocks inside every row
    return {"single bright pixel": one, "zero rows": rows, "zero columns": cols,
            "constant": np.full((45, 180, 3), 0.8, np.float32),
            "black": np.zeros((20, 40, 3), np.float32),
            "narrow (w < 16)": random_map(rng, 24, 12), "one row": random_map(rng, 1, 64),
            "partial last block": random_map(rng, 33, 203)}


def edge_points(rng, n):
    """Halton points, the square's corners and edges, dyadic points that hit CDF steps of a
    constant map exactly, and points outside [0, 1]² (clamped by both builds)."""
    special = np.array([[0, 0], [1, 1], [0, 1], [1, 0], [0.5, 0.5], [0.25, 0.75], [-0.0, 0.5],
                        [-0.5, 0.3], [1.5, 0.2], [0.3, -2.0], [0.7, 9.0], [np.inf, 0.5], [0.5, -np.inf]])
    dyadic = rng.integers(0, 64, (64, 2)) / 64.0
    return np.concatenate([halton.halton_2d(n), special, dyadic, rng.random((n, 2))])


def warp_both(rgb, layout, pts):
    h, w = rgb.shape[:2]
    ctx = mod.sampler_new(w, h, max(len(pts), 1))
    out = {}
    for simd in (GENERIC, AVX2):   # the tables (block sums) and the warp, each in that build
        assert mod.sampler_set_simd(ctx, simd) == simd
        mod.sampler_build(ctx, rgb, envmap.layout_code(layout), 0, False)
        dirs, pix = np.empty((len(pts), 3)), np.empty(len(pts), np.int32)
        mod.sampler_warp(ctx, pts, dirs, pix)
        lights = np.empty((len(pts), 3)), np.empty((len(pts), 3)), np.empty(len(pts))
        black = mod.sampler_lights(ctx, rgb, 0, pts, 0, *lights)   # paper estimator: uses the density
        out[simd] = dirs, pix, lights, black
    return out


def assert_same(out, what):
    (d0, p0, l0, b0), (d1, p1, l1, b1) = out[GENERIC], out[AVX2]
    bad = np.flatnonzero(p0 != p1)
    assert bad.size == 0, f"{what}: pixels differ at points {bad[:5]}"
    err = np.abs(d0 - d1).max()
    assert err <= TOL, f"{what}: directions differ by {err:.3g}"
    assert b0 == b1, what
    for a, b, name in zip(l0, l1, ("direction", "rgb", "solid angle")):
        rel = np.abs(a - b).max() / max(np.abs(a).max(), 1e-300)
        assert rel <= TOL, f"{what}: light {name} differs by {rel:.3g} (relative)"


@pytest.mark.parametrize("seed", range(12))
def test_avx2_warp_matches_generic_on_random_maps(seed):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 200)), int(rng.integers(16, 600))
    layout = ["latlong", "polar_hemi"][seed % 2]
    n = int(rng.integers(1, 3000))      # any count: the AVX2 build takes sixteen a step, the rest generic
    out = warp_both(random_map(rng, h, w), layout, edge_points(rng, n))
    assert_same(out, f"seed {seed}, {w}x{h} {layout}, {n} points")


@pytest.mark.parametrize("layout", ["latlong", "polar_hemi"])
def test_avx2_warp_matches_generic_on_degenerate_maps(layout):
    rng = np.random.default_rng(99)
    for name, rgb in degenerate_maps(rng).items():
        out = warp_both(rgb, layout, edge_points(rng, 500))
        assert_same(out, f"{name} ({layout})")


def test_avx2_frame_matches_generic():
    """The whole paper-style frame (sampler, restarts, FIR, clustering) in either build."""
    from vem_lights.core.temporal.filter_design import load_preset
    d = load_preset("paper")
    rng = np.random.default_rng(5)
    seq = [random_map(rng, 90, 360) for _ in range(4)]
    pts = halton.halton_2d(300)
    res = {}
    for simd in (GENERIC, AVX2):
        ctx = mod.frame_alloc(360, 90, 300, 4096, np.asarray(d.b, float), np.asarray(d.a, float), float(d.delay_frames))
        assert mod.frame_set_simd(ctx, simd) == simd
        mod.frame_configure(ctx, 1, 0, 0, True, 4, 1, 0.0, 4.0, 64, 1.85)
        frames = []
        for rgb in seq:
            bufs = (np.empty(300, np.int64), np.empty((300, 3)), np.empty((300, 3)), np.empty(300),
                    np.empty(300, np.int32), np.empty((300, 3)), np.empty((300, 3)), np.empty(300))
            r = mod.frame_step(ctx, rgb.copy(), pts, *bufs)
            frames.append((r, bufs))
        res[simd] = frames
    for k, ((r0, b0), (r1, b1)) in enumerate(zip(res[GENERIC], res[AVX2])):
        assert r0[:2] == r1[:2] and r0[6:] == r1[6:], f"frame {k}: {r0} vs {r1}"
        count = r0[0]   # the clustered outputs hold `count` lights; labels and raw lights all 300
        for i, (a, b) in enumerate(zip(b0, b1)):
            a, b = (a[:count], b[:count]) if i < 4 else (a, b)
            assert np.allclose(a, b, rtol=TOL, atol=TOL), f"frame {k}, output {i}"


def test_set_simd_refuses_unknown_builds():
    ctx = mod.sampler_new(16, 8, 4)
    with pytest.raises(ValueError):
        mod.sampler_set_simd(ctx, 7)
