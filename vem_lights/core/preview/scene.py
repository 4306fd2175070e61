"""The preview's scene as plain arrays: world-space triangles, materials and a camera.

Built from Blender by ``blender/preview/extract.py`` and consumed by both the GLSL renderer
and the reference renderer. Positions in Blender world units, normals unit (per corner),
matrices 4×4 float64 in GL convention (clip z ∈ [−w, w]).
"""
from dataclasses import dataclass

import numpy as np

from .brdf import MIN_ALPHA


@dataclass
class PreviewScene:
    positions: np.ndarray    # (T, 3, 3) triangle corners, world
    normals: np.ndarray      # (T, 3, 3) unit corner normals, world
    material: np.ndarray     # (T,) int index into kd/ks/gloss
    kd: np.ndarray           # (M, 3) diffuse albedo (Lambert: kd/π), base·(1 − metallic)
    ks: np.ndarray           # (M, 3) specular F0 colour, mix(f0, base, metallic); 0: no specular
    gloss: np.ndarray        # (M, 3) GGX α, the dielectric layer's f0, metallic (brdf.py)
    view_proj: np.ndarray    # (4, 4) world → clip
    cam_pos: np.ndarray      # (3,) camera position (perspective)
    cam_forward: np.ndarray  # (3,) unit view direction
    ortho: bool
    width: int
    height: int

    def corner_attributes(self):
        """Per-corner (3T, …) float32 arrays as the GPU batch takes them:
        pos, nrm, kd, ks and gloss."""
        m = self.material
        rep = lambda a: np.repeat(np.asarray(a)[m], 3, axis=0).astype(np.float32)
        return {"pos": self.positions.reshape(-1, 3).astype(np.float32),
                "nrm": self.normals.reshape(-1, 3).astype(np.float32),
                "kd": rep(self.kd), "ks": rep(self.ks),
                "gloss": rep(self.gloss)}


def dielectric_f0(ior=1.5, specular_level=0.5):
    """Normal-incidence reflectance of a Principled BSDF's dielectric layer: ((η − 1)/(η + 1))²
    × 2 · Specular IOR Level (0.5 leaves the IOR's value, 0 turns the layer off), ≤ 1."""
    eta = max(float(ior), 1.0)
    return float(min(((eta - 1.0) / (eta + 1.0)) ** 2 * 2.0 * max(float(specular_level), 0.0), 1.0))


def material_params(base_colour, roughness, metallic=0.0, lambert=False, f0=0.04):
    """(kd (3,), ks (3,), gloss (3,)) from Principled-style inputs, as Cycles layers them
    (brdf.py): kd = base·(1 − metallic); ks = mix(f0, base, metallic), the Schlick F0 colour;
    gloss = (GGX α = roughness² (≥ brdf.MIN_ALPHA), f0 of the dielectric layer (dielectric_f0),
    metallic). Lambert: no specular layer (ks = 0, f0 = 0)."""
    base = np.clip(np.asarray(base_colour, dtype=np.float64)[:3], 0.0, None)
    metallic = 0.0 if lambert else float(np.clip(metallic, 0.0, 1.0))
    f0 = 0.0 if lambert else float(np.clip(f0, 0.0, 1.0))
    kd = base * (1.0 - metallic)
    ks = np.zeros(3) if lambert else f0 * (1.0 - metallic) + np.minimum(base, 1.0) * metallic
    a = max(float(np.clip(roughness, 0.0, 1.0)) ** 2, MIN_ALPHA)
    return kd, ks, np.array([a, f0, metallic])


def look_at_camera(eye, target, width, height, fov_y=0.8, near=0.1, far=100.0):
    """(view_proj, cam_pos, cam_forward) of a GL perspective camera looking from eye to target
    with +Z up; for tests and benchmarks."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, [0.0, 0.0, 1.0])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    v = np.eye(4)
    v[0, :3], v[1, :3], v[2, :3] = s, u, -f
    v[:3, 3] = -v[:3, :3] @ eye
    t = 1.0 / np.tan(fov_y / 2)
    a = width / height
    p = np.array([[t / a, 0, 0, 0], [0, t, 0, 0],
                  [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]])
    return p @ v, eye, f


def uv_sphere(centre, radius, seg=24, rings=12):
    """(positions (T, 3, 3), normals (T, 3, 3)) of a smooth UV sphere."""
    th = np.linspace(0, np.pi, rings + 1)
    ph = np.linspace(0, 2 * np.pi, seg + 1)
    n = np.stack([np.sin(th)[:, None] * np.cos(ph), np.sin(th)[:, None] * np.sin(ph),
                  np.cos(th)[:, None] * np.ones_like(ph)], -1)
    tris = []
    for i in range(rings):
        for j in range(seg):
            a, b, c, d = n[i, j], n[i + 1, j], n[i + 1, j + 1], n[i, j + 1]
            if i > 0:
                tris.append((a, b, d))
            if i < rings - 1:
                tris.append((b, c, d))
    nn = np.array(tris)
    return np.asarray(centre) + radius * nn, nn


def quad(centre, half, z=0.0):
    """Two triangles of a horizontal square (normal +Z)."""
    cx, cy = centre
    p = np.array([[cx - half, cy - half, z], [cx + half, cy - half, z],
                  [cx + half, cy + half, z], [cx - half, cy + half, z]])
    pos = np.array([[p[0], p[1], p[2]], [p[0], p[2], p[3]]])
    return pos, np.broadcast_to([0.0, 0.0, 1.0], pos.shape).copy()


def test_scene(width=128, height=128, roughness=0.3, metallic=0.0, seg=24, rings=12):
    """A glossy sphere on a Lambert ground square, seen from above at an angle."""
    sp, sn = uv_sphere((0.0, 0.0, 1.0), 1.0, seg, rings)
    qp, qn = quad((0.0, 0.0), 4.0)
    kd0, ks0, n0 = material_params((0.8, 0.8, 0.8), 1.0, lambert=True)
    kd1, ks1, n1 = material_params((0.7, 0.3, 0.2), roughness, metallic)
    vp, eye, fwd = look_at_camera((5.5, -4.5, 4.0), (0.0, 0.0, 0.6), width, height)
    return PreviewScene(np.concatenate([qp, sp]), np.concatenate([qn, sn]),
                        np.r_[np.zeros(len(qp), int), np.ones(len(sp), int)],
                        np.array([kd0, kd1]), np.array([ks0, ks1]), np.array([n0, n1]),
                        vp, eye, fwd, False, width, height)
