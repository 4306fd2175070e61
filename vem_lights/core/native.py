"""Access to the native module ``vem_native`` with a clear error when it is missing.

``load()`` returns the module or raises ImportError naming the fix; ``status()`` gives a
one-line description for user interfaces that must not raise (the add-on panel).
"""
import importlib

_FIX = ("the native module 'vem_native' is not installed; build it with "
        "`bash scripts/bootstrap.sh` (development) or install the vem-lights extension zip, "
        "which bundles its wheel")

_cached = None
_error = None


def load():
    """Return the ``vem_native`` module, or raise ImportError that says how to get it."""
    global _cached, _error
    if _cached is not None:
        return _cached
    try:
        _cached = importlib.import_module("vem_native")
    except ImportError as exc:
        _error = exc
        raise ImportError(f"vem-lights: {_FIX} (import failed: {exc})") from exc
    return _cached


def available():
    """True when the native module imports."""
    try:
        load()
    except ImportError:
        return False
    return True


def status():
    """(ok, text): whether the native module loads, and a line for the user."""
    try:
        mod = load()
    except ImportError as exc:
        return False, str(exc)
    return True, f"native core {mod.version()}"


def error_type():
    """The native module's error class (``vem_native.VemError``)."""
    return load().VemError
