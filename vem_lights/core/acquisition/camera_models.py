"""Camera models: where a direction lands in a source image (forward projection only).

Every model answers one question, ``project(d) -> (x, y, valid)``: for unit directions ``d``
(N, 3) in the model's *native frame*, the pixel coordinates in the source image, in OpenCV's
convention (pixel (i, j) has its centre at x = j, y = i; cv2.remap reads the same), and
whether the direction is seen at all.  Remap tables only need this direction → pixel map;
it is evaluated once per table, never per frame.

Native frames:
  * lat-long and polar-hemisphere sources: Blender's world frame as envmap.py defines it
    (Z up, image centre facing +X).
  * lenses (fisheye, omnidir, mirror ball, angular map): OpenCV's camera frame
    (x right, y down, z along the optical axis).
Orientation (orientation.py) turns the native frame into Blender's world frame.
"""
import numpy as np

from .. import envmap
from ..errors import MapError


def _as_dirs(d):
    d = np.asarray(d, dtype=np.float64).reshape(-1, 3)
    return d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)


def _inside(x, y, width, height):
    """Pixel coordinates whose bilinear footprint touches the image (half a pixel of margin)."""
    return (x >= -0.5) & (x <= width - 0.5) & (y >= -0.5) & (y <= height - 0.5)


def _polar_angle(d):
    """Angle (radians) between directions and the optical axis +z."""
    return np.arctan2(np.hypot(d[:, 0], d[:, 1]), d[:, 2])


def _radial_to_pixels(d, r_norm, fx, fy, cx, cy):
    """Place directions at a normalised radius along their azimuth around the principal point."""
    rho = np.hypot(d[:, 0], d[:, 1])
    safe = np.where(rho > 0, rho, 1.0)
    return cx + fx * r_norm * d[:, 0] / safe, cy + fy * r_norm * d[:, 1] / safe


class CameraModel:
    """Base: a source image of ``width`` × ``height`` pixels.  Subclasses set ``kind`` and
    ``native_frame`` and implement ``project``; ``wrap_x`` is True when the image wraps
    horizontally (lat-long), so remapping may read across the left/right edge."""

    kind = "abstract"
    native_frame = "opencv_camera"
    wrap_x = False

    def __init__(self, width, height):
        self.width, self.height = int(width), int(height)
        if self.width < 1 or self.height < 1:
            raise MapError(f"{self.kind}: image size must be positive, got {width}×{height}")

    @property
    def size(self):
        return self.width, self.height

    def project(self, d):
        raise NotImplementedError

    def pixel_angle_rad(self):
        """Typical angular size of one source pixel (radians), used to pick supersampling."""
        raise NotImplementedError

    def to_dict(self):
        return {"model": self.kind, "image_size": [self.width, self.height]}


class LatLongModel(CameraModel):
    """A full-sphere lat-long image in Blender's mapping (envmap 'latlong')."""

    kind = "latlong"
    native_frame = "blender_world"
    wrap_x = True

    def project(self, d):
        d = _as_dirs(d)
        u, f = envmap.direction_to_uv(d, "latlong")
        x, y = u * self.width - 0.5, f * self.height - 0.5
        # Rows are clamped so bilinear reads never wrap over a pole.
        return x, np.clip(y, 0.0, self.height - 1.0), np.ones(len(d), bool)

    def pixel_angle_rad(self):
        return np.pi / self.height


class PolarHemiModel(CameraModel):
    """The paper's upper-hemisphere polar map (envmap 'polar_hemi') used as a source."""

    kind = "polar_hemi"
    native_frame = "blender_world"
    wrap_x = True

    def project(self, d):
        d = _as_dirs(d)
        u, f = envmap.direction_to_uv(d, "polar_hemi")
        x, y = u * self.width - 0.5, f * self.height - 0.5
        return x, np.clip(y, 0.0, self.height - 1.0), d[:, 2] >= 0.0

    def pixel_angle_rad(self):
        return 0.5 * np.pi / self.height


