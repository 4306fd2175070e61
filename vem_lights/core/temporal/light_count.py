"""Adaptive light count: the smallest N whose rendered error meets a target,
and controllers that hold a time budget. All only propose the next frame's N (``next_n(n, …)``);
with the tracked estimator a change of N moves no existing light (ids 0 … N−1 stay, the newest
go or come), and the temporal filter makes the change fade.

Error target (``AutoLightCount``): the user gives the error a render may have instead of N. The
error is the frame's rendered error of its own lights against its own map
(render_error.RenderErrorEstimate, meta['render_error'] of the raw lights: the plane-under-a-
sphere scene with each light as the Blender Sun it becomes, relative RMS over points and RGB).
Default ``DEFAULT_TARGET`` = 1 %: the eye's threshold for a difference of luminance over a
large, smooth area is about 1–2 % (Weber fraction at photopic levels), and a rig's error is
smooth over the image (shading, penumbrae), so at 1 % RMS a side-by-side with the world-lit
render shows no difference. Per frame the controller knows the error e at the N it drew;
error falls as a power of N, e(N′) ≈ e(N)·(N/N′)^p, with p measured between the last two
counts it drew (1 until it has two, clipped to [0.5, 2]), so the N that meets the target is
≈ N·(e/target)^(1/p). Stability rules: one change at a time — while the last change of N is
still cross-fading (meta['fading_cells'] of the tracked lights: cell sets still fading; the
lights measured are then partly the old set's, so their error is not the new count's, and
steering on it overshoots both ways) the count holds, unless the error rises past both the
target and the error the change was decided on (the mix of two sets errs no more than the worse
of them, so such a rise is the scene getting worse: it is answered at once). A source fading in
or out does not hold the count (the partition of the map stays exact through it). N moves
towards the prediction by at most max(max_step, ``max_rate``·N) lights (default max_rate 3:
growth at most ×4 per change, a shrink goes to the prediction); it grows whenever the error is
over the target, shrinks only when the predicted count is below N/TARGET_BAND (10 %: a settled
N at most 1.1× the smallest the estimate lets meet the target, and no oscillation: the estimate
of a still map is the same every frame, and p is only re-measured between counts ≥ 10 % apart);
it never shrinks onto a count it measured over the target within the last ``memory`` frames
(2 s at 25 fps), nor below the sources' lights + 1 (a lowered N takes a source's lights for
good: its count is fixed while it lives).
A sunny sky gets a sharp sun (its own light) plus few cells; an overcast one few cells with
wide, soft Suns; a busy one more.
``TimeBudget`` holds the sampling time (cost ∝ N); ``FrameBudget`` holds a measured frame time
with an affine cost model (the preview's frame rate: docs/preview.md); both step through
``budget_step``.
"""
import math

import numpy as np

from ..envmap import LUMINANCE_REC709

DEFAULT_TARGET = 0.01
# The count steers to target / 1.05: the estimate reads a little under the exact metric on some
# maps (16 settled rigs on held-out seeds 1000–1007, benchmarks/bench_error_target.py: truth /
# estimate median 0.95, 90th percentile 1.07, max 1.11 with the 32 × 32-point estimate).
ESTIMATE_MARGIN = 1.05
HYSTERESIS = 1.25
TARGET_BAND = 1.1
SLOPE_RANGE = (0.5, 2.0)


def relative_spread(lights):
    """Σ spread / total luminous power of a tracked frame (dimensionless, ≈ mean σ²/2)."""
    total = float((lights.rgb @ LUMINANCE_REC709).sum())
    spread = np.asarray(lights.meta.get("spread", ()), float)
    return float(spread.sum() / total) if total > 0 and spread.size else 0.0


def _towards(n, want, max_step, n_min, n_max, band=HYSTERESIS):
    want = min(max(int(want), n_min), n_max)
    if want > n:
        return min(n + max_step, want)
    if want * band < n:
        return max(n - max_step, want)
    return n


