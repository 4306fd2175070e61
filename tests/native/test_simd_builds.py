"""The run-time SIMD dispatch of the default frame's kernels: the map blocks' reduce
(blocks_set_simd) and the tracked cells' search and shares (cells_set_simd) give the same bits
in their AVX2 and generic builds, on seeded families of random maps, fields and light counts
(the seed of a failing case is in its message); the builds are picked per context, unknown ones
are refused, and VEM_SIMD=generic starts every context on the generic build."""
import os
import subprocess
import sys

import numpy as np
import pytest

from vem_lights.core import envmap, native
from vem_lights.core.sampling import estimator_tracked as et

pytestmark = pytest.mark.skipif(not native.available(), reason="native module not built")
GENERIC, AVX2 = 0, 1


def mod():
    return native.load()


def needs_avx2():
    if mod().simd_best() != AVX2:
        pytest.skip("this CPU or build has no AVX2 kernels")


def hdr_map(rng, h, w):
    """Heavy-tailed radiance with a few hot spots, some on the seam columns."""
    rgb = (rng.random((h, w, 3)) ** 8 * 50).astype(np.float32)
    for _ in range(rng.integers(0, 5)):
        rgb[rng.integers(h), rng.choice([0, w - 1, rng.integers(w)])] *= 1e4
    return rgb


@pytest.mark.parametrize("seed", range(12))
def test_blocks_builds_agree_bit_for_bit(seed):
    needs_avx2()
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 70)), int(rng.integers(1, 900))
    block = int(rng.choice([1, 2, 3, 4, 7, 16, 300]))
    layout = ("latlong", "polar_hemi")[seed % 2]
    rgb = hdr_map(rng, h, w)
    out = []
    for simd in (GENERIC, AVX2):
        ctx = mod().blocks_new(envmap.layout_code(layout), w, h, block)
        assert mod().blocks_set_simd(ctx, simd) == simd
        nb = -(-w // block) * -(-h // block)
        sums = np.empty((nb, 6))
        total = mod().blocks_reduce(ctx, rgb, sums)
        pixels, comp = np.empty(w * h, np.int32), np.empty(w * h, np.int32)
        thr = float(np.quantile(rgb @ envmap.LUMINANCE_REC709, 0.99))
        count, ncomp = mod().blocks_bright(ctx, rgb, thr, pixels, comp)
        before = sums.copy()
        mod().blocks_exclude(ctx, rgb, pixels[:count], sums)
        out.append((total, before, pixels[:count].copy(), comp[:count].copy(), ncomp, sums))
    (t0, s0, p0, c0, k0, e0), (t1, s1, p1, c1, k1, e1) = out
    msg = f"seed {seed}: {w}x{h} block {block} {layout}"
    assert np.float64(t0).tobytes() == np.float64(t1).tobytes(), msg
    assert s0.tobytes() == s1.tobytes() and e0.tobytes() == e1.tobytes(), msg
    assert k0 == k1 and np.array_equal(p0, p1) and np.array_equal(c0, c1), msg


@pytest.mark.parametrize("seed", range(8))
def test_cells_builds_agree_bit_for_bit(seed):
    needs_avx2()
    rng = np.random.default_rng(100 + seed)
    layout = ("latlong", "polar_hemi")[seed % 2]
    h, w = int(rng.integers(2, 60)), int(rng.integers(3, 160))
    m = int(rng.choice([1, 2, 7, 64, 300]))
    f = et._Field(layout, w, h)
    dirs = rng.normal(size=(m, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    frames = [hdr_map(rng, h, w) for _ in range(3)]
    held = np.where(rng.random((h, w)) < 0.8, 0.0, rng.random((h, w)))
    results = []
    for simd in (GENERIC, AVX2):
        ctx = mod().cells_new(w, h, f.pix, f.size, f.omega, m)
        assert mod().cells_set_simd(ctx, simd) == simd
        got, d = [], dirs.copy()
        for soft in (False, True):
            first, second, weight = (np.empty(w * h, np.int32), np.empty(w * h, np.int32),
                                     np.empty(w * h))
            mod().cells_assign(ctx, d, soft, first, second, weight)
            got += [first.copy(), second.copy(), weight.copy()]
            for k, rgb in enumerate(frames):   # tracked: each frame starts at the last lights
                o = [np.empty((m, 3)), np.empty((m, 3)), np.empty(m), np.empty(m)]
                mod().cells_step_shared(ctx, rgb, held if k else None, d, 2, soft, False, *o)
                got += [x.copy() for x in o]
                d = o[0]
        results.append(got)
    for i, (a, b) in enumerate(zip(*results)):
        assert a.tobytes() == b.tobytes(), f"seed {100 + seed}: {w}x{h} {layout} m {m}, output {i}"


def test_unknown_builds_are_refused():
    f = et._Field("latlong", 8, 4)
    cells = mod().cells_new(8, 4, f.pix, f.size, f.omega, 2)
    blocks = mod().blocks_new(envmap.layout_code("latlong"), 8, 4, 2)
    with pytest.raises(ValueError):
        mod().cells_set_simd(cells, 7)
    with pytest.raises(ValueError):
        mod().blocks_set_simd(blocks, -1)
    assert mod().cells_set_simd(cells, GENERIC) == GENERIC
    assert mod().blocks_set_simd(blocks, GENERIC) == GENERIC


def test_environment_override_starts_every_context_generic():
    code = ("import vem_native as m, numpy as np\n"
            "s = m.sampler_new(8, 4, 4)\n"
            "b = m.blocks_new(0, 8, 4, 2)\n"
            "print(m.simd_best(), m.sampler_set_simd(s, 1), m.blocks_set_simd(b, 1))\n")
    env = dict(os.environ, VEM_SIMD="generic")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["0", "0", "0"]
