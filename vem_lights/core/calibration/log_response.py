"""The paper's photometric calibration (Section 5.1): gray patches of known luminance,
camera values fitted to a logarithmic function, checked on extra patches.

value_c = a_c + b_c · ln L   (per channel; L the patch radiance in W/(m²·sr))
"""
from dataclasses import dataclass

import numpy as np

from ..errors import MapError
from .response import LogResponse, luminance_to_radiance


@dataclass
class LogFit:
    """The fitted response, its RMS residual in camera values, and the relative radiance
    error on each check patch (the paper's 'two other measurements')."""

    response: LogResponse
    rms_value: np.ndarray
    check_errors: np.ndarray


def fit_log_response(values, luminance, check_values=None, check_luminance=None, units="cd/m2"):
    """Least-squares fit of the log response.

    values       (n, 3) mean camera values of the n ≥ 2 patches, normalised to [0, 1]
    luminance    (n,) the patches' known luminance (cd/m², or W/(m²·sr) with units='W/m2/sr')
    check_*      the same for held-out patches: their relative radiance errors are reported
    """
    v = np.asarray(values, np.float64).reshape(-1, 3)
    conv = luminance_to_radiance if units == "cd/m2" else (lambda x: np.asarray(x, np.float64))
    L = conv(luminance).reshape(-1)
    if len(L) != len(v) or len(L) < 2:
        raise MapError(f"need ≥ 2 patches with one luminance each; got {len(v)} values, {len(L)} luminances")
    if np.any(L <= 0):
        raise MapError("patch luminances must be positive")
    if np.ptp(np.log(L)) < 1e-6:
        raise MapError("patches must differ in luminance to fit a response")
    a, b, rms = np.empty(3), np.empty(3), np.empty(3)
    for c in range(3):
        b[c], a[c] = np.polyfit(np.log(L), v[:, c], 1)
        rms[c] = np.sqrt(np.mean((a[c] + b[c] * np.log(L) - v[:, c]) ** 2))
    resp = LogResponse(a, b)
    errs = np.zeros((0, 3))
    if check_values is not None:
        cv = np.asarray(check_values, np.float64).reshape(-1, 3)
        cl = conv(check_luminance).reshape(-1, 1)
        errs = resp.to_radiance(cv) / cl - 1.0
    return LogFit(resp, rms, errs)
