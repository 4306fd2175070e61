"""A numpy triangle rasteriser with OpenGL's sampling semantics, for the reference renderer.

Pixel (x, y) is covered when its centre (x + ½, y + ½) in window coordinates lies inside the
triangle (edges inclusive; GL's top-left tie rule is not reproduced). Depth is window depth
z_ndc·½ + ½, interpolated linearly in screen space; barycentrics returned are
perspective-correct. Depth test LESS; fragments outside depth [0, 1] are dropped (far
clipping per fragment). Triangles are clipped against the near plane z = −w first, as GL
does (``clip_near``): a triangle with a corner behind the camera keeps its visible part, and
its barycentrics stay those of the original corners. Row 0 is the bottom row, as glReadPixels.
"""
import numpy as np


def clip_near(clip):
    """Triangles (T, 3, 4) clip-space corners clipped against the near plane z + w ≥ 0
    (Sutherland–Hodgman on one plane: a triangle gives 0, 1 or 2). Returns (sub (S, 3, 4),
    parent (S,) index of the source triangle, weights (S, 3, 3): sub corner j = Σ_i weights[j, i]
    · corner i of the parent, so barycentrics b of a sub-triangle are b @ weights in the parent)."""
    clip = np.asarray(clip, dtype=np.float64)
    d = clip[..., 2] + clip[..., 3]
    inside = d >= 0
    n_in = inside.sum(1)
    eye = np.eye(3)
    subs, parents, weights = [], [], []
    full = np.flatnonzero(n_in == 3)
    subs.append(clip[full])
    parents.append(full)
    weights.append(np.broadcast_to(eye, (len(full), 3, 3)))

    def cut(t, a, b):
        """Corner and weights where edge a→b of triangles t meets the plane."""
        da, db = d[t, a], d[t, b]
        u = (da / (da - db))[:, None]
        return clip[t, a] + u * (clip[t, b] - clip[t, a]), eye[a] + u * (eye[b] - eye[a])

    one = np.flatnonzero(n_in == 1)          # the inside corner i and two cut edges
    if one.size:
        i = np.argmax(inside[one], axis=1)
        j, k = (i + 1) % 3, (i + 2) % 3
        pij, wij = cut(one, i, j)
        pik, wik = cut(one, i, k)
        subs.append(np.stack([clip[one, i], pij, pik], 1))
        parents.append(one)
        weights.append(np.stack([eye[i], wij, wik], 1))
    two = np.flatnonzero(n_in == 2)          # the outside corner k: a quad, two triangles
    if two.size:
        k = np.argmin(inside[two], axis=1)
        i, j = (k + 1) % 3, (k + 2) % 3
        pjk, wjk = cut(two, j, k)
        pki, wki = cut(two, i, k)
        vi, vj = clip[two, i], clip[two, j]
        subs += [np.stack([vi, vj, pjk], 1), np.stack([vi, pjk, pki], 1)]
        parents += [two, two]
        weights += [np.stack([eye[i], eye[j], wjk], 1), np.stack([eye[i], wjk, wki], 1)]
    return (np.concatenate(subs).reshape(-1, 3, 4), np.concatenate(parents).astype(np.int64),
            np.concatenate(weights).reshape(-1, 3, 3))


def rasterize(clip, width, height, chunk=4_000_000):
    """clip (T, 3, 4) clip-space corners. Returns (tri (H, W) int, −1 empty; bary (H, W, 3)
    perspective-correct; depth (H, W) window depth, 1 where empty)."""
    clip, parent, wts = clip_near(clip)
    tri_out = np.full(height * width, -1, dtype=np.int64)
    depth_out = np.ones(height * width)
    bary_out = np.zeros((height * width, 3))
    w = clip[..., 3]
    ok = np.all(w > 1e-9, axis=1)
    ndc = clip[..., :3] / np.where(ok[:, None], w, 1.0)[..., None]
    sx = (ndc[..., 0] * 0.5 + 0.5) * width
    sy = (ndc[..., 1] * 0.5 + 0.5) * height
    sz = ndc[..., 2] * 0.5 + 0.5
    area = (sx[:, 1] - sx[:, 0]) * (sy[:, 2] - sy[:, 0]) - (sx[:, 2] - sx[:, 0]) * (sy[:, 1] - sy[:, 0])
    ok &= np.abs(area) > 1e-12
    x0 = np.clip(np.ceil(sx.min(1) - 0.5), 0, width).astype(np.int64)
    x1 = np.clip(np.floor(sx.max(1) - 0.5), -1, width - 1).astype(np.int64)
    y0 = np.clip(np.ceil(sy.min(1) - 0.5), 0, height).astype(np.int64)
    y1 = np.clip(np.floor(sy.max(1) - 0.5), -1, height - 1).astype(np.int64)
    bw, bh = np.maximum(x1 - x0 + 1, 0), np.maximum(y1 - y0 + 1, 0)
    cnt = np.where(ok, bw * bh, 0)
    tris = np.flatnonzero(cnt)
    # Process triangles in chunks of at most `chunk` candidate pixels.
    start = 0
    while start < len(tris):
        csum = np.cumsum(cnt[tris[start:]])
        stop = start + max(1, int(np.searchsorted(csum, chunk, side="right")))
        sel = tris[start:stop]
        start = stop
        c = cnt[sel]
        t = np.repeat(sel, c)
        local = np.arange(c.sum()) - np.repeat(np.cumsum(c) - c, c)
        px = x0[t] + local % bw[t]
        py = y0[t] + local // bw[t]
        cx, cy = px + 0.5, py + 0.5
        X, Y = sx[t], sy[t]
        e0 = (X[:, 2] - X[:, 1]) * (cy - Y[:, 1]) - (Y[:, 2] - Y[:, 1]) * (cx - X[:, 1])
        e1 = (X[:, 0] - X[:, 2]) * (cy - Y[:, 2]) - (Y[:, 0] - Y[:, 2]) * (cx - X[:, 2])
        e2 = (X[:, 1] - X[:, 0]) * (cy - Y[:, 0]) - (Y[:, 1] - Y[:, 0]) * (cx - X[:, 0])
        b = np.stack([e0, e1, e2], 1) / area[t][:, None]
        z = (b * sz[t]).sum(1)
        keep = np.all(b >= 0, axis=1) & (z >= 0) & (z <= 1)
        t, px, py, b, z = t[keep], px[keep], py[keep], b[keep], z[keep]
        pix = py * width + px
        order = np.lexsort((z, pix))
        pix, z, t, b = pix[order], z[order], t[order], b[order]
        first = np.r_[True, pix[1:] != pix[:-1]]
        pix, z, t, b = pix[first], z[first], t[first], b[first]
        better = z < depth_out[pix]
        pix, z, t, b = pix[better], z[better], t[better], b[better]
        depth_out[pix] = z
        tri_out[pix] = parent[t]
        pb = b / w[t]
        pb /= pb.sum(1, keepdims=True)
        bary_out[pix] = np.einsum("pj,pji->pi", pb, wts[t])   # in the parent's corners
    return (tri_out.reshape(height, width), bary_out.reshape(height, width, 3),
            depth_out.reshape(height, width))
