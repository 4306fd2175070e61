"""vem_native through ctypes: the same functions, arguments, results and errors as the CPython
extension (native/python/*.c), on the core built as a plain shared library (vem.h's C API).

This is the binding the extension zips ship on every platform: a plain shared library cross-builds
for Windows, macOS and Linux without the CPython headers or import library of each, and one Python
file serves every Python version Blender uses. Arrays are checked here as the extension checks
their buffers (dtype, C order, dimensions, writability); ctypes releases the GIL during each call,
so a context is marked busy meanwhile and a second thread is refused, as the extension does.
"""
import ctypes as _C
import os as _os
import sys as _sys
import threading as _threading

import numpy as _np

# The C API this file is written for (vem.h VEM_VERSION_MAJOR/MINOR); the library must match.
_API_MAJOR, _API_MINOR = 0, 4

LAYOUT_LATLONG = 0
LAYOUT_POLAR_HEMI = 1
LOG_HIST_BINS = 1 + 254 * 64     # vem.h VEM_LOG_HIST_BINS

_MAX_MAP_SIDE = 65536
_FILTER_MAX_COEFFS = 64
_FILTER_MAX_CHANNELS = 16
_FILTER_MAX_CAPACITY = 1 << 20
_CLUSTER_MAX_LIGHTS = 1 << 24
_SAMPLER_MAX_LIGHTS = 1 << 20
_SAMPLER_MAX_ITERATIONS = 64
_CELLS_MAX_LIGHTS = 1 << 20
_CELLS_MAX_ITERATIONS = 4096
_NO_INDEX = _C.c_size_t(-1).value
_ERR_ARGUMENT, _ERR_SHAPE, _ERR_NONFINITE, _ERR_NEGATIVE = 1, 2, 3, 4


class VemError(ValueError):
    """Error raised by the vem-lights native core."""


def _library_name():
    if _sys.platform == "win32":
        return "vem.dll"
    if _sys.platform == "darwin":
        return "libvem.dylib"
    return "libvem.so"


def _load():
    path = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), _library_name())
    try:
        lib = _C.CDLL(path)
    except OSError as exc:
        raise ImportError(f"vem_native: cannot load the native core {path}: {exc}") from exc
    lib.vem_version_number.restype = _C.c_size_t
    lib.vem_version_number.argtypes = []
    got = lib.vem_version_number()
    if got >> 16 != _API_MAJOR or (got & 0xFFFF) < _API_MINOR:
        raise ImportError(f"vem_native: {path} has C API {got >> 16}.{got & 0xFFFF}, "
                          f"this binding needs {_API_MAJOR}.{_API_MINOR}")
    return lib


_lib = _load()

_P, _Z, _I, _D = _C.c_void_p, _C.c_size_t, _C.c_int, _C.c_double


class _FilterBankOptions(_C.Structure):
    _fields_ = [("struct_size", _Z), ("b", _P), ("nb", _Z), ("a", _P), ("na", _Z),
                ("capacity", _Z), ("channels", _Z)]


class _ClustererOptions(_C.Structure):
    _fields_ = [("struct_size", _Z), ("capacity", _Z)]


class _SamplerOptions(_C.Structure):
    _fields_ = [("struct_size", _Z), ("max_width", _Z), ("max_height", _Z), ("max_lights", _Z)]


class _FrameOptions(_C.Structure):
    _fields_ = [("struct_size", _Z), ("max_width", _Z), ("max_height", _Z), ("max_lights", _Z),
                ("capacity", _Z), ("b", _P), ("nb", _Z), ("a", _P), ("na", _Z),
                ("delay_frames", _D)]


class _CellsOptions(_C.Structure):
    _fields_ = [("struct_size", _Z), ("width", _Z), ("height", _Z), ("pix", _P), ("size", _P),
                ("omega", _P), ("max_lights", _Z)]


class _CellsFrame(_C.Structure):
    _fields_ = [("struct_size", _Z), ("rgb_w", _P), ("moment", _P), ("stride", _Z),
                ("iterations", _Z), ("soft", _I), ("same_frame", _I)]


class _BlocksParams(_C.Structure):
    _fields_ = [("struct_size", _Z), ("layout", _I), ("width", _Z), ("height", _Z), ("block", _Z)]


class _FrameParams(_C.Structure):
    _fields_ = [("struct_size", _Z), ("layout", _I), ("warp", _I), ("estimator", _I),
                ("sanitize", _I), ("iterations", _Z), ("restart", _I), ("restart_deg", _D),
                ("restart_power_ratio", _D), ("cluster_q", _Z), ("cluster_c_f", _D)]


class _FrameOut(_C.Structure):
    _fields_ = [("ids", _P), ("dirs", _P), ("rgb", _P), ("solid", _P), ("labels", _P),
                ("raw_dirs", _P), ("raw_rgb", _P), ("raw_solid", _P), ("count", _Z),
                ("restarted", _Z), ("delay_frames", _D), ("total", _D), ("filtered_total", _D),
                ("eps", _D), ("sanitized", _Z), ("raw_black", _I), ("black", _I)]


