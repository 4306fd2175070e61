"""A whole recording's lights as dense arrays over (frame, light id), for baking and playback.

ids          (L,) sorted union of the light ids that occur in any frame.
directions   (F, L, 3) unit vectors towards the light, Blender world frame.
rgb          (F, L, 3) irradiance at normal incidence, W/m²; 0 where the light is absent.
solid_angle  (F, L) sr.
present      (F, L) bool: the light exists in that frame (absent lights keep their last
             direction and solid angle, so a lamp that fades out does not swing).
index, time  (F,) VEM frame index and time (s); black (F,) bool.
errors       {frame index: message} for frames that failed and hold the previous lights.
"""
from dataclasses import dataclass, field

import numpy as np

from ..lights import Lights


@dataclass
class RigArrays:
    ids: np.ndarray
    directions: np.ndarray
    rgb: np.ndarray
    solid_angle: np.ndarray
    present: np.ndarray
    index: np.ndarray
    time: np.ndarray
    black: np.ndarray
    fps: float = 25.0
    delay_frames: float = 0.0
    errors: dict = field(default_factory=dict)
    source: dict = field(default_factory=dict)

    def __len__(self):
        return int(self.index.shape[0])

    @property
    def frame_count(self):
        return len(self)

    def lights(self, f):
        """Lights of frame position f (0 … F−1), only the lights present in it."""
        m = self.present[f]
        return Lights(self.ids[m].copy(), self.directions[f, m].copy(), self.rgb[f, m].copy(),
                      self.solid_angle[f, m].copy(), bool(self.black[f]))

    def blend(self, f0, f1, w):
        """Lights between frame positions f0 and f1 with weight w ∈ [0, 1] on f1: rgb and solid
        angle linear, directions linear then renormalised; a light present in either frame."""
        if f0 == f1 or w <= 0.0:
            return self.lights(f0)
        if w >= 1.0:
            return self.lights(f1)
        m = self.present[f0] | self.present[f1]
        d = (1 - w) * self.directions[f0, m] + w * self.directions[f1, m]
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
        return Lights(self.ids[m].copy(), d, (1 - w) * self.rgb[f0, m] + w * self.rgb[f1, m],
                      (1 - w) * self.solid_angle[f0, m] + w * self.solid_angle[f1, m],
                      bool(self.black[f0] and self.black[f1]))

    def frames(self):
        """[(index, time, Lights), …] as rig_format.write_rig takes them."""
        return [(int(self.index[f]), float(self.time[f]), self.lights(f)) for f in range(len(self))]


def from_frames(frames, fps=25.0, delay_frames=0.0, errors=None, source=None):
    """Stack [(index, time, Lights), …] into RigArrays (union of ids, absent lights held)."""
    frames = list(frames)
    all_ids = [np.asarray(l.ids, dtype=np.int64) for _, _, l in frames]
    ids = np.unique(np.concatenate(all_ids)) if all_ids else np.zeros(0, dtype=np.int64)
    F, L = len(frames), len(ids)
    dirs = np.zeros((F, L, 3))
    dirs[..., 2] = 1.0
    rgb = np.zeros((F, L, 3))
    solid = np.zeros((F, L))
    present = np.zeros((F, L), dtype=bool)
    for f, (_, _, l) in enumerate(frames):
        if f > 0:  # absent lights hold their last direction and solid angle
            dirs[f], solid[f] = dirs[f - 1], solid[f - 1]
        if len(l) == 0:
            continue
        col = np.searchsorted(ids, np.asarray(l.ids, dtype=np.int64))
        dirs[f, col] = l.directions
        rgb[f, col] = l.rgb
        solid[f, col] = l.solid_angle
        present[f, col] = True
    # Before a light first appears it takes its first direction (no swing when it fades in).
    for j in range(L):
        first = np.argmax(present[:, j]) if present[:, j].any() else 0
        dirs[:first, j], solid[:first, j] = dirs[first, j], solid[first, j]
    return RigArrays(ids, dirs, rgb, solid, present,
                     np.array([i for i, _, _ in frames], dtype=np.int64),
                     np.array([t for _, t, _ in frames], dtype=np.float64),
                     np.array([bool(l.black) for _, _, l in frames], dtype=bool),
                     float(fps), float(delay_frames), dict(errors or {}), dict(source or {}))


def from_rig_file(path):
    """RigArrays of a rig JSON file (docs/rig-format.md)."""
    from . import format as rig_format

    doc, frames = rig_format.read_rig(path)
    src = dict(doc.get("source") or {})
    src.setdefault("rig", str(path))
    return from_frames(frames, doc.get("fps", 25.0), doc.get("delay_frames", 0), source=src)


def save_npz(path, arr, extra=None):
    """Write RigArrays (and ``extra`` named arrays) to a compressed .npz atomically (the bake
    checkpoint)."""
    import json

    from ..atomic import atomic_write

    with atomic_write(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **(extra or {}), ids=arr.ids, directions=arr.directions, rgb=arr.rgb, solid_angle=arr.solid_angle,
                 present=arr.present, index=arr.index, time=arr.time, black=arr.black,
                 meta=np.array(json.dumps({"fps": arr.fps, "delay_frames": arr.delay_frames,
                                           "errors": {str(k): v for k, v in arr.errors.items()},
                                           "source": arr.source})))


_NPZ_FIELDS = ("ids", "directions", "rgb", "solid_angle", "present", "index", "time", "black", "meta")


def load_npz(path, extra=False):
    """RigArrays of an .npz save_npz wrote; with extra=True, (RigArrays, {name: other array})."""
    import json

    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        arr = RigArrays(z["ids"], z["directions"], z["rgb"], z["solid_angle"], z["present"], z["index"],
                        z["time"], z["black"], meta["fps"], meta["delay_frames"],
                        {int(k): v for k, v in meta["errors"].items()}, meta.get("source", {}))
        if not extra:
            return arr
        return arr, {k: z[k] for k in z.files if k not in _NPZ_FIELDS}
