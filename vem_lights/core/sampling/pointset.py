"""The fixed progressive point sequence: 2D Halton (bases 2, 3) relaxed towards blue noise.

Havran et al., Section 3.2: the first N points of one fixed sequence serve for every N, and a
light's identity is its index in it. The relaxed table is made once, offline, by
scripts/make_pointset.py and shipped in presets/pointsets/ as JSON with its version, generator,
parameters and a SHA-256 of the points; ``load`` verifies all of it and never falls back silently
to raw Halton: a missing or corrupt table is a PointSetError.

Measures of a point set's spread (for the script, the tests and the docs) are in
vem_eval/pointset_measures.py.
"""
import hashlib
import json
import os

import numpy as np

from ..paths import presets_dir

FORMAT = "vem-pointset"
DEFAULT_NAME = "halton23_relaxed"


class PointSetError(ValueError):
    """A point-set table that is missing, unreadable, of the wrong format, or corrupt."""


def points_checksum(points):
    """SHA-256 (hex) of the points as little-endian float64, row-major (N, 2)."""
    a = np.ascontiguousarray(np.asarray(points, dtype="<f8"))
    return hashlib.sha256(a.tobytes()).hexdigest()


def table_path(name=DEFAULT_NAME):
    return os.path.join(presets_dir(), "pointsets", name + ".json")


_CACHE = {}


def load(name=DEFAULT_NAME, path=None):
    """The table as a dict: 'points' (K, 2) float64 read-only, 'version', 'generator',
    'parameters', 'sha256'. Verified: format, shape, range [0, 1)², count, checksum."""
    path = path or table_path(name)
    key = os.path.abspath(path)
    if key in _CACHE:
        return _CACHE[key]
    if not os.path.isfile(path):
        raise PointSetError(f"point-set table {path} is missing; regenerate it with "
                            "scripts/make_pointset.py")
    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
    except (OSError, ValueError) as exc:
        raise PointSetError(f"point-set table {path} cannot be read: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise PointSetError(f"point-set table {path}: not a {FORMAT!r} file")
    for field in ("version", "generator", "parameters", "count", "sha256", "points"):
        if field not in doc:
            raise PointSetError(f"point-set table {path}: field {field!r} is missing")
    try:
        pts = np.asarray(doc["points"], dtype=np.float64)
    except (TypeError, ValueError):
        raise PointSetError(f"point-set table {path}: points are not an (N, 2) array of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] != doc["count"]:
        raise PointSetError(f"point-set table {path}: points have shape {pts.shape}, "
                            f"expected ({doc['count']}, 2)")
    if not (np.all(np.isfinite(pts)) and np.all(pts >= 0.0) and np.all(pts < 1.0)):
        raise PointSetError(f"point-set table {path}: points outside [0, 1)²")
    got = points_checksum(pts)
    if got != doc["sha256"]:
        raise PointSetError(f"point-set table {path} is corrupt: checksum {got[:12]}… "
                            f"does not match the recorded {str(doc['sha256'])[:12]}…")
    pts.setflags(write=False)
    out = {"points": pts, "version": doc["version"], "generator": doc["generator"],
           "parameters": doc["parameters"], "sha256": got, "path": path}
    _CACHE[key] = out
    return out


def first_points(n, name=DEFAULT_NAME):
    """The first n points (n, 2) of the relaxed progressive sequence (point i = light id i)."""
    if isinstance(n, bool) or int(n) != n or n < 0:
        raise ValueError(f"point count must be a non-negative integer, got {n!r}")
    pts = load(name)["points"]
    if n > len(pts):
        raise PointSetError(f"{int(n)} points requested but the table {name!r} holds {len(pts)}")
    return pts[:int(n)].copy()
