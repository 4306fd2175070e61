"""Fisheye probes made from the bundled HDRIs through OpenCV's own
Kannala–Brandt model are turned back into the lat-long map within 0.5 px and 1 % energy."""
import numpy as np
import pytest

from vem_lights.core import envmap
from vem_eval import synthetic
from vem_lights.core.acquisition.camera_models import KannalaBrandtFisheye, LatLongModel
from vem_lights.core.acquisition.orientation import Orientation
from vem_lights.core.acquisition.remap_table import RemapTable, output_directions
from vem_lights.core.errors import MapError

# A 170° lens on a 1280×960 sensor, with all four distortion terms in use.
K = np.array([[320.0, 0.0, 641.3], [0.0, 320.0, 478.6], [0.0, 0.0, 1.0]])
D = np.array([0.03, -0.01, 0.002, -0.0003])
W, H, FOV = 1280, 960, 170.0
# Tilted 25° and turned 30°, so the city's sun (elevation 47.6°) is well inside the view.
TILT = Orientation(up=(np.sin(np.radians(25)), 0.0, np.cos(np.radians(25))), azimuth_deg=30.0)


@pytest.fixture(scope="module")
def kb_probe(bundled_maps):
    rays, ok = synthetic.rays_kannala_brandt(K, D, W, H, ss=2, fov_deg=FOV)
    return synthetic.render_probe(bundled_maps["city"], rays, ok, ss=2, orientation=TILT)


def _luminance_energy(rgb, layout, weight=None):
    """Σ luminance × solid angle (W/m² in luminance terms); 'polar_hemi_rows' is the top rows
    of a 90-row polar map."""
    if layout == "polar_hemi_rows":
        omega = envmap.pixel_solid_angles("polar_hemi", rgb.shape[1], 90)[:rgb.shape[0], None]
    else:
        omega = envmap.pixel_solid_angles(layout, rgb.shape[1], rgb.shape[0])[:, None]
    y = rgb.astype(np.float64) @ envmap.LUMINANCE_REC709
    return float((y * omega * (1.0 if weight is None else weight)).sum())


def _centroid_dir(rgb, layout, sel):
    """Luminance-weighted mean direction of the pixels in sel (a unit vector)."""
    d = output_directions(layout, rgb.shape[1], rgb.shape[0])
    omega = envmap.pixel_solid_angles(layout, rgb.shape[1], rgb.shape[0])[:, None]
    wgt = (rgb.astype(np.float64) @ envmap.LUMINANCE_REC709) * omega * sel
    v = (d * wgt[..., None]).sum(axis=(0, 1))
    return v / np.linalg.norm(v)


def test_kannala_brandt_front_matches_cv2_and_is_continuous_beyond_it():
    import cv2

    m = KannalaBrandtFisheye(W, H, K, D, fov_deg=FOV)
    th = np.radians(np.linspace(0.5, 88.9, 200))
    ph = np.linspace(0, 2 * np.pi, 200)
    d = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
    x, y, _ = m.project(d)
    ref, _ = cv2.fisheye.projectPoints(d.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, D)
    assert np.abs(x - ref[:, 0, 0]).max() < 1e-9 and np.abs(y - ref[:, 0, 1]).max() < 1e-9
    # Either side of the 89° switch to the numpy polynomial the image radius is continuous.
    t = np.radians([88.999999, 89.000001])
    dd = np.stack([np.sin(t), np.zeros(2), np.cos(t)], axis=-1)
    xx, _, _ = m.project(dd)
    assert abs(xx[1] - xx[0]) < 1e-3


def test_reprojection_through_opencv_inverse_below_half_pixel():
    rays, ok = synthetic.rays_kannala_brandt(K, D, W, H, ss=1, fov_deg=FOV)
    x, y, valid = KannalaBrandtFisheye(W, H, K, D, fov_deg=FOV).project(rays.reshape(-1, 3))
    gx, gy = np.meshgrid(np.arange(W), np.arange(H))
    err = np.hypot(x - gx.ravel(), y - gy.ravel())[ok.ravel()]
    assert ok.mean() > 0.5
    assert err.max() < 0.5, f"max reprojection error {err.max():.3g} px"
    assert err.max() < 1e-6                       # in fact exact to rounding
    assert np.array_equal(valid, ok.ravel())      # same field of view both ways


def test_fisheye_to_latlong_recovers_map_energy_and_sun(bundled_maps, kb_probe):
    ref = bundled_maps["city"]
    model = KannalaBrandtFisheye(W, H, K, D, fov_deg=FOV)
    table = RemapTable(model, "latlong", 1024, 512, orientation=TILT)
    out = table.apply(kb_probe)
    full = table.coverage >= 0.999
    assert full.mean() > 0.4
    e_out = _luminance_energy(out, "latlong", full)
    e_ref = _luminance_energy(ref, "latlong", full)
    rel = abs(e_out / e_ref - 1.0)
    assert rel < 0.01, f"energy off by {rel:.3%}"
    # Outside the lens's view there is no light, and it is said so by coverage.
    assert np.all(out[table.coverage == 0] == 0)
    # The sun lands where it was: centroid of its 15×15 px neighbourhood within 0.5 px.
    y = ref @ envmap.LUMINANCE_REC709
    i, j = np.unravel_index(np.argmax(y), y.shape)
    sel = np.zeros(y.shape, bool)
    sel[i - 7:i + 8, j - 7:j + 8] = True
    c_ref, c_out = _centroid_dir(ref, "latlong", sel), _centroid_dir(out, "latlong", sel)
    err_px = np.degrees(np.arccos(np.clip(c_ref @ c_out, -1, 1))) / (180.0 / 512)
    assert err_px < 0.5, f"sun moved by {err_px:.3f} px"


def test_fisheye_to_polar_hemi_energy(bundled_maps):
    """Looking straight up (the paper's set-up) into the 360×90 polar map."""
    ref = bundled_maps["city"]
    rays, ok = synthetic.rays_kannala_brandt(K, D, W, H, ss=2, fov_deg=FOV)
    probe = synthetic.render_probe(ref, rays, ok, ss=2)
    table = RemapTable(KannalaBrandtFisheye(W, H, K, D, fov_deg=FOV), "polar_hemi", 360, 90)
    out = table.apply(probe)
    assert out.shape == (90, 360, 3) and out.dtype == np.float32
    # The 170° circle is clipped by the sensor's top and bottom edge after about 80°.
    rows = int(np.argmin(table.coverage.min(axis=1) > 0.999))
    assert rows >= 80 and table.coverage[:rows].min() > 0.999
    # Reference: the map itself in the polar layout (lat-long → polar is itself tested for
    # energy in test_projection_remap.py).
    ref_polar = RemapTable(LatLongModel(1024, 512), "polar_hemi", 360, 90).apply(ref)
    e_out = _luminance_energy(out[:rows], "polar_hemi_rows")
    e_ref = _luminance_energy(ref_polar[:rows], "polar_hemi_rows")
    assert abs(e_out / e_ref - 1.0) < 0.01, f"energy off by {abs(e_out / e_ref - 1):.3%}"


def test_table_size_mismatch_is_a_clear_error(kb_probe):
    table = RemapTable(KannalaBrandtFisheye(W, H, K, D, fov_deg=FOV), "polar_hemi", 360, 90)
    with pytest.raises(MapError, match=r"frame 7.*1280×960"):
        table.apply(kb_probe[:-2], frame_name="frame 7")


def test_folding_distortion_is_refused():
    with pytest.raises(MapError, match="not monotonic"):
        KannalaBrandtFisheye(W, H, K, [0.0, 0.0, 0.0, -0.5], fov_deg=180.0)
