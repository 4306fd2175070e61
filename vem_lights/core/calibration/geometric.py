"""Geometric calibration of a fisheye probe from checkerboard views, with cv2.fisheye.calibrate
(the Kannala–Brandt model, [KB04] in the paper).  The result becomes a camera preset
(camera_preset.py) and a KannalaBrandtFisheye model for remap tables."""
import re
from dataclasses import dataclass, field

import numpy as np

from ..acquisition.camera_models import KannalaBrandtFisheye
from ..errors import SourceError
from .checkerboard import board_points, find_corners


@dataclass
class FisheyeCalibration:
    """K (3×3, pixels), D (k1..k4), image_size (w, h), rms (px, OpenCV's reprojection RMS),
    per-view RMS (px), the views used and those where no board was found."""

    K: np.ndarray
    D: np.ndarray
    image_size: tuple
    rms: float
    view_rms: list = field(default_factory=list)
    used: list = field(default_factory=list)
    rejected: list = field(default_factory=list)

    def model(self, fov_deg=180.0):
        return KannalaBrandtFisheye(self.image_size[0], self.image_size[1], self.K, self.D, fov_deg)

    def to_dict(self, fov_deg=180.0):
        return dict(self.model(fov_deg).to_dict(), rms_px=self.rms, views=len(self.used))


def calibrate_fisheye_points(object_points, image_points, image_size, names=None, fix_skew=True):
    """cv2.fisheye.calibrate on corner lists: object_points [(N, 3) m], image_points [(N, 2) px]."""
    import cv2

    if len(image_points) < 3:
        raise SourceError(f"fisheye calibration needs at least 3 views with a board, got {len(image_points)}")
    obj = [np.asarray(o, np.float64).reshape(1, -1, 3) for o in object_points]
    img = [np.asarray(i, np.float64).reshape(1, -1, 2) for i in image_points]
    flags = cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC | cv2.fisheye.CALIB_CHECK_COND
    if fix_skew:
        flags |= cv2.fisheye.CALIB_FIX_SKEW
    crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12)
    names = list(names or [f"view {k}" for k in range(len(obj))])
    dropped = []
    while True:
        try:
            rms, K, D, rvecs, tvecs = cv2.fisheye.calibrate(obj, img, tuple(image_size), None, None,
                                                            flags=flags, criteria=crit)
            break
        except cv2.error as e:
            # CALIB_CHECK_COND names the view whose extrinsics are ill-conditioned (a board
            # seen nearly edge-on or too small): leave it out and solve again, as one would by hand.
            m = re.search(r"input array (\d+)", str(e))
            if m is None or len(obj) <= 3:
                raise SourceError(f"fisheye calibration failed: {str(e).strip().splitlines()[-1]}") from None
            k = int(m.group(1))
            dropped.append(names.pop(k))
            del obj[k], img[k]
    view_rms = []
    for o, i, r, t in zip(obj, img, rvecs, tvecs):
        p, _ = cv2.fisheye.projectPoints(o, r, t, K, D)
        view_rms.append(float(np.sqrt(((p - i) ** 2).sum(-1).mean())))
    return FisheyeCalibration(K, D.reshape(4), tuple(image_size), float(rms), view_rms, names,
                              [f"{n} (ill-conditioned)" for n in dropped])


def calibrate_fisheye_images(images, cols, rows, square, names=None):
    """Detect the board in each 8-bit image (arrays, or paths read with OpenCV) and calibrate.
    Views without a board are listed in ``rejected``, not fatal."""
    import cv2

    obj, img, used, rejected, size = [], [], [], [], None
    for k, im in enumerate(images):
        name = (names[k] if names else (im if isinstance(im, str) else f"view {k}"))
        if isinstance(im, str):
            arr = cv2.imread(im, cv2.IMREAD_GRAYSCALE)
            if arr is None:
                raise SourceError(f"{im}: cannot be read as an image")
            im = arr
        s = (im.shape[1], im.shape[0])
        if size is not None and s != size:
            raise SourceError(f"{name}: {s[0]}×{s[1]}, but the other views are {size[0]}×{size[1]}")
        size = s
        c = find_corners(im, cols, rows, name)
        if c is None:
            rejected.append(name)
            continue
        obj.append(board_points(cols, rows, square))
        img.append(c)
        used.append(name)
    cal = calibrate_fisheye_points(obj, img, size, used)
    cal.rejected = [f"{n} (no board found)" for n in rejected] + cal.rejected
    return cal


def main(argv=None):
    """python -m vem_lights.core.calibration.geometric IMAGE… --board 9x6 --square 0.04
    --fov 185 --name my_probe [--out presets/cameras/my_probe.json]"""
    import argparse
    import os

    from .camera_preset import cameras_dir, save_preset

    ap = argparse.ArgumentParser(prog="python -m vem_lights.core.calibration.geometric",
                                 description="Fisheye calibration from checkerboard images → camera preset")
    ap.add_argument("images", nargs="+")
    ap.add_argument("--board", default="9x6", help="inner corners, COLSxROWS")
    ap.add_argument("--square", type=float, required=True, help="square size, metres")
    ap.add_argument("--fov", type=float, default=180.0, help="lens field of view, degrees")
    ap.add_argument("--name", required=True)
    ap.add_argument("--out", help="preset path (default presets/cameras/NAME.json)")
    a = ap.parse_args(argv)
    cols, rows = (int(v) for v in a.board.lower().split("x"))
    cal = calibrate_fisheye_images(a.images, cols, rows, a.square)
    out = a.out or os.path.join(cameras_dir(), f"{a.name}.json")
    save_preset(out, a.name, cal.to_dict(fov_deg=a.fov),
                description=f"cv2.fisheye.calibrate from {len(cal.used)} views, RMS {cal.rms:.3f} px")
    print(f"{out}: K={cal.K.round(3).tolist()} D={cal.D.round(6).tolist()} RMS {cal.rms:.3f} px; "
          f"{len(cal.used)} views used, rejected: {cal.rejected or 'none'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
