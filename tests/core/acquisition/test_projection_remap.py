"""Remap tables: exactness, energy (radiance is per steradian), orientation, masks, and the
round trip of every lens model against an independently unprojected probe."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.acquisition import camera_models as cm
from vem_eval import synthetic
from vem_lights.core.acquisition.orientation import Orientation
from vem_lights.core.acquisition.remap_table import RemapTable, output_directions
from vem_lights.core.errors import MapError


def energy(rgb, layout, weight=1.0):
    """Σ luminance·ω over the map (the luminance-weighted irradiance integral)."""
    omega = envmap.pixel_solid_angles(layout, rgb.shape[1], rgb.shape[0])[:, None]
    return float(((rgb.astype(np.float64) @ envmap.LUMINANCE_REC709) * omega * weight).sum())


def test_identity_latlong_is_bit_exact(bundled_maps):
    a = bundled_maps["sunrise"]
    out = RemapTable(cm.LatLongModel(1024, 512), "latlong", 1024, 512).apply(a)
    assert np.array_equal(out, a)


@pytest.mark.parametrize("layout,size", [("polar_hemi", (360, 90)), ("latlong", (512, 256))])
def test_constant_radiance_stays_constant(layout, size):
    """Weights are normalised: a uniform sky of 2.5 W/(m²·sr) stays exactly that everywhere seen."""
    K = np.array([[330.0, 0, 959.5], [0, 330.0, 539.5], [0, 0, 1]])
    model = cm.KannalaBrandtFisheye(1920, 1080, K, [0.01, 0, 0, 0], fov_deg=190)
    t = RemapTable(model, layout, *size)
    assert t.supersample > 1 and t.prefilter > 1
    out = t.apply(np.full((1080, 1920, 3), 2.5, np.float32))
    seen = t.coverage > 0
    assert np.allclose(out[seen], 2.5, rtol=1e-5) and np.all(out[~seen] == 0)


def test_latlong_to_polar_energy_all_bundled_maps(bundled_maps):
    """Upper hemisphere of each map → 360×90 polar: luminous energy within 1 %."""
    t = RemapTable(cm.LatLongModel(1024, 512), "polar_hemi", 360, 90)
    errs = {}
    for name, a in bundled_maps.items():
        omega = envmap.pixel_solid_angles("latlong", 1024, 512)[:256, None]
        e_ref = float(((a[:256].astype(np.float64) @ envmap.LUMINANCE_REC709) * omega).sum())
        errs[name] = energy(t.apply(a), "polar_hemi") / e_ref - 1.0
    worst = max(errs, key=lambda k: abs(errs[k]))
    assert abs(errs[worst]) < 0.01, f"{worst}: {errs[worst]:.3%} ({errs})"


def test_azimuth_offset_turns_counter_clockwise_and_is_a_column_roll(bundled_maps):
    a = bundled_maps["city"]
    t = RemapTable(cm.LatLongModel(1024, 512), "latlong", 1024, 512, orientation=Orientation(azimuth_deg=90.0))
    out = t.apply(a)
    # Native +X (u = 0.5) goes to world +Y (u = 0.25): 256 columns to the left.
    assert np.array_equal(out, np.roll(a, -256, axis=1))


def test_up_vector_tilts_native_axis_to_zenith():
    """A lat-long source whose zenith is at native +X: the native +X pixel becomes world up."""
    img = np.zeros((64, 128, 3), np.float32)
    img[31:33, 63:65] = 100.0                       # around native +X (u = 0.5, the horizon)
    t = RemapTable(cm.LatLongModel(128, 64), "latlong", 128, 64, orientation=Orientation(up=(1.0, 0.0, 0.0)))
    out = t.apply(img)
    y = out.sum(axis=2)
    assert y[:2].sum() > 0.9 * y.sum()              # all of it now in the top (zenith) rows


def test_orientation_matrix_must_be_a_rotation():
    with pytest.raises(MapError, match="not a rotation"):
        Orientation(matrix=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(MapError, match="non-zero"):
        Orientation(up=(0, 0, 0))


def test_mask_removes_tripod_and_reports_coverage():
    f = 300.0
    model = cm.EquidistantFisheye(960, 960, f, fov_deg=180)
    mask = np.ones((960, 960), np.uint8)
    mask[:, 700:] = 0                                # a tripod leg at the image's right
    t_all = RemapTable(model, "polar_hemi", 360, 90)
    t_m = RemapTable(model, "polar_hemi", 360, 90, mask=mask)
    img = np.ones((960, 960, 3), np.float32)
    img[:, 700:] = 1e4                               # the leg is brightly lit: must not leak in
    out = t_m.apply(img)
    assert t_m.seen_solid_angle() < 0.95 * t_all.seen_solid_angle()
    # Leakage is bounded by one prefiltered pixel along the mask's edge.
    assert np.percentile(out[t_m.coverage > 0.999], 99) == pytest.approx(1.0, rel=1e-5)
    with pytest.raises(MapError, match="mask is 10×10"):
        RemapTable(model, "polar_hemi", 360, 90, mask=np.ones((10, 10)))


# Each lens: (model, rays of its pixels by an independent inverse, orientation).
def _lenses():
    kb_k = np.array([[250.0, 0, 399.5], [0, 250.0, 299.5], [0, 0, 1]])
    omni_k = np.array([[180.0, 0, 400.0], [0, 180.0, 300.0], [0, 0, 1]])
    horizon = Orientation(up=(0.0, -1.0, 0.0), azimuth_deg=-40.0)   # lens looking at the horizon
    return {
        "equidistant": (cm.EquidistantFisheye(800, 600, 180.0, fov_deg=180),
                        lambda ss: synthetic.rays_equidistant(180.0, 800, 600, ss, fov_deg=180), None),
        "equisolid": (cm.EquisolidFisheye(800, 600, 140.0, fov_deg=180),
                      lambda ss: synthetic.rays_equidistant(140.0, 800, 600, ss, fov_deg=180, equisolid=True), None),
        "kannala_brandt_horizon": (cm.KannalaBrandtFisheye(800, 600, kb_k, [0.02, -0.004, 0.0, 0.0], fov_deg=160),
                                   lambda ss: synthetic.rays_kannala_brandt(kb_k, [0.02, -0.004, 0, 0], 800, 600, ss, 160),
                                   horizon),
        # Distortion-free here (closed-form rays keep the test fast); the distortion terms
        # are checked by test_omnidir_reprojection_with_distortion.
        "omnidir_220": (cm.OmnidirModel(800, 600, omni_k, 1.1, [0, 0, 0, 0], fov_deg=220),
                        lambda ss: synthetic.rays_omnidir(omni_k, 1.1, [0, 0, 0, 0], 800, 600, ss, 220),
                        None),
        "mirror_ball": (cm.MirrorBallModel(800, 800, 399.5, 399.5, 390.0, max_angle_deg=150),
                        lambda ss: synthetic.rays_mirror_ball(800, 800, 399.5, 399.5, 390.0, ss), horizon),
    }


@pytest.mark.parametrize("name", list(_lenses()))
def test_lens_round_trip_energy(bundled_maps, name):
    """Probe made through the lens's inverse, then remapped: energy over the fully seen part
    of the sphere within 1 % of the map's own."""
    model, rays_fn, orient = _lenses()[name]
    # The map at 512×256 (0.7° pixels), so that every probe here (0.3°–0.67° pixels) resolves it.
    ref = envmap.box_downsample(bundled_maps["interior"], 2)
    rays, ok = rays_fn(2)
    probe = synthetic.render_probe(ref, rays, ok, ss=2, orientation=orient)
    t = RemapTable(model, "latlong", 512, 256, orientation=orient)
    out = t.apply(probe)
    full = (t.coverage >= 0.999).astype(float)
    assert full.mean() > 0.2
    rel = energy(out, "latlong", full) / energy(ref, "latlong", full) - 1.0
    assert abs(rel) < 0.01, f"{name}: energy off by {rel:.3%}"