class AutoLightCount:
    """Smallest N whose rendered error (meta['render_error'] of the frame's raw lights) is at
    most ``target`` (a fraction: 0.01 = 1 % relative RMS), approached within the stability
    rules of the module docstring. ``error`` and ``wanted`` hold the last frame's figures (the
    panel shows them)."""

    def __init__(self, target=DEFAULT_TARGET, n_min=4, n_max=256, max_step=4, max_rate=3.0, memory=50,
                 margin=ESTIMATE_MARGIN):
        if not target > 0:
            raise ValueError(f"auto light count needs a positive error target, got {target!r}")
        self.goal = float(target) / float(margin)      # what the estimate must meet
        self.target, self.n_min, self.n_max, self.max_step = float(target), int(n_min), int(n_max), int(max_step)
        self.max_rate, self.memory = float(max_rate), int(memory)
        self.error = None
        self.wanted = None
        self._seen = {}            # n → error measured there (latest)
        self._over = {}            # n → (error, frame) of counts measured over the target
        self._frame = 0
        self._order = []           # counts in the order last drawn
        self._decided = None       # the error measured when the last change was decided

    def slope(self):
        """Exponent p of e ∝ N^−p between the newest count and the latest one drawn at least 10 %
        away from it (1 before there is one)."""
        if not self._order:
            return 1.0
        b = self._order[-1]
        far = [a for a in self._order[:-1] if max(a, b) >= TARGET_BAND * min(a, b)]
        if not far:
            return 1.0
        a = far[-1]
        ea, eb = self._seen[a], self._seen[b]
        if ea <= 0 or eb <= 0:
            return 1.0
        return float(np.clip(math.log(ea / eb) / math.log(b / a), *SLOPE_RANGE))

    def next_n(self, n, lights):
        e = lights.meta.get("render_error")
        if e is None:
            raise ValueError("the error-targeted light count needs meta['render_error'] "
                             "(TemporalSampler.from_options('auto') computes it)")
        n, e = int(n), float(e)
        self.error = e
        self._frame += 1
        # The last change of N is still fading in (only the cells' old sets count: a source fading
        # in or out is the scene changing, the partition of the map stays exact through it, and
        # the error then is the current set's own). The set drawn mixes the old and the new
        # count's cells, so its error is at most the larger of theirs (a convex combination of
        # two fields): while it stays within max(target, the error when the change was decided)
        # nothing says the new count fails, so hold and judge it once faded; above that the scene
        # got worse and the count answers now (a sun reaching the horizon), as if the mix were
        # the new count, and without taking it as the new count's measurement.
        mixed = bool(lights.meta.get("fading_cells", lights.meta.get("fading_sets", 0)))
        if mixed and (self._decided is None or e <= max(self.goal, self._decided)):
            return n
        if not mixed:
            if n in self._order:
                self._order.remove(n)
            self._order.append(n)
            self._seen[n] = e
        if e <= 0:
            want = self.n_min
        else:
            want = math.ceil(n * (e / self.goal) ** (1.0 / self.slope()))
        if e > self.goal:
            want = max(want, n + 1)      # over the target: always grow
        # Never shrink onto a count measured over the target within the last ``memory`` frames:
        # the tracked cells keep relaxing on a still map, so the error near the target wobbles,
        # and a prediction from a steep local slope would otherwise swing between two counts.
        over = [m for m, (em, f) in self._over.items() if self._frame - f <= self.memory and m < n]
        if want < n and over:
            want = max(want, max(over) + 1)
        # Never shrink below what the sources' lights need (N − 1 must hold them): a lowered N
        # takes lights from a source for good (its count is fixed while it lives and does not
        # grow back), so a sun cut from 4 lights to 3 keeps the worse split at every later N and
        # the count runs away (measured: 158 lights over the target on a map 4 lights meet).
        src = int(np.count_nonzero(np.asarray(lights.meta.get("source_group", ()), dtype=np.int64) >= 0))
        if want < n:
            want = max(want, min(src + 1, n))
        if e > self.goal:
            self._over[n] = (e, self._frame)
        else:
            self._over.pop(n, None)
        self.wanted = min(max(want, self.n_min), self.n_max)
        nxt = _towards(n, want, max(self.max_step, math.ceil(self.max_rate * n)), self.n_min, self.n_max,
                       TARGET_BAND)
        if nxt != n:
            self._decided = e
        return nxt


