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
largest_step         the largest angular step (degrees) of any id between two consecutive steps; an
                     id present in one step and missing from the other counts as a step to zero
                     power, reported as 180° (a light that blinks is not a light that holds still).
blinks               per id: a power drop by more than half that comes back within three steps
                     while the map's energy around the light stays within 10 % (stepped lights
                     that blink, in the sense of a light switching off and on again).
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


def largest_step(stream, missing_deg=180.0, edge_fraction=0.25, within=3):
    """(degrees, id, step): the largest angle any id moves between two consecutive steps. An
    id in one step and not the other stepped to (or from) zero power: it scores
    ``missing_deg`` when its power on the side it is present is more than ``edge_fraction`` of
    its peak over the stream (a light fading in or out over four or more steps starts or ends
    below that; one that blinks or switches does not). An appearance fewer than ``within``
    steps before the stream's end, where its peak is not yet known, is not scored."""
    ids, p = power_series(stream)
    col = {int(i): k for k, i in enumerate(ids)}
    best = (0.0, -1, -1)
    for t in range(1, len(stream)):
        a, b = stream[t - 1], stream[t]
        common, ia, ib = np.intersect1d(a.ids, b.ids, return_indices=True)
        if len(common):
            ang = angle_deg(a.directions[ia], b.directions[ib])
            k = int(np.argmax(ang))
            if ang[k] > best[0]:
                best = (float(ang[k]), int(common[k]), t)
        if missing_deg <= best[0]:
            continue
        gone = a.ids[~np.isin(a.ids, b.ids)]
        born = b.ids[~np.isin(b.ids, a.ids)]
        for i in gone.tolist():
            k = col[i]
            if p[t - 1, k] > edge_fraction * p[:, k].max():
                best = (float(missing_deg), int(i), t)
                break
        for i in born.tolist():
            k = col[i]
            if t + within >= len(stream):
                continue
            if p[t, k] > edge_fraction * p[:, k].max():
                best = (float(missing_deg), int(i), t)
                break
    return best


def power_series(stream):
    """(ids (K,), power (T, K)): luminance power of every id that ever appears, 0 where absent."""
    ids = np.unique(np.concatenate([s.ids for s in stream])) if stream else np.zeros(0, np.int64)
    p = np.zeros((len(stream), len(ids)))
    for t, s in enumerate(stream):
        p[t, np.searchsorted(ids, s.ids)] = s.strength
    return ids, p


def map_energy_around(frame, directions, radius_rad, layout="latlong"):
    """(K,) luminous irradiance (W/m²) of the map's pixels within radius_rad of each direction."""
    from vem_lights.core.envmap import pixel_directions, pixel_solid_angles
    h, w = frame.shape[:2]
    e = (frame.astype(np.float64) @ LUMINANCE_REC709) * pixel_solid_angles(layout, w, h)[:, None]
    pix = pixel_directions(layout, w, h).reshape(-1, 3)
    near = pix @ np.asarray(directions).T >= np.cos(radius_rad)
    return e.ravel() @ near


def blinks(stream, frames, delay=0, radius_rad=None, layout="latlong", drop=0.5, within=3, steady=0.10):
    """Blink events [(id, step, power before, lowest power)]: an id's power falls below
    ``drop`` × its power in the step before, and returns above it within ``within`` steps,
    while the energy of the map (frames aligned with the delay) within radius_rad of the light
    (default half the spacing of the step's lights) stays within ``steady`` of its value at
    the step before the drop."""
    d = int(round(delay))
    ids, p = power_series(stream)
    col = {int(i): k for k, i in enumerate(ids)}
    events = []
    for t in range(1, len(stream)):
        if not (0 <= t - 1 - d and t - d < len(frames)):
            continue
        prev = stream[t - 1]
        for j, i in enumerate(prev.ids):
            k = col[int(i)]
            p0 = p[t - 1, k]
            if p0 <= 0 or p[t, k] >= drop * p0:
                continue
            back = [u for u in range(t + 1, min(t + within + 1, len(stream))) if p[u, k] >= drop * p0]
            if not back:
                continue
            r = radius_rad if radius_rad is not None else 0.5 * np.sqrt(4 * np.pi / max(len(prev), 1))
            dirs = prev.directions[j][None]
            e0 = map_energy_around(frames[t - 1 - d], dirs, r, layout)[0]
            es = [map_energy_around(frames[u - d], dirs, r, layout)[0] for u in range(t, back[0] + 1)
                  if u - d < len(frames)]
            if e0 > 0 and all(abs(e - e0) <= steady * e0 for e in es):
                events.append((int(i), t, float(p0), float(p[t:back[0], k].min())))
    return events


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
