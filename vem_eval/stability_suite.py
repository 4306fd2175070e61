"""The randomized stability suite: seeded sequences (sequences/random_motion.py) over the
bundled HDRIs, each scored against its floor computed in the same run.

Floor: lights that a perfect temporal method could not beat on that sequence — the frame-0
lights of the same estimator (a fresh, unfiltered pipeline: its static answer) turned rigidly
with the map (R_t R_0ᵀ) and scaled by the exposure gain; where the scene itself changes, the
static lights of the unchanging part plus the changing light as the truth knows it (the sun
of a sunset, the lamp switched on and off, as one light each).

Bounds (``BOUNDS``) per run:
  flicker      irradiance flicker ≤ 1.5 × the floor's
  motion       light-set motion ≤ 1.1 × the map's own (EMD of the set turned rigidly); only
               where the map turns. Where N changes (n_change), ≤ 1.1 × (the map's own + the
               transport the change itself needs), see change_transport
  blinks       no blink (stability_metrics.blinks: a light's power halves and comes back within
               three frames while the map's energy around it stays within 10 %)
  shadow       per-frame shadow error ≤ 1.1 × the static error of the same estimator at that N
               (a fresh unfiltered pipeline on the frame the output describes), every
               ``shadow_every``-th frame
"""
import numpy as np

from vem_lights.core.lights import Lights
from vem_lights.core.temporal.temporal_sampler import TemporalSampler
from .metrics.irradiance import irradiance_exact
from .metrics.normals import fibonacci_sphere
from .metrics.shadow import ShadowScene, shadow_error, shadow_exact
from .sequences.random_motion import KINDS, random_sequence
from . import stability_metrics as sm

BOUNDS = {"flicker": 1.5, "motion": 1.1, "blinks": 0, "shadow": 1.1}
ROTATING = ("pan", "shake", "exposure", "noise", "n_change")


def _turned(lights, r, gain=1.0):
    return Lights(lights.ids, lights.directions @ r.T, lights.rgb * gain, lights.solid_angle)


def _with(lights, d, p, lid=-7):
    if p <= 0:
        return lights
    return Lights(np.append(lights.ids, lid), np.vstack([lights.directions, d]),
                  np.vstack([lights.rgb, np.full(3, p)]), np.append(lights.solid_angle, 0.0))


def static_lights(frame, n, **kw):
    """The estimator's answer on one frame alone (fresh pipeline, no filter)."""
    return TemporalSampler.from_options(int(n), filter=None, **kw).step(frame)


def floor_stream(seq, n, **kw):
    """The floor's lights per frame (module docstring)."""
    kind, tr = seq.truth["kind"], seq.truth
    rel = [r @ seq.rotation[0].T for r in seq.rotation]
    g = np.asarray(tr["gain"], float)
    if kind == "sunset":
        sky = static_lights(tr["sky"], n - 1, **kw)
        return [_with(sky, d, p) for d, p in zip(tr["sun_direction"], tr["sun_irradiance"])]
    base = static_lights(seq.frames[0], n, **kw)
    out = [_turned(base, r, gi / g[0]) for r, gi in zip(rel, g)]
    if kind == "switch":
        # The lamp was added to the unturned map at lamp_direction: in frame t it is at R_t d.
        out = [_with(o, r @ tr["lamp_direction"], tr["lamp_irradiance"] if on else 0.0)
               for o, r, on in zip(out, seq.rotation, tr["on"])]
    return out


def change_transport(seq, ns, scored, fade, **kw):
    """(transport °, per change): what an N change itself must move, counted over the scored
    frame pairs. Why the plain motion bound cannot hold there: the lights before a change are
    a good N₁-set and those after it a good N₂-set, and by the triangle inequality any stream of
    sets between them moves at least EMD(A, B) minus the map's own turn meanwhile (the turn
    moves no point further than its angle). A, B: the same estimator's static answers at N₁
    and N₂ on the frame of the change, their EMD T. Spread over ``fade`` frames (no switching,
    only fading) a cross-fade of power moves T/fade a frame (W₁ is linear along a mixture),
    so a change at frame k adds T·min(scored − k, fade)/fade to what the scored pairs need."""
    out = []
    for k in np.flatnonzero(np.diff(ns)) + 1:
        if k >= scored:
            continue
        a = static_lights(seq.frames[k], int(ns[k - 1]), **kw)
        b = static_lights(seq.frames[k], int(ns[k]), **kw)
        t = sm.emd_directions(a.directions, a.strength, b.directions, b.strength)
        out.append(t * min(scored - k, fade) / fade)
    return float(sum(out)), out


