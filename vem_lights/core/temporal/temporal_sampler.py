"""The temporal sampler: one map per step in, its filtered lights out (sample → detect region
changes → filter → cluster).

``TemporalSampler.step(rgb)`` samples the frame into N lights (ids 0…N−1 of the progressive
sequence, so N may change every frame without moving an existing light), restarts the filter
of any light that changed region (its raw direction jumped by more than ``restart_deg`` or its
power changed by more than ``restart_power_ratio``: filtering across such a hop smears a light
between two places), filters power, direction, colour and total power, and optionally
clusters (paper 4.3). The output of step t describes input frame t − delay
(meta['delay_frames'], meta['frame'] = that input's index); meta['raw'] holds the unfiltered
lights of the current input.

The default estimator is 'tracked' (sampling/estimator_tracked.py): compact sources get their
own lights (each source's power and colour through the same filter, its centroid on a pure
delay and its lights' offsets from it through the FIR, source_offsets: source_filter.py); the
cells pass as the delayed frame's partition at the filtered total, directions filtered per id
(cell_filter='shares': share_filter.py). The rest is shared by cells warm-started from last frame's
lights (they move with the map), with soft boundaries; a change of N relaxes last frame's set first and only then adds
or drops the newest ids, so N → N + 1 leaves the first N directions bit-identical to the run
with N unchanged (docs/temporal.md, docs/benchmarks/stability.md). 'paper' (equal power,
stateless) also keeps them; the stateless 'cell' estimator relaxes cells jointly, so changing N
moves every light (up to 0.34 rad on sunset, N 64 → 65).

With use_native and the 'paper' or 'cell' estimator, a step is one native call
(native_frame.NativeFrame: CDF, lights, restarts, filter banks and clustering in C, the same
numbers within rounding); native_frame=False keeps the Python glue around the C pieces, the
reference it is tested against. meta['sample_seconds'] then times that whole call.

n may be an int or 'auto' (light_count.AutoLightCount on the frame's own error estimate, tracked
estimator only); ``time_budget_s`` adds light_count.TimeBudget on the measured sampling time;
``preview_budget`` caps N at the lights the preview's frame budget lets it draw (both hold).
meta['n_next'] is the count the controllers chose for the next frame.
"""
import time
from collections import deque
from dataclasses import dataclass, fields

import numpy as np

from .. import native
from ..envmap import LUMINANCE_REC709
from ..sampling.sampler import sample_lights
from .clustering import Clusterer
from ..lights import Lights
from ..pipeline.settings import DEFAULTS
from ..pixel_pdf import validated_map
from .exposure import ExposureTrack
from .light_count import AutoLightCount, TimeBudget
from .render_error import RenderErrorEstimate
from .filter_design import load_preset
from .light_filter import DEFAULT_CAPACITY, LightFilter
from .source_filter import SourceFilter
from .share_filter import CellShareFilter


AUTO_START = 64


def default_restart_deg(n):
    """Angular spacing of n lights spread evenly over the sphere, degrees: a raw step larger
    than one cell means the light now stands for another region."""
    return float(np.degrees(np.sqrt(4.0 * np.pi / max(int(n), 1))))


@dataclass(frozen=True)
class Sampling:
    """What each frame is sampled into: ``count`` lights (with an 'auto' or time-budget count
    control, see CountControl) by ``estimator`` ('tracked' | 'cell' | 'paper') through ``warp``
    ('hds' | 'standard') on a ``layout`` map ('latlong' | 'polar_hemi'); ``sanitize``: a
    non-finite or negative pixel is zeroed (and counted) instead of being an error."""
    count: int = DEFAULTS.light_count
    estimator: str = DEFAULTS.estimator
    warp: str = DEFAULTS.warp
    layout: str = DEFAULTS.projection
    sanitize: bool = True


