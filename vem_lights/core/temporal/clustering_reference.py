"""Greedy light clustering in sequence order (paper, Section 4.3) — numpy reference, the test
oracle of the native vem_cluster_lights, written brute force (O(n²)) on purpose.

Lights are visited in sequence order (ascending id). A light not yet in a cluster opens one
while fewer than Q exist, and takes every unassigned light within angular distance ε of it
(cos test: d_i · d_j ≥ cos ε). Once Q clusters exist, each remaining light joins the cluster
whose opening light is nearest (largest dot product, lowest index on ties). A cluster's
direction is the luminance-weighted mean of its members' directions, normalised (equal
power, as in the paper, makes it the plain mean; with a sun among them it stays on the sun),
its rgb the sum of its members' (W/m²), its solid angle the sum (sr). Its identity is the
id of its opening light, so it is stable while that light opens it.
"""
import numpy as np

from ..envmap import LUMINANCE_REC709


def cluster_radius(q, c_f=1.85, domain="hemisphere"):
    """ε = c_f · asin(√(A/Q)) in radians: a disc of angular radius ε covers π sin²ε, and Q of
    them share the domain's solid angle 2π (A = 2, the paper's hemisphere) or 4π (A = 4)."""
    if int(q) != q or q < 1:
        raise ValueError(f"the cluster count Q must be a positive integer, got {q!r}")
    area = {"hemisphere": 2.0, "sphere": 4.0}.get(domain)
    if area is None:
        raise ValueError(f"domain must be 'hemisphere' or 'sphere', got {domain!r}")
    return float(min(np.pi, c_f * np.arcsin(min(1.0, np.sqrt(area / q)))))


def mean_directions(labels, k, dirs, rgb, first):
    """Normalised luminance-weighted mean direction of each of k clusters; falls back to the
    unweighted mean, then to the opening light, when a sum has no length."""
    w = rgb @ LUMINANCE_REC709
    acc = np.zeros((k, 3))
    plain = np.zeros((k, 3))
    for j in range(len(labels)):   # in index order, as the native code sums
        acc[labels[j]] += w[j] * dirs[j]
        plain[labels[j]] += dirs[j]
    out = np.empty((k, 3))
    for c in range(k):
        for v in (acc[c], plain[c], dirs[first[c]]):
            nrm = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            if nrm > 1e-12:
                out[c] = v / nrm
                break
    return out


def cluster_reference(dirs, rgb, solid, eps, q):
    """dirs (n, 3) unit vectors in sequence order, rgb (n, 3) W/m², solid (n,) sr, ε radians,
    Q ≥ 1. Returns labels (n,), first (k,) opening-light index, directions (k, 3), rgb (k, 3),
    solid angle (k,)."""
    dirs = np.asarray(dirs, dtype=np.float64)
    rgb = np.asarray(rgb, dtype=np.float64)
    n = len(dirs)
    cos_eps = np.cos(eps)
    labels = np.full(n, -1, dtype=np.int64)
    first = []
    for i in range(n):
        if labels[i] >= 0:
            continue
        if len(first) < q:
            c = len(first)
            first.append(i)
            labels[i] = c
            d = dirs[i]
            dots = dirs[:, 0] * d[0] + dirs[:, 1] * d[1] + dirs[:, 2] * d[2]
            take = (labels < 0) & (dots >= cos_eps)
            take[: i + 1] = False
            labels[take] = c
        else:
            cen = dirs[first]
            d = dirs[i]
            dots = cen[:, 0] * d[0] + cen[:, 1] * d[1] + cen[:, 2] * d[2]
            labels[i] = int(np.argmax(dots))
    k = len(first)
    first = np.asarray(first, dtype=np.int64)
    out_rgb = np.zeros((k, 3))
    out_solid = np.zeros(k)
    for j in range(n):
        out_rgb[labels[j]] += rgb[j]
        out_solid[labels[j]] += solid[j]
    return labels, first, mean_directions(labels, k, dirs, rgb, first), out_rgb, out_solid
