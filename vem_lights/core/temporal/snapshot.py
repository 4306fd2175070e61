"""The whole state of a temporal pipeline as plain data (a JSON tree and named arrays), and back.

A bake checkpoint must let a resumed bake continue bit-identically, so it holds every attribute
of every object in the pipeline — filter histories, tracked cells, source records, counters —
not a list of the ones known today: ``capture`` walks the object graph (``__dict__`` and
``__slots__``), so an attribute a filter gains later is saved without anyone remembering to.
What it cannot save it refuses, naming the attribute, instead of leaving it out:

  numbers, strings, None, numpy scalars and arrays (bit-exact), bytes, list/tuple/deque/dict/
  set, objects of vem_lights classes (rebuilt without calling __init__), threading locks (a
  fresh one), modules (imported again). A class holding a native handle saves it through
  ``__getstate__`` / ``__setstate__`` (filter_bank.FilterBank, native_frame.NativeFrame);
  a class whose large attributes are derived from its configuration may drop them there too.

Shared objects and arrays stay shared after ``restore`` (they are stored once). Only classes of
the vem_lights package are rebuilt, so a checkpoint cannot name code to run.
"""
import importlib
import threading
import types
from collections import deque

import numpy as np

PACKAGE = __name__.split(".")[0]
_LOCK_TYPES = (type(threading.Lock()), type(threading.RLock()))


class SnapshotError(TypeError):
    """An attribute whose value cannot be saved (or a snapshot that cannot be read)."""


def capture(obj):
    """(tree, arrays): a JSON-able tree and a {name: ndarray} dict that ``restore`` rebuilds
    ``obj`` from. Raises SnapshotError naming the first attribute it cannot save."""
    enc = _Encoder()
    tree = enc.encode(obj, type(obj).__name__)
    return tree, enc.arrays


def restore(tree, arrays):
    """The object ``capture`` saw, rebuilt from its (tree, arrays)."""
    return _Decoder(arrays).decode(tree)


def _class_path(cls):
    return f"{cls.__module__}:{cls.__qualname__}"


def _fields(obj):
    """An object's attributes: its __dict__ and every __slots__ entry it has set."""
    out = dict(getattr(obj, "__dict__", {}))
    for cls in type(obj).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if name not in ("__dict__", "__weakref__") and hasattr(obj, name):
                out[name] = getattr(obj, name)
    return out


def _custom_state(cls):
    return getattr(cls, "__getstate__", None) not in (None, object.__getstate__)


