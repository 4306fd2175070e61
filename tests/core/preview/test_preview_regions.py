"""Angular regions, cube-map LUT, TexL packing and light sets (paper 4.1, 4.2): pure numpy."""
import numpy as np
import pytest

from vem_lights.core.preview import regions as rg
from vem_lights.core.preview.light_sets import (FOREIGN_ID_BASE, LUM, SOURCE_ID_FIRST,
                                                          build_light_sets, build_tables, light_order)
from vem_lights.core.preview.settings import PreviewSettings


def _dirs(n, seed):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("n,res", [(50, 16), (200, 32), (256, 32)])
def test_lut_covering_radius_holds_for_every_direction(n, res):
    t = rg.RegionTable(n, res)
    d = _dirs(200_000, 1)
    cos = (d * t.centres[t.lookup(d)]).sum(1)
    assert np.arccos(np.clip(cos.min(), -1, 1)) <= t.radius + 1e-9
    # The radius is tight: some direction comes within 10 % of it.
    assert np.arccos(np.clip(cos.min(), -1, 1)) > 0.9 * t.radius
    # And the LUT is close to the exact nearest centre: radius under 1.5× the Voronoi one.
    exact = np.max(np.arccos(np.clip((d @ t.centres.T).max(1), -1, 1)))
    assert t.radius < 1.5 * exact


def test_cube_texel_faces_and_edges():
    f, i, j = rg.cube_texel(np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1.]]), 8)
    assert list(f) == [0, 1, 2, 3, 4, 5]
    assert list(i) == [4] * 6 and list(j) == [4] * 6
    f, i, j = rg.cube_texel(np.array([[1, -1, -1.0], [1, 1, 1.0]]), 8)   # corners clamp inside
    assert list(i) == [0, 7] and list(j) == [0, 7]


def test_diffuse_rows_hold_every_light_above_the_horizon():
    """β = α/2 + π/2 makes the culling exact: any light with N·l > 0 is in N's row."""
    t = rg.RegionTable(200, 32)
    lights = _dirs(500, 2)
    member = rg.assign(t.centres, lights, rg.diffuse_half_angle(t))
    normals = _dirs(20_000, 3)
    rows = member[t.lookup(normals)]
    above = normals @ lights.T > 0
    assert not np.any(above & ~rows)
    # And it culls: on average a row holds well under all lights (paper: speedup ≤ 2).
    assert member.sum(1).mean() < 0.75 * len(lights)


def test_glossy_rows_hold_the_whole_cone():
    t = rg.RegionTable(256, 32)
    lights = _dirs(3000, 4)
    ha = np.radians(15)
    member = rg.assign(t.centres, lights, rg.glossy_half_angle(t, ha))
    r = _dirs(20_000, 5)
    in_cone = r @ lights.T >= np.cos(ha)
    assert in_cone.sum() > 1000
    assert not np.any(in_cone & ~member[t.lookup(r)])


def test_pack_rows_budget_keeps_first_k_and_rescales_power():
    member = np.array([[True] * 10, [False, True] * 5])
    d = _dirs(10, 6)
    rgb = np.linspace(1, 2, 10)[:, None] * np.array([1.0, 0.5, 0.25])
    tex, counts, scale = rg.pack_rows(member, d, rgb, np.arange(10) - 5, budget=4)
    assert list(counts) == [4, 4]
    for r in range(2):
        dd, sid, c, s2 = rg.unpack_row(tex, r)
        want = np.flatnonzero(member[r])[:4]
        np.testing.assert_allclose(dd, d[want], atol=1e-6)
        assert np.all(s2 == 0)
        assert list(sid) == list(want - 5)
        lum = np.array([0.2126, 0.7152, 0.0722])
        np.testing.assert_allclose(c @ lum, (rgb[want] @ lum) * scale[r], rtol=1e-6)
        # Observation 1: the kept prefix carries the row's whole power.
        np.testing.assert_allclose((c @ lum).sum(), (rgb[member[r]] @ lum).sum(), rtol=1e-5)
    tex, counts, scale = rg.pack_rows(member, d, rgb, np.zeros(10), budget=50)
    assert list(counts) == [10, 5] and np.all(scale == 1)