def budget_step(n, fit, room, max_step, n_min, shrink_to=None, max_shrink=None):
    """Next count from the largest count whose predicted cost fits the budget (``fit``) and the
    largest that fits it with the hysteresis margin (``room``): over budget (fit < n) shrink at
    once, towards ``shrink_to`` (default fit) by at most ``max_shrink`` (default max_step); under
    it grow only past the margin, by at most max_step; in between hold (no oscillation)."""
    if fit < n:
        target = fit if shrink_to is None else min(shrink_to, fit)
        return max(n - (max_step if max_shrink is None else max_shrink), target, n_min)
    room = max(room, n_min)
    return min(n + max_step, room) if room > n else n


class TimeBudget:
    """Largest N whose frame time (EWMA of measured seconds, cost ∝ N: the assignment visits
    every pixel for every light) fits ``budget_s``."""

    def __init__(self, budget_s, n_min=4, n_max=256, max_step=4, smoothing=0.25):
        if not budget_s > 0:
            raise ValueError(f"time budget must be positive seconds, got {budget_s!r}")
        self.budget_s, self.n_min, self.n_max = float(budget_s), int(n_min), int(n_max)
        self.max_step, self.smoothing = int(max_step), float(smoothing)
        self.per_light_s = None

    def next_n(self, n, seconds):
        per = float(seconds) / max(int(n), 1)
        self.per_light_s = per if self.per_light_s is None else (
            (1 - self.smoothing) * self.per_light_s + self.smoothing * per)
        want = min(max(math.floor(self.budget_s / self.per_light_s), self.n_min), self.n_max)
        # Over budget: shrink at once; under it: grow only past the hysteresis band.
        return budget_step(n, want, math.floor(want / HYSTERESIS), self.max_step, self.n_min)


