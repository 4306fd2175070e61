"""Angular regions (Havran et al. 2005, Sec. 4.1) and their cube-map lookup table.

Region centres are well-spread unit vectors (a spherical Fibonacci set). The LUT stores, for
every texel of the six faces of a cube (laid side by side in one (R, 6R) image), the index of
the centre nearest the texel's centre direction, so one lookup maps a normal (or a reflected
vector) to a region. ``cube_texel`` is the exact mirror of ``vem_region_lookup`` in
``blender/preview/shaders/regions.glsl``.

Cube faces: 0 +X, 1 −X, 2 +Y, 3 −Y, 4 +Z, 5 −Z; on an X face (u, v) = (y, z)/|x|, on a Y face
(x, z)/|y|, on a Z face (x, y)/|z|; the texel is floor((u·0.5 + 0.5)·R) clamped to [0, R−1].
Texel edges are great-circle arcs, so a texel is the geodesic hull of its corners and the
largest angle from a region centre to any direction in its texels is reached at a corner.
"""
import numpy as np

from ..envmap import LUMINANCE_REC709


def fibonacci_sphere(n):
    """(n, 3) float64 well-spread unit vectors (spherical Fibonacci lattice), n ≥ 1."""
    n = int(n)
    if n < 1:
        raise ValueError(f"region count must be ≥ 1, got {n}")
    if n == 1:
        return np.array([[0.0, 0.0, 1.0]])
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def cube_texel(d, res):
    """(face, i, j) int arrays of the LUT texel holding each (…, 3) direction d (need not be unit)."""
    d = np.asarray(d, dtype=np.float64)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    on_x = (ax >= ay) & (ax >= az)
    on_y = ~on_x & (ay >= az)
    on_z = ~on_x & ~on_y
    face = np.where(on_x, np.where(x > 0, 0, 1), np.where(on_y, np.where(y > 0, 2, 3), np.where(z > 0, 4, 5)))
    m = np.where(on_x, ax, np.where(on_y, ay, az))
    m = np.where(m > 0, m, 1.0)
    u = np.where(on_x, y, x) / m
    v = np.where(on_z, y, z) / m
    i = np.clip(np.floor((u * 0.5 + 0.5) * res), 0, res - 1).astype(np.int64)
    j = np.clip(np.floor((v * 0.5 + 0.5) * res), 0, res - 1).astype(np.int64)
    return face, i, j