class _RadialFisheye(CameraModel):
    """A fisheye whose image radius depends on the polar angle alone: r = f·g(θ)."""

    def __init__(self, width, height, f, cx=None, cy=None, fov_deg=180.0, fy=None):
        super().__init__(width, height)
        self.fx = float(f)
        self.fy = float(fy if fy is not None else f)
        self.cx = float(cx if cx is not None else (width - 1) / 2.0)
        self.cy = float(cy if cy is not None else (height - 1) / 2.0)
        self.fov_deg = float(fov_deg)
        if not (0.0 < self.fov_deg <= 360.0):
            raise MapError(f"{self.kind}: field of view must be in (0, 360] degrees, got {fov_deg}")

    def radius(self, theta):
        raise NotImplementedError

    def project(self, d):
        d = _as_dirs(d)
        theta = _polar_angle(d)
        x, y = _radial_to_pixels(d, self.radius(theta), self.fx, self.fy, self.cx, self.cy)
        valid = (theta <= np.radians(self.fov_deg) / 2.0) & _inside(x, y, self.width, self.height)
        return x, y, valid

    def pixel_angle_rad(self):
        return 1.0 / max(self.fx, self.fy)

    def to_dict(self):
        return dict(super().to_dict(), f=self.fx, fy=self.fy, cx=self.cx, cy=self.cy, fov_deg=self.fov_deg)


class EquidistantFisheye(_RadialFisheye):
    """Ideal equidistant fisheye, r = f·θ (f in pixels per radian)."""

    kind = "equidistant"

    def radius(self, theta):
        return theta


class EquisolidFisheye(_RadialFisheye):
    """Ideal equisolid-angle fisheye, r = 2f·sin(θ/2)."""

    kind = "equisolid"

    def radius(self, theta):
        return 2.0 * np.sin(theta / 2.0)


class KannalaBrandtFisheye(CameraModel):
    """The generic fisheye model of Kannala & Brandt (2006) as OpenCV's cv2.fisheye defines it:
    θ_d = θ(1 + k1θ² + k2θ⁴ + k3θ⁶ + k4θ⁸), pixel = K·(θ_d·cos φ, θ_d·sin φ) (no skew).

    Directions in front of the lens go through cv2.fisheye.projectPoints itself.  OpenCV
    divides by z, so for θ ≥ 89° (lenses wider than 178°) the same polynomial is evaluated here."""

    kind = "kannala_brandt"
    _CV_LIMIT = np.radians(89.0)

    def __init__(self, width, height, K, D, fov_deg=180.0):
        super().__init__(width, height)
        self.K = np.asarray(K, dtype=np.float64).reshape(3, 3)
        self.D = np.asarray(D, dtype=np.float64).reshape(4)
        self.fov_deg = float(fov_deg)
        # Beyond the FOV, or where the polynomial folds back, a direction is not seen.
        th = np.linspace(0.0, np.radians(self.fov_deg) / 2.0, 2048)
        if np.any(np.diff(self.theta_d(th)) <= 0):
            raise MapError(f"kannala_brandt: distortion {self.D.tolist()} is not monotonic up to "
                           f"{self.fov_deg}° field of view; the lens model folds back")

    def theta_d(self, theta):
        t2 = theta * theta
        k1, k2, k3, k4 = self.D
        return theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))

    def project(self, d):
        import cv2

        d = _as_dirs(d)
        theta = _polar_angle(d)
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        x, y = _radial_to_pixels(d, self.theta_d(theta), fx, fy, cx, cy)
        front = theta < self._CV_LIMIT
        if np.any(front):
            pts, _ = cv2.fisheye.projectPoints(d[front].reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                                               self.K, self.D)
            x[front], y[front] = pts[:, 0, 0], pts[:, 0, 1]
        valid = (theta <= np.radians(self.fov_deg) / 2.0) & _inside(x, y, self.width, self.height)
        return x, y, valid

    def pixel_angle_rad(self):
        return 1.0 / max(self.K[0, 0], self.K[1, 1])

    def to_dict(self):
        return dict(super().to_dict(), K=self.K.tolist(), D=self.D.tolist(), fov_deg=self.fov_deg)