def test_light_sets_h_is_rescaled_prefix_in_id_order():
    ids = np.array([5, 0, 3, 1, 2, 4])
    d = _dirs(6, 7)
    rgb = np.ones((6, 3))
    s = build_light_sets(ids, d, rgb, high_count=3, shadow_count=2)
    order = np.argsort(ids)
    np.testing.assert_allclose(s.l_dirs, d[order])
    assert s.h_scale == pytest.approx(2.0)
    # Each of H is the Sun of its Voronoi cell (cell_sun): the cells' luminous first moment
    # Σ lum_i d_i is the whole rig's, so is the diffuse irradiance of a normal that sees it all.
    lum = s.l_rgb @ LUM
    np.testing.assert_allclose(((s.h_rgb @ LUM)[:, None] * s.h_dirs).sum(0),
                               (lum[:, None] * s.l_dirs).sum(0), atol=1e-12)
    cell = np.argmax(s.l_dirs @ d[order][:3].T, axis=1)
    for j in range(3):
        m = (lum[cell == j, None] * s.l_dirs[cell == j]).sum(0)
        np.testing.assert_allclose(s.h_dirs[j], m / np.linalg.norm(m), atol=1e-12)
    # The first K own maps; every other light (H and L) uses the nearest map, so none lights
    # through an occluder; without the fallback only the owners are shadowed.
    want = np.argmax(s.l_dirs @ s.h_dirs[:2].T, axis=1)
    assert list(s.h_shadow) == [0, 1, want[2]]
    assert list(s.l_shadow) == list(want)
    s0 = build_light_sets(ids, d, rgb, high_count=3, shadow_count=2, fallback=False)
    assert list(s0.h_shadow) == [0, 1, -1] and list(s0.l_shadow) == [0, 1, -1, -1, -1, -1]


def test_light_sets_keep_lights_outside_the_sequence_and_cast_shadow():
    """A hand-placed sun (FOREIGN_ID_BASE) and compact sources lead H at their own power, ahead
    of the sequence prefix's cell Suns, and get the first maps; a lamp with Cast Shadow off has no
    map and borrows none (as Cycles renders it); angles give the maps' penumbra tangents."""
    rng = np.random.default_rng(11)
    for trial in range(5):
        n = 30
        ids = np.r_[rng.permutation(n), FOREIGN_ID_BASE, SOURCE_ID_FIRST + 3]
        d = _dirs(n + 2, 20 + trial)
        rgb = rng.uniform(0.1, 1.0, (n + 2, 3))
        rgb[-2:] *= 40
        angle = rng.uniform(0, 0.5, n + 2)
        casts = rng.uniform(size=n + 2) > 0.2
        casts[-2:] = True
        s = build_light_sets(ids, d, rgb, high_count=8, shadow_count=4, angle=angle, casts=casts)
        order = light_order(ids)
        assert list(ids[order][:2]) == [SOURCE_ID_FIRST + 3, FOREIGN_ID_BASE], trial
        np.testing.assert_allclose(s.h_rgb[:2], rgb[order][:2])            # their own power
        seq = order[2:]
        # The sequence part of H keeps the sequence's luminous first moment (cell_sun).
        dn = d / np.linalg.norm(d, axis=1, keepdims=True)
        np.testing.assert_allclose(((s.h_rgb[2:] @ LUM)[:, None] * s.h_dirs[2:]).sum(0),
                                   ((rgb[seq] @ LUM)[:, None] * dn[seq]).sum(0), atol=1e-9)
        c = casts[order]
        owners = np.flatnonzero(c[:8])[:4]
        np.testing.assert_array_equal(s.shadow_owner, owners)
        assert list(owners[:2]) == [0, 1]
        assert (s.l_shadow[~c] == -1).all() and (s.l_shadow[c] >= 0).all(), trial
        assert (s.h_shadow[~c[:8]] == -1).all() and (s.h_shadow[c[:8]] >= 0).all()
        # Maps' penumbrae: a lamp's own angle outside the sequence; a cell's Sun at least its own.
        own = np.tan(angle[order][owners] / 2)
        np.testing.assert_allclose(s.shadow_tan[:2], own[:2])
        assert np.all(s.shadow_tan[2:] >= own[2:] - 1e-9)