def test_omnidir_reprojection_with_distortion():
    """Pixels → rays by OpenCV's pinhole undistortion + Mei's lift → cv2.omnidir.projectPoints."""
    K = np.array([[180.0, 0, 400.0], [0, 180.0, 300.0], [0, 0, 1]])
    D = [0.02, 0.003, 0.0005, -0.0005]
    rays, ok = synthetic.rays_omnidir(K, 1.1, D, 800, 600, ss=1, fov_deg=220)
    rays, ok = rays[::7, ::7], ok[::7, ::7]
    x, y, valid = cm.OmnidirModel(800, 600, K, 1.1, D, fov_deg=220).project(rays.reshape(-1, 3))
    gx, gy = np.meshgrid(np.arange(800)[::7], np.arange(600)[::7])
    sel = ok.ravel() & valid
    assert sel.mean() > 0.3
    assert np.degrees(np.arccos(rays[..., 2][ok])).max() > 105.0     # beyond 180° of view
    assert np.hypot(x - gx.ravel(), y - gy.ravel())[sel].max() < 1e-3


def test_angular_map_round_trip(bundled_maps):
    """Angular map (light-probe format): closed-form inverse, full sphere but the rim."""
    ref = bundled_maps["courtyard"]
    n = 600
    X, Y = synthetic._pixel_grid(n, n, 2)
    a, b = (X - 299.5) / 300.0, (Y - 299.5) / 300.0
    r = np.hypot(a, b)
    ang = np.pi * r
    d = np.stack([np.sin(ang) * a / np.maximum(r, 1e-12), np.sin(ang) * b / np.maximum(r, 1e-12), -np.cos(ang)], -1)
    probe = synthetic.render_probe(ref, d, r <= 1.0, ss=2)
    t = RemapTable(cm.AngularMapModel(n, n, 299.5, 299.5, 300.0), "latlong", 512, 256)
    full = (t.coverage >= 0.999).astype(float)
    assert full.mean() > 0.9
    rel = energy(t.apply(probe), "latlong", full) / energy(envmap.box_downsample(ref, 2), "latlong", full) - 1
    assert abs(rel) < 0.01, f"angular map: energy off by {rel:.3%}"


def test_output_directions_follow_envmap_convention():
    d = output_directions("latlong", 8, 4)
    u, f = envmap.direction_to_uv(d, "latlong")
    assert np.allclose(u, ((np.arange(8) + 0.5) / 8)[None, :].repeat(4, 0))
    assert np.allclose(f, ((np.arange(4) + 0.5) / 4)[:, None].repeat(8, 1))
    # Image centre faces +X; top row is the zenith.
    assert d[1, 4, 0] > 0.5 and np.all(d[0, :, 2] > 0.9)


def test_model_from_dict_round_trip():
    m = cm.KannalaBrandtFisheye(1920, 1080, np.eye(3) * [300, 300, 1] + [[0, 0, 960], [0, 0, 540], [0, 0, 0]],
                                [0.01, 0.0, 0.0, 0.0], fov_deg=185)
    m2 = cm.model_from_dict(m.to_dict())
    d = synthetic.rays_equidistant(300.0, 64, 36, 1)[0].reshape(-1, 3)
    assert np.allclose(m.project(d)[0], m2.project(d)[0])
    with pytest.raises(MapError, match="unknown camera model 'pinhole'"):
        cm.model_from_dict({"model": "pinhole", "image_size": [1, 1]})