def median_cut_motion(seq, ns):
    """Motion / map's own of median cut (Debevec 2005) run on every frame with the same N
    schedule: what a stateless method that re-splits the map each frame moves."""
    from .baselines.median_cut import light_probe_sampling_median_cut_Debevec2005 as median_cut
    st = [median_cut(f, int(k)) for f, k in zip(seq.frames, ns)]
    mo, rg = sm.light_set_motion(st, seq.rotation)
    return float(mo.sum() / rg.sum()) if rg.sum() > 1e-9 else None


def run_case(kind, name, seed, n=64, frames=32, shadow_every=4, pipeline=None, grid=24, **sequence):
    """Metrics of one seeded case for TemporalSampler.from_options(n, **pipeline): flicker and its floor,
    motion ratio, blinks, per-frame shadow error against the static error, and which bounds
    hold (``pass``). ``sequence``: keywords of random_sequence (axis, px_per_frame, …)."""
    pipeline = dict(pipeline or {})
    seq = random_sequence(kind, name, seed, frames=frames, n=n, **sequence)
    ns = np.asarray(seq.truth.get("n", np.full(len(seq), n)))
    nrm = fibonacci_sphere(256)
    ex = [irradiance_exact(f, nrm, subdivide=1) for f in seq.frames]
    p = TemporalSampler.from_options(int(ns[0]), **pipeline)
    st = [p.step(f, int(k)) for f, k in zip(seq.frames, ns)]
    d = int(round(p.delay_frames))
    est_kw = {k: v for k, v in pipeline.items() if k in ("estimator", "tracked_options", "layout")}
    fl = floor_stream(seq, int(ns[0]), **est_kw)
    h, w = seq.frames[0].shape[:2]
    res = {"kind": kind, "map": name, "seed": seed, "n": int(n), "size": f"{w}×{h}",
           "interpolation": seq.truth["interpolation"],
           "px_per_frame": float(seq.truth["px_per_frame"]), "delay": d,
           "flicker_pct": 100 * sm.irradiance_flicker(st, ex, nrm, d),
           "floor_flicker_pct": 100 * sm.irradiance_flicker(fl, ex, nrm, 0)}
    live = st[d:]
    res["largest_step_deg"] = sm.largest_step(live)[0]
    res["blinks"] = len(sm.blinks(st, seq.frames, d))
    if kind in ROTATING:
        mo, rg = sm.light_set_motion(live, seq.rotation[: len(live)])
        res["motion_ratio"] = float(mo.sum() / rg.sum()) if rg.sum() > 1e-9 else None
        res["map_motion_deg"] = float(rg.sum())
        if kind == "n_change":
            fade = getattr(p.tracker, "fade_frames", 1) if p.tracker else 1
            need, parts = change_transport(seq, ns, len(live), fade, **est_kw)
            res.update(change_transport_deg=need, plain_motion_ratio=res["motion_ratio"],
                       median_cut_motion_ratio=median_cut_motion(seq, ns))
            res["motion_ratio"] = float(mo.sum() / (rg.sum() + need)) if rg.sum() + need > 1e-9 else None
    else:
        res["motion_ratio"] = None
    scene = ShadowScene(grid=grid)
    errs, stat = [], []
    for t in range(d, len(st), shadow_every):
        f = t - d
        sx = shadow_exact(seq.frames[f], scene)
        errs.append(shadow_error(st[t], exact=sx, scene=scene))
        stat.append(shadow_error(static_lights(seq.frames[f], int(ns[f]), **est_kw), exact=sx, scene=scene))
    errs, stat = np.array(errs), np.array(stat)
    res.update(shadow_pct=100 * errs, static_shadow_pct=100 * stat,
               shadow_ratio_max=float(np.max(errs / np.maximum(stat, 1e-12))))
    res["pass"] = {
        "flicker": res["flicker_pct"] <= BOUNDS["flicker"] * res["floor_flicker_pct"],
        "motion": res["motion_ratio"] is None or res["motion_ratio"] <= BOUNDS["motion"],
        "blinks": res["blinks"] <= BOUNDS["blinks"],
        "shadow": res["shadow_ratio_max"] <= BOUNDS["shadow"]}
    return res


def describe(r):
    """One line per case, with its seed (to rerun a failure: run_case(kind, map, seed))."""
    bad = [k for k, v in r["pass"].items() if not v]
    mo = "–" if r["motion_ratio"] is None else f"{r['motion_ratio']:.3f}"
    return (f"{r['kind']:8s} {r['map']:9s} {r.get('size', '')} seed {r['seed']:>10d} {r['interpolation']:8s} "
            f"{r['px_per_frame']:.2f}px/f flicker {r['flicker_pct']:.4f}% (floor {r['floor_flicker_pct']:.4f}%) "
            f"motion {mo} step {r['largest_step_deg']:.2f}° blinks {r['blinks']} shadow/static "
            f"{r['shadow_ratio_max']:.3f} {'ok' if not bad else 'FAIL ' + ','.join(bad)}")


__all__ = ["BOUNDS", "KINDS", "run_case", "floor_stream", "describe"]
