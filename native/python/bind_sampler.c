/* Binding of the sampler context (vem_sampler_*): a capsule owns one context; calls take numpy
 * arrays through the buffer protocol, release the GIL and raise VemError. A context used by two
 * threads at once is refused (VemError) instead of racing. */
#include "bind_common.h"

#define CAPSULE_NAME "vem_native.sampler"

typedef struct { vem_sampler *s; int busy; } sampler_box;

static void box_free(PyObject *cap)
{
    sampler_box *b = PyCapsule_GetPointer(cap, CAPSULE_NAME);
    if (!b) { PyErr_Clear(); return; }
    vem_sampler_free(b->s);
    PyMem_Free(b);
}

/* Take the context out of its capsule and mark it busy; NULL with VemError set. */
static sampler_box *box_acquire(PyObject *module, PyObject *cap)
{
    sampler_box *b = PyCapsule_IsValid(cap, CAPSULE_NAME) ? PyCapsule_GetPointer(cap, CAPSULE_NAME) : NULL;
    if (!b) { PyErr_Clear(); vem_bind_error(module, "sampler must be a context from sampler_new"); return NULL; }
    if (b->busy) { vem_bind_error(module, "sampler context is in use by another thread"); return NULL; }
    b->busy = 1;
    return b;
}

/* sampler_new(max_width, max_height, max_lights) -> context */
static PyObject *py_sampler_new(PyObject *module, PyObject *args)
{
    unsigned long w, h, n;
    if (!PyArg_ParseTuple(args, "kkk", &w, &h, &n)) return NULL;
    if (w == 0 || h == 0 || w > VEM_MAX_MAP_SIDE || h > VEM_MAX_MAP_SIDE)
        return vem_bind_raise(module, VEM_ERR_SHAPE, "sampler map size must be 1 … 65536 per side");
    if (n == 0 || n > VEM_SAMPLER_MAX_LIGHTS)
        return vem_bind_raise(module, VEM_ERR_ARGUMENT, "sampler light count must be 1 … 1048576");
    sampler_box *b = PyMem_Malloc(sizeof *b);
    if (!b) return PyErr_NoMemory();
    b->busy = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), w, h, n}, &b->s);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) { PyMem_Free(b); return vem_bind_raise(module, r, NULL); }
    PyObject *cap = PyCapsule_New(b, CAPSULE_NAME, box_free);
    if (!cap) { vem_sampler_free(b->s); PyMem_Free(b); }
    return cap;
}

/* sampler_build(ctx, rgb, layout, warp, sanitize) -> (total, changed) */
static PyObject *py_sampler_build(PyObject *module, PyObject *args)
{
    PyObject *cap, *rgb_obj;
    long layout_l, warp_l;
    int sanitize;
    if (!PyArg_ParseTuple(args, "OOllp", &cap, &rgb_obj, &layout_l, &warp_l, &sanitize)) return NULL;
    vem_map_layout layout;
    if (vem_bind_layout(module, layout_l, &layout) != 0) return NULL;
    if (warp_l != VEM_WARP_HDS && warp_l != VEM_WARP_STANDARD)
        return vem_bind_error(module, "unknown warp %ld", warp_l);
    sampler_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    PyObject *result = NULL;
    Py_buffer rgb;
    if (vem_bind_get_array(module, rgb_obj, &rgb, "rgb", 'f', 3, 3, sanitize) != 0) { b->busy = 0; return NULL; }
    if (rgb.shape[0] > (Py_ssize_t)VEM_MAX_MAP_SIDE || rgb.shape[1] > (Py_ssize_t)VEM_MAX_MAP_SIDE) {
        vem_bind_raise(module, VEM_ERR_SHAPE, "map side exceeds 65536 pixels");
        goto done;
    }
    uint32_t h = (uint32_t)rgb.shape[0], w = (uint32_t)rgb.shape[1];
    double total = 0.0;
    size_t changed = 0, bad = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_sampler_build(b->s, (float *)rgb.buf, w, h, layout, (vem_warp)warp_l,
                          sanitize ? VEM_SANITIZE_ZERO : VEM_SANITIZE_NONE, &total, &changed, &bad);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_NONFINITE || r == VEM_ERR_NEGATIVE) {
        vem_bind_raise_pixel(module, r, w, bad);
        goto done;
    }
    if (r == VEM_ERR_SHAPE) {
        char msg[160];
        PyOS_snprintf(msg, sizeof msg, "map of %u x %u pixels (W x H) is larger than the sampler context or empty", w, h);
        vem_bind_raise(module, r, msg);
        goto done;
    }
    if (r != VEM_OK) { vem_bind_raise(module, r, NULL); goto done; }
    result = Py_BuildValue("(dK)", total, (unsigned long long)changed);
