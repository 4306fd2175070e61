#!/usr/bin/env python3
"""Design the temporal filter presets in presets/fir/ (design time only: needs scipy).

Paper, Section 3.3: an equiripple low-pass FIR of 9 taps, "pass 7 Hz, stop 9 Hz at 21 Hz"
in the text; the published taps are in fact reproduced (to ~7e-6) by remez with 9 taps at
fs = 25 Hz, pass 7 Hz, stop 9.6 Hz, and they sum to 1.0924, so they are normalised to unit DC
gain here (otherwise every light would be 9 % too bright in steady state).

For other capture rates the bands stay the same in Hz (the rationale is perceptual, so it
lives in absolute frequency): pass 0–7 Hz, stop 9.6 Hz–Nyquist, and the tap count is the
smallest odd one whose measured stop-band attenuation reaches 20 dB. The low-delay IIR
option is a 2nd-order Butterworth whose cut-off is the highest that still gives 20 dB over
the same stop band (bisection), at the price of a softer pass band.

Every preset records what is measured from its own coefficients: delay (frames and seconds;
group delay at DC for the IIR), stop-band attenuation (dB, minimum over the stop band),
pass-band deviation (dB), DC gain.

Usage: python scripts/design_fir.py [--out presets/fir]
"""
import argparse
import json
import os

import numpy as np
from scipy import signal

PAPER_TAPS = [0.06216, 0.01296, -0.13816, 0.28315, 0.65223, 0.28315, -0.13816, 0.01296, 0.06216]
PASS_HZ = 7.0
STOP_HZ = 9.6
MIN_ATTENUATION_DB = 20.0
RATES = (24, 25, 30, 50, 60)
GRID = 4096


def response(b, a, fs, lo, hi):
    """|H(f)| on a dense grid of [lo, hi] Hz."""
    _, h = signal.freqz(b, a, worN=np.linspace(lo, hi, GRID), fs=fs)
    return np.abs(h)


def measure(b, a, fs):
    """Delay (frames), stop-band attenuation (dB), pass-band deviation (dB), DC gain."""
    b = np.asarray(b, float)
    a = np.asarray(a, float)
    att = -20.0 * np.log10(response(b, a, fs, STOP_HZ, fs / 2).max())
    pb = 20.0 * np.log10(response(b, a, fs, 0.0, PASS_HZ))
    dc = float(b.sum() / a.sum())
    if len(a) == 1:
        delay = (len(b) - 1) / 2.0   # linear phase: exact, every frequency
    else:
        delay = float(signal.group_delay((b, a), w=[1e-6], fs=fs)[1][0])
    return delay, float(att), float(max(abs(pb.min()), abs(pb.max()))), dc


def preset(name, kind, fs, b, a, note, extra=None):
    delay, att, ripple, dc = measure(b, a, fs)
    out = {
        "name": name,
        "kind": kind,
        "fps": fs,
        "b": [float(x) for x in b],
        "a": [float(x) for x in a],
        "delay_frames": round(delay, 6),
        "delay_s": round(delay / fs, 6),
        "passband_hz": [0.0, PASS_HZ],
        "stopband_hz": [STOP_HZ, fs / 2.0],
        "stopband_attenuation_db": round(att, 3),
        "passband_deviation_db": round(ripple, 3),
        "dc_gain": round(dc, 12),
        "linear_phase": kind == "fir",
        "note": note,
    }
    out.update(extra or {})
    return out


def paper_preset():
    taps = np.array(PAPER_TAPS)
    redesign = signal.remez(9, [0, PASS_HZ, STOP_HZ, 12.5], [1, 0], fs=25)
    err = float(np.abs(redesign - taps).max())
    assert err < 1e-5, f"remez no longer reproduces the paper's taps (max error {err})"
    return preset("paper", "fir", 25, taps / taps.sum(), [1.0],
                  "Havran et al. Sec. 3.3 taps, normalised to unit DC gain (published sum 1.09245).",
                  {"published_taps": PAPER_TAPS, "published_sum": float(taps.sum()),
                   "remez_reproduction_max_error": err,
                   "remez_reproduction": "remez(9, [0, 7, 9.6, 12.5], [1, 0], fs=25)"})


def fir_preset(fs):
    for n in range(5, 101, 2):
        try:
            h = signal.remez(n, [0, PASS_HZ, STOP_HZ, fs / 2.0], [1, 0], fs=fs, maxiter=200)
        except ValueError:
            continue
        h = h / h.sum()
        if measure(h, [1.0], fs)[1] >= MIN_ATTENUATION_DB:
            return preset(f"fir_{fs}fps", "fir", fs, h, [1.0],
                          f"Equiripple (remez) {n} taps, pass {PASS_HZ} Hz, stop {STOP_HZ} Hz, "
                          f"smallest odd length reaching {MIN_ATTENUATION_DB} dB; unit DC gain.")
    raise RuntimeError(f"no FIR up to 99 taps reaches {MIN_ATTENUATION_DB} dB at {fs} fps")


def iir_preset(fs):
    lo, hi = 0.5, STOP_HZ
    for _ in range(60):   # the largest cut-off that still reaches the attenuation
        mid = 0.5 * (lo + hi)
        b, a = signal.butter(2, mid, fs=fs)
        lo, hi = (mid, hi) if measure(b, a, fs)[1] >= MIN_ATTENUATION_DB else (lo, mid)
    b, a = signal.butter(2, lo, fs=fs)
    return preset(f"iir_lowdelay_{fs}fps", "iir", fs, b, a,
                  f"2nd-order Butterworth, cut-off {lo:.3f} Hz (-3 dB), the highest reaching "
                  f"{MIN_ATTENUATION_DB} dB over the stop band. Not linear phase; the delay is the "
                  "group delay at DC.", {"cutoff_hz": round(lo, 6)})


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out", default=os.path.join(here, "..", "presets", "fir"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    presets = [paper_preset()] + [fir_preset(fs) for fs in RATES] + [iir_preset(fs) for fs in RATES]
    for p in presets:
        with open(os.path.join(args.out, p["name"] + ".json"), "w") as f:
            json.dump(p, f, indent=2)
            f.write("\n")
        print(f"{p['name']:<20} {len(p['b']):>2} b, {len(p['a'])} a  delay {p['delay_frames']:.3f} frames "
              f"({p['delay_s'] * 1000:.1f} ms)  stop {p['stopband_attenuation_db']:.2f} dB  "
              f"pass dev {p['passband_deviation_db']:.2f} dB")


if __name__ == "__main__":
    main()
