"""The native per-id filter bank (vem_filter_bank_*), same contract as FilterBankReference.

A handle is used by one thread at a time (the C contract); the lock makes concurrent Python
callers take turns instead of racing while the GIL is released.
"""
import threading

import numpy as np

from .. import native


class FilterBank:
    """Filter ``channels`` float64 values per light id in [0, capacity) with one design.
    step(ids, values, restart=None) → (n, channels) filtered values (see FilterBankReference)."""

    def __init__(self, design, capacity, channels):
        self._mod = native.load()
        self.capacity = int(capacity)
        self.channels = int(channels)
        self.design = design
        self._h = self._mod.filter_bank_alloc(np.asarray(design.b, dtype=np.float64),
                                              np.asarray(design.a, dtype=np.float64),
                                              self.capacity, self.channels)
        self._lock = threading.Lock()

    def __getstate__(self):
        """Design, shape and the C bank's whole state (snapshot.py: bake checkpoints)."""
        with self._lock:
            return {"design": self.design, "capacity": self.capacity, "channels": self.channels,
                    "state": self._mod.filter_bank_state(self._h)}

    def __setstate__(self, st):
        self.__init__(st["design"], st["capacity"], st["channels"])
        self._mod.filter_bank_set_state(self._h, st["state"])

    def reset(self):
        """Forget every id; the next step primes all."""
        with self._lock:
            self._mod.filter_bank_reset(self._h)

    def step(self, ids, values, restart=None, out=None):
        ids = np.ascontiguousarray(ids, dtype=np.int64)
        x = np.ascontiguousarray(values, dtype=np.float64).reshape(len(ids), self.channels)
        rs = None if restart is None else np.ascontiguousarray(restart, dtype=np.int32)
        if out is None:
            out = np.empty_like(x)
        with self._lock:
            self._mod.filter_bank_step(self._h, ids, x, rs, out)
        return out