def test_tables_without_culling_are_one_row_of_everything():
    s = build_light_sets(np.arange(40), _dirs(40, 8), np.ones((40, 3)), 10, 4)
    tb = build_tables(s, PreviewSettings(use_culling=False))
    assert tb.tex_h.shape[0] == 1 and int(tb.tex_h[0, 0, 0]) == 10
    assert tb.tex_l.shape[0] == 1 and int(tb.tex_l[0, 0, 0]) == 40


def test_empty_light_set_gives_empty_rows():
    s = build_light_sets(np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)), 72, 72)
    tb = build_tables(s, PreviewSettings())
    assert tb.tex_h[:, 0, 0].max() == 0 and len(s.shadow_dirs) == 0


def test_cap_cosine_is_the_clipped_disc_integral():
    """A Sun of angular radius a (Cycles: uniform radiance E/(π sin²a) over the disc) on a surface
    at θ from it: the closed form against a Monte Carlo integral of max(N·ω, 0) over the disc,
    for random radii and angles across the horizon; it is cos θ away from the horizon, 0 below."""
    rng = np.random.default_rng(5)
    for trial in range(12):
        a = rng.uniform(0.02, np.pi / 2)
        th = rng.uniform(np.pi / 2 - a, np.pi / 2 + a) if trial % 3 else rng.uniform(0, np.pi)
        m = 400_000
        cos_r = 1 - rng.uniform(size=m) * (1 - np.cos(a))         # uniform over the disc
        phi = rng.uniform(0, 2 * np.pi, m)
        sr = np.sqrt(1 - cos_r ** 2)
        w = np.stack([sr * np.cos(phi), sr * np.sin(phi), cos_r], 1)
        nrm = np.array([np.sin(th), 0.0, np.cos(th)])
        # E · mean(max(N·ω, 0)) · Ω / (π sin²a) per unit E
        mc = np.maximum(w @ nrm, 0).mean() * 2 * np.pi * (1 - np.cos(a)) / (np.pi * np.sin(a) ** 2)
        got = float(rg.cap_cosine(np.cos(th), np.sin(a) ** 2))
        assert abs(got - mc) <= 3e-3 + 5e-3 * mc, (trial, a, th, got, mc)
    c = np.linspace(-1, 1, 101)
    s2 = np.sin(0.3) ** 2
    v = rg.cap_cosine(c, s2)
    far = c >= np.sin(0.3)
    np.testing.assert_allclose(v[far], c[far], rtol=1e-12)
    assert np.all(v[c <= -np.sin(0.3)] == 0) and np.all(np.diff(v) >= -1e-12)
    np.testing.assert_allclose(rg.cap_cosine(c, 0.0), np.maximum(c, 0))


def test_h_keeps_a_split_sun_where_it_is():
    """A sky of equal lights plus a sun split over four lights whose ids fall in and out of the
    prefix (seeded families): H carries L's first moment, and the power within 10° of the sun in H is
    L's there (each L light's power goes to its nearest H light), where a uniform rescale of the
    prefix would scale the sun by the share of its lights the prefix happened to hold."""
    rng = np.random.default_rng(8)
    for trial in range(8):
        n, nh = 200, 40
        d = _dirs(n, 100 + trial)
        rgb = np.full((n, 3), 0.01)
        sun = d[0] + 0.0
        ids = rng.permutation(n)
        near = rng.choice(np.arange(1, n), 3, replace=False)
        for j in near:
            d[j] = sun + rng.normal(scale=0.01, size=3)
            d[j] /= np.linalg.norm(d[j])
        rgb[np.r_[0, near]] = 1.0
        s = build_light_sets(ids, d, rgb, nh, 0)
        lum = lambda c: c @ LUM
        np.testing.assert_allclose((lum(s.h_rgb)[:, None] * s.h_dirs).sum(0),
                                   (lum(s.l_rgb)[:, None] * s.l_dirs).sum(0), atol=1e-12)
        cone = lambda dirs: dirs @ sun >= np.cos(np.radians(10))
        in_l = s.l_rgb[cone(s.l_dirs)].sum()
        if cone(s.h_dirs).any():
            np.testing.assert_allclose(s.h_rgb[cone(s.h_dirs)].sum(), in_l, rtol=0.05, err_msg=str(trial))
