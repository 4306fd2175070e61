"""One shared orthographic shadow projection and per-light lookAt views (paper 5.2.1).

Only the projection P (fitted to the scene's bounding sphere, centre c, radius r) is passed to
the shader; the view of light d is rebuilt there from d alone, as gluLookAt(eye = c + r·d,
centre = c, up), up = +Z unless |d_z| > 0.99, then +Y. Depth is the window depth
ndc_z·0.5 + 0.5 in [0, 1] over [0, 2r] along −d. Mirrors ``shaders/shadow_common.glsl``.
Shadow map k is tile (k mod g, k div g) of a g×g atlas of T² tiles, g = ceil(sqrt(K)).
"""
import math

import numpy as np


def bounding_sphere(points):
    """(centre (3,), radius) of the box around (…, 3) points, radius grown by 1 % (≥ 1e-3)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    return (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2 * 1.01, 1e-3)


def projection(radius):
    """4×4 GL orthographic matrix over x, y ∈ [−r, r], view depth ∈ [0, 2r]."""
    r = float(radius)
    n, f = 0.0, 2 * r
    return np.array([[1 / r, 0, 0, 0], [0, 1 / r, 0, 0],
                     [0, 0, -2 / (f - n), -(f + n) / (f - n)], [0, 0, 0, 1]])


def up_vector(d):
    return np.array([0.0, 1.0, 0.0]) if abs(d[2]) > 0.99 else np.array([0.0, 0.0, 1.0])


def look_at(d, centre, radius):
    """4×4 view matrix of the light towards d (gluLookAt from c + r·d to c)."""
    d = np.asarray(d, dtype=np.float64)
    eye = np.asarray(centre) + radius * d
    f = -d
    s = np.cross(f, up_vector(d))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def grid_size(k):
    """Tiles per atlas side for k shadow maps."""
    return max(1, math.ceil(math.sqrt(max(int(k), 1))))


def atlas_tile(k, grid):
    """(column, row) of shadow map k in the atlas."""
    return k % grid, k // grid


def shadow_bias(ndl, radius, res, bias_const, bias_slope):
    """Depth bias in window-depth units: (c + s·tan θ) texels of world size 2r/T over depth 2r."""
    ndl = np.clip(ndl, 1e-3, 1.0)
    tan = np.minimum(np.sqrt(1 - ndl * ndl) / ndl, 10.0)
    return (bias_const + bias_slope * tan) / res