done:
    PyBuffer_Release(&rgb);
    b->busy = 0;
    return result;
}

/* sampler_warp(ctx, points (N,2) f8, dirs_out (N,3) f8, pixel_out (N,) i4 or None) */
static PyObject *py_sampler_warp(PyObject *module, PyObject *args)
{
    PyObject *cap, *pts_obj, *dir_obj, *pix_obj;
    if (!PyArg_ParseTuple(args, "OOOO", &cap, &pts_obj, &dir_obj, &pix_obj)) return NULL;
    sampler_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    PyObject *result = NULL;
    Py_buffer pts, dirs, pix;
    int have_pix = pix_obj != Py_None, got_dirs = 0, got_pix = 0;
    if (vem_bind_get_array(module, pts_obj, &pts, "points", 'd', 2, 2, 0) != 0) { b->busy = 0; return NULL; }
    if (vem_bind_get_array(module, dir_obj, &dirs, "dirs_out", 'd', 2, 3, 1) != 0) goto done;
    got_dirs = 1;
    if (have_pix) {
        if (vem_bind_get_array(module, pix_obj, &pix, "pixel_out", 'i', 1, 0, 1) != 0) goto done;
        got_pix = 1;
    }
    if (dirs.shape[0] != pts.shape[0] || (have_pix && pix.shape[0] != pts.shape[0])) {
        vem_bind_error(module, "output arrays must have one row per point");
        goto done;
    }
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_sampler_warp(b->s, pts.buf, (size_t)pts.shape[0], dirs.buf, have_pix ? pix.buf : NULL, NULL);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_NONFINITE) vem_bind_raise(module, r, "points hold NaN");
    else if (r == VEM_ERR_ARGUMENT) vem_bind_raise(module, r, "sampler has no frame built");
    else if (r != VEM_OK) vem_bind_raise(module, r, NULL);
    else result = Py_NewRef(Py_None);
done:
    if (got_pix) PyBuffer_Release(&pix);
    if (got_dirs) PyBuffer_Release(&dirs);
    PyBuffer_Release(&pts);
    b->busy = 0;
    return result;
}

/* sampler_invert(ctx, dirs (N,3) f8, points_out (N,2) f8) */
static PyObject *py_sampler_invert(PyObject *module, PyObject *args)
{
    PyObject *cap, *dir_obj, *pts_obj;
    if (!PyArg_ParseTuple(args, "OOO", &cap, &dir_obj, &pts_obj)) return NULL;
    sampler_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    PyObject *result = NULL;
    Py_buffer dirs, pts;
    if (vem_bind_get_array(module, dir_obj, &dirs, "dirs", 'd', 2, 3, 0) != 0) { b->busy = 0; return NULL; }
    if (vem_bind_get_array(module, pts_obj, &pts, "points_out", 'd', 2, 2, 1) != 0) {
        PyBuffer_Release(&dirs); b->busy = 0; return NULL;
    }
    if (dirs.shape[0] != pts.shape[0]) { vem_bind_error(module, "points_out must have one row per direction"); goto done; }
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_sampler_invert(b->s, dirs.buf, (size_t)dirs.shape[0], pts.buf, NULL);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_NONFINITE) vem_bind_raise(module, r, "directions hold NaN or Inf");
    else if (r == VEM_ERR_ARGUMENT) vem_bind_raise(module, r, "a direction has zero length, or the sampler has no frame built");
    else if (r != VEM_OK) vem_bind_raise(module, r, NULL);
    else result = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&pts);
    PyBuffer_Release(&dirs);
    b->busy = 0;
    return result;
}

