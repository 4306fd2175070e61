"""Temporal figures of the main job: irradiance flicker (stability_metrics.irradiance_flicker,
256 Fibonacci normals, against the steady light) of a light stream, per step and in total.

Per step t (after the stream's delay d is removed, so step t describes frame f = t − d):
    excess_t = sqrt(mean over normals of (ΔE_lights − ΔE_exact)²) / mean E_exact
with Δ the change from the previous frame of the luminance irradiance on each normal and the
mean over all normals and frames; the RMS of excess_t over steps is exactly the sequence's
irradiance_flicker figure.
"""
import numpy as np

from vem_lights.core.envmap import LUMINANCE_REC709

from .. import stability_metrics as sm
from ..metrics.irradiance import irradiance_exact, irradiance_lights
from ..metrics.normals import fibonacci_sphere


def steady_exact(seq, normals):
    """(T, M, 3) exact irradiance of each frame's steady light (the capture without its gain)."""
    scale = seq.steady_scale()
    return [irradiance_exact(m, normals, subdivide=1) * s for m, s in zip(seq.maps, scale)]


def excess_per_step(stream, exact, normals, delay):
    """(frames (K,), excess (K,)) of a stream against per-frame exact fields (module docstring):
    the frame index f each value ends at, and excess_t (fraction)."""
    d = int(round(delay))
    pairs = [(t, t - d) for t in range(len(stream)) if 0 <= t - d < len(exact)]
    el = np.array([irradiance_lights(stream[t], normals) @ LUMINANCE_REC709 for t, _ in pairs])
    ex = np.array([exact[f] @ LUMINANCE_REC709 for _, f in pairs])
    excess = np.diff(el, axis=0) - np.diff(ex, axis=0)
    return np.array([f for _, f in pairs[1:]]), np.sqrt(np.mean(excess ** 2, axis=1)) / np.mean(ex)


def score(streams, seq, normals=None):
    """{name: {'flicker_pct', 'frames', 'excess_pct', 'capture_flicker_pct', 'capture_excess_pct',
    'mean_irradiance' (per frame f, W/m² over the normals, luminance), 'delay'}} for streams
    {name: (list of Lights, delay)}: the flicker against the steady light (what a viewer sees
    against the room as it is) and against the capture (what the lights add beyond the map's own
    change, the flicker included). A stream named 'floor' is the steady floor; against the capture
    its lights carry each frame's gain. Plus 'truth': the steady and the captured light's mean
    irradiance per frame."""
    from vem_lights.core.lights import Lights

    nrm = fibonacci_sphere(256) if normals is None else normals
    exact = steady_exact(seq, nrm)
    scale = seq.steady_scale()
    capture = [e / s for e, s in zip(exact, scale)]
    out = {}
    for name, (stream, delay) in streams.items():
        frames, ex = excess_per_step(stream, exact, nrm, delay)
        cap_stream = stream
        if name == "floor":
            cap_stream = [Lights(l.ids, l.directions, l.rgb / s, l.solid_angle) for l, s in zip(stream, scale)]
        cframes, cex = excess_per_step(cap_stream, capture, nrm, delay)
        d = int(round(delay))
        mean_e = [float(np.mean(irradiance_lights(stream[f + d], nrm) @ LUMINANCE_REC709))
                  if f + d < len(stream) else None for f in range(len(seq))]
        out[name] = {"flicker_pct": 100 * sm.irradiance_flicker(stream, exact, nrm, delay),
                     "frames": frames.tolist(), "excess_pct": (100 * ex).tolist(), "delay": float(delay),
                     "capture_flicker_pct": 100 * sm.irradiance_flicker(cap_stream, capture, nrm, delay),
                     "capture_excess_pct": (100 * cex).tolist(), "mean_irradiance": mean_e}
    out["truth"] = {"steady": [float(np.mean(e @ LUMINANCE_REC709)) for e in exact],
                    "capture": [float(np.mean(e @ LUMINANCE_REC709)) for e in capture]}
    return out