@dataclass(frozen=True)
class Filtering:
    """How lights are filtered over time. ``design``: a filter preset name (presets/fir), a
    FilterDesign, or None (unfiltered). ``source_filter`` (tracked source lights): 'fir' | 'fade'
    | 'delay' | 'joint'; ``source_offsets``: the source lights' offsets from their centroid go
    through the FIR; ``cell_filter`` (tracked cells): 'shares' | 'power'; ``capacity``: light ids
    the filter banks track. A light restarts its filter when its raw direction moved more than
    ``restart_deg`` ('auto': one cell's spacing; None: never) or its power changed by more than
    ``restart_power_ratio``. ``exposure``: 'global' takes a change of the whole map's scale
    out of the filter (exposure.py; tracked cells with shares and a FIR), 'none' leaves it in."""
    design: object = DEFAULTS.filter_name()
    source_filter: str = "fir"
    source_offsets: bool = True
    cell_filter: str = "shares"
    capacity: int = DEFAULT_CAPACITY
    restart_deg: object = "auto"
    restart_power_ratio: float = 4.0
    exposure: str = "global"


@dataclass(frozen=True)
class Clustering:
    """Paper 4.3 clustering of the filtered lights to at most ``q`` (None: off) with the
    radius factor ``c_f``."""
    q: object = None
    c_f: float = 1.85


@dataclass(frozen=True)
class CountControl:
    """The light-count control. ``auto``: N moves within ``n_range`` to the smallest count whose
    rendered error is at most ``target`` (a fraction; None: light_count.AutoLightCount's own),
    tracked estimator only; ``time_budget_s``: N also stays where the measured sampling time fits
    (light_count.TimeBudget); neither: N is Sampling.count."""
    auto: bool = False
    n_range: tuple = (4, 256)
    target: object = None
    time_budget_s: object = None


@dataclass(frozen=True)
class TrackedTuning:
    """Tuning of the tracked estimator (sampling/estimator_tracked.TrackedCellEstimator's
    options of the same names); None leaves the estimator's own default (``sources``:
    DEFAULTS.sun_extraction, ``pixels_per_light``: DEFAULTS.block_pixels_per_light,
    ``fade_frames``: the filter's length, ``source_id_base``: the top
    of the filter's id range)."""
    sources: object = None
    iterations: object = None
    max_sources: object = None
    lights_per_source: object = None
    source_id_base: object = None
    source_split: object = None
    warm: object = None
    soft: object = None
    cold_iterations: object = None
    use_native: object = None
    source_tracking: object = None
    fade_frames: object = None
    confirm_frames: object = None
    residual_gain: object = None
    predict: object = None
    turn_smoothing: object = None
    source_budget: object = None
    change_iterations: object = None
    sun_cone: object = None
    pixels_per_light: object = None      # block level (DEFAULTS.block_pixels_per_light)

    def options(self):
        """The options set here, as TrackedCellEstimator keywords."""
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}


# Flat option names (as benchmark and test configurations spell them) → (group, field).
_FLAT = {"layout": ("sampling", "layout"), "warp": ("sampling", "warp"),
         "estimator": ("sampling", "estimator"), "sanitize": ("sampling", "sanitize"),
         "filter": ("filtering", "design"), "source_filter": ("filtering", "source_filter"),
         "source_offsets": ("filtering", "source_offsets"), "cell_filter": ("filtering", "cell_filter"),
         "capacity": ("filtering", "capacity"), "restart_deg": ("filtering", "restart_deg"),
         "restart_power_ratio": ("filtering", "restart_power_ratio"), "exposure": ("filtering", "exposure"),
         "cluster_q": ("clustering", "q"), "c_f": ("clustering", "c_f"),
         "auto_target": ("count", "target"), "n_range": ("count", "n_range"),
         "time_budget_s": ("count", "time_budget_s")}
_GROUPS = {"sampling": Sampling, "filtering": Filtering, "clustering": Clustering, "count": CountControl}