_ZP = _C.POINTER(_C.c_size_t)
_SIGNATURES = {
    "vem_result_string": (_C.c_char_p, [_I]),
    "vem_version": (_C.c_char_p, []),
    "vem_pixel_solid_angle": (_D, [_I, _Z, _Z, _Z]),
    "vem_pixel_pdf": (_I, [_P, _Z, _Z, _I, _I, _P, _C.POINTER(_D), _ZP, _ZP]),
    "vem_filter_bank_alloc": (_I, [_C.POINTER(_FilterBankOptions), _C.POINTER(_P)]),
    "vem_filter_bank_free": (None, [_P]),
    "vem_filter_bank_reset": (None, [_P]),
    "vem_filter_bank_channels": (_Z, [_P]),
    "vem_filter_bank_step": (_I, [_P, _Z, _P, _P, _P, _P, _ZP]),
    "vem_filter_bank_state_size": (_Z, [_P]),
    "vem_filter_bank_state_save": (_I, [_P, _P, _Z]),
    "vem_filter_bank_state_load": (_I, [_P, _P, _Z]),
    "vem_clusterer_alloc": (_I, [_C.POINTER(_ClustererOptions), _C.POINTER(_P)]),
    "vem_clusterer_free": (None, [_P]),
    "vem_cluster_lights": (_I, [_P, _Z, _P, _P, _P, _D, _Z, _P, _P, _P, _P, _P, _ZP, _ZP]),
    "vem_sampler_alloc": (_I, [_C.POINTER(_SamplerOptions), _C.POINTER(_P)]),
    "vem_sampler_free": (None, [_P]),
    "vem_sampler_build": (_I, [_P, _P, _Z, _Z, _I, _I, _I, _C.POINTER(_D), _ZP, _ZP]),
    "vem_sampler_warp": (_I, [_P, _P, _Z, _P, _P, _ZP]),
    "vem_sampler_invert": (_I, [_P, _P, _Z, _P, _ZP]),
    "vem_sampler_lights": (_I, [_P, _P, _I, _P, _Z, _Z, _P, _P, _P, _C.POINTER(_I)]),
    "vem_sampler_set_simd": (_I, [_P, _I]),
    "vem_simd_best": (_I, []),
    "vem_frame_alloc": (_I, [_C.POINTER(_FrameOptions), _C.POINTER(_P)]),
    "vem_frame_free": (None, [_P]),
    "vem_frame_reserve": (_I, [_P, _Z, _Z, _Z]),
    "vem_frame_reset": (None, [_P]),
    "vem_frame_set_simd": (_I, [_P, _I]),
    "vem_frame_state_size": (_Z, [_P]),
    "vem_frame_state_save": (_I, [_P, _P, _Z]),
    "vem_frame_state_load": (_I, [_P, _P, _Z]),
    "vem_frame_step": (_I, [_P, _P, _Z, _Z, _C.POINTER(_FrameParams), _P, _Z,
                            _C.POINTER(_FrameOut), _ZP]),
    "vem_cells_alloc": (_I, [_C.POINTER(_CellsOptions), _C.POINTER(_P), _ZP]),
    "vem_cells_free": (None, [_P]),
    "vem_cells_capacity": (_Z, [_P]),
    "vem_cells_set_simd": (_I, [_P, _I]),
    "vem_cells_pixels": (_Z, [_P]),
    "vem_cells_assign": (_I, [_P, _P, _Z, _I, _P, _P, _P, _ZP]),
    "vem_cells_step": (_I, [_P, _P, _P, _Z, _Z, _I, _P, _P, _P, _P, _ZP, _ZP]),
    "vem_cells_step_map": (_I, [_P, _P, _P, _P, _Z, _Z, _I, _P, _P, _P, _P, _ZP, _ZP]),
    "vem_cells_step_shared": (_I, [_P, _P, _P, _Z, _P, _P, _P, _P, _ZP, _ZP]),
    "vem_cells_step_frame": (_I, [_P, _C.POINTER(_CellsFrame), _P, _Z, _P, _P, _P, _P, _ZP, _ZP]),
    "vem_blocks_alloc": (_I, [_C.POINTER(_BlocksParams), _C.POINTER(_P)]),
    "vem_blocks_free": (None, [_P]),
    "vem_blocks_count": (_Z, [_P, _ZP, _ZP]),
    "vem_blocks_set_simd": (_I, [_P, _I]),
    "vem_blocks_reduce": (_I, [_P, _P, _P, _C.POINTER(_D), _ZP]),
    "vem_blocks_read": (_I, [_P, _P, _P, _C.POINTER(_D), _P, _P, _C.POINTER(_C.c_float), _P, _ZP]),
    "vem_blocks_bright": (_I, [_P, _P, _D, _P, _P, _Z, _ZP, _ZP]),
    "vem_blocks_exclude": (_I, [_P, _P, _P, _Z, _P]),
    "vem_log_histogram": (_I, [_P, _Z, _Z, _P, _P, _C.POINTER(_C.c_float)]),
}
for _name, (_res, _args) in _SIGNATURES.items():
    _fn = getattr(_lib, _name)
    _fn.restype, _fn.argtypes = _res, _args


# ---- errors and array checks (bind_common.c) ----

def _raise(r, context=None):
    exc = VemError(context if context is not None else _lib.vem_result_string(r).decode())
    exc.code = r
    raise exc


