"""Calibrate from synthetic checkerboard views rendered through a known
Kannala–Brandt model (OpenCV's own inverse) and recover its K and D; save it as a preset."""
import numpy as np
import pytest

from vem_eval import synthetic
from vem_lights.core.acquisition.remap_table import RemapTable
from vem_lights.core.calibration import checkerboard as cb
from vem_lights.core.calibration.camera_preset import load_preset, save_preset
from vem_lights.core.calibration.geometric import calibrate_fisheye_images, calibrate_fisheye_points
from vem_lights.core.errors import SourceError

K = np.array([[200.0, 0.0, 319.3], [0.0, 200.0, 241.1], [0.0, 0.0, 1.0]])
D = np.array([0.03, -0.01, 0.002, -0.0003])
W, H = 640, 480
COLS, ROWS, SQ = 9, 6, 0.04


def theta_d(d, th):
    t2 = th * th
    return th * (1 + d[0] * t2 + d[1] * t2 ** 2 + d[2] * t2 ** 3 + d[3] * t2 ** 4)


@pytest.fixture(scope="module")
def views():
    """Nine renders of a 9×6 board, 0.3 m away, up to 50° off axis, tilted and rolled."""
    rays, ok = synthetic.rays_kannala_brandt(K, D, W, H, ss=2, fov_deg=178)
    rays = rays.astype(np.float32)
    rng = np.random.default_rng(1)
    out = []
    for th, ph in [(0, 0), (30, 0), (30, 90), (30, 180), (30, 270), (50, 45), (50, 135), (50, 225), (50, 315)]:
        th, ph = np.radians(th), np.radians(ph)
        R, t = cb.look_at_pose([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], 0.3,
                               tilt_deg=rng.uniform(-25, 25, 2), roll_deg=rng.uniform(-20, 20))
        out.append((cb.render_board(rays, ok, R, t, COLS, ROWS, SQ, ss=2), R, t))
    return out


def test_detected_corners_match_opencv_projection(views):
    img, R, t = views[5]
    c = cb.find_corners(img, COLS, ROWS)
    truth = cb.board_corners_in_image(R, t, COLS, ROWS, SQ, K, D)
    err = min(np.linalg.norm(c - truth, axis=1).mean(), np.linalg.norm(c[::-1] - truth, axis=1).mean())
    assert err < 0.25, f"mean corner error {err:.3f} px"


def test_calibration_recovers_k_and_d(views, tmp_path):
    cal = calibrate_fisheye_images([v[0] for v in views], COLS, ROWS, SQ)
    assert len(cal.used) >= 8 and cal.rms < 0.3
    assert abs(cal.K[0, 0] / K[0, 0] - 1) < 0.005 and abs(cal.K[1, 1] / K[1, 1] - 1) < 0.005
    assert abs(cal.K[0, 2] - K[0, 2]) < 0.5 and abs(cal.K[1, 2] - K[1, 2]) < 0.5
    # D as what it means: the image radius of each ray angle, within 0.5 px out to 75°
    # (the boards reach about that far), and each coefficient close.
    th = np.radians(np.linspace(0, 75, 100))
    r_err = np.abs(theta_d(cal.D, th) * cal.K[0, 0] - theta_d(D, th) * K[0, 0]).max()
    assert r_err < 0.5, f"radius error {r_err:.3f} px"
    assert np.abs(cal.D - D).max() < 0.01, f"D {cal.D} vs {D}"
    # As a preset, and back into a remap table.
    p = save_preset(str(tmp_path / "probe.json"), "probe", cal.to_dict(fov_deg=170.0),
                    description="synthetic 640×480 fisheye")
    pre = load_preset(p)
    assert np.allclose(pre.model.K, cal.K) and np.allclose(pre.model.D, cal.D)
    assert RemapTable(pre.model, "polar_hemi", 90, 23).coverage.max() == 1.0


def test_too_few_views_or_mixed_sizes_are_errors(views):
    with pytest.raises(SourceError, match="at least 3 views"):
        calibrate_fisheye_points([cb.board_points(COLS, ROWS, SQ)], [np.zeros((54, 2))], (W, H))
    with pytest.raises(SourceError, match=r"view 1: 320×240, but the other views are 640×480"):
        calibrate_fisheye_images([views[0][0], views[1][0][::2, ::2]], COLS, ROWS, SQ)


def test_blank_views_are_rejected_not_fatal(views):
    blank = np.full((H, W), 128, np.uint8)
    cal = calibrate_fisheye_images([v[0] for v in views[:6]] + [blank], COLS, ROWS, SQ)
    # The blank is listed; CALIB_CHECK_COND may also leave out a weak view of the six.
    assert cal.rejected[0] == "view 6 (no board found)" and "view 6" not in cal.used
    assert len(cal.used) >= 5 and all(r.endswith("(ill-conditioned)") for r in cal.rejected[1:])


def test_command_line_writes_a_preset(views, tmp_path):
    import cv2

    from conftest import run_py

    paths = []
    for k, (img, _, _) in enumerate(views):
        paths.append(str(tmp_path / f"v{k}.png"))
        cv2.imwrite(paths[-1], img)
    out = str(tmp_path / "cam.json")
    r = run_py(["-m", "vem_lights.core.calibration.geometric", *paths, "--board", "9x6", "--square", "0.04",
                "--fov", "170", "--name", "cam", "--out", out], timeout=300)
    assert r.returncode == 0, r.stderr
    pre = load_preset(out)
    assert abs(pre.model.K[0, 0] / K[0, 0] - 1) < 0.005 and pre.model.fov_deg == 170.0