class TemporalSampler:
    """One map per ``step`` in, its lights out: sample → restarts → filter → cluster. Every
    default is the one set in core/pipeline/settings.py (DEFAULTS), so ``TemporalSampler()`` is
    what the panel's buttons and the CLI run; pipeline/build.make_temporal builds one from a
    Settings. The options come in small value objects (Sampling, Filtering, CountControl,
    TrackedTuning, Clustering); ``from_options`` takes them flat. ``preview_budget``: an object
    with ``.limit`` (the lights the preview can draw, None = no limit) that N never exceeds;
    ``use_native``: the C kernels when the module loads; ``native_frame``: the 'paper' and
    'cell' estimators' step is one native call (False: the Python glue, its reference)."""

    def __init__(self, sampling=Sampling(), filtering=Filtering(), count=CountControl(),
                 tracked=TrackedTuning(), clustering=Clustering(), *, preview_budget=None,
                 use_native=True, native_frame=True):
        for name, value, cls in (("sampling", sampling, Sampling), ("filtering", filtering, Filtering),
                                 ("count", count, CountControl), ("tracked", tracked, TrackedTuning),
                                 ("clustering", clustering, Clustering)):
            if not isinstance(value, cls):
                raise TypeError(f"{name} must be a {cls.__name__}, got {value!r} "
                                "(TemporalSampler.from_options takes flat options)")
        self.sampling, self.filtering, self.count_control = sampling, filtering, count
        self.tracked, self.clustering = tracked, clustering
        n, layout, warp, estimator, sanitize = (sampling.count, sampling.layout, sampling.warp,
                                                sampling.estimator, sampling.sanitize)
        filter, source_filter, source_offsets, cell_filter, capacity = (
            filtering.design, filtering.source_filter, filtering.source_offsets, filtering.cell_filter,
            filtering.capacity)
        restart_deg, restart_power_ratio = filtering.restart_deg, filtering.restart_power_ratio
        exposure = filtering.exposure
        cluster_q, c_f = clustering.q, clustering.c_f
        n_range, auto_target, time_budget_s = count.n_range, count.target, count.time_budget_s
        tracked_options = tracked.options() or None
        # What identifies this sampler's output (a bake's checkpoint refuses another's): one
        # flat description whose keys do not follow the grouping.
        self.config = {k: getattr(v, "name", v) for k, v in (
            ("n", "auto" if count.auto else n), ("filter", filter), ("cluster_q", cluster_q), ("c_f", c_f),
            ("layout", layout), ("warp", warp), ("estimator", estimator), ("sanitize", sanitize),
            ("restart_deg", restart_deg), ("restart_power_ratio", restart_power_ratio),
            ("capacity", capacity), ("use_native", use_native), ("tracked_options", tracked_options),
            ("auto_target", auto_target), ("n_range", n_range), ("time_budget_s", time_budget_s),
            ("source_filter", source_filter), ("native_frame", native_frame),
            ("source_offsets", source_offsets), ("cell_filter", cell_filter), ("exposure", exposure))}
        self.auto = bool(count.auto)
        # 'auto' starts from the usual count (64, within the range) and moves to the target. From
        # the bottom of the range instead, the sources found there keep the one light a low N
        # gives them for their life (a compact sun then holds the error at 2 % at any N, measured
        # on city); from above, a disc sun keeps the 3–4 lights a high N split it into (worse
        # than one wide cone): either way the rig at a count depends on the path to it.
        self.n = int(min(max(AUTO_START, n_range[0]), n_range[1]) if self.auto else n)
        self.layout = layout
        self.tracker = None
        if estimator == "tracked":
            from ..sampling.estimator_tracked import TrackedCellEstimator
            opts = dict(source_id_base=int(capacity) - 1, sources=DEFAULTS.sun_extraction,
                        pixels_per_light=DEFAULTS.block_pixels_per_light)
            if filter:   # structural changes fade over the filter's length
                design = load_preset(filter) if isinstance(filter, str) else filter
                opts["fade_frames"] = max(len(np.atleast_1d(design.b)), 1)
            opts.update(tracked_options or {})
            self.tracker = TrackedCellEstimator(layout, sanitize=sanitize, **opts)
        elif self.auto:
            raise ValueError("n='auto' needs the tracked estimator (its per-cell error estimate)")
        lo, hi = n_range
        self.count = AutoLightCount(auto_target, lo, hi) if self.auto and auto_target else (
            AutoLightCount(n_min=lo, n_max=hi) if self.auto else None)
        # The error the count steers by: the frame's own lights rendered against its own map.
        self.render_error = RenderErrorEstimate(layout) if self.auto else None
        self.budget = TimeBudget(time_budget_s, lo, hi) if time_budget_s else None
        # The preview's frame budget (preview/frame_budget.PreviewFrameStats, or any
        # object with .limit: lights the preview can draw, None = no limit): N never exceeds it,
        # so no more lights are sampled than the preview draws; with n fixed, n is the maximum.
        self.preview_budget = preview_budget
        self.n_user, self.n_min = self.n, int(lo)
        # Compact-source lights (tracked estimator), source_filter.py: 'fir' (default) filters
        # each source's power and colour with the cells' design within the source's life; its
        # centroid and its lights' shares on a pure delay, their offsets from the centroid
        # through the FIR (source_offsets), birth and death exact at the delay;
        # 'fade' fades births and deaths through the filter; 'delay' passes them on a pure delay (flicker passes);
        # 'joint' runs them through the cells' LightFilter (a vanished source's power lands on
        # the cells through the total rescaling).
        if source_filter not in ("fir", "fade", "delay", "joint"):
            raise ValueError(f"source_filter must be 'fir', 'fade', 'delay' or 'joint', got {source_filter!r}")
        self.source_filter = source_filter
        self._src_line = deque()
        self._src_fir = SourceFilter(load_preset(filter) if isinstance(filter, str) else filter,
                                     "fade" if source_filter == "fade" else "hold", source_offsets) \
            if filter and source_filter in ("fir", "fade") else None
        self.sample_args = dict(layout=layout, warp=warp, estimator=estimator, sanitize=sanitize,
                                use_native=use_native)
        self.filter = LightFilter(filter, capacity, use_native) if filter else None
        # Tracked cells (share_filter.py): 'shares' passes each frame's partition on the delay
        # and filters its total; 'power' filters every cell's power, direction and colour.
        if cell_filter not in ("shares", "power"):
            raise ValueError(f"cell_filter must be 'shares' or 'power', got {cell_filter!r}")
        self.cell_filter = cell_filter
        self._cell_shares = CellShareFilter(self.filter.design, capacity, use_native) \
            if self.filter and self.tracker and cell_filter == "shares" else None
        # Exposure changes (exposure.py): 'global' measures the whole map's scale each frame and
        # takes every light's power history to the described frame's exposure, so a step of
        # exposure lands at once at the delay and moves no direction (tracked cells with
        # shares and a FIR design); 'none' leaves steps to the filter and its edge hold.
        if exposure not in ("global", "none"):
            raise ValueError(f"exposure must be 'global' or 'none', got {exposure!r}")
        self.exposure = ExposureTrack(layout, int(round(self.filter.delay_frames))) \
            if exposure == "global" and self._cell_shares is not None and self._cell_shares._fir else None
        self.cluster_q = cluster_q
        self.c_f = c_f
        self.clusterer = Clusterer(capacity, use_native) if cluster_q else None
        self.restart_deg = restart_deg
        self.restart_power_ratio = float(restart_power_ratio)
        self.capacity = int(capacity)
        self._prev = None     # raw lights of the previous input
        self.t = 0
        self._native = None
        if native.wanted(use_native) and native_frame and estimator in ("paper", "cell"):
            from .native_frame import NativeFrame
            self._native = NativeFrame(self.filter.design if self.filter else None, self.capacity, layout,
                                       warp, estimator, sanitize, restart_deg, restart_power_ratio,
                                       cluster_q, c_f)

    @staticmethod
    def option_defaults():
        """{flat option name: default} of from_options, n included: what a configuration dict
        leaves out (the value objects' own defaults, so DEFAULTS)."""
        groups = {g: t() for g, t in _GROUPS.items()}
        out = {"n": Sampling().count}
        out.update({k: getattr(groups[g], f) for k, (g, f) in _FLAT.items()})
        out.update(tracked_options=None, preview_budget=None, use_native=True, native_frame=True)
        return out

    @classmethod
    def from_options(cls, n=DEFAULTS.light_count, **options):
        """A TemporalSampler from flat options, as configuration dicts spell them: ``n`` (a
        count or 'auto'), filter, cluster_q, c_f, layout, warp, estimator, sanitize, restart_deg,
        restart_power_ratio, capacity, source_filter, source_offsets, cell_filter, exposure, auto_target,
        n_range, time_budget_s, tracked_options (a dict of TrackedTuning fields), and the
        constructor's preview_budget, use_native, native_frame. An unknown name is an error."""
        groups = {g: {} for g in _GROUPS}
        direct = {k: options.pop(k) for k in ("preview_budget", "use_native", "native_frame") if k in options}
        tracked = TrackedTuning(**(options.pop("tracked_options", None) or {}))
        bad = sorted(set(options) - set(_FLAT))
        if bad:
            raise TypeError(f"unknown TemporalSampler option(s) {', '.join(bad)}")
        for k, v in options.items():
            group, field = _FLAT[k]
            groups[group][field] = v
        if n == "auto":
            groups["count"]["auto"] = True
        else:
            groups["sampling"]["count"] = n
        return cls(**{g: _GROUPS[g](**kw) for g, kw in groups.items()}, tracked=tracked, **direct)

    @property
    def delay_frames(self):
        return self.filter.delay_frames if self.filter else 0.0

    def reset(self):
        if self.filter:
            self.filter.reset()
        if self.tracker:
            self.tracker.reset()
        self._src_line.clear()
        if self._cell_shares:
            self._cell_shares.reset()
        if self._src_fir:
            self._src_fir.reset()
        if self._native:
            self._native.reset()
        if self.exposure:
            self.exposure.reset()
        self._prev = None
        self.t = 0

    def restart_mask(self, raw):
        """(n,) bool: lights whose raw sample hopped to another region since the last frame."""
        prev = self._prev
        mask = np.zeros(len(raw), dtype=bool)
        if prev is None or len(raw) == 0:
            return mask
        lim = default_restart_deg(len(raw)) if self.restart_deg == "auto" else self.restart_deg
        if lim is None:
            return mask
        pos = np.full(self.capacity, -1)
        pos[prev.ids] = np.arange(len(prev))
        j = pos[raw.ids]
        seen = j >= 0
        cosang = np.sum(raw.directions[seen] * prev.directions[j[seen]], axis=1)
        jump = cosang < np.cos(np.radians(lim))
        p_new = raw.rgb[seen] @ LUMINANCE_REC709
        p_old = (prev.rgb[j[seen]] @ LUMINANCE_REC709) * raw.meta.get("exposure_gain", 1.0)
        r = self.restart_power_ratio
        hop = (p_new > r * p_old) | (p_old > r * p_new)
        mask[np.flatnonzero(seen)] = jump | hop
        return mask

    def _filter_split(self, raw, restart):
        """Cells through the FIR (their own total); source lights through the SourceFilter
        ('fir') or a pure delay ('delay')."""
        src = raw.ids >= self.capacity - self.tracker.max_sources * self.tracker.lights_per_source
        cells = _subset(raw, ~src)
        out = self._cell_shares.step(cells, restart[~src], self.exposure) if self._cell_shares else \
            self.filter.step(cells, restart[~src])
        if self._src_fir:
            s = self._src_fir.step(_subset(raw, src), raw.meta["source_group"][src], self.exposure)
        else:
            self._src_line.append(_subset(raw, src))
            d = int(round(self.delay_frames))
            while len(self._src_line) > d + 1:
                self._src_line.popleft()
            s = self._src_line[0]   # the frame the cells describe (the first one while priming)
        out.meta["filtered_total_power"] = out.meta["filtered_total_power"] + float(s.strength.sum())
        merged = Lights(np.concatenate([out.ids, s.ids]), np.concatenate([out.directions, s.directions]),
                        np.concatenate([out.rgb, s.rgb]), np.concatenate([out.solid_angle, s.solid_angle]),
                        black=bool(out.black and len(s) == 0), meta=out.meta)
        return merged

    def step(self, rgb, n=None):
        """Lights for one frame (filtered, clustered when asked). n overrides the light count."""
        n = self.n if n is None else int(n)
        reserved = self.tracker.max_sources * self.tracker.lights_per_source if self.tracker else 0
        if n >= self.capacity - reserved:
            raise ValueError(f"{n} lights: at most {self.capacity - reserved - 1} (the pipeline capacity "
                             f"is {self.capacity} light ids, {reserved} of them kept for source lights)")
        t0 = time.perf_counter()
        if self._native:   # sampling, restarts, filtering and clustering in one call
            done, raw, restarted = self._native.step(rgb, n)
        elif self.tracker:
            # The exposure is measured on the map the cells see, after the estimator's own
            # check, and taken into its history only once the estimator took the frame.
            raw = self.tracker.step(rgb, n, exposure=self.exposure)
            gain = 1.0
            if self.exposure:
                seen = raw.meta.pop("exposure_seen")
                self.exposure.push(seen)
                gain = seen[1]
            raw.meta["exposure_gain"] = gain
        else:
            raw = sample_lights(rgb, n, **self.sample_args)
        seconds = time.perf_counter() - t0
        n_next = n
        if self.count:
            raw.meta["render_error"] = self.render_error.estimate(validated_map(rgb, True)[0], raw)
            n_next = self.count.next_n(n, raw)
        if self.budget:
            n_next = min(n_next, self.budget.next_n(n, seconds))
        if self.preview_budget is not None:
            if not (self.count or self.budget):
                n_next = self.n_user          # a fixed n comes back once the preview allows it
            limit = self.preview_budget.limit
            if limit is not None:             # the preview's count holds the sources' lights too
                # (only those: the old cells of a cross-fade in progress are not part of N)
                n_src = int(np.count_nonzero(raw.ids >= self.capacity - self.tracker.max_sources
                                             * self.tracker.lights_per_source)) if self.tracker else 0
                n_next = min(n_next, max(int(limit) - n_src, self.n_min))
        if self.count or self.budget or self.preview_budget is not None:
            self.n = n_next
        if self._native:
            out = done if self.filter else raw   # unfiltered: raw carries the keys, as below
        else:
            restart = self.restart_mask(raw)
            restarted = int(restart.sum())
            if self.filter and self.tracker and self.source_filter != "joint":
                out = self._filter_split(raw, restart)
            else:
                out = self.filter.step(raw, restart) if self.filter else raw
        self._prev = raw
        out.meta["raw"] = raw
        out.meta["restarted"] = restarted
        out.meta["n"] = n
        out.meta["n_next"] = n_next
        out.meta["sample_seconds"] = seconds
        out.meta["delay_frames"] = self.delay_frames
        out.meta["frame"] = self.t - int(round(self.delay_frames))
        if self.clusterer:
            domain = "hemisphere" if self.layout == "polar_hemi" else "sphere"
            meta = out.meta
            out = done if self._native else self.clusterer.cluster(out, self.cluster_q, self.c_f, domain)
            out.meta.update({k: v for k, v in meta.items() if k not in out.meta})
        self.t += 1
        return out


def _subset(lights, keep):
    return Lights(lights.ids[keep], lights.directions[keep], lights.rgb[keep], lights.solid_angle[keep],
                  black=lights.black, meta=dict(lights.meta))