def _raise_pixel(r, w, bad):
    _raise(r, "%s at pixel (row %d, column %d)" % (_lib.vem_result_string(r).decode(),
                                                   bad // w if w else 0, bad % w if w else 0))


_DTYPES = {"f": (_np.dtype(_np.float32), "float32"), "d": (_np.dtype(_np.float64), "float64"),
           "q": (_np.dtype(_np.int64), "int64"), "i": (_np.dtype(_np.int32), "int32"),
           "?": (_np.dtype(_np.bool_), "bool")}


def _array(obj, name, fmt, ndim, last=0, writable=False):
    """(array, address) of a C-contiguous array of the dtype `fmt` names; VemError otherwise."""
    want, dname = _DTYPES[fmt]
    a = obj if isinstance(obj, _np.ndarray) else None
    if a is None:
        try:
            a = _np.asarray(memoryview(obj))
        except TypeError:
            a = None
    if a is None or not a.flags.c_contiguous or (writable and not a.flags.writeable):
        raise VemError("%s must be a C-contiguous %s%s array" % (name, dname, " writable" if writable else ""))
    if a.dtype != want:
        raise VemError("%s must have dtype %s, got format '%s'" % (name, dname, a.dtype.char))
    if a.ndim != ndim or (last > 0 and a.shape[ndim - 1] != last):
        if last > 0:
            raise VemError("%s must have %d dimensions with last size %d, got ndim %d" % (name, ndim, last, a.ndim))
        raise VemError("%s must have %d dimensions, got %d" % (name, ndim, a.ndim))
    return a, a.ctypes.data


def _layout(v):
    if v not in (LAYOUT_LATLONG, LAYOUT_POLAR_HEMI):
        raise VemError("unknown map layout %d" % v)
    return int(v)


class _Context:
    """One native context: freed with its owner, used by one thread at a time (a second
    thread is refused, not queued, as the extension does)."""
    __slots__ = ("_ptr", "_free", "_lock", "w", "h", "params")

    def __init__(self, ptr, free):
        self._ptr, self._free, self._lock = ptr, free, _threading.Lock()

    def release(self):
        self._lock.release()

    def __del__(self):
        if self._ptr:
            self._free(self._ptr)
            self._ptr = None


class _Sampler(_Context):
    __slots__ = ()


class _Frame(_Context):
    __slots__ = ()


class _Cells(_Context):
    __slots__ = ()


class _FilterBank(_Context):
    __slots__ = ()


class _Clusterer(_Context):
    __slots__ = ()


class _Blocks(_Context):
    __slots__ = ("nb",)


def _acquire(ctx, cls, what, maker):
    if not isinstance(ctx, cls) or not ctx._ptr:
        raise VemError("%s must be a context from %s" % (what, maker))
    if not ctx._lock.acquire(blocking=False):
        raise VemError("%s context is in use by another thread" % what)
    return ctx


def _new_handle():
    return _C.c_void_p()


def _index():
    return _C.c_size_t(_NO_INDEX)


# ---- module functions (the names, arguments and results of vem_native_module.c) ----

def version():
    """Native library version string."""
    return _lib.vem_version().decode()


def pixel_pdf(rgb, pdf_out, layout, sanitize):
    """pixel_pdf(rgb, pdf_out, layout, sanitize) -> (total, changed): luminance x solid angle."""
    layout = _layout(layout)
    sanitize = bool(sanitize)
    rgb, prgb = _array(rgb, "rgb", "f", 3, 3, sanitize)
    pdf, ppdf = _array(pdf_out, "pdf_out", "d", 2, 0, True)
    if pdf.shape[0] != rgb.shape[0] or pdf.shape[1] != rgb.shape[1]:
        raise VemError("pdf_out must have shape (H, W) of rgb")
    if rgb.shape[0] > _MAX_MAP_SIDE or rgb.shape[1] > _MAX_MAP_SIDE:
        _raise(_ERR_SHAPE, "map side exceeds 65536 pixels")
    h, w = rgb.shape[0], rgb.shape[1]
    total, changed, bad = _C.c_double(), _C.c_size_t(), _index()
    r = _lib.vem_pixel_pdf(prgb, w, h, layout, int(sanitize), ppdf, total, changed, bad)
    if r in (_ERR_NONFINITE, _ERR_NEGATIVE):
        _raise_pixel(r, w, bad.value)
    if r:
        _raise(r)
    return total.value, changed.value


def pixel_solid_angle(layout, width, height, row):
    """pixel_solid_angle(layout, width, height, row) -> exact pixel solid angle in sr."""
    layout = _layout(layout)
    if width == 0 or height == 0 or row >= height or width > _MAX_MAP_SIDE or height > _MAX_MAP_SIDE:
        _raise(_ERR_SHAPE, "row outside the map or unusable map size")
    return _lib.vem_pixel_solid_angle(layout, width, height, row)


def filter_bank_alloc(b, a, capacity, channels):
    """filter_bank_alloc(b, a, capacity, channels) -> handle of a per-id IIR/FIR filter bank."""
    b, pb = _array(b, "b", "d", 1)
    a, pa = _array(a, "a", "d", 1)
    if not (1 <= b.shape[0] <= _FILTER_MAX_COEFFS and 1 <= a.shape[0] <= _FILTER_MAX_COEFFS
            and 1 <= capacity <= _FILTER_MAX_CAPACITY and 1 <= channels <= _FILTER_MAX_CHANNELS):
        raise VemError("filter bank needs 1..%d coefficients in b and a, capacity 1..%d, channels 1..%d"
                       % (_FILTER_MAX_COEFFS, _FILTER_MAX_CAPACITY, _FILTER_MAX_CHANNELS))
    opt = _FilterBankOptions(_C.sizeof(_FilterBankOptions), pb, b.shape[0], pa, a.shape[0], capacity, channels)
    h = _new_handle()
    r = _lib.vem_filter_bank_alloc(opt, h)
    if r:
        _raise(r, "filter coefficients must be finite with a[0] != 0" if r == _ERR_ARGUMENT else None)
    return _FilterBank(h.value, _lib.vem_filter_bank_free)


def filter_bank_step(bank, ids, values, restart, out):
    """filter_bank_step(bank, ids, values, restart, out): filter one frame (restart may be None)."""
    if not isinstance(bank, _FilterBank) or not bank._ptr:
        raise VemError("bank must be a handle from filter_bank_alloc")
    ids, pids = _array(ids, "ids", "q", 1)
    vals, pin = _array(values, "values", "d", 2)
    outa, pout = _array(out, "out", "d", 2, 0, True)
    prs = None
    if restart is not None:
        rs, prs = _array(restart, "restart", "i", 1)
    n = ids.shape[0]
    channels = _lib.vem_filter_bank_channels(bank._ptr)
    if (vals.shape[0] != n or outa.shape[0] != n or vals.shape[1] != outa.shape[1]
            or (restart is not None and rs.shape[0] != n) or n > _FILTER_MAX_CAPACITY
            or vals.shape[1] != channels):
        raise VemError("ids (n,), values (n, %d), out (n, %d) and restart (n,) must agree" % (channels, channels))
    if pin == pout and n > 0:
        raise VemError("out must not alias values")
    bad = _index()
    r = _lib.vem_filter_bank_step(bank._ptr, n, pids, pin, prs, pout, bad)
    if r == _ERR_ARGUMENT:
        raise VemError("light id at index %d is out of range or repeated in this frame" % bad.value)
    if r == _ERR_NONFINITE:
        raise VemError("non-finite value for the light at index %d" % bad.value)
    if r:
        _raise(r)


def filter_bank_reset(bank):
    """filter_bank_reset(bank): forget every id."""
    if not isinstance(bank, _FilterBank) or not bank._ptr:
        raise VemError("bank must be a handle from filter_bank_alloc")
    _lib.vem_filter_bank_reset(bank._ptr)


def _state_save(size_fn, save_fn, ptr):
    size = size_fn(ptr)
    buf = _C.create_string_buffer(size)
    r = save_fn(ptr, buf, size)
    if r:
        _raise(r)
    return buf.raw


def _state_bytes(state):
    data = bytes(memoryview(state))
    return data, _C.c_char_p(data)


def filter_bank_state(bank):
    """filter_bank_state(bank) -> bytes: the whole filter state, for a checkpoint."""
    if not isinstance(bank, _FilterBank) or not bank._ptr:
        raise VemError("bank must be a handle from filter_bank_alloc")
    return _state_save(_lib.vem_filter_bank_state_size, _lib.vem_filter_bank_state_save, bank._ptr)


def filter_bank_set_state(bank, state):
    """filter_bank_set_state(bank, state): continue from a state filter_bank_state returned."""
    if not isinstance(bank, _FilterBank) or not bank._ptr:
        raise VemError("bank must be a handle from filter_bank_alloc")
    data, p = _state_bytes(state)
    r = _lib.vem_filter_bank_state_load(bank._ptr, p, len(data))
    if r == _ERR_ARGUMENT:
        raise VemError("filter state of %d bytes does not belong to this bank (other coefficients, "
                       "capacity or channels; it needs %d)" % (len(data), _lib.vem_filter_bank_state_size(bank._ptr)))
    if r:
        _raise(r)


def clusterer_alloc(capacity):
    """clusterer_alloc(capacity) -> handle of a clustering workspace."""
    if not 1 <= capacity <= _CLUSTER_MAX_LIGHTS:
        raise VemError("clusterer capacity must be 1..%d lights" % _CLUSTER_MAX_LIGHTS)
    h = _new_handle()
    r = _lib.vem_clusterer_alloc(_ClustererOptions(_C.sizeof(_ClustererOptions), capacity), h)
    if r:
        _raise(r)
    return _Clusterer(h.value, _lib.vem_clusterer_free)


def cluster_lights(h, dirs, rgb, solid, eps, q, labels, first, dir_out, rgb_out, solid_out):
    """cluster_lights(h, dirs, rgb, solid, eps, q, labels, first, dir_out, rgb_out, solid_out) -> cluster count."""
    if not isinstance(h, _Clusterer) or not h._ptr:
        raise VemError("clusterer must be a handle from clusterer_alloc")
    eps = float(eps)
    d, pd = _array(dirs, "dirs", "d", 2, 3)
    c, pc = _array(rgb, "rgb", "d", 2, 3)
    ps = None
    if solid is not None:
        s, ps = _array(solid, "solid", "d", 1)
    lab, plab = _array(labels, "labels", "i", 1, 0, True)
    fi, pfi = _array(first, "first", "i", 1, 0, True)
    do, pdo = _array(dir_out, "dir_out", "d", 2, 3, True)
    ro, pro = _array(rgb_out, "rgb_out", "d", 2, 3, True)
    so, pso = _array(solid_out, "solid_out", "d", 1, 0, True)
    n = d.shape[0]
    room = min(q, n)
    if (c.shape[0] != n or (solid is not None and s.shape[0] != n) or lab.shape[0] != n
            or fi.shape[0] < room or do.shape[0] < room or ro.shape[0] < room or so.shape[0] < room):
        raise VemError("dirs, rgb, solid and labels need n rows; first, dir_out, rgb_out "
                       "and solid_out need min(n, q) = %d" % room)
    if n > _CLUSTER_MAX_LIGHTS:
        raise VemError("too many lights")
    k = _C.c_size_t()
    r = _lib.vem_cluster_lights(h._ptr, n, pd, pc, ps, eps, q, plab, pfi, pdo, pro, pso, k, None)
    if r == _ERR_ARGUMENT:
        raise VemError("clustering needs n <= the clusterer's capacity, q >= 1 and "
                       "0 <= eps <= pi (got n %d, q %d, eps %g)" % (n, q, eps))
    if r == _ERR_NONFINITE:
        raise VemError("a light direction, rgb or solid angle is NaN or Inf")
    if r:
        _raise(r)
    return k.value


def simd_best():
    """simd_best() -> the best SIMD build this CPU runs: 0 generic, 1 AVX2."""
    return _lib.vem_simd_best()


def sampler_set_simd(ctx, simd):
    """sampler_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."""
    if simd not in (0, 1):
        raise VemError("unknown SIMD build %r" % (simd,))
    b = _acquire(ctx, _Sampler, "sampler", "sampler_new")
    try:
        return _lib.vem_sampler_set_simd(b._ptr, simd)
    finally:
        b.release()


def cells_set_simd(ctx, simd):
    """cells_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."""
    if simd not in (0, 1):
        raise VemError("unknown SIMD build %r" % (simd,))
    b = _acquire(ctx, _Cells, "cells", "cells_new")
    try:
        return _lib.vem_cells_set_simd(b._ptr, simd)
    finally:
        b.release()


def blocks_set_simd(ctx, simd):
    """blocks_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."""
    if simd not in (0, 1):
        raise VemError("unknown SIMD build %r" % (simd,))
    b = _acquire(ctx, _Blocks, "blocks", "blocks_new")
    try:
        return _lib.vem_blocks_set_simd(b._ptr, simd)
    finally:
        b.release()


def sampler_new(max_width, max_height, max_lights):
    """sampler_new(max_width, max_height, max_lights) -> context (preallocated for that size)."""
    if not (1 <= max_width <= _MAX_MAP_SIDE and 1 <= max_height <= _MAX_MAP_SIDE):
        _raise(_ERR_SHAPE, "sampler map size must be 1 … 65536 per side")
    if not 1 <= max_lights <= _SAMPLER_MAX_LIGHTS:
        _raise(_ERR_ARGUMENT, "sampler light count must be 1 … 1048576")
    h = _new_handle()
    r = _lib.vem_sampler_alloc(_SamplerOptions(_C.sizeof(_SamplerOptions), max_width, max_height, max_lights), h)
    if r:
        _raise(r)
    return _Sampler(h.value, _lib.vem_sampler_free)


def sampler_build(ctx, rgb, layout, warp, sanitize):
    """sampler_build(ctx, rgb, layout, warp, sanitize) -> (total W/m^2, changed): CDF tables of a frame."""
    layout = _layout(layout)
    if warp not in (0, 1):
        raise VemError("unknown warp %d" % warp)
    sanitize = bool(sanitize)
    b = _acquire(ctx, _Sampler, "sampler", "sampler_new")
    try:
        m, pm = _array(rgb, "rgb", "f", 3, 3, sanitize)
        if m.shape[0] > _MAX_MAP_SIDE or m.shape[1] > _MAX_MAP_SIDE:
            _raise(_ERR_SHAPE, "map side exceeds 65536 pixels")
        h, w = m.shape[0], m.shape[1]
        total, changed, bad = _C.c_double(), _C.c_size_t(), _index()
        r = _lib.vem_sampler_build(b._ptr, pm, w, h, layout, int(warp), int(sanitize), total, changed, bad)
        if r in (_ERR_NONFINITE, _ERR_NEGATIVE):
            _raise_pixel(r, w, bad.value)
        if r == _ERR_SHAPE:
            _raise(r, "map of %d x %d pixels (W x H) is larger than the sampler context or empty" % (w, h))
        if r:
            _raise(r)
        return total.value, changed.value
    finally:
        b.release()


def sampler_warp(ctx, points, dirs_out, pixel_out):
    """sampler_warp(ctx, points, dirs_out, pixel_out|None): points of [0,1]^2 -> directions."""
    b = _acquire(ctx, _Sampler, "sampler", "sampler_new")
    try:
        pts, pp = _array(points, "points", "d", 2, 2)
        dirs, pdirs = _array(dirs_out, "dirs_out", "d", 2, 3, True)
        ppix = None
        if pixel_out is not None:
            pix, ppix = _array(pixel_out, "pixel_out", "i", 1, 0, True)
        if dirs.shape[0] != pts.shape[0] or (pixel_out is not None and pix.shape[0] != pts.shape[0]):
            raise VemError("output arrays must have one row per point")
        r = _lib.vem_sampler_warp(b._ptr, pp, pts.shape[0], pdirs, ppix, None)
        if r == _ERR_NONFINITE:
            _raise(r, "points hold NaN")
        if r == _ERR_ARGUMENT:
            _raise(r, "sampler has no frame built")
        if r:
            _raise(r)
    finally:
        b.release()


def sampler_invert(ctx, dirs, points_out):
    """sampler_invert(ctx, dirs, points_out): directions -> points of [0,1]^2."""
    b = _acquire(ctx, _Sampler, "sampler", "sampler_new")
    try:
        d, pd = _array(dirs, "dirs", "d", 2, 3)
        pts, pp = _array(points_out, "points_out", "d", 2, 2, True)
        if d.shape[0] != pts.shape[0]:
            raise VemError("points_out must have one row per direction")
        r = _lib.vem_sampler_invert(b._ptr, pd, d.shape[0], pp, None)
        if r == _ERR_NONFINITE:
            _raise(r, "directions hold NaN or Inf")
        if r == _ERR_ARGUMENT:
            _raise(r, "a direction has zero length, or the sampler has no frame built")
        if r:
            _raise(r)
    finally:
        b.release()


def sampler_lights(ctx, rgb, estimator, points, iterations, dirs_out, rgb_out, solid_out):
    """sampler_lights(ctx, rgb, estimator, points, iterations, dirs_out, rgb_out, solid_out) -> black."""
    if estimator not in (0, 1):
        raise VemError("unknown estimator %d" % estimator)
    if iterations > _SAMPLER_MAX_ITERATIONS:
        raise VemError("iterations must be 0 … %d" % _SAMPLER_MAX_ITERATIONS)
    b = _acquire(ctx, _Sampler, "sampler", "sampler_new")
    try:
        m, pm = _array(rgb, "rgb", "f", 3, 3)
        pts, pp = _array(points, "points", "d", 2, 2)
        do, pdo = _array(dirs_out, "dirs_out", "d", 2, 3, True)
        ro, pro = _array(rgb_out, "rgb_out", "d", 2, 3, True)
        so, pso = _array(solid_out, "solid_out", "d", 1, 0, True)
        n = pts.shape[0]
        if do.shape[0] != n or ro.shape[0] != n or so.shape[0] != n:
            raise VemError("output arrays must have one row per point")
        black = _C.c_int()
        r = _lib.vem_sampler_lights(b._ptr, pm, int(estimator), pp, n, iterations, pdo, pro, pso, black)
        if r == _ERR_NONFINITE:
            _raise(r, "points hold NaN")
        if r == _ERR_ARGUMENT:
            _raise(r, "light count is 0 or above the sampler context's maximum, or no frame is built")
        if r:
            _raise(r)
        return bool(black.value)
    finally:
        b.release()


def frame_alloc(max_width, max_height, max_lights, capacity, b, a, delay_frames):
    """frame_alloc(max_width, max_height, max_lights, capacity, b|None, a|None, delay_frames) -> context."""
    delay_frames = float(delay_frames)
    if not (1 <= max_width <= _MAX_MAP_SIDE and 1 <= max_height <= _MAX_MAP_SIDE):
        _raise(_ERR_SHAPE, "frame map size must be 1 … 65536 per side")
    if not (1 <= capacity <= _FILTER_MAX_CAPACITY and 1 <= max_lights <= capacity
            and max_lights <= _SAMPLER_MAX_LIGHTS):
        raise VemError("frame needs 1 <= max_lights (%d) <= capacity (%d) <= %d"
                       % (max_lights, capacity, _FILTER_MAX_CAPACITY))
    filtered = b is not None
    if filtered != (a is not None):
        raise VemError("filter b and a must both be given or both None")
    pb = pa = None
    nb = na = 0
    if filtered:
        b, pb = _array(b, "b", "d", 1)
        a, pa = _array(a, "a", "d", 1)
        nb, na = b.shape[0], a.shape[0]
        if not (1 <= nb <= _FILTER_MAX_COEFFS and 1 <= na <= _FILTER_MAX_COEFFS):
            raise VemError("filter needs 1 … %d coefficients in b and in a" % _FILTER_MAX_COEFFS)
        if not (delay_frames >= 0.0 and _np.isfinite(delay_frames)):
            raise VemError("filter delay must be finite and >= 0")
    opt = _FrameOptions(_C.sizeof(_FrameOptions), max_width, max_height, max_lights, capacity,
                        pb, nb, pa, na, delay_frames)
    h = _new_handle()
    r = _lib.vem_frame_alloc(opt, h)
    if r:
        _raise(r, "frame filter coefficients unusable (a[0] must be non-zero)" if r == _ERR_ARGUMENT else None)
    ctx = _Frame(h.value, _lib.vem_frame_free)
    # Defaults until frame_configure: the paper's estimator, automatic restarts, no clustering.
    ctx.params = _FrameParams(_C.sizeof(_FrameParams), 0, 0, 0, 0, 4, 1, 0.0, 4.0, 0, 1.85)
    return ctx


def frame_configure(ctx, layout, warp, estimator, sanitize, iterations, restart_mode, restart_deg,
                    restart_power_ratio, cluster_q, cluster_c_f):
    """frame_configure(ctx, layout, warp, estimator, ...): parameters of the following steps."""
    layout = _layout(layout)
    restart_deg, ratio, c_f = float(restart_deg), float(restart_power_ratio), float(cluster_c_f)
    if warp not in (0, 1):
        raise VemError("unknown warp %d" % warp)
    if estimator not in (0, 1):
        raise VemError("unknown estimator %d" % estimator)
    if iterations > _SAMPLER_MAX_ITERATIONS:
        raise VemError("iterations must be 0 … %d" % _SAMPLER_MAX_ITERATIONS)
    if restart_mode not in (0, 1, 2):
        raise VemError("unknown restart mode %d" % restart_mode)
    if restart_mode == 2 and not _np.isfinite(restart_deg):
        raise VemError("restart angle must be finite, got %g" % restart_deg)
    if ratio != ratio:
        raise VemError("restart power ratio must not be NaN")
    if cluster_q > _CLUSTER_MAX_LIGHTS:
        raise VemError("cluster count Q must be 0 … %d" % _CLUSTER_MAX_LIGHTS)
    if cluster_q > 0 and not (_np.isfinite(c_f) and c_f > 0.0):
        raise VemError("cluster c_f must be finite and > 0, got %g" % c_f)
    b = _acquire(ctx, _Frame, "frame", "frame_alloc")
    b.params = _FrameParams(_C.sizeof(_FrameParams), layout, int(warp), int(estimator),
                            1 if sanitize else 0, iterations, int(restart_mode), restart_deg, ratio,
                            cluster_q, c_f)
    b.release()


def frame_reserve(ctx, max_width, max_height, max_lights):
    """frame_reserve(ctx, max_width, max_height, max_lights): grow the context, keeping its state."""
    if max_width > _MAX_MAP_SIDE or max_height > _MAX_MAP_SIDE:
        _raise(_ERR_SHAPE, "map side exceeds 65536 pixels")
    if max_lights > 0xFFFFFFFF:
        raise VemError("light count %d too large" % max_lights)
    b = _acquire(ctx, _Frame, "frame", "frame_alloc")
    try:
        r = _lib.vem_frame_reserve(b._ptr, max_width, max_height, max_lights)
    finally:
        b.release()
    if r == _ERR_ARGUMENT:
        raise VemError("frame cannot hold %d lights (above its capacity)" % max_lights)
    if r:
        _raise(r)


def frame_set_simd(ctx, simd):
    """frame_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."""
    if simd not in (0, 1):
        raise VemError("unknown SIMD build %r" % (simd,))
    b = _acquire(ctx, _Frame, "frame", "frame_alloc")
    try:
        return _lib.vem_frame_set_simd(b._ptr, simd)
    finally:
        b.release()


def frame_reset(ctx):
    """frame_reset(ctx): forget every light (a new shot)."""
    b = _acquire(ctx, _Frame, "frame", "frame_alloc")
    _lib.vem_frame_reset(b._ptr)
    b.release()


def frame_state(ctx):
    """frame_state(ctx) -> bytes: the temporal state, for a checkpoint."""
    b = _acquire(ctx, _Frame, "frame", "frame_alloc")
    try:
        return _state_save(_lib.vem_frame_state_size, _lib.vem_frame_state_save, b._ptr)
    finally:
        b.release()


def frame_set_state(ctx, state):
    """frame_set_state(ctx, state): continue from a state frame_state returned."""
    b = _acquire(ctx, _Frame, "frame", "frame_alloc")
    try:
        data, p = _state_bytes(state)
        r = _lib.vem_frame_state_load(b._ptr, p, len(data))
    finally:
        b.release()
    if r == _ERR_ARGUMENT:
        raise VemError("frame state of %d bytes does not belong to this context "
                       "(other filter or capacity, or more lights than it holds)" % len(data))
    if r:
        _raise(r)


_STEP_SPEC = (("rgb", "f", 3, 3, False, False), ("points", "d", 2, 2, False, False),
              ("ids_out", "q", 1, 0, True, False), ("dirs_out", "d", 2, 3, True, False),
              ("rgb_out", "d", 2, 3, True, False), ("solid_out", "d", 1, 0, True, False),
              ("labels_out", "i", 1, 0, True, True), ("raw_dirs_out", "d", 2, 3, True, True),
              ("raw_rgb_out", "d", 2, 3, True, True), ("raw_solid_out", "d", 1, 0, True, True))


def frame_step(ctx, rgb, points, ids_out, dirs_out, rgb_out, solid_out, labels_out, raw_dirs,
               raw_rgb, raw_solid):
    """frame_step(ctx, rgb, points, ids_out, ...) -> (count, restarted, delay_frames, total,
    filtered_total, eps, sanitized, raw_black, black)."""
    b = _acquire(ctx, _Frame, "frame", "frame_alloc")
    try:
        objs = (rgb, points, ids_out, dirs_out, rgb_out, solid_out, labels_out, raw_dirs, raw_rgb, raw_solid)
        sanitize = b.params.sanitize == 1
        arrs, ptrs = [None] * 10, [None] * 10
        for i, (name, fmt, nd, last, wr, optional) in enumerate(_STEP_SPEC):
            if optional and objs[i] is None:
                continue
            arrs[i], ptrs[i] = _array(objs[i], name, fmt, nd, last, wr or (i == 0 and sanitize))
        m = arrs[0]
        if m.shape[0] > _MAX_MAP_SIDE or m.shape[1] > _MAX_MAP_SIDE:
            _raise(_ERR_SHAPE, "map side exceeds 65536 pixels")
        n = arrs[1].shape[0]
        if n < 1 or n > 0xFFFFFFFF:
            raise VemError("frame needs at least one point, got %d" % n)
        for i in range(2, 10):
            if arrs[i] is not None and arrs[i].shape[0] != n:
                raise VemError("%s must have one row per point (%d), got %d" % (_STEP_SPEC[i][0], n, arrs[i].shape[0]))
        h, w = m.shape[0], m.shape[1]
        out = _FrameOut(*ptrs[2:10])
        bad = _index()
        r = _lib.vem_frame_step(b._ptr, ptrs[0], w, h, b.params, ptrs[1], n, out, bad)
        if r in (_ERR_NEGATIVE, _ERR_NONFINITE) and bad.value != _NO_INDEX:
            _raise_pixel(r, w, bad.value)
        if r == _ERR_SHAPE:
            _raise(r, "map of %d x %d pixels (W x H) is larger than the frame context or empty" % (w, h))
        if r == _ERR_ARGUMENT:
            raise VemError("%d lights: above the frame context's maximum" % n)
        if r == _ERR_NONFINITE:
            _raise(r, "points hold NaN")
        if r:
            _raise(r)
        return (out.count, out.restarted, out.delay_frames, out.total, out.filtered_total, out.eps,
                out.sanitized, out.raw_black, out.black)
    finally:
        b.release()


def cells_new(width, height, pix, size, omega, max_lights):
    """cells_new(width, height, pix, size, omega, max_lights) -> context of the tracked cells."""
    if not (1 <= width <= _MAX_MAP_SIDE and 1 <= height <= _MAX_MAP_SIDE):
        _raise(_ERR_SHAPE, "cells field size must be 1 … 65536 per side")
    if not 1 <= max_lights <= _CELLS_MAX_LIGHTS:
        _raise(_ERR_ARGUMENT, "cells light capacity must be 1 … 1048576")
    p, pp = _array(pix, "pix", "d", 2, 3)
    s, ps = _array(size, "size", "d", 1)
    o, po = _array(omega, "omega", "d", 1)
    n = width * height
    if p.shape[0] != n or s.shape[0] != n or o.shape[0] != n:
        raise VemError("pix, size and omega need width × height = %d rows, got %d, %d, %d"
                       % (n, p.shape[0], s.shape[0], o.shape[0]))
    h, bad = _new_handle(), _index()
    r = _lib.vem_cells_alloc(_CellsOptions(_C.sizeof(_CellsOptions), width, height, pp, ps, po, max_lights), h, bad)
    if r:
        if bad.value != _NO_INDEX:
            raise VemError("cells field: pixel %d (row %d, column %d) has a %s "
                           "(pix must be unit vectors, size finite > 0, omega finite >= 0)"
                           % (bad.value, bad.value // width, bad.value % width,
                              "NaN or Inf entry" if r == _ERR_NONFINITE else "value out of range"))
        _raise(r)
    ctx = _Cells(h.value, _lib.vem_cells_free)
    ctx.w, ctx.h = width, height
    return ctx


def _light_error(r, bad, m, cap):
    if bad == _NO_INDEX:
        raise VemError("light count must be 1 … %d (the context's capacity), got %d" % (cap, m))
    if r == _ERR_NONFINITE:
        raise VemError("light direction %d is NaN or Inf" % bad)
    raise VemError("light direction %d is not a unit vector" % bad)


def cells_assign(ctx, dirs, soft, first, second, weight):
    """cells_assign(ctx, dirs, soft, first, second, weight): two nearest lights per pixel and the first's share."""
    b = _acquire(ctx, _Cells, "cells", "cells_new")
    try:
        d, pd = _array(dirs, "dirs", "d", 2, 3)
        f, pf = _array(first, "first", "i", 1, 0, True)
        s, ps = _array(second, "second", "i", 1, 0, True)
        wt, pw = _array(weight, "weight", "d", 1, 0, True)
        n, m = _lib.vem_cells_pixels(b._ptr), d.shape[0]
        if f.shape[0] != n or s.shape[0] != n or wt.shape[0] != n:
            raise VemError("first, second and weight need one entry per pixel (%d)" % n)
        cap = _lib.vem_cells_capacity(b._ptr)
        if m < 1 or m > cap:
            _light_error(_ERR_ARGUMENT, _NO_INDEX, m, cap)
        bad = _index()
        r = _lib.vem_cells_assign(b._ptr, pd, m, 1 if soft else 0, pf, ps, pw, bad)
        if r:
            _light_error(r, bad.value, m, cap)
    finally:
        b.release()


def _step_lights(b, lights, iterations):
    m = lights[0].shape[0]
    if any(a.shape[0] != m for a in lights[1:]):
        raise VemError("dirs_out, rgb_out, solid_out and spread_out need one row per light (%d)" % m)
    cap = _lib.vem_cells_capacity(b._ptr)
    if m < 1 or m > cap:
        _light_error(_ERR_ARGUMENT, _NO_INDEX, m, cap)
    if iterations > _CELLS_MAX_ITERATIONS:
        raise VemError("iterations must be 0 … %d, got %d" % (_CELLS_MAX_ITERATIONS, iterations))
    return m, cap


def _step_error(b, r, bad_light, bad_pixel, m, cap):
    if bad_pixel != _NO_INDEX:
        _raise_pixel(r, b.w, bad_pixel)
    _light_error(r, bad_light, m, cap)


_LIGHT_OUT = (("dirs_out", 2, 3), ("rgb_out", 2, 3), ("solid_out", 1, 0), ("spread_out", 1, 0))


def _light_arrays(dirs_in, outs):
    arrs = [_array(dirs_in, "dirs_in", "d", 2, 3)]
    for obj, (name, nd, last) in zip(outs, _LIGHT_OUT):
        arrs.append(_array(obj, name, "d", nd, last, True))
    return [a for a, _ in arrs], [p for _, p in arrs]


def cells_step(ctx, rgb_w, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out, spread_out):
    """cells_step(ctx, rgb_w, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out, spread_out):
    Lloyd steps, then per-cell rgb (W/m²), solid angle (sr) and spread (W/m²)."""
    b = _acquire(ctx, _Cells, "cells", "cells_new")
    try:
        rw, prw = _array(rgb_w, "rgb_w", "d", 2, 3)
        lights, ptrs = _light_arrays(dirs_in, (dirs_out, rgb_out, solid_out, spread_out))
        n = _lib.vem_cells_pixels(b._ptr)
        if rw.shape[0] != n:
            raise VemError("rgb_w must have one row per pixel of the %d × %d field (%d), got %d"
                           % (b.w, b.h, n, rw.shape[0]))
        m, cap = _step_lights(b, lights, iterations)
        bl, bp = _index(), _index()
        r = _lib.vem_cells_step(b._ptr, prw, ptrs[0], m, iterations, 1 if soft else 0, *ptrs[1:], bl, bp)
        if r:
            _step_error(b, r, bl.value, bp.value, m, cap)
    finally:
        b.release()


def cells_step_map(ctx, rgb, mask, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out, spread_out):
    """cells_step_map(ctx, rgb, mask, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out,
    spread_out): cells_step on the float32 (H, W, 3) radiance map, rgb·Ω and the mask applied in C."""
    b = _acquire(ctx, _Cells, "cells", "cells_new")
    try:
        m_, pm = _array(rgb, "rgb", "f", 3, 3)
        if m_.shape[0] != b.h or m_.shape[1] != b.w:
            raise VemError("rgb must be %d × %d × 3 (the field), got %d × %d × 3" % (b.h, b.w, m_.shape[0], m_.shape[1]))
        pmask = None
        if mask is not None:
            k, pmask = _array(mask, "mask", "?", 2)
            if k.shape[0] != b.h or k.shape[1] != b.w:
                raise VemError("mask must be %d × %d (the field), got %d × %d" % (b.h, b.w, k.shape[0], k.shape[1]))
        lights, ptrs = _light_arrays(dirs_in, (dirs_out, rgb_out, solid_out, spread_out))
        m, cap = _step_lights(b, lights, iterations)
        bl, bp = _index(), _index()
        r = _lib.vem_cells_step_map(b._ptr, pm, pmask, ptrs[0], m, iterations, 1 if soft else 0,
                                    *ptrs[1:], bl, bp)
        if r:
            _step_error(b, r, bl.value, bp.value, m, cap)
    finally:
        b.release()


class _CellsMap(_C.Structure):
    _fields_ = [("struct_size", _C.c_size_t), ("rgb", _C.c_void_p), ("mask", _C.c_void_p),
                ("held", _C.c_void_p), ("iterations", _C.c_size_t), ("soft", _C.c_int),
                ("same_frame", _C.c_int)]


def cells_step_shared(ctx, rgb, held, dirs_in, iterations, soft, same_frame, dirs_out, rgb_out, solid_out,
                      spread_out):
    """cells_step_shared(ctx, rgb, held, dirs_in, iterations, soft, same_frame, dirs_out, rgb_out,
    solid_out, spread_out): cells_step_map on the map the cells share with the sources (held:
    float64 (H, W) share of each pixel the sources hold, or None); same_frame: the previous
    call's map again, its read reused."""
    b = _acquire(ctx, _Cells, "cells", "cells_new")
    try:
        m_, pm = _array(rgb, "rgb", "f", 3, 3)
        if m_.shape[0] != b.h or m_.shape[1] != b.w:
            raise VemError("rgb must be %d × %d × 3 (the field), got %d × %d × 3" % (b.h, b.w, m_.shape[0], m_.shape[1]))
        ph = None
        if held is not None:
            k, ph = _array(held, "held", "d", 2)
            if k.shape[0] != b.h or k.shape[1] != b.w:
                raise VemError("held must be %d × %d (the field), got %d × %d" % (b.h, b.w, k.shape[0], k.shape[1]))
        lights, ptrs = _light_arrays(dirs_in, (dirs_out, rgb_out, solid_out, spread_out))
        m, cap = _step_lights(b, lights, iterations)
        mp = _CellsMap(_C.sizeof(_CellsMap), pm, None, ph, iterations, 1 if soft else 0,
                       1 if same_frame else 0)
        bl, bp = _index(), _index()
        r = _lib.vem_cells_step_shared(b._ptr, _C.byref(mp), ptrs[0], m, *ptrs[1:], bl, bp)
        if r:
            _step_error(b, r, bl.value, bp.value, m, cap)
    finally:
        b.release()


def cells_step_frame(ctx, sums, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out, spread_out,
                     same_frame=False):
    """cells_step_frame(ctx, sums, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out,
    spread_out[, same_frame]): cells_step on (P, 6) rgb·Ω and first moments per field pixel (a
    block level); same_frame: sums are the previous call's, whose read is reused."""
    b = _acquire(ctx, _Cells, "cells", "cells_new")
    try:
        sm, psm = _array(sums, "sums", "d", 2, 6)
        lights, ptrs = _light_arrays(dirs_in, (dirs_out, rgb_out, solid_out, spread_out))
        n = _lib.vem_cells_pixels(b._ptr)
        if sm.shape[0] != n:
            raise VemError("sums must have one row per pixel of the %d × %d field (%d), got %d"
                           % (b.w, b.h, n, sm.shape[0]))
        m, cap = _step_lights(b, lights, iterations)
        fr = _CellsFrame(_C.sizeof(_CellsFrame), psm, psm + 3 * 8, 6, iterations, 1 if soft else 0,
                         1 if same_frame else 0)
        bl, bp = _index(), _index()
        r = _lib.vem_cells_step_frame(b._ptr, _C.byref(fr), ptrs[0], m, *ptrs[1:], bl, bp)
        if r:
            _step_error(b, r, bl.value, bp.value, m, cap)
    finally:
        b.release()


# ---- the map's block level (bind_blocks.c) ----

def blocks_new(layout, width, height, block):
    """blocks_new(layout, width, height, block) -> context of a map's block level."""
    p = _BlocksParams(_C.sizeof(_BlocksParams), _layout(layout), width, height, block)
    h = _new_handle()
    r = _lib.vem_blocks_alloc(_C.byref(p), _C.byref(h))
    if r:
        _raise(r, "blocks: map must be 1 … 65536 per side" if r == 2   # VEM_ERR_SHAPE
               else ("blocks: block side must be 1 … 65536" if r == 1 else None))   # VEM_ERR_ARGUMENT
    ctx = _Blocks(h.value, _lib.vem_blocks_free)
    ctx.w, ctx.h = int(width), int(height)
    ctx.nb = int(_lib.vem_blocks_count(h.value, None, None))
    return ctx


def _blocks_map(b, rgb):
    m, pm = _array(rgb, "rgb", "f", 3, 3)
    if m.shape[0] != b.h or m.shape[1] != b.w:
        raise VemError("rgb must be %d × %d × 3 (the context's map), got %d × %d × 3"
                       % (b.h, b.w, m.shape[0], m.shape[1]))
    return pm


def _blocks_sums(b, sums):
    s, ps = _array(sums, "sums", "d", 2, 6, True)
    if s.shape[0] != b.nb:
        raise VemError("sums must have one row per block (%d), got %d" % (b.nb, s.shape[0]))
    return ps


def blocks_reduce(ctx, rgb, sums):
    """blocks_reduce(ctx, rgb, sums) -> total: one read of the map into per-block rgb·Ω and first moments."""
    b = _acquire(ctx, _Blocks, "blocks", "blocks_new")
    try:
        pm, ps = _blocks_map(b, rgb), _blocks_sums(b, sums)
        total, bad = _D(0.0), _index()
        r = _lib.vem_blocks_reduce(b._ptr, pm, ps, _C.byref(total), _C.byref(bad))
        if r:
            if bad.value != _NO_INDEX:
                _raise_pixel(r, b.w, bad.value)
            _raise(r)
        return total.value
    finally:
        b.release()


def blocks_read(ctx, rgb, sums, row_weight, hist, copy):
    """blocks_read(ctx, rgb, sums, row_weight|None, hist|None, copy|None) -> (total, top): blocks_reduce
    and, in the same read, log_histogram of the map with row_weight (top: its largest luminance)
    and a copy of it."""
    b = _acquire(ctx, _Blocks, "blocks", "blocks_new")
    try:
        pm, ps = _blocks_map(b, rgb), _blocks_sums(b, sums)
        pw = ph = pc = None
        if hist is not None:
            if row_weight is None:
                raise VemError("a histogram needs row_weight")
            wt, pw = _array(row_weight, "row_weight", "d", 1)
            hs, ph = _array(hist, "hist", "d", 1, 0, True)
            if wt.shape[0] != b.h:
                raise VemError("row_weight must have one value per row (%d), got %d" % (b.h, wt.shape[0]))
            if hs.shape[0] != LOG_HIST_BINS:
                raise VemError("hist must have %d bins, got %d" % (LOG_HIST_BINS, hs.shape[0]))
        if copy is not None:
            cp, pc = _array(copy, "copy", "f", 3, 3, True)
            if cp.shape[0] != b.h or cp.shape[1] != b.w:
                raise VemError("copy must be %d × %d × 3 (the context's map)" % (b.h, b.w))
            if pc == pm:
                raise VemError("copy must not be rgb itself")
        total, top, bad = _D(0.0), _C.c_float(0.0), _index()
        r = _lib.vem_blocks_read(b._ptr, pm, ps, _C.byref(total), pw, ph, _C.byref(top), pc, _C.byref(bad))
        if r:
            if bad.value != _NO_INDEX:
                _raise_pixel(r, b.w, bad.value)
            _raise(r, "a luminance overflows float32" if r == _ERR_NONFINITE else None)
        return total.value, float(top.value)
    finally:
        b.release()


def blocks_bright(ctx, rgb, threshold, pixels, component):
    """blocks_bright(ctx, rgb, threshold, pixels, component) -> (count, components): bright pixels
    of the last reduced map and their connected components."""
    b = _acquire(ctx, _Blocks, "blocks", "blocks_new")
    try:
        pm = _blocks_map(b, rgb)
        px, ppx = _array(pixels, "pixels", "i", 1, 0, True)
        cp, pcp = _array(component, "component", "i", 1, 0, True)
        if px.shape[0] != cp.shape[0]:
            raise VemError("pixels and component need the same length")
        n, k = _C.c_size_t(0), _C.c_size_t(0)
        r = _lib.vem_blocks_bright(b._ptr, pm, float(threshold), ppx, pcp, px.shape[0], _C.byref(n), _C.byref(k))
        if r:
            raise VemError("blocks_bright: no reduced frame, a NaN threshold or more than %d "
                           "bright pixels" % px.shape[0])
        return n.value, k.value
    finally:
        b.release()


def blocks_exclude(ctx, rgb, pixels, sums):
    """blocks_exclude(ctx, rgb, pixels, sums): the blocks holding pixels summed again without them."""
    b = _acquire(ctx, _Blocks, "blocks", "blocks_new")
    try:
        pm = _blocks_map(b, rgb)
        px, ppx = _array(pixels, "pixels", "i", 1)
        ps = _blocks_sums(b, sums)
        r = _lib.vem_blocks_exclude(b._ptr, pm, ppx, px.shape[0], ps)
        if r:
            raise VemError("blocks_exclude: no reduced frame or a pixel index past the map")
    finally:
        b.release()


# ---- log-luminance histogram (vem_loghist.c) ----

def log_histogram(rgb, row_weight, hist):
    """log_histogram(rgb, row_weight, hist) -> top: adds each pixel's row weight to its absolute
    1/64-stop log2-luminance bin; the largest luminance."""
    m, pm = _array(rgb, "rgb", "f", 3, 3)
    wt, pw = _array(row_weight, "row_weight", "d", 1)
    hs, ph = _array(hist, "hist", "d", 1, 0, True)
    if wt.shape[0] != m.shape[0]:
        raise VemError("row_weight must have one value per row (%d), got %d" % (m.shape[0], wt.shape[0]))
    if hs.shape[0] != LOG_HIST_BINS:
        raise VemError("hist must have %d bins, got %d" % (LOG_HIST_BINS, hs.shape[0]))
    top = _C.c_float(0.0)
    r = _lib.vem_log_histogram(pm, m.shape[1], m.shape[0], pw, ph, _C.byref(top))
    if r:
        _raise(r, "log_histogram: a luminance is NaN, negative or Inf" if r == _ERR_NONFINITE else None)
    return float(top.value)
