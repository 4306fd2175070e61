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

SETTLE_FRAMES = 16


def settled(rgb, n, steps=None, max_steps=64, **kw):
    """The rig the pipeline draws at a fixed n on a still map once its filter has filled, the
    cells have tracked away from their cold start (they relax one step a frame, and the output
    shows the partition of the frame ``delay`` back) and nothing fades any more (a source the
    tracker confirms a few frames in fades in over the filter's length): ``steps`` frames if
    given, else at least delay + SETTLE_FRAMES and until nothing fades (at most ``max_steps``).
    Measured on courtyard at N = 16: 3.45 % at frame 6, 4.06 % at 11, 4.067 % from 20 on."""
    tp = TemporalSampler.from_options(int(n), **kw)
    least = int(math.ceil(tp.delay_frames)) + SETTLE_FRAMES
    for t in range(steps if steps is not None else max_steps):
        out = tp.step(rgb)
        if steps is None and t + 1 >= least and not out.meta["raw"].meta.get("fading_sets", 0):
            break
    return out


def true_error(lights, exact):
    return shadow_disk.shadow_disk_error(lights, exact=exact)


def oracle_n(rgb, target, exact, lo=4, hi=256, **kw):
    """(n, {n: error}) the smallest n in [lo, hi] whose settled rig meets ``target`` by the
    exact metric, found by a full scan upward from lo (hi when none does). A bisection is not
    safe: the settled error is not monotonic in n, since the sources' lights are a function of n
    (a quarter of n, one light below n = 8, two below 12, three below 16: a disc sun drawn by one
    uniform cone meets it far better than by two or three), so the error can be under the target
    at n = 4 and over it at n = 12. The table of every n tried is returned."""
    seen = {}
    for n in range(int(lo), int(hi) + 1):
        seen[n] = true_error(settled(rgb, n, **kw), exact)
        if seen[n] <= target:
            return n, seen
    return int(hi), seen


def bisection_n(table, target, lo, hi, err):
    """The n a bisection for the first n meeting ``target`` would report (it assumes the error
    falls with n), reading ``table`` and calling err(n) for counts it lacks: for comparing
    with oracle_n's scan."""
    def e(n):
        if n not in table:
            table[n] = err(n)
        return table[n]
    if e(hi) > target:
        return hi
    if e(lo) <= target:
        return lo
    a, b = lo, hi
    while b - a > 1:
        m = (a + b) // 2
        if e(m) <= target:
            b = m
        else:
            a = m
    return b


def auto_run(frames, target, n_range=(4, 256), **kw):
    """Outputs of TemporalSampler.from_options('auto') stepped over ``frames`` (a list of maps)."""
    tp = TemporalSampler.from_options("auto", auto_target=target, n_range=n_range, **kw)
    return [tp.step(m) for m in frames], tp


def exact_field(rgb):
    return shadow_disk.shadow_exact_fine(rgb)


def check_still(rgb, target, frames=80, n_range=(4, 256)):
    """Auto count on a still map (``frames``: 3.2 s at 25 fps; the count changes at most once per
    cross-fade): the chosen n, the estimate and the true error of the raw lights it measured
    (the estimate's own accuracy), the true error of what it draws, the oracle n (full scan)
    and the n a bisection would report. The chosen n is the count of the last output; ``held``
    says it no longer moves."""
    outs, tp = auto_run([rgb] * frames, target, n_range)
    last = outs[-1]
    exact = exact_field(rgb)
    n_or, table = oracle_n(rgb, target, exact, *n_range)
    n_bis = bisection_n(table, target, n_range[0], n_range[1],
                        lambda n: true_error(settled(rgb, n), exact))
    return {"chosen": int(last.meta["n"]), "held": bool(last.meta["n_next"] == last.meta["n"]),
            "estimate": float(last.meta["raw"].meta["render_error"]), "true": true_error(last, exact),
            "true_raw": true_error(last.meta["raw"], exact),
            "oracle": int(n_or), "bisection": int(n_bis),
            "oracle_table": {int(k): float(v) for k, v in sorted(table.items())},
            "sources": int(last.meta["raw"].meta.get("sources", 0)),
            "trace": [int(o.meta["n"]) for o in outs]}


def held_out_map(seed, base_maps):
    """(label, (H, W, 3) map) of a family the count was not developed on: a bundled map (from
    ``base_maps``, name → map) turned by a random rotation (any axis, up to 60°: its horizon
    tilts), its exposure scaled by 2^U(−3, 3), and with probability ½ a random disc sun
    (0.3–4° radius, 1–20× the map's own power, 5–80° above the horizon) added."""
    from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles
    from .sequences.map_ops import add_disc, rotate_general
    from .sequences.random_motion import rotation_axis_angle

    rng = np.random.default_rng(seed)
    names = sorted(base_maps)
    name = names[int(rng.integers(len(names)))]
    axis = rng.normal(size=3)
    deg = float(rng.uniform(10.0, 60.0))
    m = rotate_general(base_maps[name], rotation_axis_angle(axis / np.linalg.norm(axis), deg))
    m = (m * 2.0 ** rng.uniform(-3.0, 3.0)).astype(np.float32)
    label = f"{name} turned {deg:.0f}°"
    if rng.random() < 0.5:
        h, w = m.shape[:2]
        power = float(((m.astype(np.float64) @ LUMINANCE_REC709) * pixel_solid_angles("latlong", w, h)[:, None]).sum())
        el, az = np.radians(rng.uniform(5.0, 80.0)), rng.uniform(0.0, 2 * np.pi)
        d = (np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el))
        r, k = float(rng.uniform(0.3, 4.0)), float(rng.uniform(1.0, 20.0))
        m = add_disc(m, d, r, [k * power] * 3)
        label += f" + {r:.1f}° sun ×{k:.0f}"
    return label, m


def check_sequence(frames, target, every=8, n_range=(4, 256)):
    """Auto count over a sequence: at every ``every``-th output (delay compensated: output t
    shows frame t − d) the n that drew frame t − d, the true error of the output against that
    frame, the estimate the count saw there against the truth of the same raw lights, and the
    oracle n of that frame alone (full scan)."""
    outs, tp = auto_run(frames, target, n_range)
    d = int(round(tp.delay_frames))
    rows = []
    for t in range(d + 16, len(outs), every):
        rgb = frames[t - d]
        exact = exact_field(rgb)
        n_or, _ = oracle_n(rgb, target, exact, *n_range)
        # the estimate the count saw at frame t − d, against the truth of the same raw lights
        raw = outs[t - d].meta["raw"]
        rows.append({"frame": t - d, "chosen": int(outs[t - d].meta["n"]), "true": true_error(outs[t], exact),
                     "estimate": float(raw.meta["render_error"]), "true_raw": true_error(raw, exact),
                     "oracle": int(n_or)})
    return rows, [int(o.meta["n"]) for o in outs]


def estimate_calibration(seeds, base_maps, counts=2):
    """Rows (label, n, true, estimate) of the rendered-error estimate against the exact metric on
    held_out_map(seed) at ``counts`` seeded random n in [8, 128) each (settled fixed-n rigs)."""
    from vem_lights.core.temporal.render_error import RenderErrorEstimate

    est = RenderErrorEstimate()
    rows = []
    for sd in seeds:
        label, m = held_out_map(sd, base_maps)
        exact = exact_field(m)
        for n in np.random.default_rng(sd).integers(8, 128, counts):
            raw = settled(m, int(n)).meta["raw"]
            rows.append({"seed": int(sd), "map": label, "n": int(n), "true": true_error(raw, exact),
                         "estimate": float(est.estimate(m, raw))})
    return rows
