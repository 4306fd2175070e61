"""A bounded queue that drops its oldest item when full, and counts what it dropped.

Live capture must never block on a late consumer (Blender's UI thread): the newest frame
matters, a stale one does not.
"""
import threading
from collections import deque


class DropOldestQueue:
    """Thread-safe FIFO of at most ``maxsize`` items; ``put`` never blocks."""

    def __init__(self, maxsize=2):
        if maxsize < 1:
            raise ValueError(f"queue size must be at least 1, got {maxsize}")
        self._items = deque()
        self._maxsize = int(maxsize)
        self._cv = threading.Condition()
        self.dropped = 0
        self.put_count = 0

    def put(self, item):
        """Append; if full, the oldest item is dropped (counted).  Returns True if one was dropped."""
        with self._cv:
            dropped = len(self._items) >= self._maxsize
            if dropped:
                self._items.popleft()
                self.dropped += 1
            self._items.append(item)
            self.put_count += 1
            self._cv.notify()
            return dropped

    def get(self, timeout=None):
        """Oldest item, waiting up to ``timeout`` seconds; None if none came."""
        with self._cv:
            if not self._items and not self._cv.wait_for(lambda: self._items, timeout):
                return None
            return self._items.popleft()

    def get_latest(self, timeout=None):
        """Newest item (older ones are dropped and counted), or None after ``timeout``."""
        with self._cv:
            if not self._items and not self._cv.wait_for(lambda: self._items, timeout):
                return None
            while len(self._items) > 1:
                self._items.popleft()
                self.dropped += 1
            return self._items.popleft()

    def __len__(self):
        with self._cv:
            return len(self._items)
