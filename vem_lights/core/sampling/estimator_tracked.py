"""Tracked cells: the cell estimator warm-started from the previous frame, with compact sources
taken out first (numpy, with the cells' Lloyd steps, sums and spread in C by default:
cells.py, native/src/vem_tracked.c; its numpy oracle is cells_reference.py with _relax and
_spread here; beyond the paper).

Per frame:
1. Compact sources (sun_extraction): each gets its own lights (up to ``lights_per_source``)
   with its exact power; ids come from a reserved block counting down from ``source_id_base``
   so they never collide with sequence ids. Each source as a whole is tracked by its energy
   centroid (it keeps its key while one lies within half a light spacing of where it was):
   meta['source_group'] (n,) holds its key per light (−1 for cells), which the temporal filter
   uses to filter a source's total power. With the default ``source_split='moments'`` a source
   holds a slot of ids for its life and a light's id is (slot, role in the moment pattern); it
   keeps the light count it reached (sun_extraction keep_counts). With 'pixels' each light is
   matched to the nearest light of the last frame within half a spacing.
2. The rest of the map is shared by the cell lights, ids 0 … m−1 (m = n − sources). Their
   start is last frame's directions of the same ids (first frame: the sampler's cell estimator
   from the warped progressive points), then ``iterations`` power-weighted Lloyd steps. Lights
   therefore follow the map instead of being re-placed by the warp each frame.
3. Soft cell boundaries: a pixel within about a pixel width of the bisector between its two
   nearest lights is split between them linearly (weight ½ + d/s, d its angular distance to the
   bisector, s = √Ω its angular size). A hard Voronoi cell gains or loses whole pixels as it
   slides, so its power steps; the split makes cell power and centroid continuous in both the
   map and the light directions. Energy is still partitioned exactly.
4. Light count changes never move an existing light: the relaxation runs on last frame's set;
   only then are lights dropped (ids ≥ m) or added (id i at the warp of sequence point i on
   this frame's map), and the final assignment shares power among the new set. Added lights
   relax from the next frame on.
5. The Sun each cell light renders as (``sun_cone='moments'``, default). A light of power E
   (rgb, W/m²) and solid angle Ω becomes a Sun that spreads E evenly over a cone of half-angle
   a, Ω = 2π(1 − cos a) (sun_params.sun_strength: Strength E (1 + cos a)/2). On a normal n that
   sees all of it that gives E (1 + cos a)/2 (n·d); the cell gives |E c| (n·ĉ), c its
   energy-weighted mean direction. So the cone is the one whose mean-direction length
   (1 + cos a)/2 is the cell's |c|: it renders the cell's exact irradiance there, and is as
   wide as the cell's light, not as its area: solid_angle = 4π (1 − |c|) = 4π spread/E
   (``cone_solid_angle``). A cell holding a bright patch in a dim sky gets a narrow cone (a
   sharp shadow), an even round cell the cap of its own area. With ``sun_cone='region'``
   solid_angle is the cell's area Σ Ω, as the other estimators report. rgb is the cell's
   energy either way (the partition of the map's energy stays exact).

Across frames (defaults; docs/temporal.md "No switching, only fading"): sources go through
temporal/source_tracker.py (``source_tracking='hysteresis'``: births and deaths on evidence that
persists, a smooth window of membership, fades of a source's share of the map; the detector of
step 1 only proposes); a change of the cells' count is a cross-fade over ``fade_frames`` of the
old set into the new one, per id; after each Lloyd step the cells' common rigid turn is kept
whole and the rest of each move scaled by ``residual_gain``. State (for a checkpoint): _dirs,
_old_dirs, _old_weights, _turn, _turn_vec, the tracker's arrays, and the per-frame tracking of
the 'per_frame' mode (_src_ids, _src_dirs, _grp_keys, _grp_dirs, _next_key, _slots, _counts).

Directions point towards the light; rgb is W/m² at normal incidence; solid angle sr.
"""
import numpy as np

from ..native import available as native_available
from ..envmap import LUMINANCE_REC709, pixel_solid_angles, theta_span
from ..pixel_pdf import validated_map
from ..lights import Lights
from .cells_reference import cell_sums, soft_assign
from .estimators import pixel_centre_directions
from .sun_extraction import (DEFAULT_CANDIDATES, DEFAULT_LIGHTS_PER_SOURCE, DEFAULT_MAX_SOURCES,
                             find_compact_sources, light_spacing)
from ..temporal.source_tracker import DEFAULT_CONFIRM_FRAMES, DEFAULT_FADE_FRAMES, SourceTracker

SOURCE_TRACKING = ("hysteresis", "per_frame")

