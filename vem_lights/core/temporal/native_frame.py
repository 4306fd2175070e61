"""The whole per-frame pipeline in one native call (C, vem_frame_*): CDF tables, N lights from
the progressive point set, restart detection, the filter banks, clustering.

``NativeFrame.step(rgb, n)`` computes what TemporalSampler's Python glue computes for the
stateless 'paper' and 'cell' estimators (sample_lights → restart_mask → LightFilter.step →
Clusterer.cluster; that code stays the oracle, tests/core/temporal/test_frame_native.py) and returns the
same Lights and meta keys. The context is allocated at the first frame for its map size and
light count and grows (keeping the filter state) when a larger map or more lights arrive;
nothing is allocated per frame on the C side. One thread at a time per instance.

Sanitizing never copies a clean frame: the C step runs on the caller's map as it is and refuses
a bad pixel before it changes any state; only then is the map copied (into a buffer kept for
the next bad frame), its NaN, ±Inf and negative channels zeroed as the C would, and stepped.
"""
import numpy as np

from .. import native
from ..envmap import check_map, layout_code
from ..errors import MapError
from ..lights import Lights
from ..sampling import estimators, halton
from ..sampling.warp import check_warp

RESTART_OFF, RESTART_AUTO, RESTART_ANGLE = 0, 1, 2
ERR_NONFINITE, ERR_NEGATIVE = 3, 4   # vem_result codes of a bad pixel


