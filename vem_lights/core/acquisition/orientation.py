"""Orientation of a probe: the rotation from a camera model's native frame to Blender's world.

``up`` is the world zenith as seen in the source's native frame (what a spirit level, an
IMU or the horizon tells you about the camera): (0, 0, 1) for an upright lat-long map or a
fisheye looking straight up, (0, −1, 0) for a lens looking at the horizon with its image
upright.  The native frame is first turned the shortest way so that ``up`` becomes +Z, then
by ``azimuth_deg`` about +Z (counter-clockwise seen from above) to line the probe up with
the set.  ``matrix`` (3×3, native → world) overrides both.
"""
import numpy as np

from ..errors import MapError


def _shortest_rotation(a, b):
    """Rotation matrix turning unit vector a onto unit vector b by the smallest angle."""
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    if c < -1.0 + 1e-12:
        # Opposite vectors: half a turn about any axis perpendicular to a.
        axis = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(a, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def rotation_z(angle_deg):
    """Rotation about +Z by angle_deg degrees (counter-clockwise seen from above)."""
    a = np.radians(angle_deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Orientation:
    """Native → world rotation of a probe.  ``to_world(d)`` and ``to_native(d)`` rotate
    (..., 3) direction arrays."""

    def __init__(self, up=(0.0, 0.0, 1.0), azimuth_deg=0.0, matrix=None):
        if matrix is not None:
            m = np.asarray(matrix, dtype=np.float64).reshape(3, 3)
            if not np.allclose(m @ m.T, np.eye(3), atol=1e-6) or np.linalg.det(m) < 0:
                raise MapError(f"orientation matrix is not a rotation: {m.tolist()}")
            self.matrix = m
            self.up, self.azimuth_deg = None, None
            return
        u = np.asarray(up, dtype=np.float64).reshape(3)
        n = np.linalg.norm(u)
        if not np.isfinite(n) or n < 1e-9:
            raise MapError(f"orientation up vector must be a non-zero direction, got {list(up)}")
        self.up, self.azimuth_deg = u / n, float(azimuth_deg)
        self.matrix = rotation_z(self.azimuth_deg) @ _shortest_rotation(self.up, np.array([0.0, 0.0, 1.0]))

    def to_world(self, d):
        return np.asarray(d, dtype=np.float64) @ self.matrix.T

    def to_native(self, d):
        return np.asarray(d, dtype=np.float64) @ self.matrix

    def to_dict(self):
        if self.up is None:
            return {"matrix": self.matrix.tolist()}
        return {"up": self.up.tolist(), "azimuth_deg": self.azimuth_deg}

    @classmethod
    def from_dict(cls, spec):
        spec = spec or {}
        if "matrix" in spec:
            return cls(matrix=spec["matrix"])
        return cls(up=spec.get("up", (0.0, 0.0, 1.0)), azimuth_deg=spec.get("azimuth_deg", 0.0))