DEFAULT_TRACKED_ITERATIONS = 1
DEFAULT_SOURCE_ID_BASE = 4095
DEFAULT_COLD_ITERATIONS = 64
DEFAULT_CHANGE_ITERATIONS = 16
DEFAULT_RESIDUAL_GAIN = 0.5
SETTLE_PX = 0.005          # the cold start settles until a Lloyd step moves no light more (pixels)
SETTLE_CHUNK = 4
SETTLE_MAX_ITERATIONS = 256
PREDICT_FROM_PX = 0.4
PREDICT_FULL_PX = 0.8
SUN_CONES = ("moments", "region")


def cone_solid_angle(energy, spread, region):
    """(m,) sr: solid angle of the uniform cone whose mean-direction length is the cell's,
    Ω = 4π spread/E (spread = E (1 − |c|), both luminance W/m²); a cell without energy keeps
    its region's solid angle."""
    e = np.asarray(energy, dtype=np.float64)
    ok = e > 0
    ratio = np.clip(np.asarray(spread, dtype=np.float64) / np.where(ok, e, 1.0), 0.0, 1.0)
    return np.where(ok, 4.0 * np.pi * ratio, np.asarray(region, dtype=np.float64))


class _Field:
    """Pixel directions, angular sizes and solid angles of one map shape (cached)."""

    def __init__(self, layout, w, h):
        self.layout, self.w, self.h = layout, w, h
        self.cells = None      # cells.NativeCells of this shape, made on first use
        self.scan = None       # map_blocks.NativeBlocks: the frame's one read (total, bright pixels)
        self.levels = {}       # block factor -> (NativeBlocks, NativeCells of its block field)
        self.copies = []       # (H, W, 3) float32 rooms the read copies the frame into (the tracker's last frame)
        self.pix = pixel_centre_directions(layout, w, h)
        om = pixel_solid_angles(layout, w, h)
        self.omega = np.repeat(om, w)
        self.size = np.sqrt(self.omega)

    def __getstate__(self):
        # Everything here follows from the shape; a fresh C kernel gives the same numbers (its
        # reuse of the last assignment is bit-identical to a fresh start), so only its room is kept.
        return {"layout": self.layout, "w": self.w, "h": self.h,
                "cells_room": None if self.cells is None else self.cells._cap}

    def __setstate__(self, st):
        self.__init__(st["layout"], st["w"], st["h"])
        if st["cells_room"] is not None:
            from .cells import NativeCells
            self.cells = NativeCells(self.w, self.h, self.pix, self.size, self.omega, st["cells_room"])


def rotation_vector(r):
    """(3,) axis × angle (rad) of rotation matrix r."""
    ang = np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    if ang < 1e-12:
        return np.zeros(3)
    k = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2.0 * np.sin(ang))
    return k * ang


def rotation_from_vector(v):
    """Rotation matrix of axis × angle v (Rodrigues)."""
    ang = float(np.linalg.norm(v))
    if ang < 1e-12:
        return np.eye(3)
    k = v / ang
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(ang) * kx + (1 - np.cos(ang)) * (kx @ kx)


def scaled_turn(r, f):
    """The rotation about r's axis by f × r's angle (Rodrigues)."""
    c = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    ang = np.arccos(c)
    if ang < 1e-12:
        return np.eye(3)
    k = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2.0 * np.sin(ang))
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    a = f * ang
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * (kx @ kx)


def damped(start, moved, weight, gain):
    """Directions that take the rigid rotation best matching start → moved (weighted Kabsch,
    the map's own turn as the cells see it) in full and the rest of each light's move times
    ``gain``."""
    w = np.clip(np.asarray(weight, float), 0.0, None)
    if w.sum() <= 0:
        return moved, np.eye(3)
    h = (start * w[:, None]).T @ moved
    u, _, vt = np.linalg.svd(h)
    dsign = np.sign(np.linalg.det(vt.T @ u.T)) or 1.0
    r = vt.T @ np.diag([1.0, 1.0, dsign]) @ u.T
    rigid = start @ r.T
    out = rigid + gain * (moved - rigid)
    return out / np.linalg.norm(out, axis=1, keepdims=True), r


