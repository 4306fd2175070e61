"""The VEM Preview engine against Cycles on the same lamps (tests/blender/preview_cycles_job.py): direct
light only (Cycles max_bounces 0), linear HDR, default preview settings.

Cases: rigs of N = 16, 64, 256 lamps sampled from four bundled HDRIs (sunrise, courtyard, forest,
city), single suns at four elevations (one also with Exposure, Color and Temperature), over a
diffuse plane, a diffuse sphere and a glossy (dielectric, roughness 0.3) sphere.

Measures, on luminance, over 4×4-pixel block means wholly inside a material's pixels (Cycles'
Monte Carlo noise averages out there, bias does not):
  rel       Σ|preview − Cycles| / Σ Cycles                 (mean relative difference)
  contrast  1 − mean(plane) / U, U the plane's radiance with no shadows (the same lamps, the
            Sun discs' clipped cosine, albedo/π: exact, the same for both engines): how much
            the shadows darken the plane (a sun's umbra area × depth, a rig's occlusion). A mean,
            so Cycles' noise does not bias it; the issue's darkest-5 %-to-median ratio is printed
            too, but noise lowers Cycles' p5 and raises its spread, so it is not compared.
Bounds (issue): rel ≤ 5 % on the diffuse surfaces (plane + diffuse sphere), ≤ 10 % on the glossy
sphere; contrast within 10 % of Cycles'. The noise floor (Cycles against itself with another
seed) is computed in the same run and must sit well under the bounds, or the test could not see
a 5 % bias. KNOWN_OPEN lists the cases that miss a bound today (xfail, not strict), with why.
"""
import os

import numpy as np
import pytest

from conftest import ROOT, run_py

LUM = np.array([0.2126, 0.7152, 0.0722])
DIFFUSE_BOUND, GLOSSY_BOUND, CONTRAST_BOUND = 0.05, 0.10, 0.10
# Cases that miss a bound today, and why (docs/preview.md, "Against Cycles").
KNOWN_OPEN = {
    ("courtyard_16", "contrast"): "16 lamps of 10°–45° radius, split into 70 parts of their discs (|H| = 72): "
                                  "15 % under; what is left: lamps of 10°–12° near the horizon stay whole "
                                  "(no room) and their maps fade at grazing N·L, PCSS ~5 % light at low sun",
}


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("cycles") / "job.npz")
    r = run_py([os.path.join(ROOT, "tests", "blender", "preview_cycles_job.py"), out], timeout=1500)
    assert r.returncode == 0 and "JOB OK" in r.stdout, r.stdout[-3000:] + r.stderr[-3000:]
    return dict(np.load(out))


def blocks(img, mask, b=4):
    lum = img[..., :3] @ LUM
    h, w = (lum.shape[0] // b) * b, (lum.shape[1] // b) * b
    full = mask[:h, :w].reshape(h // b, b, w // b, b).all(axis=(1, 3))
    return lum[:h, :w].reshape(h // b, b, w // b, b).mean(axis=(1, 3))[full]


def rel(a, b, mask):
    ba, bb = blocks(a, mask), blocks(b, mask)
    return float(np.abs(ba - bb).sum() / bb.sum())


def contrast(img, plane, unshadowed):
    return float(1.0 - blocks(img, plane).mean() / unshadowed)


def p5_median(img, plane):
    v = blocks(img, plane, 2)
    return float(np.percentile(v, 5) / np.median(v))


def table(job):
    m = job["masks"]
    rows = {}
    for c in job["cases"]:
        cyc, pre = job[f"cycles_{c}"], job[f"preview_{c}"]
        u = float(job[f"unshadowed_{c}"])
        rows[str(c)] = dict(diffuse=rel(pre, cyc, (m == 0) | (m == 1)), glossy=rel(pre, cyc, m == 2),
                            plane=rel(pre, cyc, m == 0), c_preview=contrast(pre, m == 0, u),
                            c_cycles=contrast(cyc, m == 0, u), p5_preview=p5_median(pre, m == 0),
                            p5_cycles=p5_median(cyc, m == 0))
    return rows


def test_preview_agrees_with_cycles(job):
    m = job["masks"]
    assert (m == 0).sum() > 1000 and (m == 1).sum() > 150 and (m == 2).sum() > 150
    noise = job["cycles_noise"]
    floor = rel(noise, job[f"cycles_{job['noise_of']}"], (m == 0) | (m == 1))
    floor_g = rel(noise, job[f"cycles_{job['noise_of']}"], m == 2)
    print(f"\nnoise floor ({job['noise_of']}): diffuse {floor:.4f} glossy {floor_g:.4f}")
    assert floor <= 0.5 * DIFFUSE_BOUND and floor_g <= 0.5 * GLOSSY_BOUND
    bad, open_missed = [], []
    for c, r in table(job).items():
        print(f"{c:>16}: rel diffuse {r['diffuse']:.4f} (plane {r['plane']:.4f}) glossy {r['glossy']:.4f}  "
              f"contrast preview {r['c_preview']:.4f} cycles {r['c_cycles']:.4f}  "
              f"p5/median preview {r['p5_preview']:.3f} cycles {r['p5_cycles']:.3f}")
        for what, miss in (("diffuse", r["diffuse"] > DIFFUSE_BOUND), ("glossy", r["glossy"] > GLOSSY_BOUND),
                           ("contrast", abs(r["c_preview"] - r["c_cycles"]) > CONTRAST_BOUND * r["c_cycles"])):
            if miss:
                (open_missed if (c, what) in KNOWN_OPEN else bad).append((c, what))
    assert not bad, bad
    if open_missed:
        pytest.xfail(f"known open: {open_missed}")


def test_lamps_without_maps_are_shadowed_by_the_nearest_map(job):
    """sunrise, N = 256, |H| = N: K maps with the nearest-map fallback against K maps and the rest
    unshadowed, both against every lamp shadowed (K = N): the fallback keeps the shadows, without
    it they fade as K falls."""
    m = job["masks"]
    plane = m == 0
    u = float(job["unshadowed_sunrise_256"])
    full = contrast(job["study_256_1"], plane, u)
    print(f"\nall 256 shadowed: contrast {full:.4f}  (Cycles {contrast(job['cycles_study'], plane, u):.4f})")
    for k in (8, 16, 72):
        with_fb = contrast(job[f"study_{k}_1"], plane, u)
        without = contrast(job[f"study_{k}_0"], plane, u)
        print(f"K = {k:>3}: contrast nearest map {with_fb:.4f} ({with_fb / full:.3f} of all), "
              f"unshadowed rest {without:.4f} ({without / full:.3f})")
        assert abs(with_fb - full) < abs(without - full), k
        assert without < full


def test_background_is_the_world_map(job):
    """Film opaque, the world an Environment Texture: the background pixels are the map along
    the camera rays in both engines (Blender's equirectangular mapping), never a fixed colour."""
    m = job["masks"]
    bg = m < 0
    cyc, pre = job["cycles_background"], job["preview_background"]
    assert np.all(pre[bg][:, 3] == 1.0)
    r = rel(pre, cyc, bg)
    print(f"\nbackground rel {r:.4f}")
    assert r <= 0.05
    lum = blocks(pre, bg)
    assert lum.std() > 0.1 * lum.mean()        # the map's structure, not one colour
