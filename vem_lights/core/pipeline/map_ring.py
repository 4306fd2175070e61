"""The map a frame's lights describe, for live mode: the temporal filter's output at input step k
describes input k − round(delay_frames), so the world image shown with those lights is that
input's map, not the newest one.

``MapRing`` keeps the maps of the last few filter inputs keyed by input step (bounded: depth
maps, the oldest dropped); ``MapMatchedStep`` wraps a pipeline step (rgb → Lights) so that the
Lights it returns carry ``meta['map']`` (that map, the array the source delivered, not a copy)
and ``meta['map_frame']`` (its input step). A frame the step refuses (ValueError: a bad frame)
is neither counted nor kept, as the filter's clock does not advance for it either. While the
filter primes (k − delay < 0) the oldest map held stands in, the first one, as the tracked
estimator's source lights do (temporal_sampler._filter_split).
"""
import math
from collections import OrderedDict

MAX_DEPTH = 64   # maps held at most: 64 × 1024×512 float32 RGB is 400 MB, beyond any filter here


def depth_for(delay_frames):
    """Maps a ring must hold for a filter of ``delay_frames`` (the newest one included)."""
    d = float(delay_frames or 0.0)
    if not (d >= 0.0 and math.isfinite(d)):
        raise ValueError(f"filter delay must be a finite number of frames ≥ 0, got {delay_frames}")
    n = int(round(d)) + 1
    if n > MAX_DEPTH:
        raise ValueError(f"a filter delay of {d:g} frames needs {n} maps held, more than {MAX_DEPTH}")
    return n


class MapRing:
    """The last ``depth`` maps, keyed by input step (consecutive, increasing)."""

    def __init__(self, depth):
        if int(depth) < 1:
            raise ValueError(f"a map ring holds at least one map, got depth {depth}")
        self.depth = int(depth)
        self._maps = OrderedDict()

    def __len__(self):
        return len(self._maps)

    def put(self, step, rgb):
        self._maps[int(step)] = rgb
        while len(self._maps) > self.depth:
            self._maps.popitem(last=False)

    def get(self, step):
        """(step, map) held for input ``step``; a step older than the ring holds gives the oldest
        held, a newer one the newest. KeyError when the ring is empty."""
        if not self._maps:
            raise KeyError("no map held yet")
        oldest, newest = next(iter(self._maps)), next(reversed(self._maps))
        k = min(max(int(step), oldest), newest)
        return k, self._maps[k]

    def clear(self):
        self._maps.clear()


class MapMatchedStep:
    """rgb → Lights, with meta['map'] / meta['map_frame'] the map those lights describe.

    ``delay_frames`` is the step's filter delay (a TemporalSampler's); a Lights that states its
    own (meta['delay_frames']) is matched by that."""

    def __init__(self, step, delay_frames=0.0):
        self.step = step
        self.delay_frames = float(delay_frames or 0.0)
        self.ring = MapRing(depth_for(self.delay_frames))
        self.count = 0        # input steps taken (the next map's key)

    def __call__(self, rgb):
        lights = self.step(rgb)      # a bad frame raises here: not counted, not kept
        k = self.count
        self.count += 1
        self.ring.put(k, rgb)
        meta = getattr(lights, "meta", None)
        if meta is not None:
            delay = float(meta.get("delay_frames", self.delay_frames) or 0.0)
            self.ring.depth = max(self.ring.depth, depth_for(delay))
            meta["map_frame"], meta["map"] = self.ring.get(k - int(round(delay)))
        return lights
