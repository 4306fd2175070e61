"""A numpy triangle rasteriser with OpenGL's sampling semantics, for the reference renderer.

Pixel (x, y) is covered when its centre (x + ½, y + ½) in window coordinates lies inside the
triangle (edges inclusive; GL's top-left tie rule is not reproduced). Depth is window depth
z_ndc·½ + ½, interpolated linearly in screen space; barycentrics returned are
perspective-correct. Depth test LESS; fragments outside depth [0, 1] are dropped (as GL's
near/far clipping does); triangles with a corner at w ≤ 0 are dropped whole (GL would clip
them: keep test scenes in front of the camera). Row 0 is the bottom row, as glReadPixels.
"""
import numpy as np


def rasterize(clip, width, height, chunk=4_000_000):
    """clip (T, 3, 4) clip-space corners. Returns (tri (H, W) int, −1 empty; bary (H, W, 3)
    perspective-correct; depth (H, W) window depth, 1 where empty)."""
    clip = np.asarray(clip, dtype=np.float64)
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
        tri_out[pix] = t
        pb = b / w[t]
        bary_out[pix] = pb / pb.sum(1, keepdims=True)
    return (tri_out.reshape(height, width), bary_out.reshape(height, width, 3),
            depth_out.reshape(height, width))