class TrackedCellEstimator:
    """Stateful per-stream estimator; ``step(rgb, n)`` returns the frame's Lights."""

    def __init__(self, layout="latlong", iterations=DEFAULT_TRACKED_ITERATIONS, sources=True,
                 max_sources=DEFAULT_MAX_SOURCES, lights_per_source=DEFAULT_LIGHTS_PER_SOURCE,
                 source_id_base=DEFAULT_SOURCE_ID_BASE, source_split="moments",
                 warm=True, soft=True, sanitize=False, cold_iterations=DEFAULT_COLD_ITERATIONS,
                 use_native=True, source_tracking="hysteresis", fade_frames=DEFAULT_FADE_FRAMES,
                 confirm_frames=DEFAULT_CONFIRM_FRAMES, residual_gain=DEFAULT_RESIDUAL_GAIN, predict="speed",
                 turn_smoothing=0.0,
                 change_iterations=DEFAULT_CHANGE_ITERATIONS, sun_cone="moments", pixels_per_light=0,
                 source_budget="pattern"):
        if sun_cone not in SUN_CONES:
            raise ValueError(f"sun_cone must be one of {SUN_CONES}, got {sun_cone!r}")
        self.sun_cone = sun_cone
        # Block level (map_blocks.py): the cells run on f × f blocks of the map, f the largest
        # power of two leaving ≥ pixels_per_light level pixels per light (0: every pixel).
        self.pixels_per_light = int(pixels_per_light)
        self.cold_iterations = int(cold_iterations)
        self.layout = layout
        self.iterations = int(iterations)
        self.sources = bool(sources)
        self.max_sources = int(max_sources)
        self.lights_per_source = int(lights_per_source)
        self.source_id_base = int(source_id_base)
        self.source_split = str(source_split)   # sun_extraction.SPLITS
        self.warm = bool(warm)
        self.soft = bool(soft)
        self.sanitize = bool(sanitize)
        # C kernel (cells.py) for the Lloyd steps and cell sums when the module loads;
        # the numpy functions here stay the reference and run with use_native=False.
        self.use_native = bool(use_native)
        # Sources across frames (temporal/source_tracker.py): 'hysteresis' (default) births and
        # deaths on persisting evidence, soft membership, fades; 'per_frame': the detector's
        # decision of each frame (session 2), sources switching with their pixels.
        if source_tracking not in SOURCE_TRACKING:
            raise ValueError(f"source_tracking must be one of {SOURCE_TRACKING}, got {source_tracking!r}")
        self.source_tracking = source_tracking
        # A change of the cells' count (N, or a source born or gone) is a cross-fade over
        # fade_frames (1: a switch within the frame).
        self.fade_frames = max(int(fade_frames), 1)
        self.confirm_frames = int(confirm_frames)
        self.residual_gain = float(residual_gain)
        self.change_iterations = int(change_iterations)
        # Last frame's turn applied again before the Lloyd step: a number is the fraction of it;
        # 'speed' ramps from none at PREDICT_FROM_PX to all of it at PREDICT_FULL_PX pixels a
        # frame (the measured turn), so only a fast pan, which one step a frame lags, is
        # predicted (measured, N = 64: fast pans' flicker and shadow error fall by up to a third
        # with the turn predicted, slow pans' light-set motion rises 10–17 % with it).
        self.predict = predict if predict == "speed" else float(predict)
        self.turn_smoothing = float(turn_smoothing)
        # Lights per source (temporal/source_tracker.py): 'pattern' 1 or 4, 'energy' its share
        # of N by energy (up to lights_per_source, which must then be raised from its 4).
        self.source_budget = source_budget
        self._tracker = SourceTracker(layout, self.max_sources, self.lights_per_source, self.source_id_base,
                                      confirm_frames, self.fade_frames, source_budget) \
            if self.sources and source_tracking == "hysteresis" else None
        self._field = None
        self.reset()

    def reset(self):
        self._dirs = None          # (m, 3) cell-light directions of the last frame, ids 0 … m−1
        # Cross-fade of cell counts: earlier sets still fading out, [(m_k, 3) directions] and
        # their weights (the current set _dirs holds 1 − their sum).
        self._turn = None          # (3, 3) the cells' rigid turn per frame, smoothed (predict)
        self._turn_vec = None      # (3,) its rotation vector (axis × angle, rad)
        self._old_dirs = []
        self._old_weights = np.zeros(0)
        if getattr(self, "_tracker", None):
            self._tracker.reset()
        self._src_ids = np.zeros(0, np.int64)
        self._src_dirs = np.zeros((0, 3))
        self._grp_keys = np.zeros(0, np.int64)   # tracked keys of last frame's sources
        self._grp_dirs = np.zeros((0, 3))        # and their energy centroids
        self._next_key = 0
        self._slots = {}                         # moment split: source key -> id slot
        self._counts = None     # (centroids, light counts) of last frame's sources (moments split)
        self._level_n = None    # the count whose block level the last frame ran on

    def _get_field(self, w, h):
        if self._field is None or self._field[0] != (w, h):
            self._field = ((w, h), _Field(self.layout, w, h))
        return self._field[1]

    def _warped(self, rgb, ids):
        """Directions of sequence points ``ids`` warped on this map (the sampler's HDS warp)."""
        from .sampler import default_points, sample_lights
        pts = default_points(int(ids.max()) + 1)[ids]
        return sample_lights(rgb, len(ids), self.layout, estimator="paper", points=pts,
                             sanitize=self.sanitize).directions

    def _cold_start(self, rgb, m):
        """First frame: the native cell estimator run to (near) convergence, so that later
        frames' few steps track the map rather than finish converging."""
        from .sampler import sample_lights
        return sample_lights(rgb, m, self.layout, estimator="cell", iterations=self.cold_iterations,
                             sanitize=self.sanitize).directions

    def _settle_runner(self, f, cells, run, rgb, mask, held):
        """run() for the settle: the numpy path too settles in C where the module is built,
        as its cold start is C already (the settle is part of it; a numpy Lloyd step of
        N = 1024 cells on a 256×128 map costs 0.15 s, the settle up to 256 of them)."""
        if cells is not None or not native_available():
            return run
        nc = getattr(f, "settle_cells", None)
        if nc is None:
            from .cells import NativeCells
            nc = f.settle_cells = NativeCells(f.w, f.h, f.pix, f.size, f.omega)
        if mask is not None:
            return lambda d, k: nc.step_map(rgb, mask, d, k, self.soft)
        return lambda d, k: nc.step_shared(rgb, held, d, k, self.soft)

    @staticmethod
    def _settle(run, dirs, field):
        """Lloyd steps after the cold start until no light moves more than SETTLE_PX of a
        pixel in a step (at most SETTLE_MAX_ITERATIONS): the cold start's fixed count leaves
        cells that still converge by 0.1–0.2° a frame (sunrise at 1024×512, N = 64), as much
        as a slow pan turns the map, and the damped tracking spreads that drift over seconds."""
        if len(dirs) <= 1 or field.omega.size == 0:
            return dirs
        tol = SETTLE_PX * np.sqrt(float(field.omega.sum()) / field.omega.size)
        done = 0
        while done < SETTLE_MAX_ITERATIONS:
            nxt = run(dirs, SETTLE_CHUNK)[0]
            done += SETTLE_CHUNK
            move = float(np.max(np.arccos(np.clip(np.sum(nxt * dirs, axis=1), -1.0, 1.0))))
            dirs = nxt
            if move <= tol * SETTLE_CHUNK:
                break
        return dirs

    def _track_sources(self, src, n):
        """Ids for this frame's sources: nearest previous source within half a spacing keeps
        its id; others take the lowest free reserved id."""
        lim = np.cos(0.5 * light_spacing(n, self.layout))
        ids = np.full(len(src), -1, np.int64)
        taken = set()
        if len(self._src_ids) and len(src):
            dots = src.directions @ self._src_dirs.T
            for i in range(len(src)):          # brightest first claims its match
                for j in np.argsort(-dots[i]):
                    if dots[i, j] < lim:
                        break
                    if self._src_ids[j] not in taken:
                        ids[i] = self._src_ids[j]
                        taken.add(int(ids[i]))
                        break
        free = (self.source_id_base - k for k in range(10 ** 6))
        for i in range(len(src)):
            if ids[i] < 0:
                ids[i] = next(f for f in free if f not in taken)
                taken.add(int(ids[i]))
        return ids

    def _role_ids(self, keys, roles):
        """Ids of moment lights: each tracked source holds a slot of ``lights_per_source``
        reserved ids while it lives, and a light's id is its slot's id for its role (its place
        in the moment pattern), so the pattern keeps its identities even where its lights
        coincide (a one-pixel sun) and nearest-direction matching would be arbitrary."""
        live = set(int(k) for k in keys)
        self._slots = {k: v for k, v in self._slots.items() if k in live}
        for k in dict.fromkeys(int(k) for k in keys):     # brightest source first
            if k not in self._slots:
                used = set(self._slots.values())
                self._slots[k] = next(i for i in range(len(used) + 1) if i not in used)
        slot = np.array([self._slots[int(k)] for k in keys], np.int64)
        return self.source_id_base - slot * self.lights_per_source - np.asarray(roles, np.int64)

    def _track_groups(self, src, n):
        """(S_lights,) key of the source each light belongs to. A source keeps the key of the
        previous frame's source whose energy centroid lies within half a light spacing of its
        own (brightest first); others get a new key. Keys never repeat within a stream."""
        k = int(src.source.max()) + 1
        lum = src.rgb @ LUMINANCE_REC709
        cen = np.stack([np.bincount(src.source, lum * src.directions[:, j], k) for j in range(3)], 1)
        cen /= np.linalg.norm(cen, axis=1, keepdims=True)
        lim = np.cos(0.5 * light_spacing(n, self.layout))
        keys = np.full(k, -1, np.int64)
        taken = set()
        if len(self._grp_keys):
            dots = cen @ self._grp_dirs.T
            for g in range(k):                 # sources come brightest first
                for j in np.argsort(-dots[g]):
                    if dots[g, j] < lim:
                        break
                    if self._grp_keys[j] not in taken:
                        keys[g] = self._grp_keys[j]
                        taken.add(int(keys[g]))
                        break
        for g in range(k):
            if keys[g] < 0:
                keys[g] = self._next_key
                self._next_key += 1
        self._grp_keys, self._grp_dirs = keys, cen
        return keys[src.source]

    def step(self, rgb, n, gain=1.0, exposure=None):
        """Lights of one (H, W, 3) frame for a budget of n ≥ 1 lights (sources + cells); gain:
        the whole map's scale since the last frame (an exposure change), for the sources'
        tracker. exposure (temporal/exposure.ExposureTrack): measures the gain on the map as
        checked here (bad channels zeroed, or the frame refused first); its measurement is
        meta['exposure_seen'], for the caller to push once the frame is taken."""
        n = int(n)
        if n < 1:
            raise ValueError(f"light count must be a positive integer, got {n!r}")
        # A count change relaxes the old set on the level it ran on (kept lights stay as with N
        # unchanged); the new count's level applies from the next frame.
        rgb, changed, scan, level = self._read(rgb, n if self._level_n is None else self._level_n,
                                               histogram=exposure is not None, copy=self._tracker is not None)
        self._level_n = n
        seen = None
        if exposure is not None:
            seen = exposure.measure(rgb, scan)
            gain = seen[1]
        h, w = rgb.shape[:2]
        f = self._get_field(w, h)
        src = ts = None
        mask = held = None
        if self.sources:
            # With the tracker the detector only proposes (its brightest few); the tracker
            # holds up to max_sources.
            limit = min(self.max_sources, DEFAULT_CANDIDATES) if self._tracker else self.max_sources
            cand = find_compact_sources(rgb, n, self.layout, limit, self.lights_per_source,
                                        self.source_split, None if self._tracker else self._counts, scan=scan)
            if self._tracker:
                ts = self._tracker.step(rgb, n, cand, gain, total=None if scan is None else scan.total,
                                        copied=None if scan is None else scan.copied)
                s = len(ts)
                if s:      # the cells share what the sources do not hold of each pixel
                    held = ts.weight
            else:
                src = cand
                s = len(src)
                mask = src.mask if s else None
        else:
            s = 0
        cells = self._native_cells(f)
        if level is not None:
            level_sums = self._level_sums(level, rgb, ts)
        vals_cache = []
        map_cache = []
        loaded = []            # the C kernel has read this frame (later calls reuse its read)

        def cell_map():
            """(H, W, 3) float32: the map the cells share (the sources' held share taken out)."""
            if held is None:
                return rgb
            if not map_cache:
                map_cache.append((rgb * (1.0 - held)[..., None]).astype(np.float32))
            return map_cache[0]

        def weighted():
            """rgb·Ω per pixel (W/m²) of the map the cells share (numpy path and the warp)."""
            out = cell_map().reshape(-1, 3).astype(np.float64) * f.omega[:, None]
            if mask is not None:
                out[mask.ravel()] = 0.0
            return out

        def vals():
            if not vals_cache:
                rgb_w = weighted()
                lum_w = rgb_w @ LUMINANCE_REC709
                vals_cache.append(np.concatenate([lum_w[:, None] * f.pix, rgb_w, f.omega[:, None]], axis=1))
            return vals_cache[0]

        def sky():
            """The map the cells share (sources removed), for the warp and the cold start."""
            if mask is None:
                return cell_map()
            return (weighted() / f.omega[:, None]).reshape(h, w, 3).astype(np.float32)

        def run(dirs, iters):
            """(dirs, rgb W/m², solid angle sr, spread W/m²) of one cell set after iters
            Lloyd steps and the final assignment."""
            if cells is None:
                v = vals()
                for _ in range(iters):
                    dirs = self._relax(f, dirs, v)
                first, second, wt = self._assign(f, dirs)
                sums = cell_sums(first, second, wt, v[:, 3:], len(dirs))
                return dirs, sums[:, :3], sums[:, 3], self._spread(first, second, wt, v, len(dirs), dirs)
            if level is not None:
                out = level[1].step_frame(level_sums, dirs, iters, self.soft, same_frame=bool(loaded))
                loaded.append(True)
                return out
            if mask is not None:
                return cells.step_map(rgb, mask, dirs, iters, self.soft)
            out = cells.step_shared(rgb, held, dirs, iters, self.soft, same_frame=bool(loaded))
            loaded.append(True)
            return out

        damp = (self.residual_gain < 1.0 or self.predict) and self.iterations > 0

        def relax(d, main=False):
            """One tracking step of a cell set (run()'s tuple): ``iterations`` Lloyd steps —
            from last frame's turn applied again when predicting — and the part of each
            light's move beyond the cells' common rigid turn scaled by residual_gain."""
            if not damp or len(d) <= 2:
                if main:
                    self._turn, self._turn_vec = None, None
                return run(d, self.iterations)
            frac = self._predicted_fraction(h) if main else 0.0
            x = d @ scaled_turn(self._turn, frac).T if frac > 0 else d
            r = run(x, self.iterations)
            nd, turn = damped(d, r[0], r[1] @ LUMINANCE_REC709, self.residual_gain)
            if main:   # the turn per frame, smoothed (a pan's speed is steady, one estimate is not)
                w = rotation_vector(turn)
                self._turn_vec = w if self._turn_vec is None else \
                    self.turn_smoothing * self._turn_vec + (1.0 - self.turn_smoothing) * w
                self._turn = rotation_from_vector(self._turn_vec)
            return run(nd, 0)

        m = n - s
        prev = self._dirs if self.warm else None
        fresh = 0              # old sets made this frame (already relaxed)
        if prev is None or len(prev) == 0:
            self._old_dirs, self._old_weights = [], np.zeros(0)
            result = run(self._settle(self._settle_runner(f, cells, run, rgb, mask, held),
                                      self._cold_start(sky(), m), f), self.iterations)
        elif len(prev) != m:   # relax the old set alone; the changed set is measured below
            dirs = relax(prev, main=True)[0] if self.iterations else prev.copy()
            if self.fade_frames > 1 and self.warm:
                self._old_dirs.append(dirs.copy())
                self._old_weights = np.append(self._old_weights, 1.0 - self._old_weights.sum())
                fresh = 1
            # Count change: drop or add only after relaxing, so kept lights do not move.
            if len(dirs) > m:
                dirs = dirs[:m]
            else:
                new = np.arange(len(dirs), m)
                add = self._warped(sky(), new)
                # Ids still fading out of an earlier set come back where they are, not at the warp.
                for d in self._old_dirs[:-fresh or None]:
                    k = min(len(d), m) - len(dirs)
                    if k > 0:
                        add[:k] = d[len(dirs):len(dirs) + k]
                dirs = np.concatenate([dirs, add], axis=0)
            # The new set starts under the old one's weight (1/fade_frames): it can settle at
            # once (its kept lights blend towards where it puts them over the fade).
            result = run(dirs, self.change_iterations if fresh else 0)
        else:
            result = relax(prev, main=True)
        dirs, rgb_out, solid, spread = result
        self._dirs = dirs
        if len(self._old_dirs):
            dirs, rgb_out, solid, spread = self._cross_fade(run, relax, fresh, dirs, rgb_out, solid, spread)
        if self.sun_cone == "moments":
            solid = cone_solid_angle(rgb_out @ LUMINANCE_REC709, spread, solid)
        m_out = len(dirs)
        ids = np.arange(m_out, dtype=np.int64)
        out_dirs = dirs
        group = np.full(m_out, -1, np.int64)
        if ts is not None:
            if s:
                ids = np.concatenate([ids, ts.ids])
                group = np.concatenate([group, ts.group])
                out_dirs = np.concatenate([dirs, ts.directions])
                rgb_out = np.concatenate([rgb_out, ts.rgb])
                solid = np.concatenate([solid, ts.solid_angle])
            radius = ts.radius.copy()
        elif s:
            if self.source_split == "moments":
                keys = self._track_groups(src, n)
                sid = self._role_ids(keys, src.role)
                cnt = np.bincount(src.source)
                self._counts = (self._grp_dirs, cnt)
            else:
                sid = self._track_sources(src, n)
                keys = None
            self._src_ids, self._src_dirs = sid, src.directions.copy()
            group = np.concatenate([group, keys if keys is not None else self._track_groups(src, n)])
            ids = np.concatenate([ids, sid])
            out_dirs = np.concatenate([dirs, src.directions])
            rgb_out = np.concatenate([rgb_out, src.rgb])
            solid = np.concatenate([solid, src.solid_angle])
            radius = src.radius.copy()
        else:
            self._src_ids, self._src_dirs = np.zeros(0, np.int64), np.zeros((0, 3))
            self._grp_keys, self._grp_dirs = np.zeros(0, np.int64), np.zeros((0, 3))
            self._counts = None
            radius = np.zeros(0)
        black = bool(rgb_out.sum() <= 0)
        lights = Lights(ids, out_dirs.copy(), rgb_out, solid, black=black)
        lights.meta.update(sanitized=changed, sources=s, source_radius_rad=radius,
                           total_luminous_irradiance=float((rgb_out @ LUMINANCE_REC709).sum()),
                           estimator="tracked", source_group=group, spread=spread,
                           fading_sets=len(self._old_dirs) + self._sources_fading(),
                           fading_cells=len(self._old_dirs))
        if seen is not None:
            lights.meta["exposure_seen"] = seen
        return lights

    def _sources_fading(self):
        """Live tracked sources whose share of the map is still fading in or out (0 < α < 1)."""
        t = self._tracker
        return 0 if t is None else int(np.count_nonzero(t.live & (t.alpha > 0.0) & (t.alpha < 1.0)))

    def _predicted_fraction(self, h):
        """Fraction of last frame's turn to apply again (``predict``); h: the map's rows."""
        if self._turn is None:
            return 0.0
        if self.predict != "speed":
            return float(self.predict)
        px = float(np.linalg.norm(self._turn_vec)) / (theta_span(self.layout) / h)
        return float(np.clip((px - PREDICT_FROM_PX) / (PREDICT_FULL_PX - PREDICT_FROM_PX), 0.0, 1.0))

    def _cross_fade(self, run, relax, fresh, dirs, rgb, solid, spread):
        """Blend the current cell set with the sets still fading out, per id: power, solid
        angle and spread weighted by each set's weight, direction the power-weighted mean
        (what two coinciding lights sum to for every normal that sees both). Each old set
        relaxes on this frame's map like the current one; their weights fall by
        1/fade_frames per frame and the current set's rises by as much."""
        total = self._old_weights.sum()
        self._old_weights *= max(total - 1.0 / self.fade_frames, 0.0) / total
        sets = []
        for k, d in enumerate(self._old_dirs):
            r = run(d, 0) if k >= len(self._old_dirs) - fresh else relax(d)
            self._old_dirs[k] = r[0]
            sets.append((self._old_weights[k],) + tuple(r))
        keep = self._old_weights > 1e-12
        self._old_dirs = [d for d, k in zip(self._old_dirs, keep) if k]
        self._old_weights = self._old_weights[keep]
        sets.append((1.0 - sum(x[0] for x in sets),) + (dirs, rgb, solid, spread))
        size = max(len(x[1]) for x in sets)
        vec, col, sol, spr = np.zeros((size, 3)), np.zeros((size, 3)), np.zeros(size), np.zeros(size)
        best_w, fallback = np.full(size, -1.0), np.zeros((size, 3))
        for wt, d, c, so, sp in sets:
            k = len(d)
            lum = c @ LUMINANCE_REC709
            vec[:k] += wt * lum[:, None] * d
            col[:k] += wt * c
            sol[:k] += wt * so
            spr[:k] += wt * sp
            better = wt > best_w[:k]
            fallback[:k][better] = d[better]
            best_w[:k][better] = wt
        norm = np.linalg.norm(vec, axis=1)
        out = np.where(norm[:, None] > 0, vec / np.where(norm > 0, norm, 1.0)[:, None], fallback)
        return out, col, sol, spr

    def _read(self, rgb, n, histogram=False, copy=False):
        """(map, channels sanitized, the NativeBlocks that has read it or None, the block level
        (NativeBlocks, NativeCells of its field) or None): the frame checked as
        pixel_pdf.validated_map does. With the native module the C read (its total and bright
        pixels serve the sources, its block sums the level) is the check: only a map it refuses
        goes through the numpy check or sanitizing, which names the bad pixel or zeroes it.
        histogram: the read also makes the exposure's histogram (NativeBlocks.log_quantiles);
        copy: it also copies the map into a room of the field the tracker does not hold (its
        last frame), which the NativeBlocks returned names as ``copied``."""
        from ..envmap import check_map
        rgb = check_map(rgb)
        h, w = rgb.shape[:2]
        scan = level = None
        if self.use_native and (self.sources or self.pixels_per_light > 0):
            from .. import native
            if native.available():
                level = self._level(w, h, n)
                if level is not None:
                    scan = level[0]
                elif self.sources:
                    f = self._get_field(w, h)
                    if f.scan is None:
                        from .map_blocks import SCAN_FACTOR, NativeBlocks
                        f.scan = NativeBlocks(self.layout, w, h, SCAN_FACTOR)
                    scan = f.scan
                if scan is not None:
                    scan.copied = self._spare_copy(w, h) if copy else None
                    try:
                        scan.reduce(rgb, histogram, scan.copied)
                        return rgb, 0, scan, level
                    except native.error_type():
                        pass
        rgb, changed = validated_map(rgb, self.sanitize)
        if scan is not None:
            scan.reduce(rgb, histogram, scan.copied)
        return rgb, changed, scan, level

    def _spare_copy(self, w, h):
        """A room of the field for the read's copy of this frame that is not the tracker's last
        frame (two, alternating: the tracker keeps the one filled here as its next)."""
        rooms = self._get_field(w, h).copies
        held = self._tracker.prev_rgb if self._tracker is not None else None
        for r in rooms:
            if r is not held:
                return r
        rooms.append(np.empty((h, w, 3), np.float32))
        return rooms[-1]

    def _level(self, w, h, n):
        """The block level for a w × h map and n lights (made once per shape and factor), or
        None for every pixel: pixels_per_light 0, a factor of 1, or the per-frame source mode
        (its sources are a pixel mask, which the level does not take out)."""
        if self.pixels_per_light <= 0 or (self.sources and self._tracker is None):
            return None
        from .map_blocks import NativeBlocks, block_factor, block_field
        fac = block_factor(w, h, n, self.pixels_per_light)
        if fac < 2:
            return None
        levels = self._get_field(w, h).levels
        if fac not in levels:
            from .cells import NativeCells
            pix, size, omega = block_field(self.layout, w, h, fac)
            blocks = NativeBlocks(self.layout, w, h, fac)
            bw, bh = -(-w // fac), -(-h // fac)
            levels.clear()             # one level at a time (N changes the factor rarely)
            levels[fac] = (blocks, NativeCells(bw, bh, pix, size, omega))
        return levels[fac]

    def _level_sums(self, level, rgb, ts):
        """(B, 6) the level's block sums (rgb·Ω, first moment L·Ω·d; W/m²) of the map the cells
        share: the read's sums less the sources' held share of their pixels (in place: the next
        read writes them anew)."""
        blocks, _ = level
        out = blocks.sums
        if ts is not None and len(ts.held_pixels):
            from .estimators import pixel_directions_at
            h, w = rgb.shape[:2]
            p = ts.held_pixels
            rows, cols = p // w, p % w
            v = rgb.reshape(-1, 3)[p].astype(np.float64) * (blocks.row_omega[rows] * ts.held_share)[:, None]
            lum = v @ LUMINANCE_REC709
            mom = lum[:, None] * pixel_directions_at(self.layout, w, h, p)
            fac, bw = blocks.f, -(-w // blocks.f)
            blk = (rows // fac) * bw + cols // fac
            np.subtract.at(out, blk, np.concatenate([v, mom], axis=1))
            out[blk, :3] = np.maximum(out[blk, :3], 0.0)   # rounding below an emptied block's zero
        return out

    def _native_cells(self, f):
        """The field's C kernel (cells.NativeCells), or None for the numpy path."""
        if not self.use_native:
            return None
        if f.cells is None:
            from .. import native
            if not native.available():
                return None
            from .cells import NativeCells
            f.cells = NativeCells(f.w, f.h, f.pix, f.size, f.omega)
        return f.cells

    def _assign(self, f, dirs):
        if self.soft:
            return soft_assign(f.pix, f.size, dirs)
        first = np.argmax(f.pix @ dirs.T, axis=1)
        return first, first, np.ones(len(first))

    def _relax(self, f, dirs, vals):
        """One power-weighted Lloyd step: lights move to their cells' energy centroids; a light
        with an empty cell stays."""
        first, second, wt = self._assign(f, dirs)
        vec = cell_sums(first, second, wt, vals[:, :3], len(dirs))
        norm = np.linalg.norm(vec, axis=1)
        moved = norm > 0
        out = dirs.copy()
        out[moved] = vec[moved] / norm[moved, None]
        return out

    @staticmethod
    def _spread(first, second, wt, vals, m, dirs):
        """(m,) per cell: energy × (1 − |energy-weighted mean direction|) (W/m²), ≈ E σ²/2 with
        σ the cell's RMS angular radius — the quantity a point light's error grows with."""
        vec = cell_sums(first, second, wt, vals[:, :3], m)
        e = cell_sums(first, second, wt, vals[:, 3:6] @ LUMINANCE_REC709[:, None], m)[:, 0]
        return np.clip(e - np.linalg.norm(vec, axis=1), 0.0, None)
