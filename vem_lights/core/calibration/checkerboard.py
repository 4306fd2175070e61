"""Checkerboard corners for geometric calibration: detection in images, and synthetic views.

Detection uses cv2.findChessboardCorners + cornerSubPix, falling back to
cv2.findChessboardCornersSB (sector-based, robust under blur and strong fisheye bending).  Synthetic views are test data: each pixel's ray through a
Kannala–Brandt lens (OpenCV's own inverse, cv2.fisheye.undistortPoints) is intersected with
a board placed at a known pose.
"""
import numpy as np

from ..errors import SourceError


def board_points(cols, rows, square):
    """Inner-corner positions on the board plane (z = 0), row by row: (cols·rows, 3) metres."""
    j, i = np.mgrid[0:rows, 0:cols]
    return np.stack([(i.ravel() + 1) * square, (j.ravel() + 1) * square, np.zeros(cols * rows)], axis=1)


def find_corners(image, cols, rows, name="image"):
    """Inner corners (cols·rows, 2) in pixels of an 8-bit image, or None if the board is not found."""
    import cv2

    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    if img.dtype != np.uint8:
        raise SourceError(f"{name}: checkerboard images must be 8-bit, got {img.dtype}")
    # The classic detector refined by cornerSubPix is fast and, on sharp boards, the more
    # accurate; the sector-based detector is the fallback for blurred or strongly bent boards.
    ok, corners = cv2.findChessboardCorners(img, (cols, rows), flags=cv2.CALIB_CB_ADAPTIVE_THRESH
                                            | cv2.CALIB_CB_NORMALIZE_IMAGE)
    if ok:
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 50, 1e-4)
        corners = cv2.cornerSubPix(img, corners, (5, 5), (-1, -1), crit)
    else:
        ok, corners = cv2.findChessboardCornersSB(img, (cols, rows), flags=cv2.CALIB_CB_NORMALIZE_IMAGE
                                                  | cv2.CALIB_CB_ACCURACY)
    return corners.reshape(-1, 2).astype(np.float64) if ok else None


def look_at_pose(direction, distance, tilt_deg=(0.0, 0.0), roll_deg=0.0):
    """(R, t) of a board whose centre lies ``distance`` m along ``direction`` (camera frame),
    facing the camera, then tilted about its own x and y axes and rolled about its normal."""
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    z = d                                            # board normal points away from the camera
    x = np.cross([0.0, 1.0, 0.0], z)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z], axis=1)
    ax, ay = np.radians(tilt_deg)
    rz = np.radians(roll_deg)
    Rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    Ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
    Rz = np.array([[np.cos(rz), -np.sin(rz), 0], [np.sin(rz), np.cos(rz), 0], [0, 0, 1]])
    return R @ Rx @ Ry @ Rz, distance * d


def render_board(rays, valid, R, t, cols, rows, square, ss=1, centre=True):
    """8-bit grey image of a checkerboard with (cols × rows) inner corners seen along ``rays``
    ((H·ss, W·ss, 3) camera-frame directions); a white margin of one square, grey beyond.
    The pose maps board coordinates to the camera: p = R·(X, Y, 0) + t; with ``centre`` the
    board's middle is at t."""
    n = R[:, 2]
    off = np.array([(cols + 1) * square / 2.0, (rows + 1) * square / 2.0, 0.0]) if centre else np.zeros(3)
    origin = t - R @ off
    denom = rays @ n
    s = (origin @ n) / np.where(np.abs(denom) > 1e-12, denom, np.nan)
    hit = rays * s[..., None] - origin
    X, Y = hit @ R[:, 0], hit @ R[:, 1]
    inside = (X > -square) & (X < (cols + 2) * square) & (Y > -square) & (Y < (rows + 2) * square)
    checker = (np.floor(X / square) + np.floor(Y / square)) % 2 == 0
    squares = (X > 0) & (X < (cols + 1) * square) & (Y > 0) & (Y < (rows + 1) * square)
    img = np.full(rays.shape[:2], 0.5)
    img[inside] = 1.0                                         # white margin
    img[squares & checker] = 0.05
    img[~(valid & (s > 0))] = 0.0                             # outside the lens's view
    h, w = img.shape[0] // ss, img.shape[1] // ss
    img = img.reshape(h, ss, w, ss).mean(axis=(1, 3))
    return np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8)


def board_corners_in_image(R, t, cols, rows, square, K, D, centre=True):
    """Where OpenCV's fisheye model puts the inner corners: (cols·rows, 2) pixels."""
    import cv2

    off = np.array([(cols + 1) * square / 2.0, (rows + 1) * square / 2.0, 0.0]) if centre else np.zeros(3)
    P = (board_points(cols, rows, square) - off) @ R.T + t
    pts, _ = cv2.fisheye.projectPoints(P.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, D)
    return pts.reshape(-1, 2)