class OmnidirModel(CameraModel):
    """Mei's unified omnidirectional model (cv2.omnidir): the direction is shifted by ξ along
    the axis, x = X/(Z + ξ), then radial-tangential distortion D = (k1, k2, p1, p2) and K.
    With ξ ≥ 1 it covers fields of view beyond 180°."""

    kind = "omnidir"

    def __init__(self, width, height, K, xi, D=(0, 0, 0, 0), fov_deg=200.0):
        super().__init__(width, height)
        self.K = np.asarray(K, dtype=np.float64).reshape(3, 3)
        self.xi = float(xi)
        self.D = np.asarray(D, dtype=np.float64).reshape(4)
        self.fov_deg = float(fov_deg)

    def project(self, d):
        import cv2

        d = _as_dirs(d)
        theta = _polar_angle(d)
        ok = (d[:, 2] + self.xi > 1e-6) & (theta <= np.radians(self.fov_deg) / 2.0)
        x = np.full(len(d), -1e6)
        y = np.full(len(d), -1e6)
        if np.any(ok):
            pts, _ = cv2.omnidir.projectPoints(d[ok].reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                                               self.K, self.xi, self.D)
            x[ok], y[ok] = pts[:, 0, 0], pts[:, 0, 1]
        return x, y, ok & _inside(x, y, self.width, self.height)

    def pixel_angle_rad(self):
        # On the axis dr/dθ = f/(1 + ξ): one pixel spans (1 + ξ)/f radians.
        return (1.0 + self.xi) / max(self.K[0, 0], self.K[1, 1])

    def to_dict(self):
        return dict(super().to_dict(), K=self.K.tolist(), xi=self.xi, D=self.D.tolist(), fov_deg=self.fov_deg)


class MirrorBallModel(CameraModel):
    """A mirrored sphere seen orthographically by a camera looking along +z: the ball's
    silhouette is the circle (cx, cy, radius) in pixels.  A pixel at normalised (a, b) sees
    the reflection of the view ray off the normal n = (a, b, −√(1−a²−b²)); inverted, a
    direction r reflects at n ∝ r − ẑ.  The centre sees back towards the camera (−z), the rim
    the direction straight behind the ball (+z), which is lost; ``max_angle_deg`` caps it."""

    kind = "mirror_ball"

    def __init__(self, width, height, cx, cy, radius, max_angle_deg=170.0):
        super().__init__(width, height)
        self.cx, self.cy, self.radius = float(cx), float(cy), float(radius)
        self.max_angle_deg = float(max_angle_deg)

    def project(self, d):
        d = _as_dirs(d)
        n = d - np.array([0.0, 0.0, 1.0])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        x = self.cx + self.radius * n[:, 0]
        y = self.cy + self.radius * n[:, 1]
        # Angle from the direction back towards the camera (−z) up to max_angle_deg.
        ang = np.arccos(np.clip(-d[:, 2], -1.0, 1.0))
        return x, y, (ang <= np.radians(self.max_angle_deg)) & _inside(x, y, self.width, self.height)

    def pixel_angle_rad(self):
        # Near the centre, one pixel turns the reflected ray by 2/radius radians.
        return 2.0 / self.radius

    def to_dict(self):
        return dict(super().to_dict(), cx=self.cx, cy=self.cy, radius=self.radius,
                    max_angle_deg=self.max_angle_deg)


class AngularMapModel(CameraModel):
    """Debevec's angular map (light-probe format): the disc (cx, cy, radius) with the image
    centre facing −z (back towards the camera) and the radius linear in the angle from −z,
    reaching 180° (+z) at the rim."""

    kind = "angular_map"

    def __init__(self, width, height, cx=None, cy=None, radius=None):
        super().__init__(width, height)
        self.cx = float(cx if cx is not None else (width - 1) / 2.0)
        self.cy = float(cy if cy is not None else (height - 1) / 2.0)
        self.radius = float(radius if radius is not None else min(width, height) / 2.0)

    def project(self, d):
        d = _as_dirs(d)
        ang = np.arccos(np.clip(-d[:, 2], -1.0, 1.0))
        x, y = _radial_to_pixels(d, ang / np.pi, self.radius, self.radius, self.cx, self.cy)
        return x, y, _inside(x, y, self.width, self.height)

    def pixel_angle_rad(self):
        return np.pi / self.radius

    def to_dict(self):
        return dict(super().to_dict(), cx=self.cx, cy=self.cy, radius=self.radius)


MODELS = {m.kind: m for m in (LatLongModel, PolarHemiModel, EquidistantFisheye, EquisolidFisheye,
                             KannalaBrandtFisheye, OmnidirModel, MirrorBallModel, AngularMapModel)}


def model_from_dict(spec):
    """Rebuild a model from ``to_dict()`` output (a camera preset's ``geometry`` block)."""
    spec = dict(spec)
    kind = spec.pop("model", None)
    if kind not in MODELS:
        raise MapError(f"unknown camera model {kind!r}; expected one of {sorted(MODELS)}")
    import inspect

    w, h = spec.pop("image_size")
    # Presets also carry fit statistics (rms_px, views…); only constructor arguments are used.
    params = inspect.signature(MODELS[kind].__init__).parameters
    return MODELS[kind](w, h, **{k: v for k, v in spec.items() if k in params})
