"""sample_lights and the estimators: native against the numpy reference, exact power, black
frames, progressive identities, bad input for every entry point, the CLI."""
import json

import numpy as np
import pytest

from conftest import run_py
from vem_lights.core import envmap
from vem_lights.core.errors import MapError
from vem_lights.core.sampling.native_sampler import NativeSampler
from vem_lights.core.sampling.sampler import sample_lights
from vem_lights.core.sampling.sampler_reference import sample_lights_reference


def _maps(bundled_maps):
    rng = np.random.default_rng(5)
    return {"random": rng.random((45, 90, 3), dtype=np.float32) ** 8 * 100,
            "sunset": envmap.box_downsample(bundled_maps["sunset"], 4),
            "night": envmap.box_downsample(bundled_maps["night"], 4)}


@pytest.mark.parametrize("layout", ["latlong", "polar_hemi"])
@pytest.mark.parametrize("warp", ["hds", "standard"])
@pytest.mark.parametrize("estimator", ["cell", "paper"])
def test_native_matches_reference(layout, warp, estimator, bundled_maps):
    for name, rgb in _maps(bundled_maps).items():
        if layout == "polar_hemi":
            rgb = np.ascontiguousarray(rgb[: rgb.shape[0] // 2])
        a = sample_lights(rgb, 48, layout, warp, estimator)
        b = sample_lights_reference(rgb, 48, layout, warp, estimator)
        assert np.abs(a.directions - b.directions).max() < 1e-5, name
        np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-4, atol=0, err_msg=name)
        np.testing.assert_allclose(a.solid_angle, b.solid_angle, rtol=1e-4, atol=0, err_msg=name)
        assert a.black is b.black is False
        # The native pixel weights are float32 (speed); the total keeps their rounding, ~1e-7.
        assert a.meta["total_luminous_irradiance"] == pytest.approx(b.meta["total_luminous_irradiance"], rel=1e-6)


@pytest.mark.parametrize("warp", ["hds", "standard"])
def test_cell_power_is_exact_and_cells_cover_the_sphere(warp, bundled_maps):
    rgb = _maps(bundled_maps)["sunset"]
    omega = envmap.pixel_solid_angles("latlong", rgb.shape[1], rgb.shape[0])
    exact = (rgb.astype(np.float64) * omega[:, None, None]).sum(axis=(0, 1))
    for n in (1, 7, 64):
        lights = sample_lights(rgb, n, warp=warp, estimator="cell")
        np.testing.assert_allclose(lights.rgb.sum(axis=0), exact, rtol=1e-12)
        assert lights.solid_angle.sum() == pytest.approx(4 * np.pi, rel=1e-12)
        assert np.allclose(np.linalg.norm(lights.directions, axis=1), 1, atol=1e-12)


def test_paper_lights_have_equal_power_and_are_progressive(bundled_maps):
    rgb = _maps(bundled_maps)["sunset"]
    a = sample_lights(rgb, 32, estimator="paper")
    b = sample_lights(rgb, 64, estimator="paper")
    assert np.allclose(a.strength, a.meta["total_luminous_irradiance"] / 32, rtol=1e-12)
    # Light i is the same point for every N: same direction and colour.
    assert np.abs(a.directions - b.directions[:32]).max() < 1e-15
    assert np.allclose(a.colour, b.colour[:32])
    assert list(a.ids) == list(range(32))


@pytest.mark.parametrize("estimator", ["cell", "paper"])
@pytest.mark.parametrize("layout,full", [("latlong", 4 * np.pi), ("polar_hemi", 2 * np.pi)])
def test_black_frame_gives_zero_power_and_flag(estimator, layout, full):
    rgb = np.zeros((16, 32, 3), np.float32)
    for fn in (sample_lights, sample_lights_reference):
        lights = fn(rgb, 16, layout=layout, estimator=estimator)
        assert lights.black and np.all(lights.rgb == 0)
        assert np.all(np.isfinite(lights.directions)) and np.all(np.isfinite(lights.solid_angle))
        assert lights.solid_angle.sum() == pytest.approx(full, rel=1e-9)


def test_any_point_array_plugs_in():
    rgb = np.random.default_rng(6).random((16, 32, 3), dtype=np.float32)
    pts = np.random.default_rng(7).random((10, 2))
    a = sample_lights(rgb, None, points=pts)
    b = sample_lights_reference(rgb, None, points=pts)
    assert len(a) == 10 and np.abs(a.directions - b.directions).max() < 1e-9


@pytest.mark.parametrize("fn", [sample_lights, sample_lights_reference])
def test_bad_input_names_the_problem(fn):
    rgb = np.ones((8, 16, 3), np.float32)
    with pytest.raises(ValueError, match="light count"):
        fn(rgb, 0)
    with pytest.raises(ValueError, match="light count"):
        fn(rgb, 2.5)
    with pytest.raises(ValueError, match="unknown warp"):
        fn(rgb, 4, warp="fast")
    with pytest.raises(ValueError, match="unknown estimator"):
        fn(rgb, 4, estimator="median")
    with pytest.raises(ValueError, match="iterations"):
        fn(rgb, 4, iterations=-1)
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        fn(rgb, None, points=np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        fn(rgb, None, points=np.array([[0.5, np.nan]]))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        fn(rgb, None, points=np.array([[0.5, 1.5]]))
    with pytest.raises(MapError, match="float32"):
        fn(rgb.astype(np.float64), 4)
    with pytest.raises(MapError, match="layout"):
        fn(rgb, 4, layout="cube")
    bad = rgb.copy()
    bad[3, 5, 1] = np.nan
    with pytest.raises(MapError, match=r"non-finite pixel .*row 3, column 5"):
        fn(bad, 4)
    bad[3, 5, 1] = -1
    with pytest.raises(MapError, match=r"negative pixel .*row 3, column 5"):
        fn(bad, 4)
    lights = fn(bad, 4, sanitize=True)
    assert lights.meta["sanitized"] == 1 and bad[3, 5, 1] == -1


def test_native_sampler_entry_points_reject_bad_input():
    s = NativeSampler(8, 4, 4)
    with pytest.raises(ValueError, match="build"):
        s.warp_points(np.zeros((1, 2)))
    rgb = np.ones((4, 8, 3), np.float32)
    s.build(rgb)
    with pytest.raises(ValueError, match="zero-length"):
        s.invert(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="NaN or Inf"):
        s.invert(np.array([[np.inf, 0, 0]]))
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        s.invert(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="unknown warp"):
        s.build(rgb, warp="x")
    # It grows for a bigger map or more lights, without losing correctness.
    big = np.random.default_rng(8).random((16, 32, 3), dtype=np.float32)
    s.build(big)
    lights = s.lights(np.random.default_rng(9).random((20, 2)), np.arange(20))
    assert len(lights) == 20 and lights.solid_angle.sum() == pytest.approx(4 * np.pi)


def test_native_refuses_raw_misuse():
    from vem_lights.core import native

    mod = native.load()
    ctx = mod.sampler_new(8, 4, 4)
    with pytest.raises(mod.VemError, match="sampler"):
        mod.sampler_build(object(), np.ones((4, 8, 3), np.float32), 0, 0, False)
    with pytest.raises(mod.VemError, match="larger than the sampler context"):
        mod.sampler_build(ctx, np.ones((8, 8, 3), np.float32), 0, 0, False)
    with pytest.raises(mod.VemError, match="no frame"):
        mod.sampler_warp(ctx, np.zeros((1, 2)), np.zeros((1, 3)), None)
    with pytest.raises(mod.VemError, match="float64"):
        mod.sampler_warp(ctx, np.zeros((1, 2), np.float32), np.zeros((1, 3)), None)
    with pytest.raises(mod.VemError, match="unknown warp"):
        mod.sampler_build(ctx, np.ones((4, 8, 3), np.float32), 0, 7, False)
    with pytest.raises(mod.VemError, match="light count"):
        mod.sampler_new(8, 4, 0)


def test_cli_sample_writes_the_rig(tmp_path, root):
    import OpenImageIO as oiio

    src = tmp_path / "map.exr"
    rgb = np.random.default_rng(10).random((32, 64, 3), dtype=np.float32)
    out = oiio.ImageOutput.create(str(src))
    out.open(str(src), oiio.ImageSpec(64, 32, 3, oiio.FLOAT))
    out.write_image(rgb)
    out.close()
    for warp, est in (("hds", "cell"), ("standard", "paper")):
        rig = tmp_path / f"{warp}-{est}.json"
        r = run_py(["-m", "vem_lights", "sample", str(src), "--lights", "12", "--warp", warp,
                    "--estimator", est, "--json", str(rig)])
        assert r.returncode == 0, r.stderr
        doc = json.load(open(rig))
        assert doc["source"]["warp"] == warp and doc["source"]["estimator"] == est
        ls = doc["frames"][0]["lights"]
        assert [l["id"] for l in ls] == list(range(12))
        ref = sample_lights(rgb, 12, warp=warp, estimator=est)
        assert np.abs(np.array([l["rgb"] for l in ls]) - ref.rgb).max() < 1e-9
    r = run_py(["-m", "vem_lights", "sample", str(src), "--warp", "bogus", "--json", str(rig)])
    assert r.returncode == 2 and "bogus" in r.stderr
