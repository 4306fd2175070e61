"""The warps (numpy reference and native): concentric map, uniformity, histograms against the
exact pixel probabilities, round trips, continuity (HDS against the standard inversion)."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.pixel_pdf_reference import pixel_pdf_reference
from vem_lights.core.sampling import concentric
from vem_lights.core.sampling.native_sampler import NativeSampler
from vem_lights.core.sampling.warp_reference import WarpReference

CHI2_Z = 4.0   # reject when chi² exceeds dof + 4·sqrt(2·dof): a false alarm well under 1e-4


def chi2_ok(counts, expected):
    ok = expected > 5
    chi = float(((counts[ok] - expected[ok]) ** 2 / expected[ok]).sum())
    dof = int(ok.sum()) - 1
    return chi, dof, chi < dof + CHI2_Z * np.sqrt(2 * dof)


def test_concentric_round_trip_and_uniform():
    p = np.random.default_rng(0).random((200000, 2))
    area, angle = concentric.square_to_disk(p)
    assert np.abs(concentric.disk_to_square(area, angle) - p).max() < 1e-12
    # Uniform square → uniform disk: area and angle are independent and uniform.
    counts = np.histogram2d(area, angle, bins=16, range=[[0, 1], [0, 1]])[0]
    assert chi2_ok(counts.ravel(), np.full(256, len(p) / 256))[2]
    corners = np.array([[0, 0], [1, 1], [0.5, 0.5], [1, 0.5], [0.5, 1.0]])
    a, f = concentric.square_to_disk(corners)
    assert np.allclose(a, [1, 1, 0, 1, 1]) and np.all((f >= 0) & (f < 1))


def _warpers(rgb, layout, warp):
    pdf = pixel_pdf_reference(rgb, layout)
    ref = WarpReference(pdf.weights, layout, warp)
    nat = NativeSampler()
    nat.build(rgb, layout, warp)
    return ref, nat


@pytest.mark.parametrize("layout", ["latlong", "polar_hemi"])
@pytest.mark.parametrize("warp", ["hds", "standard"])
def test_uniform_map_gives_uniform_directions(layout, warp):
    """Chi-square on equal-area bins: 8 bands uniform in cos θ × 16 azimuth sectors."""
    rgb = np.full((32, 64, 3), 0.7, np.float32)
    ref, nat = _warpers(rgb, layout, warp)
    pts = np.random.default_rng(1).random((100000, 2))
    for dirs in (ref.sample(pts)[0], nat.warp_points(pts)[0]):
        z_lo = -1.0 if layout == "latlong" else 0.0
        zb = np.clip(((dirs[:, 2] - z_lo) / (1 - z_lo) * 8).astype(int), 0, 7)
        pb = np.clip(((np.arctan2(dirs[:, 1], dirs[:, 0]) + np.pi) / (2 * np.pi) * 16).astype(int), 0, 15)
        counts = np.bincount(zb * 16 + pb, minlength=128)
        chi, dof, ok = chi2_ok(counts, np.full(128, len(pts) / 128))
        assert ok, f"{layout}/{warp}: chi² {chi:.1f} on {dof} dof"


@pytest.mark.parametrize("warp", ["hds", "standard"])
def test_each_bundled_hdri_histogram_matches_its_pdf(warp, bundled_maps):
    """1e5 samples per map, binned on 16 × 32 blocks of the map, against the warp's exact pixel
    probabilities (for hds: the map's luminance linearly interpolated between ring centres)."""
    pts = np.random.default_rng(2).random((100000, 2))
    for name, full in bundled_maps.items():
        rgb = envmap.box_downsample(full, 4)
        ref, nat = _warpers(rgb, "latlong", warp)
        prob = ref.pixel_probabilities()
        assert abs(prob.sum() - 1) < 1e-12
        expected = prob.reshape(16, 8, 32, 8).sum(axis=(1, 3)).ravel() * len(pts)
        _, rows, cols = nat.warp_points(pts)
        counts = np.bincount((rows // 8) * 32 + cols // 8, minlength=512)
        chi, dof, ok = chi2_ok(counts, expected)
        assert ok, f"{name}/{warp}: chi² {chi:.1f} on {dof} dof"
        if warp == "standard":   # the standard inversion realises the map's own pmf exactly
            pmf = pixel_pdf_reference(rgb).weights
            assert np.abs(prob - pmf / pmf.sum()).max() < 1e-12


@pytest.mark.parametrize("layout", ["latlong", "polar_hemi"])
@pytest.mark.parametrize("warp", ["hds", "standard"])
def test_square_direction_square_round_trip(layout, warp, bundled_maps):
    rng = np.random.default_rng(3)
    maps = [rng.random((45, 90, 3), dtype=np.float32) ** 8 * 100,
            envmap.box_downsample(bundled_maps["sunrise"], 4)[: (64 if layout == "polar_hemi" else 128)]]
    pts = rng.random((20000, 2))
    for rgb in maps:
        ref, nat = _warpers(np.ascontiguousarray(rgb), layout, warp)
        d_ref = ref.sample(pts)[0]
        d_nat = nat.warp_points(pts)[0]
        assert np.abs(np.linalg.norm(d_nat, axis=1) - 1).max() < 1e-12
        assert np.abs(ref.invert(d_ref) - pts).max() < 1e-5
        assert np.abs(nat.invert(d_nat) - pts).max() < 1e-5


def _largest_step(warp_fn, step, lines=16):
    """Largest direction change per step (rad) along lines across the square, and the worst
    ratio of output to input motion."""
    k = np.arange(int(round(1 / step)) + 1) * step
    jump = ratio = 0.0
    for line in range(lines):
        fixed = np.full_like(k, (line + 0.37) / lines)
        pts = np.stack([fixed, k] if line % 2 == 0 else [k, fixed], axis=1)
        d = warp_fn(np.clip(pts, 0, 1))
        mv = np.linalg.norm(np.diff(d, axis=0), axis=1)
        jump, ratio = max(jump, mv.max()), max(ratio, mv.max() / step)
    return jump, ratio


def test_hds_is_continuous_where_the_standard_inversion_jumps(bundled_maps, capsys):
    """Forward: the largest step of HDS shrinks like √step or faster (Hölder-½ only at the
    nadir, where the lat-long disk's rim collapses to a point); the standard inversion jumps
    at row boundaries and its largest step does not shrink. Inverse: a small move on the sphere
    across φ = 0 moves the HDS point a little, the standard one across the whole square."""
    rgb = envmap.box_downsample(bundled_maps["courtyard"], 8) + np.float32(0.05)
    report = {}
    for warp in ("hds", "standard"):
        nat = NativeSampler()
        nat.build(rgb, "latlong", warp)
        coarse, _ = _largest_step(lambda p: nat.warp_points(p)[0], 2e-4)
        fine, ratio = _largest_step(lambda p: nat.warp_points(p)[0], 2e-5)
        report[warp] = (coarse, fine, ratio)
        # Across the map's seam u = 0 (−X in Blender's convention: the paper's φ = 0 border),
        # at several heights, including close to both poles.
        z = np.array([0.999, 0.9, 0.5, 0.0, -0.5, -0.9, -0.999])
        s = np.sqrt(1 - z * z)
        eps = 1e-6
        a = nat.invert(np.stack([-s * np.cos(eps), s * np.sin(eps), z], 1))
        b = nat.invert(np.stack([-s * np.cos(eps), -s * np.sin(eps), z], 1))
        report[warp] += (float(np.linalg.norm(a - b, axis=1).max() / (2 * eps)),)
    with capsys.disabled():
        for warp, (c, f, r, inv) in report.items():
            print(f"\n{warp}: largest step {c:.3g} rad (step 2e-4) → {f:.3g} rad (2e-5); worst "
                  f"output/input motion {r:.3g}; inverse across the seam: {inv:.3g}")
    hc, hf, _, hinv = report["hds"]
    sc, sf, _, sinv = report["standard"]
    assert hf < hc / np.sqrt(10) * 1.05
    assert sf > 0.5 * sc and sf > 0.3
    assert hinv < 1e3 and sinv > 1e5


def test_poles_are_continuous():
    """Directions around the zenith (and nadir) invert to nearby points and warp back."""
    rgb = np.random.default_rng(4).random((32, 64, 3), dtype=np.float32) + 0.1
    nat = NativeSampler()
    nat.build(rgb, "latlong", "hds")
    ang = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    for z0 in (1.0, -1.0):
        ring = np.stack([1e-7 * np.cos(ang), 1e-7 * np.sin(ang), np.full_like(ang, z0)], 1)
        q = nat.invert(ring)
        spread = np.linalg.norm(q - q.mean(axis=0), axis=1).max()
        if z0 > 0:
            assert spread < 1e-4   # the zenith is the disk centre, one point of the square
        else:
            # The nadir is the whole rim of the square: points differ but all lie on it.
            assert np.all(np.minimum(np.minimum(q, 1 - q).min(axis=1), 1) < 1e-6)
        back = nat.warp_points(q)[0]
        assert np.abs(back[:, 2] - z0).max() < 1e-9
