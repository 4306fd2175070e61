"""A Sun's disc cut into parts (core/preview/disc_parts.py) and the wide-lamp split of the light
sets (light_sets.build_light_sets): the parts' closed-form moments against a dense quadrature of
each part's region, the moments adding up to the disc's, the split plan within its room, and
the split's light sets keeping every lamp's irradiance on seeded random rigs."""
import numpy as np
import pytest

from vem_lights.core.preview import disc_parts as dp
from vem_lights.core.preview import regions as rg
from vem_lights.core.preview.light_sets import LUM, build_light_sets, lights_drawn

LAYOUTS = [(1, 3), (1, 5), (1, 6), (1, 6, 4), (1, 6, 12), (1, 6, 12, 18)]


def _random_dir(rng):
    d = rng.normal(size=3)
    return d / np.linalg.norm(d)


@pytest.mark.parametrize("seed", [3, 4])
def test_part_moments_against_a_dense_quadrature_of_each_part(seed):
    """Each part's Strength fraction w (|first moment| / (π sin²a)), direction and radius
    (from |m|/Ω) against the moments of its region summed over an equal-area midpoint grid of
    the disc whose rows and columns fall on the parts' boundaries (≥ 1000 × 2000 cells)."""
    rng = np.random.default_rng(seed)
    for lay in LAYOUTS:
        half = rng.uniform(0.1, np.pi / 2)
        d = _random_dir(rng)
        dirs, rad, w, ring = dp.parts(d, half, lay)
        t, b = dp.tangent_frame(d)
        nu = sum(lay) * int(np.ceil(1000 / sum(lay)))
        step = 2 * int(np.lcm.reduce(np.array(lay)))         # sector edges and half-offsets on columns
        nph = step * int(np.ceil(2000 / step))
        u = (np.arange(nu) + 0.5) / nu * (1 - np.cos(half))
        ph = (np.arange(nph) + 0.5) / nph * 2 * np.pi
        ct, st = 1 - u, np.sqrt(1 - (1 - u) ** 2)
        cell = 2 * np.pi * (1 - np.cos(half)) / (nu * nph)
        cum = np.r_[0, np.cumsum(lay)]
        ring_of = np.minimum(np.searchsorted(cum[1:], u / (1 - np.cos(half)) * cum[-1], side="right"),
                             len(lay) - 1)
        first = 0
        for i, c in enumerate(lay):
            off = np.pi * max(i - 1, 0) / c
            sector = np.floor(((ph - off) % (2 * np.pi)) / (2 * np.pi / c) + 0.5).astype(int) % c
            rows = np.flatnonzero(ring_of == i)
            for j in range(c):
                cols = np.flatnonzero(sector == j)
                om = len(rows) * len(cols) * cell
                x = (st[rows, None] * np.cos(ph[cols])[None]).sum() * cell
                y = (st[rows, None] * np.sin(ph[cols])[None]).sum() * cell
                z = (ct[rows, None] * np.ones(len(cols))[None]).sum() * cell
                m = x * t + y * b + z * d
                k = first + j
                assert w[k] == pytest.approx(np.linalg.norm(m) / (np.pi * np.sin(half) ** 2), rel=2e-3), (lay, i, j)
                assert np.degrees(np.arccos(np.clip(dirs[k] @ m / np.linalg.norm(m), -1, 1))) < 0.2, (lay, i, j)
                assert (1 + np.cos(rad[k])) / 2 == pytest.approx(np.linalg.norm(m) / om, abs=2e-3), (lay, i, j)
            first += c
        assert ring.tolist() == sum(([i] * c for i, c in enumerate(lay)), [])


@pytest.mark.parametrize("seed", [5, 6])
def test_parts_add_up_to_the_disc(seed):
    """Σ w·direction = d (the first moment: the disc's irradiance on any normal that sees all
    of it) and Σ of the parts' solid angles = the disc's, for full and grown layouts."""
    rng = np.random.default_rng(seed)
    for _ in range(20):
        half = rng.uniform(0.01, np.pi / 2)
        d = _random_dir(rng)
        lay = LAYOUTS[rng.integers(len(LAYOUTS))]
        dirs, rad, w, _ = dp.parts(d, half, lay)
        assert np.allclose((w[:, None] * dirs).sum(0), d, atol=1e-12)
        # A part of Strength fraction w and radius r has solid angle w·π sin²a·2/(1 + cos r).
        om = w * np.pi * np.sin(half) ** 2 * 2 / (1 + np.cos(rad))
        assert om.sum() == pytest.approx(2 * np.pi * (1 - np.cos(half)), rel=1e-9)
        assert np.allclose(om, om.mean(), rtol=1e-6)             # equal-area parts
        assert rad.max() < half


def test_grow_adds_one_part_and_full_rings_follow_hex_layout():
    lay, sizes = (1,), []
    for _ in range(40):
        lay = dp.grow(lay)
        sizes.append(sum(lay))
        assert all(3 <= c <= 6 * i for i, c in enumerate(lay) if i)
    assert sizes[:5] == [4, 5, 6, 7, 10]
    assert set(np.diff(sizes)) == {1, 3}
    assert all(_previous(dp.grow(x)) == x for x in [(1,), (1, 3), (1, 6), (1, 6, 12), (1, 6, 7)])
    assert dp.hex_layout(3) == (1, 6, 12, 18) and dp.part_count(3) == 37