class FrameBudget:
    """Largest light count n whose predicted frame time fits ``budget_s`` (e.g. 1 / target fps
    of the preview), from measured (n, k, seconds) of past frames, k = shadow maps drawn.

    Cost model t ≈ a + b·n + c·k, fitted by weighted least squares. Why a fit and not
    TimeBudget's EWMA of t/n: a frame has a fixed part (tables, uploads, passes, the wait for
    the GPU) that t/n charges to the lights, so after a cut the proportional model predicts
    too low a time (several over-budget frames follow) and, settled, too high a gain from
    growing (it never grows into the room it has); the fit learns the intercept.
    Data: one point per distinct count drawn (its frame time smoothed by ``smoothing`` when
    revisited), weighted ``forget``^(frames since it was drawn): the controller rarely varies
    n, so points of earlier counts must outlive many frames to keep a and b apart.
    A small ridge (``ridge`` × the data's weight) pulls a and c to 0 with b free: with one
    distinct n the fit is exactly the proportional model t = (t/n)·n (safe: it under-predicts
    nothing when growing), and it becomes affine as n moves. Negative a or c are refitted as
    0; b ≤ 0 falls back to the newest frame's t/n. k(n) = min(n, shadow_cap): the shadow maps
    belong to the first lights, so cutting the count also cuts them.
    Changes and spikes (a shared machine): a frame at an already drawn n more than the
    hysteresis margin off its point means the cost changed, so the other points are dropped;
    a frame over ``spike`` × its prediction is held back (n kept) until the next frame
    confirms it, so one stalled frame does not cut the lights.

    Decision (budget_step): over budget (prediction at the current n above budget_s) go at
    once to the count that fits budget_s / HYSTERESIS (≤ ``max_shrink`` lights per frame,
    default unlimited: an over-budget preview frame is a visible stall); under it grow by at
    most ``max_step`` up to that count; in between hold. Settled, the prediction sits in
    [budget/HYSTERESIS, budget]: 25 % headroom for noise, no oscillation.
    """

    def __init__(self, budget_s, n_min=4, n_max=4096, max_step=8, max_shrink=None,
                 shadow_cap=0, forget=0.95, smoothing=0.5, ridge=1e-3, spike=2.0):
        if not budget_s > 0:
            raise ValueError(f"frame budget must be positive seconds, got {budget_s!r}")
        if not 0 < forget <= 1:
            raise ValueError(f"forgetting factor must be in (0, 1], got {forget!r}")
        self.budget_s, self.n_min, self.n_max = float(budget_s), int(n_min), int(n_max)
        self.max_step, self.max_shrink = int(max_step), max_shrink
        self.shadow_cap, self.forget, self.smoothing = int(shadow_cap), float(forget), float(smoothing)
        self.ridge, self.spike = float(ridge), float(spike)
        self._points = {}      # n → [seconds, k, frame last drawn]
        self._frame = 0
        self._held = None      # a spike waiting for confirmation: (n, k, seconds)
        self._last = None      # (n, seconds) of the newest accepted frame
        self.coef = None       # (a s, b s/light, c s/shadow map) of the current fit

    def shadows(self, n):
        return np.minimum(np.asarray(n), self.shadow_cap)

    def observe(self, n, k, seconds):
        """Add one measured frame (n lights, k shadow maps, seconds); False when it was held
        back as a possible spike."""
        n, k, t = max(int(n), 1), int(k), float(seconds)
        self._frame += 1
        if self.coef is not None and t > self.spike * float(self.predict(n)):
            if self._held is None:
                self._held = (n, k, t)
                return False
            self._points.clear()        # confirmed: the cost went up
            hn, hk, ht = self._held
            self._points[hn] = [ht, hk, self._frame - 1]
        self._held = None
        p = self._points.get(n)
        if p is not None and abs(t - p[0]) > (HYSTERESIS - 1.0) * p[0]:
            self._points = {}           # the same count, another cost: start again from here
            p = None
        if p is None:
            self._points[n] = [t, k, self._frame]
        else:
            p[0] += self.smoothing * (t - p[0])
            p[1], p[2] = k, self._frame
        self._last = (n, t)
        self.coef = self._fit()
        return True

    def _fit(self):
        scale = float(max(self.n_max, 1))     # features n/scale, k/scale: a well-scaled system
        rows = np.array([[1.0, m / scale, pk / scale, pt, self.forget ** (self._frame - f)]
                         for m, (pt, pk, f) in self._points.items()])
        x, t, w = rows[:, :3], rows[:, 3], rows[:, 4]
        free = [0, 1, 2]
        for _ in range(3):
            xf = x[:, free]
            a = (xf * w[:, None]).T @ xf
            pen = [j for j, i in enumerate(free) if i != 1]
            a[pen, pen] += self.ridge * w.sum()
            try:
                th = np.linalg.solve(a, (xf * w[:, None]).T @ t)
            except np.linalg.LinAlgError:
                break
            coef = np.zeros(3)
            coef[free] = th
            neg = [i for i in free if i != 1 and coef[i] < 0]
            if not neg:
                if coef[1] > 0:
                    return np.array([coef[0], coef[1] / scale, coef[2] / scale])
                break
            free = [i for i in free if i not in neg]
        n, t = self._last
        return np.array([0.0, t / n, 0.0])

    def predict(self, n):
        """Predicted seconds of a frame drawing n lights (and their k(n) shadow maps)."""
        a, b, c = self.coef
        return a + b * np.asarray(n) + c * self.shadows(n)

    def largest_fitting(self, budget_s, n_max=None):
        """Largest n in [n_min, n_max] whose prediction fits budget_s (n_min when none does)."""
        hi = self.n_max if n_max is None else min(int(n_max), self.n_max)
        ns = np.arange(self.n_min, max(hi, self.n_min) + 1)
        ok = np.flatnonzero(self.predict(ns) <= budget_s)
        return int(ns[ok[-1]]) if ok.size else self.n_min

    def next_n(self, n, seconds, k=None, n_max=None):
        """Count for the next frame after a frame of n lights (k shadow maps, default k(n))
        measured at ``seconds``; n_max caps growth (e.g. the lights there are)."""
        n = int(n)
        if not self.observe(n, self.shadows(n) if k is None else k, seconds):
            return n
        fit = self.largest_fitting(self.budget_s, n_max)
        room = self.largest_fitting(self.budget_s / HYSTERESIS, n_max)
        if self.predict(n) <= self.budget_s:
            fit = max(fit, n)     # n itself fits (the search stops at n_max)
        return budget_step(n, fit, room, self.max_step, self.n_min, shrink_to=room,
                           max_shrink=self.max_shrink if self.max_shrink is not None else n)
