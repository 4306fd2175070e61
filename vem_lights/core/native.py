"""Access to the native module ``vem_native``, with the numpy references as the fallback.

``load()`` returns the module or raises ImportError naming the fix (also for a stale build whose
version is not the one this package is written for, so that it falls back as if missing); ``wanted(use_native)`` is
what every caller that has both paths asks (native when asked for and present, else the numpy
reference of the same contract); ``status()`` gives the line the add-on panel shows: which
backend runs and, for the fallback, what it costs.
"""
import importlib

_FIX = ("the native module 'vem_native' is not installed; build it with "
        "`bash scripts/bootstrap.sh` (development) or install the vem-lights extension zip "
        "for your platform, which bundles it")

# The native API this package calls (native/include/vem.h VEM_VERSION_MAJOR.MINOR): the module
# must have this major and at least this minor; an older build lacks entry points that are called.
NATIVE_VERSION = (0, 4)

# Per-frame time of the numpy references over the native core (sample_lights, the default
# 'cell' estimator, 64 lights, the 1024 × 512 sunset HDRI), benchmarks/bench_binding.py.
FALLBACK_SLOWDOWN = 13

_cached = None
_error = None


def version_problem(found, where="vem_native"):
    """None when the version string `found` of the native module serves this package, else the
    sentence saying what is wrong (both versions and the fix)."""
    want = "%d.%d" % NATIVE_VERSION
    try:
        major, minor = (int(p) for p in str(found).split(".")[:2])
    except ValueError:
        major = minor = None
    if major == NATIVE_VERSION[0] and minor >= NATIVE_VERSION[1]:
        return None
    return (f"the native module {where} is version {found}, this vem-lights needs "
            f"{want}.x (the same major, at least this minor): a stale build; rebuild it with "
            "`bash scripts/bootstrap.sh` (development) or install the vem-lights extension zip "
            "for your platform")


def load():
    """Return the ``vem_native`` module, or raise ImportError that says how to get it (a module
    of another version is refused the same way, naming both versions)."""
    global _cached, _error
    if _cached is not None:
        return _cached
    try:
        mod = importlib.import_module("vem_native")
    except ImportError as exc:
        _error = exc
        raise ImportError(f"vem-lights: {_FIX} (import failed: {exc})") from exc
    try:
        found = mod.version()
    except Exception as exc:   # a module without version() predates every supported API
        found = f"unknown ({exc})"
    problem = version_problem(found, getattr(mod, "__file__", "vem_native"))
    if problem:
        _error = ImportError(f"vem-lights: {problem}")
        raise _error
    _cached = mod
    return _cached


def available():
    """True when the native module imports."""
    try:
        load()
    except ImportError:
        return False
    return True


def wanted(use_native=True):
    """Whether a caller offered both paths runs the native one: asked for and present."""
    return bool(use_native) and available()


def backend():
    """'c-extension', 'c-ctypes' or 'numpy': which implementation runs."""
    if not available():
        return "numpy"
    return "c-ctypes" if _cached.__file__.endswith(".py") else "c-extension"


def status():
    """(ok, text): whether the native core runs, and a line for the user saying which backend
    runs (and, for the numpy fallback, why and what it costs)."""
    try:
        mod = load()
    except ImportError as exc:
        return False, (f"numpy fallback, about {FALLBACK_SLOWDOWN}× slower per frame: {exc}")
    kind = "ctypes binding" if backend() == "c-ctypes" else "CPython extension"
    return True, f"native core {mod.version()} ({kind})"


def error_type():
    """The native module's error class (``vem_native.VemError``)."""
    return load().VemError
