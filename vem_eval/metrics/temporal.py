"""Stability metrics over a sequence of frames.

``irradiance_flicker``  excess frame-to-frame change of the lights' irradiance over the normals
                        beyond the exact change, after compensating a constant filter delay.
``emd_sphere``          earth mover's distance between two weighted direction sets (radians),
                        by log-domain Sinkhorn iterations (Cuturi 2013) with a small ε.
``light_set_motion``    EMD between consecutive light sets against the EMD of the maps' own motion.
``largest_tracked_step`` the largest angular step of a light tracked by id between frames.
``power_flicker_spectrum`` share of power fluctuation above a cut-off frequency (10 Hz).
"""
import numpy as np

from vem_lights.core.envmap import LUMINANCE_REC709


def irradiance_flicker(lights_seq, exact_seq, max_delay=8):
    """Excess flicker of irradiance fields (T, M, 3) W/m² (lights, exact; e.g. from
    metrics.irradiance_lights / irradiance_exact per frame).

    The delay k ∈ 0 … max_delay minimising Σ |E_l(t) − E_x(t − k)|² is found first (a causal
    temporal filter lags the map). Then flicker = sqrt(Σ_t |ΔE_l(t) − ΔE_x(t − k)|²) /
    sqrt(Σ_t |E_x(t)|²) · sqrt(T), i.e. the RMS excess per-frame change relative to the RMS exact
    irradiance. Returns (flicker, delay)."""
    el = np.asarray(lights_seq, dtype=np.float64)
    ex = np.asarray(exact_seq, dtype=np.float64)
    if el.shape != ex.shape or el.ndim < 2 or el.shape[0] < 3:
        raise ValueError(f"need two equal (T ≥ 3, …) sequences, got {el.shape} and {ex.shape}")
    t = el.shape[0]
    max_delay = int(min(max_delay, t - 3))
    fits = [np.mean((el[k:] - ex[:t - k]) ** 2) for k in range(max_delay + 1)]
    k = int(np.argmin(fits))
    dl = np.diff(el[k:], axis=0)
    dx = np.diff(ex[:t - k], axis=0)
    den = np.sqrt(np.mean(ex[:t - k] ** 2))
    if den == 0:
        return (0.0 if not np.any(dl) else float("inf")), k
    return float(np.sqrt(np.mean((dl - dx) ** 2)) / den), k


def emd_sphere(dirs_a, w_a, dirs_b, w_b, eps=0.01, iterations=500):
    """Earth mover's distance (radians of great-circle travel per unit weight) between weighted
    direction sets, weights normalised to sum 1 each. Entropic transport with regularisation ε
    (radians) solved in the log domain; the cost of the resulting plan is returned, which tends to
    the exact EMD as ε → 0 (error of order ε·log N). Zero total weight on either side: 0."""
    a = np.asarray(w_a, dtype=np.float64)
    b = np.asarray(w_b, dtype=np.float64)
    if a.sum() <= 0 or b.sum() <= 0:
        return 0.0
    a, b = a / a.sum(), b / b.sum()
    c = np.arccos(np.clip(np.asarray(dirs_a, float) @ np.asarray(dirs_b, float).T, -1.0, 1.0))
    la = np.where(a > 0, np.log(np.where(a > 0, a, 1.0)), -np.inf)
    lb = np.where(b > 0, np.log(np.where(b > 0, b, 1.0)), -np.inf)
    f = np.zeros(len(a))
    g = np.zeros(len(b))

    def lse(x, axis):
        m = np.max(x, axis=axis, keepdims=True)
        m = np.where(np.isfinite(m), m, 0.0)
        return np.squeeze(m, axis) + np.log(np.sum(np.exp(x - m), axis=axis))

    for _ in range(int(iterations)):
        f = eps * (la - lse((g[None, :] - c) / eps + 0.0, 1))
        g = eps * (lb - lse((f[:, None] - c) / eps, 0))
    plan = np.exp((f[:, None] + g[None, :] - c) / eps)
    return float(np.sum(plan * c) / max(np.sum(plan), 1e-300))


def _weights(lights):
    return np.clip(np.asarray(lights.rgb) @ LUMINANCE_REC709, 0.0, None)


def light_set_motion(lights_seq, map_dirs_seq=None, map_weights_seq=None, eps=0.01):
    """Per step t−1 → t: EMD between consecutive light sets (weights = luminous power).
    With the maps' own samples (directions (T, K, 3) and weights (T, K), e.g. a coarse grid of
    each map) also their EMD, so motion can be judged against the map's motion. Returns dict of
    arrays 'lights' (T−1,) and, if given, 'map' (T−1,) in radians."""
    out = {"lights": np.array([emd_sphere(p.directions, _weights(p), q.directions, _weights(q), eps)
                               for p, q in zip(lights_seq[:-1], lights_seq[1:])])}
    if map_dirs_seq is not None:
        out["map"] = np.array([emd_sphere(map_dirs_seq[t - 1], map_weights_seq[t - 1],
                                          map_dirs_seq[t], map_weights_seq[t], eps)
                               for t in range(1, len(map_dirs_seq))])
    return out


def largest_tracked_step(lights_seq):
    """Largest angle (radians) any light moved between consecutive frames, lights matched by id
    (ids present in only one of the two frames are skipped). Returns (angle, frame, id)."""
    best = (0.0, -1, -1)
    for t in range(1, len(lights_seq)):
        p, q = lights_seq[t - 1], lights_seq[t]
        common, ip, iq = np.intersect1d(p.ids, q.ids, return_indices=True)
        if not len(common):
            continue
        ang = np.arccos(np.clip(np.sum(p.directions[ip] * q.directions[iq], axis=1), -1.0, 1.0))
        j = int(np.argmax(ang))
        if ang[j] > best[0]:
            best = (float(ang[j]), t, int(common[j]))
    return best


def power_flicker_spectrum(power, fps, cutoff_hz=10.0):
    """Power flicker above ``cutoff_hz`` of power series (T,) or (T, N) sampled at ``fps``.

    Returns dict: 'fraction' — share of the fluctuation energy (mean removed) above the cut-off;
    'relative_rms' — RMS of the part above the cut-off over the mean power (both summed over
    lights). A constant signal gives 0 for both."""
    x = np.asarray(power, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.shape[0] < 4 or fps <= 0:
        raise ValueError(f"need ≥ 4 frames and fps > 0, got {x.shape[0]} frames at {fps}")
    mean = x.mean(axis=0)
    spec = np.abs(np.fft.rfft(x - mean, axis=0)) ** 2
    freq = np.fft.rfftfreq(x.shape[0], 1.0 / fps)
    total = spec[1:].sum()
    high = spec[freq > cutoff_hz].sum()
    # Parseval: Σ|x|² = (|X0|² + 2 Σ_{k≥1}|Xk|² [− |X_{T/2}|² for even T]) / T; the small Nyquist term
    # is counted twice, which is immaterial for a measure of flicker.
    rms_high = np.sqrt(2.0 * high / x.shape[0] ** 2)
    m = float(np.abs(mean).sum())
    return {"fraction": float(high / total) if total > 0 else 0.0,
            "relative_rms": float(rms_high / m) if m > 0 else 0.0}