class NativeFrame:
    """design: FilterDesign or None (unfiltered); capacity: light ids the filter tracks;
    restart_deg: 'auto' | None (no restarts at all) | degrees; cluster_q: None or Q ≥ 1."""

    def __init__(self, design, capacity, layout="latlong", warp="hds", estimator="paper",
                 sanitize=False, restart_deg="auto", restart_power_ratio=4.0, cluster_q=None,
                 c_f=1.85, iterations=estimators.DEFAULT_CELL_ITERATIONS):
        self._mod = native.load()
        self.design = design
        self.capacity = int(capacity)
        self.layout, self.warp, self.estimator = layout, warp, estimator
        self.sanitize = bool(sanitize)
        if restart_deg is None:
            mode, deg = RESTART_OFF, 0.0
        elif isinstance(restart_deg, str):
            if restart_deg != "auto":
                raise ValueError(f"restart_deg must be 'auto', None or degrees, got {restart_deg!r}")
            mode, deg = RESTART_AUTO, 0.0
        else:
            mode, deg = RESTART_ANGLE, float(restart_deg)
        q = 0 if not cluster_q else int(cluster_q)
        if cluster_q and (q != cluster_q or q < 1):
            raise ValueError(f"the cluster count Q must be a positive integer, got {cluster_q!r}")
        self.cluster_q = q
        self._config = (layout_code(layout), check_warp(warp), estimators.check_estimator(estimator),
                        self.sanitize, estimators.check_iterations(iterations), mode, deg,
                        float(restart_power_ratio), q, float(c_f))
        self._ctx = None
        self._cap = (0, 0, 0)
        self._points = np.empty((0, 2))
        self._clean = None   # the sanitized copy of the last bad frame (reused)

    def __getstate__(self):
        """Configuration, sizes and the C context's temporal state (snapshot.py)."""
        st = {k: v for k, v in self.__dict__.items() if k not in ("_mod", "_ctx", "_clean")}
        st["ctx_state"] = None if self._ctx is None else self._mod.frame_state(self._ctx)
        return st

    def __setstate__(self, st):
        st = dict(st)
        ctx_state = st.pop("ctx_state")
        self.__dict__.update(st)
        self._mod = native.load()
        self._ctx = None
        self._clean = None
        cap, self._cap = self._cap, (0, 0, 0)
        if ctx_state is not None:
            self._reserve(*cap)
            self._mod.frame_set_state(self._ctx, ctx_state)

    def reset(self):
        """Forget every light and the previous frame (a new shot)."""
        if self._ctx is not None:
            self._mod.frame_reset(self._ctx)

    def _reserve(self, w, h, n):
        cw, ch, cn = self._cap
        if w <= cw and h <= ch and n <= cn:
            return
        # Light room grows geometrically: an adaptive N creeping up must not reallocate every frame.
        cap = (max(w, cw), max(h, ch), cn if n <= cn else min(self.capacity, max(n, 2 * cn, 64)))
        if self._ctx is None:
            d = self.design
            b = None if d is None else np.asarray(d.b, dtype=np.float64)
            a = None if d is None else np.asarray(d.a, dtype=np.float64)
            delay = 0.0 if d is None else float(d.delay_frames)
            self._ctx = self._mod.frame_alloc(cap[0], cap[1], cap[2], self.capacity, b, a, delay)
            cfg = list(self._config)
            cfg[3] = False   # the C never zeroes the caller's map in place (see _sanitized)
            self._mod.frame_configure(self._ctx, *cfg)
        else:
            self._mod.frame_reserve(self._ctx, *cap)
        self._cap = cap
        if len(self._points) < cap[2]:
            self._points = halton.halton_2d(cap[2])   # progressive: the first n are halton_2d(n)

    def step(self, rgb, n):
        """(output Lights, raw Lights, restarted count) of one (H, W, 3) float32 frame with n
        lights (ids 0…n−1).
        Meta as TemporalSampler's before its own keys: raw {sanitized,
        total_luminous_irradiance, warp, estimator}; output adds delay_frames and
        filtered_total_power (filtered), labels and eps_rad (clustered)."""
        rgb = check_map(rgb)
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise ValueError(f"light count must be a positive integer, got {n!r}")
        n = int(n)
        if n > self.capacity:
            raise ValueError(f"{n} lights exceed the frame capacity {self.capacity}")
        h, w = rgb.shape[:2]
        self._reserve(w, h, n)
        ids = np.empty(n, dtype=np.int64)
        dirs, col, solid = np.empty((n, 3)), np.empty((n, 3)), np.empty(n)
        raw_dirs, raw_rgb, raw_solid = np.empty((n, 3)), np.empty((n, 3)), np.empty(n)
        labels = np.empty(n, dtype=np.int32) if self.cluster_q else None
        args = (self._points[:n], ids, dirs, col, solid, labels, raw_dirs, raw_rgb, raw_solid)
        changed = 0
        try:
            try:
                res = self._mod.frame_step(self._ctx, rgb, *args)
            except self._mod.VemError as exc:
                if not self.sanitize or getattr(exc, "code", None) not in (ERR_NONFINITE, ERR_NEGATIVE):
                    raise
                clean, changed = self._sanitized(rgb)
                res = self._mod.frame_step(self._ctx, clean, *args)
        except self._mod.VemError as exc:
            raise MapError(str(exc)) from None
        count, restarted, delay, total, ftotal, eps, _, raw_black, black = res
        raw = Lights(np.arange(n, dtype=np.int64), raw_dirs, raw_rgb, raw_solid, black=bool(raw_black),
                     meta={"sanitized": changed, "total_luminous_irradiance": total,
                           "warp": self.warp, "estimator": self.estimator})
        if self.design is None and not self.cluster_q:
            out = raw   # unfiltered and unclustered: the pipeline hands on the raw lights
        else:
            meta = dict(raw.meta)
            if self.design is not None:
                meta["delay_frames"] = delay
                meta["filtered_total_power"] = ftotal
            if self.cluster_q:
                meta["labels"] = labels.astype(np.int64)
                meta["eps_rad"] = eps
            out = Lights(ids[:count], dirs[:count], col[:count], solid[:count], black=bool(black), meta=meta)
        return out, raw, int(restarted)

    def _sanitized(self, rgb):
        """(copy of rgb with its NaN, ±Inf and negative channels zeroed, their count): what the
        C's in-place sanitize gives (−0 passes), in a buffer kept for the next bad frame."""
        if self._clean is None or self._clean.shape != rgb.shape:
            self._clean = np.empty_like(rgb)
        buf = self._clean
        np.copyto(buf, rgb)
        bad = ~np.isfinite(buf)
        bad |= buf < 0
        buf[bad] = 0.0
        return buf, int(np.count_nonzero(bad))