/* sampler_lights(ctx, rgb, estimator, points, iterations, dirs_out, rgb_out, solid_out) -> black */
static PyObject *py_sampler_lights(PyObject *module, PyObject *args)
{
    PyObject *cap, *rgb_obj, *pts_obj, *dir_obj, *out_obj, *sol_obj;
    long est;
    unsigned long iters;
    if (!PyArg_ParseTuple(args, "OOlOkOOO", &cap, &rgb_obj, &est, &pts_obj, &iters, &dir_obj,
                          &out_obj, &sol_obj)) return NULL;
    if (est != VEM_ESTIMATOR_PAPER && est != VEM_ESTIMATOR_CELL) return vem_bind_error(module, "unknown estimator %ld", est);
    if (iters > VEM_SAMPLER_MAX_ITERATIONS) return vem_bind_error(module, "iterations must be 0 … %u", VEM_SAMPLER_MAX_ITERATIONS);
    sampler_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    PyObject *result = NULL;
    Py_buffer bufs[5];
    int got = 0;
    struct { PyObject *o; const char *name; char f; int nd; Py_ssize_t last; int wr; } spec[5] = {
        {rgb_obj, "rgb", 'f', 3, 3, 0}, {pts_obj, "points", 'd', 2, 2, 0},
        {dir_obj, "dirs_out", 'd', 2, 3, 1}, {out_obj, "rgb_out", 'd', 2, 3, 1},
        {sol_obj, "solid_out", 'd', 1, 0, 1}};
    for (; got < 5; ++got)
        if (vem_bind_get_array(module, spec[got].o, &bufs[got], spec[got].name, spec[got].f,
                               spec[got].nd, spec[got].last, spec[got].wr) != 0) goto done;
    Py_ssize_t n = bufs[1].shape[0];
    if (bufs[2].shape[0] != n || bufs[3].shape[0] != n || bufs[4].shape[0] != n) {
        vem_bind_error(module, "output arrays must have one row per point");
        goto done;
    }
    int black = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_sampler_lights(b->s, bufs[0].buf, (vem_estimator)est, bufs[1].buf, (size_t)n,
                           (uint32_t)iters, bufs[2].buf, bufs[3].buf, bufs[4].buf, &black);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_NONFINITE) vem_bind_raise(module, r, "points hold NaN");
    else if (r == VEM_ERR_ARGUMENT)
        vem_bind_raise(module, r, "light count is 0 or above the sampler context's maximum, or no frame is built");
    else if (r != VEM_OK) vem_bind_raise(module, r, NULL);
    else result = PyBool_FromLong(black);
done:
    while (got-- > 0) PyBuffer_Release(&bufs[got]);
    b->busy = 0;
    return result;
}

/* sampler_set_simd(ctx, simd) -> simd in effect */
static PyObject *py_sampler_set_simd(PyObject *module, PyObject *args)
{
    PyObject *cap;
    long simd;
    if (!PyArg_ParseTuple(args, "Ol", &cap, &simd)) return NULL;
    if (simd != VEM_SIMD_GENERIC && simd != VEM_SIMD_AVX2) return vem_bind_error(module, "unknown SIMD build %ld", simd);
    sampler_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    const vem_simd r = vem_sampler_set_simd(b->s, (vem_simd)simd);
    b->busy = 0;
    return PyLong_FromLong((long)r);
}

PyMethodDef vem_bind_sampler_methods[] = {
    {"sampler_new", py_sampler_new, METH_VARARGS,
     "sampler_new(max_width, max_height, max_lights) -> context (preallocated for that size)."},
    {"sampler_build", py_sampler_build, METH_VARARGS,
     "sampler_build(ctx, rgb, layout, warp, sanitize) -> (total W/m^2, changed): CDF tables of a frame."},
    {"sampler_warp", py_sampler_warp, METH_VARARGS,
     "sampler_warp(ctx, points, dirs_out, pixel_out|None): points of [0,1]^2 -> directions."},
    {"sampler_invert", py_sampler_invert, METH_VARARGS,
     "sampler_invert(ctx, dirs, points_out): directions -> points of [0,1]^2."},
    {"sampler_lights", py_sampler_lights, METH_VARARGS,
     "sampler_lights(ctx, rgb, estimator, points, iterations, dirs_out, rgb_out, solid_out) -> black."},
    {"sampler_set_simd", py_sampler_set_simd, METH_VARARGS,
     "sampler_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."},
    {NULL, NULL, 0, NULL},
};
