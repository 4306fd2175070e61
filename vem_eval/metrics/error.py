"""The one error measure every accuracy metric reports."""
import numpy as np


def relative_rms(approx, exact):
    """Relative RMS error sqrt(Σ (a − e)²) / sqrt(Σ e²) over all entries (points × RGB channels).

    Normalised by the RMS of the exact values, not per point, so dim points (normals facing
    the ground, deep shadow) count in absolute terms and cannot blow the figure up.
    Returns 0 for an exact zero field matched exactly, inf when only the exact field is zero."""
    a = np.asarray(approx, dtype=np.float64)
    e = np.asarray(exact, dtype=np.float64)
    if a.shape != e.shape:
        raise ValueError(f"shapes differ: approx {a.shape}, exact {e.shape}")
    num = float(np.sqrt(np.sum((a - e) ** 2)))
    den = float(np.sqrt(np.sum(e ** 2)))
    if den == 0.0:
        return 0.0 if num == 0.0 else float("inf")
    return num / den
