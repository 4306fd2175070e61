"""The error-targeted light count against the truth: the exact disk-shadow metric of the rig on
the map, and the smallest N that actually meets the target (found by search with that metric).

Truth of a light set: metrics.shadow_disk_error against shadow_exact_fine (the metric's 64 × 64
plane points, each light the Sun it becomes, 64 directions per cone). The count's own estimate
(core/temporal/render_error) is a cheaper version of the same measure; this module is the judge.
"""
import math

import numpy as np

from vem_lights.core.temporal.temporal_sampler import TemporalSampler

from .metrics import shadow_disk


def settled(rgb, n, steps=None, **kw):
    """The rig the pipeline draws at a fixed n on a still map, once its filter has filled."""
    tp = TemporalSampler.from_options(int(n), **kw)
    steps = int(math.ceil(tp.delay_frames)) + 3 if steps is None else steps
    for _ in range(steps):
        out = tp.step(rgb)
    return out


def true_error(lights, exact):
    return shadow_disk.shadow_disk_error(lights, exact=exact)


def oracle_n(rgb, target, exact, lo=4, hi=256, **kw):
    """(n, {n: error}) the smallest n in [lo, hi] whose settled rig meets ``target`` by the
    exact metric: bisection for the first n meeting it (the error falls with n; the table of
    every n tried is returned so a caller can check that), hi when none does."""
    seen = {}

    def err(n):
        if n not in seen:
            seen[n] = true_error(settled(rgb, n, **kw), exact)
        return seen[n]
    if err(hi) > target:
        return hi, seen
    if err(lo) <= target:
        return lo, seen
    a, b = lo, hi                 # err(a) > target ≥ err(b)
    while b - a > 1:
        m = (a + b) // 2
        if err(m) <= target:
            b = m
        else:
            a = m
    return b, seen


def auto_run(frames, target, n_range=(4, 256), **kw):
    """Outputs of TemporalSampler.from_options('auto') stepped over ``frames`` (a list of maps)."""
    tp = TemporalSampler.from_options("auto", auto_target=target, n_range=n_range, **kw)
    return [tp.step(m) for m in frames], tp


def exact_field(rgb):
    return shadow_disk.shadow_exact_fine(rgb)


def check_still(rgb, target, frames=40, n_range=(4, 256)):
    """Auto count on a still map: the chosen n, the estimate, the true error at it, the oracle n.
    The chosen n is the count of the last output once the count has held for the filter's length."""
    outs, tp = auto_run([rgb] * frames, target, n_range)
    last = outs[-1]
    exact = exact_field(rgb)
    n_or, table = oracle_n(rgb, target, exact, *n_range)
    return {"chosen": int(last.meta["n"]), "held": bool(last.meta["n_next"] == last.meta["n"]),
            "estimate": float(last.meta["raw"].meta["render_error"]), "true": true_error(last, exact),
            "oracle": int(n_or), "oracle_table": {int(k): float(v) for k, v in sorted(table.items())},
            "sources": int(last.meta["raw"].meta.get("sources", 0)),
            "trace": [int(o.meta["n"]) for o in outs]}


def check_sequence(frames, target, every=8, n_range=(4, 256)):
    """Auto count over a sequence: at every ``every``-th output (delay compensated: output t
    shows frame t − d) the chosen n, the true error of the output against that frame, and the
    oracle n of that frame alone."""
    outs, tp = auto_run(frames, target, n_range)
    d = int(round(tp.delay_frames))
    rows = []
    for t in range(d + 16, len(outs), every):
        rgb = frames[t - d]
        exact = exact_field(rgb)
        n_or, _ = oracle_n(rgb, target, exact, *n_range)
        rows.append({"frame": t - d, "chosen": int(outs[t].meta["n"]), "true": true_error(outs[t], exact),
                     "estimate": float(outs[t].meta["raw"].meta["render_error"]), "oracle": int(n_or)})
    return rows, [int(o.meta["n"]) for o in outs]
