"""Temporal filter designs (presets/fir/*.json, written by scripts/design_fir.py).

A design is the transfer function H(z) = Σ b_k z^-k / Σ a_k z^-k (a_0 = 1) applied once per
frame, with unit DC gain, and its delay in frames: exact for the linear-phase FIRs, the group
delay at DC for the IIRs. Consumers shift the filtered output back by ``delay_frames``.
"""
import json
import os
from dataclasses import dataclass

import numpy as np

from ..paths import presets_dir

MAX_TAPS = 64   # the native filter bank's limit on len(b) and len(a)


@dataclass(frozen=True)
class FilterDesign:
    name: str
    b: tuple
    a: tuple
    fps: float
    delay_frames: float
    stopband_attenuation_db: float = float("nan")

    @property
    def delay_s(self):
        """Delay in seconds at the design's capture rate."""
        return self.delay_frames / self.fps

    @property
    def is_fir(self):
        return len(self.a) == 1


def make_design(b, a=(1.0,), fps=25.0, name="custom"):
    """A design from raw coefficients; a is normalised to a_0 = 1 and the whole filter to unit
    DC gain, so that a constant signal passes unchanged (no dimmed lights)."""
    b = np.asarray(b, dtype=np.float64).ravel()
    a = np.asarray(a, dtype=np.float64).ravel()
    if not (1 <= len(b) <= MAX_TAPS and 1 <= len(a) <= MAX_TAPS):
        raise ValueError(f"filter {name!r}: need 1..{MAX_TAPS} b and a coefficients, got {len(b)}, {len(a)}")
    if not (np.all(np.isfinite(b)) and np.all(np.isfinite(a))) or a[0] == 0:
        raise ValueError(f"filter {name!r}: coefficients must be finite with a[0] != 0")
    b, a = b / a[0], a / a[0]
    dc = b.sum() / a.sum() if a.sum() != 0 else np.inf
    if not np.isfinite(dc) or abs(dc) < 1e-9:
        raise ValueError(f"filter {name!r}: DC gain {dc} cannot be normalised to 1")
    b = b / dc
    if len(a) > 1 and np.any(np.abs(np.roots(a)) >= 1.0):
        raise ValueError(f"filter {name!r}: IIR denominator is unstable (a pole on or outside |z| = 1)")
    k = np.arange(len(b))
    ka = np.arange(len(a))
    delay = float((k * b).sum() / b.sum() - (ka * a).sum() / a.sum())   # group delay at DC
    return FilterDesign(name, tuple(b), tuple(a), float(fps), delay)


def preset_names():
    """Names of the shipped presets (file stems in presets/fir/)."""
    d = os.path.join(presets_dir(), "fir")
    return sorted(f[:-5] for f in os.listdir(d) if f.endswith(".json"))


def load_preset(name):
    """A shipped preset by name ('paper', 'fir_25fps', 'iir_lowdelay_30fps', …)."""
    path = os.path.join(presets_dir(), "fir", name + ".json")
    if not os.path.isfile(path):
        raise ValueError(f"unknown filter preset {name!r}; available: {', '.join(preset_names())}")
    with open(path) as f:
        p = json.load(f)
    d = make_design(p["b"], p["a"], p["fps"], p["name"])
    return FilterDesign(d.name, d.b, d.a, d.fps, float(p["delay_frames"]),
                        float(p.get("stopband_attenuation_db", "nan")))


def preset_for_fps(fps, low_delay=False):
    """The preset designed for the nearest shipped capture rate (24, 25, 30, 50, 60 fps)."""
    rates = (24, 25, 30, 50, 60)
    r = min(rates, key=lambda x: abs(x - float(fps)))
    return load_preset(f"iir_lowdelay_{r}fps" if low_delay else f"fir_{r}fps")
