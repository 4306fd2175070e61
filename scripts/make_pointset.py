#!/usr/bin/env python3
"""Make the relaxed progressive point table presets/pointsets/halton23_relaxed.json (run once).

Method (prefix-preserving relaxation of the 2D Halton sequence, bases 2 and 3):
point k is placed, in index order, at the candidate near its Halton position h_k that lies
farthest from
  * the already placed points 0 … k−1 (final, never moved again), and
  * the raw Halton positions of the next `lookahead` points, whose distances count `ahead_weight`×
    (they will still move a little, and ignoring them lets point k sit where they are due),
under the toroidal metric of the unit square. Candidates fill a disk of radius
`radius` × s(k+1) around h_k, s(n) = sqrt(2/(√3 n)) the hexagonal spacing of n points, so moves
shrink with index like the spacing does, every point stays in its own Halton stratum's
neighbourhood, and every prefix is relaxed at its own scale. Each point depends only on earlier
points and a bounded look-ahead, so regenerating any prefix reproduces the table exactly.
Scipy's Lloyd option relaxes all points at once and would break the prefix property.

    .venv/bin/python scripts/make_pointset.py            # write the table (4096 points)
    .venv/bin/python scripts/make_pointset.py --check    # regenerate and compare the whole table
    .venv/bin/python scripts/make_pointset.py --report   # spread and discrepancy, Halton vs relaxed
"""
import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from vem_lights.core.sampling import halton, pointset  # noqa: E402

VERSION = 1
PARAMS = {"count": 4096, "radius": 0.5, "lookahead": 8, "ahead_weight": 1.5, "rings": 6}


def _candidates(rings):
    """Offsets in the unit disk: the centre and `rings` concentric rings of 6·i points."""
    pts = [(0.0, 0.0)]
    for i in range(1, rings + 1):
        r = i / rings
        a = np.arange(6 * i) * (2 * np.pi / (6 * i)) + (0.5 * i)   # rings rotated against each other
        pts.extend(zip(r * np.cos(a), r * np.sin(a)))
    return np.array(pts)


def _torus_min_d2(c, pts):
    """Squared toroidal distance from each candidate (C, 2) to its nearest point of pts (P, 2)."""
    if len(pts) == 0:
        return np.full(len(c), np.inf)
    d = np.abs(c[:, None, :] - pts[None, :, :])
    d = np.minimum(d, 1.0 - d)
    return np.min(np.sum(d * d, axis=2), axis=1)


def relax(count, radius, lookahead, ahead_weight, rings):
    """The first `count` relaxed points, (count, 2) float64 in [0, 1)²."""
    raw = halton.halton_2d(count + lookahead)
    offs = _candidates(rings)
    out = np.empty((count, 2))
    for k in range(count):
        r = radius * pointset.hex_spacing(k + 1)
        cand = np.mod(raw[k] + r * offs, 1.0)
        score = _torus_min_d2(cand, out[:k])
        ahead = raw[k + 1:k + 1 + lookahead]
        score = np.minimum(score, (ahead_weight ** 2) * _torus_min_d2(cand, ahead))
        # Largest clearance; among equals (early points) the one nearest the Halton position.
        best = np.flatnonzero(score >= score.max() * (1 - 1e-12))[0]
        out[k] = cand[best]
    # mod can return exactly 1.0 for -tiny inputs; keep the half-open square.
    out[out >= 1.0] = 0.0
    return out


def table(points, params):
    return {
        "format": pointset.FORMAT,
        "version": VERSION,
        "name": pointset.DEFAULT_NAME,
        "generator": "scripts/make_pointset.py: prefix-preserving max-clearance relaxation of 2D Halton (2, 3)",
        "parameters": params,
        "count": len(points),
        "sha256": pointset.points_checksum(points),
        "points": [[float(x), float(y)] for x, y in points],
    }


def report(points, sizes=(16, 64, 256, 1024, 4096)):
    raw = halton.halton_2d(len(points))
    rows = []
    for n in sizes:
        if n > len(points):
            break
        for label, p in (("halton", raw[:n]), ("relaxed", points[:n])):
            s = pointset.spread(p)
            rows.append({"n": n, "set": label, **s, "l2_star": pointset.l2_star_discrepancy(p)})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "presets", "pointsets", pointset.DEFAULT_NAME + ".json"))
    ap.add_argument("--check", action="store_true", help="regenerate and compare with the table")
    ap.add_argument("--report", action="store_true", help="print spread and discrepancy")
    args = ap.parse_args(argv)
    if args.report:
        pts = pointset.load(path=args.out)["points"]
        print(f"{'N':>5} {'set':>8} {'min/hex':>8} {'meanNN/hex':>10} {'min/meanNN':>10} {'L2*':>10}")
        for r in report(pts):
            print(f"{r['n']:5d} {r['set']:>8} {r['min_distance']:8.3f} {r['mean_nn']:10.3f} "
                  f"{r['min_over_mean']:10.3f} {r['l2_star']:10.3e}")
        return 0
    pts = relax(**PARAMS)
    if args.check:
        doc = pointset.load(path=args.out)
        ok = doc["sha256"] == pointset.points_checksum(pts) and doc["parameters"] == PARAMS
        print("table reproduces" if ok else "table differs from a fresh regeneration")
        return 0 if ok else 1
    with open(args.out, "w", encoding="utf-8") as fh:
        json.dump(table(pts, PARAMS), fh, separators=(",", ":"))
        fh.write("\n")
    print(f"wrote {args.out}: {len(pts)} points, sha256 {pointset.points_checksum(pts)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
