"""Light clustering (paper, Section 4.3) on Lights: native, with clustering_reference as oracle.

``Clusterer(capacity).cluster(lights, q)`` returns the clusters as Lights: ids = the id of
each cluster's opening light (its first member in sequence order, so identities are stable
while that light opens it), directions the normalised luminance-weighted mean, rgb the sum
(W/m²), solid angle the sum (sr); meta['labels'] gives each input light's cluster index and
meta['eps_rad'] the radius used. Input lights are visited in ascending id.
"""
import threading

import numpy as np

from .. import native
from ..lights import Lights
from .clustering_reference import cluster_radius, cluster_reference

__all__ = ["Clusterer", "cluster_lights", "cluster_radius"]


def _as_lights(lights, labels, first, dirs, rgb, solid, eps):
    order_ids = lights.ids
    out = Lights(order_ids[first].astype(np.int64), dirs, rgb, solid, black=lights.black,
                 meta=dict(lights.meta))
    out.meta["labels"] = labels
    out.meta["eps_rad"] = eps
    return out


class Clusterer:
    """Reusable native workspace for up to ``capacity`` lights per frame."""

    def __init__(self, capacity=4096, use_native=True):
        self.capacity = int(capacity)
        self.use_native = native.wanted(use_native)
        if self.use_native:
            self._mod = native.load()
            self._h = self._mod.clusterer_alloc(self.capacity)
        self._lock = threading.Lock()

    def __getstate__(self):
        # A workspace only: nothing of one frame's clustering carries into the next.
        return {"capacity": self.capacity, "use_native": self.use_native}

    def __setstate__(self, st):
        self.__init__(st["capacity"], st["use_native"])

    def cluster(self, lights, q, c_f=1.85, domain="hemisphere", eps=None):
        """Clusters of ``lights`` (at most q). eps (radians) overrides c_f·asin(√(A/q))."""
        eps = cluster_radius(q, c_f, domain) if eps is None else float(eps)
        order = np.argsort(lights.ids, kind="stable")
        if not np.all(order == np.arange(len(order))):
            lights = Lights(lights.ids[order], lights.directions[order], lights.rgb[order],
                            lights.solid_angle[order], lights.black, dict(lights.meta))
        n = len(lights)
        if n > self.capacity:
            raise ValueError(f"{n} lights exceed the clusterer capacity {self.capacity}")
        dirs = np.ascontiguousarray(lights.directions, dtype=np.float64)
        rgb = np.ascontiguousarray(lights.rgb, dtype=np.float64)
        solid = np.ascontiguousarray(lights.solid_angle, dtype=np.float64)
        if not self.use_native:
            labels, first, cd, crgb, cs = cluster_reference(dirs, rgb, solid, eps, int(q))
            return _as_lights(lights, labels, first, cd, crgb, cs, eps)
        room = min(n, int(q))
        labels = np.empty(n, dtype=np.int32)
        first = np.empty(room, dtype=np.int32)
        cd = np.empty((room, 3))
        crgb = np.empty((room, 3))
        cs = np.empty(room)
        with self._lock:
            k = self._mod.cluster_lights(self._h, dirs, rgb, solid, eps, int(q), labels, first, cd, crgb, cs)
        return _as_lights(lights, labels.astype(np.int64), first[:k].astype(np.int64), cd[:k], crgb[:k], cs[:k], eps)


def cluster_lights(lights, q, c_f=1.85, domain="hemisphere", use_native=True):
    """One-off clustering (allocates a workspace; reuse a Clusterer per stream)."""
    return Clusterer(max(len(lights), 1), use_native).cluster(lights, q, c_f, domain)