class _Encoder:
    def __init__(self):
        self.arrays = {}
        self._memo = {}      # id(object) -> reference, so shared objects are stored once
        self._keep = []      # keeps memoised objects alive while encoding (ids stay unique)

    def _ref(self, value):
        ref = self._memo.get(id(value))
        return {"ref": ref} if ref is not None else None

    def _remember(self, value):
        key = f"o{len(self._memo)}"
        self._memo[id(value)] = key
        self._keep.append(value)
        return key

    def encode(self, v, path):
        if v is None or isinstance(v, (bool, str)):
            return v
        if isinstance(v, (int, float)) and type(v) in (int, float):
            return v if isinstance(v, int) else {"float": v.hex()}
        if isinstance(v, np.generic):
            name = f"a{len(self.arrays)}"
            self.arrays[name] = np.asarray(v)
            return {"scalar": name}
        if isinstance(v, np.ndarray):
            ref = self._ref(v)
            if ref:
                return ref
            if v.dtype.hasobject:
                raise SnapshotError(f"{path}: an array of Python objects cannot be saved")
            key = self._remember(v)
            name = f"a{len(self.arrays)}"
            self.arrays[name] = v
            return {"array": name, "id": key}
        if isinstance(v, (bytes, bytearray)):
            name = f"a{len(self.arrays)}"
            self.arrays[name] = np.frombuffer(bytes(v), np.uint8)
            return {"bytes": name}
        if isinstance(v, list):
            return {"list": [self.encode(x, f"{path}[{i}]") for i, x in enumerate(v)]}
        if isinstance(v, tuple):
            return {"tuple": [self.encode(x, f"{path}[{i}]") for i, x in enumerate(v)]}
        if isinstance(v, deque):
            return {"deque": [self.encode(x, f"{path}[{i}]") for i, x in enumerate(v)], "maxlen": v.maxlen}
        if isinstance(v, (set, frozenset)):
            return {"set": [self.encode(x, f"{path}{{}}") for x in sorted(v, key=repr)],
                    "frozen": isinstance(v, frozenset)}
        if isinstance(v, dict):
            return {"dict": [[self.encode(k, f"{path} key"), self.encode(x, f"{path}[{k!r}]")]
                             for k, x in v.items()]}
        if isinstance(v, _LOCK_TYPES):
            return {"lock": isinstance(v, _LOCK_TYPES[1])}
        if isinstance(v, types.ModuleType):
            return {"module": v.__name__}
        cls = type(v)
        if cls.__module__.split(".")[0] != PACKAGE or isinstance(v, (types.FunctionType, types.MethodType)):
            raise SnapshotError(f"{path}: a {cls.__module__}.{cls.__qualname__} cannot be saved; give the "
                                f"class that holds it __getstate__/__setstate__")
        ref = self._ref(v)
        if ref:
            return ref
        key = self._remember(v)
        if _custom_state(cls):
            return {"object": _class_path(cls), "id": key, "state": self.encode(v.__getstate__(), f"{path}.state")}
        return {"object": _class_path(cls), "id": key,
                "fields": {k: self.encode(x, f"{path}.{k}") for k, x in _fields(v).items()}}


class _Decoder:
    def __init__(self, arrays):
        self.arrays = arrays
        self._memo = {}

    def _class(self, path):
        module, _, qual = path.partition(":")
        if module.split(".")[0] != PACKAGE:
            raise SnapshotError(f"snapshot names class {path}, which is not part of {PACKAGE}")
        obj = importlib.import_module(module)
        for part in qual.split("."):
            obj = getattr(obj, part)
        return obj

    def decode(self, t):
        if t is None or isinstance(t, (bool, str, int)):
            return t
        if not isinstance(t, dict):
            raise SnapshotError(f"unreadable snapshot entry {t!r}")
        if "ref" in t:
            return self._memo[t["ref"]]
        if "float" in t:
            return float.fromhex(t["float"])
        if "scalar" in t:
            return self.arrays[t["scalar"]][()]
        if "array" in t:
            a = np.array(self.arrays[t["array"]])   # a writable copy, as the live one was
            self._memo[t["id"]] = a
            return a
        if "bytes" in t:
            return np.asarray(self.arrays[t["bytes"]], np.uint8).tobytes()
        if "list" in t:
            return [self.decode(x) for x in t["list"]]
        if "tuple" in t:
            return tuple(self.decode(x) for x in t["tuple"])
        if "deque" in t:
            return deque((self.decode(x) for x in t["deque"]), t["maxlen"])
        if "set" in t:
            s = {self.decode(x) for x in t["set"]}
            return frozenset(s) if t["frozen"] else s
        if "dict" in t:
            return {self.decode(k): self.decode(x) for k, x in t["dict"]}
        if "lock" in t:
            return threading.RLock() if t["lock"] else threading.Lock()
        if "module" in t:
            return importlib.import_module(t["module"])
        if "object" in t:
            cls = self._class(t["object"])
            obj = cls.__new__(cls)
            self._memo[t["id"]] = obj
            if "state" in t:
                obj.__setstate__(self.decode(t["state"]))
            else:
                for k, x in t["fields"].items():
                    object.__setattr__(obj, k, self.decode(x))
            return obj
        raise SnapshotError(f"unreadable snapshot entry with keys {sorted(t)}")
