"""Hold a persistent step out of a linear-phase FIR window (what the filter bank's restart
does for a light that changed region, decided here from the samples themselves).

A linear-phase FIR of length L = 2d + 1 centred on frame c = t − d sees d frames after c.
A step of the light (an exposure change, a lamp or sun going out) inside that window is
smoothed over L frames and leaks into the frames before it (measured: a sun setting behind
a hard horizon, its source's total through the FIR: 7 % irradiance error on the frames before
it set; an exposure step ×2: 11 % flicker against 0.9 % for lights scaled with the map).
Flicker is removed by the same filter because it does *not* persist: the samples alternate.

``held(x, centre)``: x (L, C), slot 0 the newest; walking out from the centre slot, the first
persistent step — a jump of at least STEP of the larger level, with the PERSIST samples
beyond it (there must be as many) on the far side by at least half the jump and every sample
between the centre and it within half the jump of the centre side — is held: the samples beyond it take the value next to the edge
on the centre's side. The decision reads the samples' luminance-like first column sum.
"""
import numpy as np

STEP = 0.2
PERSIST = 3       # samples beyond an edge, at least: flicker repeats a level twice at most


def _level(x):
    return np.asarray(x, float).sum(axis=1)


def held(x, centre, valid=None):
    """A copy of x with persistent steps on either side of slot ``centre`` held (module doc).
    ``valid``: slots 0 … valid−1 are real samples, the rest priming (a constant history is no
    evidence of a step)."""
    x = np.array(x, float)
    v = _level(x)
    L = len(v) if valid is None else min(int(valid), len(v))
    for direction in (-1, 1):           # towards the newest (slot 0), towards the oldest
        k = centre
        while 0 <= k + direction < L:
            nxt = k + direction
            jump = v[nxt] - v[k]
            big = abs(jump) >= STEP * max(abs(v[nxt]), abs(v[k]), 1e-300)
            if big:
                beyond = v[nxt:min(nxt + PERSIST, L)] if direction > 0 else v[max(nxt - PERSIST + 1, 0):nxt + 1]
                between = v[centre:k + 1] if direction > 0 else v[k:centre + 1]
                far = len(beyond) >= PERSIST and np.all(np.sign(jump) * (beyond - v[k]) >= 0.5 * abs(jump))
                near = np.all(np.abs(between - v[k]) <= 0.5 * abs(jump))
                if far and near:
                    if direction > 0:
                        x[nxt:] = x[k]
                    else:
                        x[: nxt + 1] = x[k]
                    break
            k = nxt
    return x
