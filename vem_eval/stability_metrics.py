"""Temporal stability of a light stream against its map sequence.

All take a list of Lights (one per step) and, where needed, per-frame exact fields; a filtered
stream lags its input by ``delay`` frames (meta['delay_frames'], rounded), so step t is
compared with frame t − delay (delay compensation).

irradiance_flicker   RMS over normals and frames of (ΔE_lights − ΔE_exact) / mean E_exact, where
                     Δ is the frame-to-frame change of the luminance irradiance on each normal.
                     Lights that turn rigidly with the map score near zero.
light_set_motion     power-weighted earth mover's distance (degrees) between consecutive light
                     sets, and the same distance for the set turned rigidly with the map (the
                     map's own motion); their ratio is 1 for lights that move with the map.
largest_step         the largest angular step (degrees) of any id present in two consecutive steps.
power_flicker_db     attenuation (dB) of the frame-to-frame fluctuation of total power.

The transport solve (exact, by linear programming) imports scipy: benchmark time only.
"""
import numpy as np

from vem_lights.core.envmap import LUMINANCE_REC709
from .metrics.irradiance import irradiance_lights


def _lum(e):
    return np.asarray(e) @ LUMINANCE_REC709


def _aligned(stream, exact, delay):
    """Pairs (step index, frame index) with the lag removed."""
    d = int(round(delay))
    return [(t, t - d) for t in range(len(stream)) if 0 <= t - d < len(exact)]


def irradiance_flicker(stream, exact_irradiance, normals, delay=0):
    """stream: list of Lights; exact_irradiance: list of (M, 3) exact fields per frame on the
    same (M, 3) normals. Returns the relative RMS excess flicker (fraction, 0.01 = 1 %)."""
    pairs = _aligned(stream, exact_irradiance, delay)
    el = np.array([_lum(irradiance_lights(stream[t], normals)) for t, _ in pairs])
    ex = np.array([_lum(exact_irradiance[f]) for _, f in pairs])
    if len(pairs) < 2:
        raise ValueError("irradiance flicker needs at least two aligned frames")
    excess = np.diff(el, axis=0) - np.diff(ex, axis=0)
    return float(np.sqrt(np.mean(excess ** 2)) / np.mean(ex))


def angle_deg(a, b):
    """Angle between unit vectors, degrees, via atan2(|a × b|, a · b): accurate near 0 and 180°
    where arccos of the dot product loses half its digits."""
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))


def emd_directions(d_a, w_a, d_b, w_b):
    """Earth mover's distance (degrees) between two weighted direction sets, weights normalised
    to unit mass each, ground distance = great-circle angle. Exact (scipy linprog, HiGHS)."""
    from scipy.optimize import linprog
    from scipy.sparse import coo_matrix, vstack

    w_a = np.asarray(w_a, float)
    w_b = np.asarray(w_b, float)
    if w_a.sum() <= 0 or w_b.sum() <= 0:
        return 0.0
    keep_a, keep_b = w_a > 0, w_b > 0
    d_a, w_a = np.asarray(d_a)[keep_a], w_a[keep_a] / w_a[keep_a].sum()
    d_b, w_b = np.asarray(d_b)[keep_b], w_b[keep_b] / w_b[keep_b].sum()
    na, nb = len(w_a), len(w_b)
    cost = angle_deg(d_a[:, None, :], d_b[None, :, :])
    rows = np.repeat(np.arange(na), nb)
    cols = np.arange(na * nb)
    a_rows = coo_matrix((np.ones(na * nb), (rows, cols)), shape=(na, na * nb))
    b_rows = coo_matrix((np.ones(na * nb), (np.tile(np.arange(nb), na), cols)), shape=(nb, na * nb))
    res = linprog(cost.ravel(), A_eq=vstack([a_rows, b_rows]).tocsr(),
                  b_eq=np.concatenate([w_a, w_b]), bounds=(0, None), method="highs")
    if not res.success:
        raise RuntimeError(f"transport solve failed: {res.message}")
    return float(res.fun)


def light_set_motion(stream, rotation, delay=0):
    """(motion (T−1,), rigid (T−1,)) in degrees: EMD between consecutive light sets, and EMD
    between a set and the same set turned by the map's own rotation R_{f+1} R_fᵀ."""
    pairs = _aligned(stream, rotation, delay)
    motion, rigid = [], []
    for (t0, f0), (t1, f1) in zip(pairs[:-1], pairs[1:]):
        a, b = stream[t0], stream[t1]
        wa, wb = a.strength, b.strength
        motion.append(emd_directions(a.directions, wa, b.directions, wb))
        rel = rotation[f1] @ rotation[f0].T
        rigid.append(emd_directions(a.directions, wa, a.directions @ rel.T, wa))
    return np.array(motion), np.array(rigid)


def largest_step(stream):
    """(degrees, id, step): the largest angle any id moves between two consecutive steps."""
    best = (0.0, -1, -1)
    for t in range(1, len(stream)):
        a, b = stream[t - 1], stream[t]
        common, ia, ib = np.intersect1d(a.ids, b.ids, return_indices=True)
        if len(common) == 0:
            continue
        ang = angle_deg(a.directions[ia], b.directions[ib])
        k = int(np.argmax(ang))
        if ang[k] > best[0]:
            best = (float(ang[k]), int(common[k]), t)
    return best


def power_flicker_db(input_power, output_power, delay=0, skip=0):
    """Attenuation (dB) of the frame-to-frame fluctuation: 20 log10(RMS(x − mean x) / RMS(y − mean y))
    over the delay-aligned frames after ``skip`` warm-up frames."""
    d = int(round(delay))
    x = np.asarray(input_power, float)
    y = np.asarray(output_power, float)
    x = x[skip: len(y) - d] if d else x[skip: len(y)]
    y = y[skip + d:]
    n = min(len(x), len(y))
    rx, ry = np.std(x[:n]), np.std(y[:n])
    if ry == 0:
        return float("inf")
    return float(20 * np.log10(rx / ry))
