"""Numpy reference of the native filter bank (the test oracle of vem_filter_bank_*).

A bank filters C channels for each of up to ``capacity`` light ids (id = index in the
progressive point sequence, the light's identity). Direct form I: per id a ring of the last
L = max(len(b), len(a)) inputs and outputs,

    y[t] = Σ_k b_k x[t−k] − Σ_{k≥1} a_k y[t−k].

Priming: an id that was not present in the previous step (new, or returned after an
absence) gets its whole history set to its current value, so a light starts at its true
value (no dimmed or swinging first frames; a unit-DC-gain filter then outputs the input
exactly until it changes). Values are in whatever units the caller passes.

Restart (a light that changed region at step h): an IIR is primed afresh. An FIR of delay
D = (len(b) − 1) // 2 filters the two segments apart, each held constant beyond its end:
outputs describing frames before h (t − D < h) read frames ≥ h as frame h − 1, later outputs
read frames < h as frame h; the switch lands D steps late like the rest of the stream and no
output blends the two regions.
"""
import numpy as np


class FilterBankReference:
    def __init__(self, design, capacity, channels):
        if capacity < 1 or channels < 1:
            raise ValueError("capacity and channels must be >= 1")
        self.b = np.asarray(design.b, dtype=np.float64)
        self.a = np.asarray(design.a, dtype=np.float64)
        self.L = max(len(self.b), len(self.a))
        self.capacity = int(capacity)
        self.channels = int(channels)
        self.x = np.zeros((capacity, self.L, channels))
        self.y = np.zeros((capacity, self.L, channels))
        self.last = np.full(capacity, -2, dtype=np.int64)   # step index an id was last seen
        self.seg = np.full(capacity, -1, dtype=np.int64)    # step of an FIR id's last restart
        self.fir = len(self.a) == 1
        self.delay = (len(self.b) - 1) // 2
        self.t = 0

    def reset(self):
        """Forget every id (the next step primes all)."""
        self.last[:] = -2
        self.seg[:] = -1
        self.t = 0

    def step(self, ids, values, restart=None):
        """Filter one frame: ids (n,) distinct ints in [0, capacity), values (n, C).
        Returns (n, C) filtered values; ``restart`` (n,) bool primes those ids afresh."""
        ids = np.asarray(ids, dtype=np.int64)
        x = np.asarray(values, dtype=np.float64).reshape(len(ids), self.channels)
        if ids.size and (ids.min() < 0 or ids.max() >= self.capacity):
            raise ValueError(f"light ids must lie in [0, {self.capacity})")
        if len(np.unique(ids)) != len(ids):
            raise ValueError("light ids must be distinct within a frame")
        pos = self.t % self.L   # ring slot of the current frame; slot (pos − k) mod L is t − k
        out = np.empty_like(x)
        t = self.t
        for j, i in enumerate(ids):
            split = restart is not None and bool(restart[j])
            if self.last[i] != t - 1 or (split and not self.fir):
                self.x[i] = x[j]
                self.y[i] = x[j]
                self.seg[i] = -1
            elif split:
                self.seg[i] = t
            self.x[i, pos] = x[j]
            frames = t - np.arange(self.L)          # frame read by tap k
            h = self.seg[i]
            if self.fir and h >= 0 and t - h < self.L:
                if t < h + self.delay:
                    frames = np.where(frames >= h, h - 1, frames)
                else:
                    frames = np.where(frames < h, h, frames)
            acc = np.zeros(self.channels)
            for k, bk in enumerate(self.b):
                acc += bk * self.x[i, frames[k] % self.L]
            for k in range(1, len(self.a)):
                acc -= self.a[k] * self.y[i, (pos - k) % self.L]
            self.y[i, pos] = acc
            self.last[i] = t
            out[j] = acc
        self.t += 1
        return out