def _previous(layout):
    """The layout grow() made this one from."""
    if layout == (1, 3):
        return (1,)
    return layout[:-1] if layout[-1] == 3 else layout[:-1] + (layout[-1] - 1,)


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_split_plan_stays_in_its_room_and_splits_only_wide_lamps(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 30))
    half = rng.uniform(0.0, np.pi / 2, n)
    lum = rng.uniform(0.0, 2.0, n)
    part_half = np.radians(10.0)
    for slots in (n, n + 5, 72, 200):
        plan = dp.split_plan(half, slots, part_half, lum)
        total = sum(sum(p) for p in plan)
        assert n <= total <= max(slots, n), (seed, slots)
        for h, p in zip(half, plan):
            if len(p) > 1:       # it grew only while its widest part was wider than part_half
                assert dp.widest_part(h, _previous(p)) > part_half, (seed, slots, h, p)
        if slots >= n + 3:      # room left: no lamp that could still grow by what is left
            left = slots - total
            for h, p, lu in zip(half, plan, lum):
                cost = sum(dp.grow(p)) - sum(p)
                assert not (lu > 0 and dp.widest_part(h, p) > part_half and cost <= left), (seed, slots)
    assert dp.split_plan(half, 200, 0.0, lum) == [(1,)] * n


# The diffuse bound of the preview against Cycles (issue): what a clipped part may lose.
DIFFUSE_BOUND = 0.05


@pytest.mark.parametrize("seed", [10, 11])
def test_split_light_sets_keep_every_lamps_irradiance(seed):
    """Random rigs of 4–20 lamps of 0–60° radius, |H| = 72: with the split, L holds at most 72
    lights (lights_drawn of them), Σ rgb·d is the rig's, and every lamp's centre part owns a map
    before any lamp's second part; each lamp alone, split, gives every normal that sees its disc
    and all its parts' discs whole the disc's irradiance (1e-9) and the other normals it lights within
    DIFFUSE_BOUND (parts clipped by the horizon as discs); with no room (N ≥ |H|) no split."""
    rng = np.random.default_rng(seed)
    for _ in range(6):
        n = int(rng.integers(4, 21))
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        rgb = rng.uniform(0.1, 2.0, (n, 3))
        ang = 2 * rng.uniform(0.0, np.radians(60), n)
        ids = np.arange(n)
        s = build_light_sets(ids, d, rgb, 72, 72, ang)
        s0 = build_light_sets(ids, d, rgb, 72, 72, ang, split_half=0.0)
        assert len(s0.l_dirs) == n
        assert len(s.l_dirs) == lights_drawn(ang, rgb, 72) <= 72
        assert np.allclose((s.l_rgb[:, :, None] * s.l_dirs[:, None, :]).sum(0),
                           (s0.l_rgb[:, :, None] * s0.l_dirs[:, None, :]).sum(0), atol=1e-9)
        assert len(s.shadow_dirs) == len(s.l_dirs) and np.array_equal(s.h_shadow, np.arange(len(s.l_dirs)))
        assert np.allclose(s.shadow_dirs[:n], s0.l_dirs, atol=1e-12)   # centre parts first
    nrm = rng.normal(size=(4000, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    worst = 0.0
    for _ in range(20):
        d1, a1 = _random_dir(rng), 2 * rng.uniform(np.radians(15), np.radians(60))
        one = build_light_sets([0], [d1], [[1.0, 1.0, 1.0]], 72, 72, [a1])
        assert len(one.l_dirs) > 1
        e = (rg.cap_cosine(nrm @ one.l_dirs.T, np.sin(one.l_half)[None] ** 2) * one.l_rgb[:, 0][None]).sum(1)
        want = rg.cap_cosine(nrm @ d1, np.sin(a1 / 2) ** 2)
        whole = (nrm @ one.l_dirs.T >= np.sin(one.l_half)[None]).all(1) & (nrm @ d1 >= np.sin(a1 / 2))
        straddle = ~whole & (nrm @ d1 > -np.sin(a1 / 2))
        assert np.allclose(e[whole], want[whole], rtol=1e-9, atol=1e-12)
        err = np.abs(e - want)[straddle].sum() / want[straddle].sum()
        worst = max(worst, err)
        assert err <= DIFFUSE_BOUND, (np.degrees(a1 / 2), err)
    print(f"\nstraddling normals: split vs whole disc, worst mean relative {worst:.4f}")
    many = build_light_sets(np.arange(80), d[np.arange(80) % n], rgb[np.arange(80) % n], 72, 72,
                            ang[np.arange(80) % n])
    assert len(many.l_dirs) == 80 and len(many.h_dirs) == 72


def test_a_budget_limit_caps_the_split_parts():
    """The frame budget's limit counts lights drawn after the split: with slots = limit the sets
    hold at most max(N, min(|H|, limit)) lights, lights_drawn says how many, and a limit at or
    under N leaves the lamps whole."""
    rng = np.random.default_rng(12)
    n = 12
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    rgb = rng.uniform(0.1, 2.0, (n, 3))
    ang = np.full(n, np.radians(70.0))
    counts = []
    for limit in (5, 12, 20, 40, 72, 500):
        s = build_light_sets(np.arange(n), d, rgb, 72, 72, ang, slots=limit)
        assert len(s.l_dirs) == lights_drawn(ang, rgb, 72, slots=limit) <= max(n, min(72, limit))
        counts.append(len(s.l_dirs))
    assert counts[0] == counts[1] == n and counts[2] > n and counts == sorted(counts)
    assert counts[-1] == counts[-2] > 60