def _face_dirs(face, u, v):
    """Unnormalised directions of cube points (face, u, v), u, v in [−1, 1]."""
    one = np.ones_like(u)
    s = np.where(face % 2 == 0, 1.0, -1.0)
    return np.where((face // 2 == 0)[..., None], np.stack([s * one, u, v], -1),
                    np.where((face // 2 == 1)[..., None], np.stack([u, s * one, v], -1),
                             np.stack([u, v, s * one], -1)))


class RegionTable:
    """Region centres, the (R, 6R) float32 LUT image and its covering radius.

    centres (M, 3) float64 unit vectors; lut (R, 6R) float32 region indices, row j, column
    face·R + i; radius: largest angle (rad) between any direction and the centre of the region
    its texel names (the paper's α/2).
    """

    def __init__(self, n_regions, lut_resolution=32):
        self.centres = fibonacci_sphere(n_regions)
        res = int(lut_resolution)
        if res < 1:
            raise ValueError(f"LUT resolution must be ≥ 1, got {res}")
        self.resolution = res
        f, j, i = np.meshgrid(np.arange(6), np.arange(res), np.arange(res), indexing="ij")
        u = (i + 0.5) / res * 2.0 - 1.0
        v = (j + 0.5) / res * 2.0 - 1.0
        c = _face_dirs(f, u, v)
        c /= np.linalg.norm(c, axis=-1, keepdims=True)
        idx = np.argmax(c.reshape(-1, 3) @ self.centres.T, axis=1).reshape(f.shape)
        self.index = idx                                  # (6, R, R) [face, j, i]
        self.lut = np.concatenate(list(idx.astype(np.float32)), axis=1)  # (R, 6R)
        # Covering radius: the worst texel corner against its texel's centre.
        worst = 1.0
        for du in (0.0, 1.0):
            for dv in (0.0, 1.0):
                k = _face_dirs(f, (i + du) / res * 2 - 1, (j + dv) / res * 2 - 1)
                k /= np.linalg.norm(k, axis=-1, keepdims=True)
                cos = np.einsum("...k,...k->...", k, self.centres[idx])
                worst = min(worst, float(cos.min()))
        self.radius = float(np.arccos(np.clip(worst, -1.0, 1.0)))

    def __len__(self):
        return len(self.centres)

    def lookup(self, d):
        """Region index of each (…, 3) direction, by the LUT (as the shader does)."""
        face, i, j = cube_texel(d, self.resolution)
        return self.index[face, j, i]


def assign(centres, directions, half_angle, eps=1e-4, extra=None):
    """Boolean (M, N): light n is held by region m when angle(centre, light) ≤ half_angle
    (+ extra[n], a Sun's angular radius: its disc reaches that much further), cos compared with
    eps slack for float32 shaders."""
    cos = np.asarray(centres) @ np.asarray(directions).T
    lim = half_angle + (0.0 if extra is None else np.asarray(extra, dtype=np.float64))
    return cos >= np.cos(np.minimum(lim, np.pi)) - eps


def cap_cosine(cos_t, sin2):
    """Irradiance of a Blender Sun per unit Strength on a surface at cos θ from its direction:
    Cycles gives the Sun uniform radiance E/(π sin²a) over a disc of angular radius a
    (sin2 = sin²a), so a surface facing it gets E·cos θ and one near the horizon also the part
    of the disc above it: the exact clipped-cap integral (Snyder 1996, "Area light sources for
    real-time graphics"; the form of Lagarde & de Rousiers 2014, "Moving Frostbite to PBR",
    eq. 21) over π sin²a. sin2 = 0: max(cos θ, 0). Mirrors vem_cap_cosine (main_frag.glsl)."""
    c = np.atleast_1d(np.asarray(cos_t, dtype=np.float64))
    s2 = np.broadcast_to(np.asarray(sin2, dtype=np.float64), c.shape)
    out = np.maximum(c, 0.0)
    sa = np.sqrt(s2)
    part = (s2 > 0) & (c < sa) & (c > -sa)
    if part.any():
        cp, sp = c[part], s2[part]
        st = np.sqrt(np.maximum(1.0 - cp * cp, 1e-12))
        x = np.sqrt(np.maximum(1.0 / sp - 1.0, 0.0))
        y = np.clip(-x * cp / st, -1.0, 1.0)
        sty = st * np.sqrt(1.0 - y * y)
        ill = (cp * np.arccos(y) - x * sty) * sp + np.arctan2(sty, x)
        out[part] = np.maximum(ill, 0.0) / (np.pi * sp)
    out[(s2 > 0) & (c <= -sa)] = 0.0
    return out.reshape(np.shape(cos_t))


def diffuse_half_angle(table):
    """β = α/2 + π/2 (paper 4.1): every light above the horizon of any normal of the region."""
    return table.radius + np.pi / 2


def glossy_half_angle(table, cone_half_angle):
    """Size of an S_L region: any R of the region has its whole cone C inside it."""
    return table.radius + cone_half_angle


def pack_rows(member, directions, rgb, shadow_ids, budget, sin2=None):
    """TexL image: one region per row, lights in their given (progressive) order.

    member (M, N) bool; directions (N, 3); rgb (N, 3) W/m²; shadow_ids (N,) int (−1: none);
    sin2 (N,) sin² of each Sun's angular radius (None: 0, point-like).
    A row with more than ``budget`` lights keeps its first ``budget`` with power rescaled by
    Σ luminance(all) / Σ luminance(kept) (Observation 1). Returns (tex (M, 1 + 2W, 4) float32,
    counts (M,) int, scale (M,) float64): texel 0 = (count, 0, 0, 0); light k of the row at
    texels 1 + 2k = (direction, shadow id) and 2 + 2k = (rgb, sin²(angular radius)).
    """
    member = np.asarray(member, dtype=bool)
    m, n = member.shape
    budget = max(int(budget), 1)
    s2 = np.zeros(n) if sin2 is None else np.asarray(sin2, dtype=np.float64)
    lum = np.asarray(rgb) @ LUMINANCE_REC709
    counts = np.minimum(member.sum(axis=1), budget)
    width = max(int(counts.max()) if m else 0, 1)
    tex = np.zeros((m, 1 + 2 * width, 4), dtype=np.float32)
    scale = np.ones(m)
    tex[:, 0, 0] = counts
    for r in range(m):
        idx = np.flatnonzero(member[r])
        kept = idx[:budget]
        if len(idx) > budget:
            tot, part = lum[idx].sum(), lum[kept].sum()
            scale[r] = tot / part if part > 0 else len(idx) / len(kept)
        k = len(kept)
        tex[r, 1:1 + 2 * k:2, :3] = directions[kept]
        tex[r, 1:1 + 2 * k:2, 3] = shadow_ids[kept]
        tex[r, 2:2 + 2 * k:2, :3] = rgb[kept] * scale[r]
        tex[r, 2:2 + 2 * k:2, 3] = s2[kept]
    return tex, counts, scale


def unpack_row(tex, r):
    """(directions (k, 3), shadow ids (k,), rgb (k, 3), sin² of the radius (k,)) of row r of a TexL."""
    k = int(tex[r, 0, 0])
    d = tex[r, 1:1 + 2 * k:2].astype(np.float64)
    c = tex[r, 2:2 + 2 * k:2].astype(np.float64)
    return d[:, :3], d[:, 3].astype(np.int64), c[:, :3], c[:, 3]
