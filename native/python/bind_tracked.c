/* Binding of the tracked cells (vem_cells_*): a capsule owns one context and its field's shape;
 * calls take numpy arrays through the buffer protocol, release the GIL and raise VemError naming
 * the array and element at fault. A context used by two threads at once is refused. */
#include "bind_common.h"

#define CELLS_CAPSULE "vem_native.cells"

typedef struct { vem_cells *c; uint32_t w, h; int busy; } cells_box;

static void cells_box_free(PyObject *cap)
{
    cells_box *b = PyCapsule_GetPointer(cap, CELLS_CAPSULE);
    if (!b) { PyErr_Clear(); return; }
    vem_cells_free(b->c);
    PyMem_Free(b);
}

/* Take the context out of its capsule and mark it busy; NULL with VemError set. */
static cells_box *cells_acquire(PyObject *module, PyObject *cap)
{
    cells_box *b = PyCapsule_IsValid(cap, CELLS_CAPSULE) ? PyCapsule_GetPointer(cap, CELLS_CAPSULE) : NULL;
    if (!b) { PyErr_Clear(); vem_bind_error(module, "cells must be a context from cells_new"); return NULL; }
    if (b->busy) { vem_bind_error(module, "cells context is in use by another thread"); return NULL; }
    b->busy = 1;
    return b;
}

static void release_all(Py_buffer *v, int n)
{
    for (int i = 0; i < n; ++i) PyBuffer_Release(&v[i]);
}

/* cells_new(width, height, pix (P,3), size (P,), omega (P,), max_lights) -> context */
static PyObject *py_cells_new(PyObject *module, PyObject *args)
{
    unsigned long w, h, cap;
    PyObject *o[3];
    if (!PyArg_ParseTuple(args, "kkOOOk", &w, &h, &o[0], &o[1], &o[2], &cap)) return NULL;
    if (w == 0 || h == 0 || w > VEM_MAX_MAP_SIDE || h > VEM_MAX_MAP_SIDE)
        return vem_bind_raise(module, VEM_ERR_SHAPE, "cells field size must be 1 … 65536 per side");
    if (cap == 0 || cap > VEM_CELLS_MAX_LIGHTS)
        return vem_bind_raise(module, VEM_ERR_ARGUMENT, "cells light capacity must be 1 … 1048576");
    static const char *names[3] = {"pix", "size", "omega"};
    Py_buffer v[3];
    int held = 0;
    for (; held < 3; ++held)
        if (vem_bind_get_array(module, o[held], &v[held], names[held], 'd', held ? 1 : 2,
                               held ? 0 : 3, 0) != 0) {
            release_all(v, held);
            return NULL;
        }
    const Py_ssize_t n = (Py_ssize_t)(w * h);
    if (v[0].shape[0] != n || v[1].shape[0] != n || v[2].shape[0] != n) {
        release_all(v, 3);
        return vem_bind_error(module, "pix, size and omega need width × height = %zd rows, got %zd, %zd, %zd",
                              n, v[0].shape[0], v[1].shape[0], v[2].shape[0]);
    }
    cells_box *b = PyMem_Malloc(sizeof *b);
    if (!b) { release_all(v, 3); return PyErr_NoMemory(); }
    b->busy = 0; b->w = (uint32_t)w; b->h = (uint32_t)h;
    size_t bad = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    const vem_cells_options opt = {sizeof opt, w, h, (const double *)v[0].buf, (const double *)v[1].buf,
                                   (const double *)v[2].buf, cap};
    r = vem_cells_alloc(&opt, &b->c, &bad);
    Py_END_ALLOW_THREADS
    release_all(v, 3);
    if (r != VEM_OK) {
        PyMem_Free(b);
        if (bad != VEM_NO_INDEX)
            return vem_bind_error(module, "cells field: pixel %llu (row %llu, column %llu) has a %s "
                                  "(pix must be unit vectors, size finite > 0, omega finite >= 0)",
                                  (unsigned long long)bad, (unsigned long long)(bad / w),
                                  (unsigned long long)(bad % w),
                                  r == VEM_ERR_NONFINITE ? "NaN or Inf entry" : "value out of range");
        return vem_bind_raise(module, r, NULL);
    }
    PyObject *capsule = PyCapsule_New(b, CELLS_CAPSULE, cells_box_free);
    if (!capsule) { vem_cells_free(b->c); PyMem_Free(b); }
    return capsule;
}

/* Error for a light-set failure: count, NaN or non-unit direction. Returns NULL. */
static PyObject *light_error(PyObject *module, vem_result r, size_t bad, Py_ssize_t m, size_t cap)
{
    if (bad == VEM_NO_INDEX)
        return vem_bind_error(module, "light count must be 1 … %zu (the context's capacity), got %zd", cap, m);
    if (r == VEM_ERR_NONFINITE)
        return vem_bind_error(module, "light direction %zu is NaN or Inf", bad);
    return vem_bind_error(module, "light direction %zu is not a unit vector", bad);
}

/* cells_assign(ctx, dirs (m,3), soft, first int32 (P,), second int32 (P,), weight (P,)) -> None */
static PyObject *py_cells_assign(PyObject *module, PyObject *args)
{
    PyObject *cap, *o[4];
    int soft;
    if (!PyArg_ParseTuple(args, "OOpOOO", &cap, &o[0], &soft, &o[1], &o[2], &o[3])) return NULL;
    cells_box *b = cells_acquire(module, cap);
    if (!b) return NULL;
    static const char *names[4] = {"dirs", "first", "second", "weight"};
    static const char fmts[4] = {'d', 'i', 'i', 'd'};
    Py_buffer v[4];
    int held = 0;
    PyObject *result = NULL;
    for (; held < 4; ++held)
        if (vem_bind_get_array(module, o[held], &v[held], names[held], fmts[held], held ? 1 : 2,
                               held ? 0 : 3, held > 0) != 0)
            goto done;
    const Py_ssize_t n = (Py_ssize_t)vem_cells_pixels(b->c), m = v[0].shape[0];
    if (v[1].shape[0] != n || v[2].shape[0] != n || v[3].shape[0] != n) {
        vem_bind_error(module, "first, second and weight need one entry per pixel (%zd)", n);
        goto done;
    }
    const uint32_t capacity = vem_cells_capacity(b->c);
    if (m < 1 || m > (Py_ssize_t)capacity) { light_error(module, VEM_ERR_ARGUMENT, VEM_NO_INDEX, m, capacity); goto done; }
    size_t bad = VEM_NO_INDEX;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_cells_assign(b->c, (const double *)v[0].buf, (uint32_t)m, soft, (int32_t *)v[1].buf,
                         (int32_t *)v[2].buf, (double *)v[3].buf, &bad);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) { light_error(module, r, bad, m, capacity); goto done; }
    result = Py_NewRef(Py_None);
done:
    release_all(v, held);
    b->busy = 0;
    return result;
}

/* The five light arrays of a step (dirs_in, dirs_out, rgb_out, solid_out, spread_out, in
 * lights[0..4]) against each other, the context's capacity and the iteration bound; 0 with
 * *m and *capacity set, or -1 with the error raised. */
static int check_step_lights(PyObject *module, const cells_box *b, const Py_buffer *lights,
                             unsigned long iters, Py_ssize_t *m, uint32_t *capacity)
{
    *m = lights[0].shape[0];
    for (int k = 1; k < 5; ++k)
        if (lights[k].shape[0] != *m) {
            vem_bind_error(module, "dirs_out, rgb_out, solid_out and spread_out need one row per light (%zd)", *m);
            return -1;
        }
    *capacity = vem_cells_capacity(b->c);
    if (*m < 1 || *m > (Py_ssize_t)*capacity) {
        light_error(module, VEM_ERR_ARGUMENT, VEM_NO_INDEX, *m, *capacity);
        return -1;
    }
    if (iters > VEM_CELLS_MAX_ITERATIONS) {
        vem_bind_error(module, "iterations must be 0 … %u, got %lu", VEM_CELLS_MAX_ITERATIONS, iters);
        return -1;
    }
    return 0;
}

/* Raises the error of a failed step: the bad pixel when the kernel named one, else the light. */
static void raise_step_error(PyObject *module, const cells_box *b, vem_result r, size_t bad_light,
                             size_t bad_pixel, Py_ssize_t m, size_t capacity)
{
    if (bad_pixel != VEM_NO_INDEX) vem_bind_raise_pixel(module, r, b->w, bad_pixel);
    else light_error(module, r, bad_light, m, capacity);
}

/* cells_step(ctx, rgb_w (P,3) rgb·Ω per pixel, dirs_in (m,3), iterations, soft, dirs_out (m,3),
 *            rgb_out (m,3), solid_out (m,), spread_out (m,)) -> None */
static PyObject *py_cells_step(PyObject *module, PyObject *args)
{
    PyObject *cap, *o[6];
    unsigned long iters;
    int soft;
    if (!PyArg_ParseTuple(args, "OOOkpOOOO", &cap, &o[0], &o[1], &iters, &soft, &o[2], &o[3],
                          &o[4], &o[5]))
        return NULL;
    cells_box *b = cells_acquire(module, cap);
    if (!b) return NULL;
    static const char *names[6] = {"rgb_w", "dirs_in", "dirs_out", "rgb_out", "solid_out", "spread_out"};
    static const char fmts[6] = {'d', 'd', 'd', 'd', 'd', 'd'};
    static const int ndims[6] = {2, 2, 2, 2, 1, 1};
    static const Py_ssize_t lasts[6] = {3, 3, 3, 3, 0, 0};
    Py_buffer v[6];
    int held = 0;
    PyObject *result = NULL;
    for (; held < 6; ++held)
        if (vem_bind_get_array(module, o[held], &v[held], names[held], fmts[held], ndims[held],
                               lasts[held], held >= 2) != 0)
            goto done;
    if (v[0].shape[0] != (Py_ssize_t)vem_cells_pixels(b->c)) {
        vem_bind_error(module, "rgb_w must have one row per pixel of the %u × %u field (%llu), got %zd",
                       b->w, b->h, (unsigned long long)vem_cells_pixels(b->c), v[0].shape[0]);
        goto done;
    }
    Py_ssize_t m;
    uint32_t capacity;
    if (check_step_lights(module, b, &v[1], iters, &m, &capacity) != 0) goto done;
    size_t bad_light = VEM_NO_INDEX, bad_pixel = VEM_NO_INDEX;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_cells_step(b->c, (const double *)v[0].buf, (const double *)v[1].buf, (uint32_t)m,
                       (uint32_t)iters, soft, (double *)v[2].buf, (double *)v[3].buf,
                       (double *)v[4].buf, (double *)v[5].buf, &bad_light, &bad_pixel);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        raise_step_error(module, b, r, bad_light, bad_pixel, m, capacity);
        goto done;
    }
    result = Py_NewRef(Py_None);
done:
    release_all(v, held);
    b->busy = 0;
    return result;
}

/* cells_step_map(ctx, rgb float32 (H,W,3) radiance, mask bool (H,W) or None, dirs_in (m,3),
 *                iterations, soft, dirs_out (m,3), rgb_out (m,3), solid_out (m,), spread_out (m,))
 * -> None: cells_step with rgb·Ω and the masked pixels' removal done in C. */
static PyObject *py_cells_step_map(PyObject *module, PyObject *args)
{
    PyObject *cap, *omap, *omask, *o[5];
    unsigned long iters;
    int soft;
    if (!PyArg_ParseTuple(args, "OOOOkpOOOO", &cap, &omap, &omask, &o[0], &iters, &soft, &o[1], &o[2],
                          &o[3], &o[4]))
        return NULL;
    cells_box *b = cells_acquire(module, cap);
    if (!b) return NULL;
    static const char *names[5] = {"dirs_in", "dirs_out", "rgb_out", "solid_out", "spread_out"};
    static const int ndims[5] = {2, 2, 2, 1, 1};
    static const Py_ssize_t lasts[5] = {3, 3, 3, 0, 0};
    Py_buffer v[7];      /* rgb, mask (when given), then the five above */
    int held = 0;
    const int has_mask = omask != Py_None;
    PyObject *result = NULL;
    if (vem_bind_get_array(module, omap, &v[held], "rgb", 'f', 3, 3, 0) != 0) goto done;
    ++held;
    if (v[0].shape[0] != (Py_ssize_t)b->h || v[0].shape[1] != (Py_ssize_t)b->w) {
        vem_bind_error(module, "rgb must be %u × %u × 3 (the field), got %zd × %zd × 3", b->h, b->w,
                       v[0].shape[0], v[0].shape[1]);
        goto done;
    }
    if (has_mask) {
        if (vem_bind_get_array(module, omask, &v[held], "mask", '?', 2, 0, 0) != 0) goto done;
        ++held;
        if (v[1].shape[0] != (Py_ssize_t)b->h || v[1].shape[1] != (Py_ssize_t)b->w) {
            vem_bind_error(module, "mask must be %u × %u (the field), got %zd × %zd", b->h, b->w,
                           v[1].shape[0], v[1].shape[1]);
            goto done;
        }
    }
    const int base = held;
    for (int k = 0; k < 5; ++k, ++held)
        if (vem_bind_get_array(module, o[k], &v[held], names[k], 'd', ndims[k], lasts[k], k >= 1) != 0)
            goto done;
    Py_ssize_t m;
    uint32_t capacity;
    if (check_step_lights(module, b, &v[base], iters, &m, &capacity) != 0) goto done;
    size_t bad_light = VEM_NO_INDEX, bad_pixel = VEM_NO_INDEX;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_cells_step_map(b->c, (const float *)v[0].buf, has_mask ? (const uint8_t *)v[1].buf : NULL,
                           (const double *)v[base].buf, (uint32_t)m, (uint32_t)iters, soft,
                           (double *)v[base + 1].buf, (double *)v[base + 2].buf,
                           (double *)v[base + 3].buf, (double *)v[base + 4].buf, &bad_light, &bad_pixel);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        raise_step_error(module, b, r, bad_light, bad_pixel, m, capacity);
        goto done;
    }
    result = Py_NewRef(Py_None);
done:
    release_all(v, held);
    b->busy = 0;
    return result;
}

/* cells_step_shared(ctx, rgb float32 (H,W,3) radiance, held float64 (H,W) or None: the share
 *                   of each pixel the sources hold, dirs_in (m,3), iterations, soft, same_frame,
 *                   dirs_out (m,3), rgb_out (m,3), solid_out (m,), spread_out (m,)) -> None */
static PyObject *py_cells_step_shared(PyObject *module, PyObject *args)
{
    PyObject *cap, *omap, *oheld, *o[5];
    unsigned long iters;
    int soft, same;
    if (!PyArg_ParseTuple(args, "OOOOkppOOOO", &cap, &omap, &oheld, &o[0], &iters, &soft, &same,
                          &o[1], &o[2], &o[3], &o[4]))
        return NULL;
    cells_box *b = cells_acquire(module, cap);
    if (!b) return NULL;
    static const char *names[5] = {"dirs_in", "dirs_out", "rgb_out", "solid_out", "spread_out"};
    static const int ndims[5] = {2, 2, 2, 1, 1};
    static const Py_ssize_t lasts[5] = {3, 3, 3, 0, 0};
    Py_buffer v[7];      /* rgb, held (when given), then the five above */
    int held = 0;
    const int has_held = oheld != Py_None;
    PyObject *result = NULL;
    if (vem_bind_get_array(module, omap, &v[held], "rgb", 'f', 3, 3, 0) != 0) goto done;
    ++held;
    if (v[0].shape[0] != (Py_ssize_t)b->h || v[0].shape[1] != (Py_ssize_t)b->w) {
        vem_bind_error(module, "rgb must be %u × %u × 3 (the field), got %zd × %zd × 3", b->h, b->w,
                       v[0].shape[0], v[0].shape[1]);
        goto done;
    }
    if (has_held) {
        if (vem_bind_get_array(module, oheld, &v[held], "held", 'd', 2, 0, 0) != 0) goto done;
        ++held;
        if (v[1].shape[0] != (Py_ssize_t)b->h || v[1].shape[1] != (Py_ssize_t)b->w) {
            vem_bind_error(module, "held must be %u × %u (the field), got %zd × %zd", b->h, b->w,
                           v[1].shape[0], v[1].shape[1]);
            goto done;
        }
    }
    const int base = held;
    for (int k = 0; k < 5; ++k, ++held)
        if (vem_bind_get_array(module, o[k], &v[held], names[k], 'd', ndims[k], lasts[k], k >= 1) != 0)
            goto done;
    Py_ssize_t m;
    uint32_t capacity;
    if (check_step_lights(module, b, &v[base], iters, &m, &capacity) != 0) goto done;
    const vem_cells_map map = {sizeof map, (const float *)v[0].buf, NULL,
                               has_held ? (const double *)v[1].buf : NULL, iters, soft, same};
    size_t bad_light = VEM_NO_INDEX, bad_pixel = VEM_NO_INDEX;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_cells_step_shared(b->c, &map, (const double *)v[base].buf, (size_t)m,
                              (double *)v[base + 1].buf, (double *)v[base + 2].buf,
                              (double *)v[base + 3].buf, (double *)v[base + 4].buf, &bad_light, &bad_pixel);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        raise_step_error(module, b, r, bad_light, bad_pixel, m, capacity);
        goto done;
    }
    result = Py_NewRef(Py_None);
done:
    release_all(v, held);
    b->busy = 0;
    return result;
}

/* cells_step_frame(ctx, sums (P,6) rgb·Ω and first moment per pixel (as blocks_reduce writes),
 *                  dirs_in (m,3), iterations, soft, dirs_out (m,3), rgb_out (m,3), solid_out (m,),
 *                  spread_out (m,)) -> None */
static PyObject *py_cells_step_frame(PyObject *module, PyObject *args)
{
    PyObject *cap, *o[6];
    unsigned long iters;
    int soft;
    if (!PyArg_ParseTuple(args, "OOOkpOOOO", &cap, &o[0], &o[1], &iters, &soft, &o[2], &o[3],
                          &o[4], &o[5]))
        return NULL;
    cells_box *b = cells_acquire(module, cap);
    if (!b) return NULL;
    static const char *names[6] = {"sums", "dirs_in", "dirs_out", "rgb_out", "solid_out", "spread_out"};
    static const int ndims[6] = {2, 2, 2, 2, 1, 1};
    static const Py_ssize_t lasts[6] = {6, 3, 3, 3, 0, 0};
    Py_buffer v[6];
    int held = 0;
    PyObject *result = NULL;
    for (; held < 6; ++held)
        if (vem_bind_get_array(module, o[held], &v[held], names[held], 'd', ndims[held], lasts[held],
                               held >= 2) != 0)
            goto done;
    if (v[0].shape[0] != (Py_ssize_t)vem_cells_pixels(b->c)) {
        vem_bind_error(module, "sums must have one row per pixel of the %u × %u field (%llu), got %zd",
                       b->w, b->h, (unsigned long long)vem_cells_pixels(b->c), v[0].shape[0]);
        goto done;
    }
    Py_ssize_t m;
    uint32_t capacity;
    if (check_step_lights(module, b, &v[1], iters, &m, &capacity) != 0) goto done;
    const double *sums = (const double *)v[0].buf;
    const vem_cells_frame fr = {sizeof fr, sums, sums + 3, 6, iters, soft};
    size_t bad_light = SIZE_MAX, bad_pixel = SIZE_MAX;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_cells_step_frame(b->c, &fr, (const double *)v[1].buf, (size_t)m, (double *)v[2].buf,
                             (double *)v[3].buf, (double *)v[4].buf, (double *)v[5].buf, &bad_light,
                             &bad_pixel);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        raise_step_error(module, b, r, bad_light == SIZE_MAX ? UINT32_MAX : (uint32_t)bad_light,
                         bad_pixel == SIZE_MAX ? UINT64_MAX : (uint64_t)bad_pixel, m, capacity);
        goto done;
    }
    result = Py_NewRef(Py_None);
done:
    release_all(v, held);
    b->busy = 0;
    return result;
}

/* cells_set_simd(ctx, simd) -> simd in effect */
static PyObject *py_cells_set_simd(PyObject *module, PyObject *args)
{
    PyObject *cap;
    long simd;
    if (!PyArg_ParseTuple(args, "Ol", &cap, &simd)) return NULL;
    if (simd != VEM_SIMD_GENERIC && simd != VEM_SIMD_AVX2) return vem_bind_error(module, "unknown SIMD build %ld", simd);
    cells_box *b = cells_acquire(module, cap);
    if (!b) return NULL;
    const vem_simd r = vem_cells_set_simd(b->c, (vem_simd)simd);
    b->busy = 0;
    return PyLong_FromLong((long)r);
}

PyMethodDef vem_bind_tracked_methods[] = {
    {"cells_new", py_cells_new, METH_VARARGS,
     "cells_new(width, height, pix, size, omega, max_lights) -> context of the tracked cells."},
    {"cells_assign", py_cells_assign, METH_VARARGS,
     "cells_assign(ctx, dirs, soft, first, second, weight): two nearest lights per pixel and "
     "the first's share (soft_assign)."},
    {"cells_step", py_cells_step, METH_VARARGS,
     "cells_step(ctx, rgb_w, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out, spread_out): "
     "Lloyd steps, then per-cell rgb (W/m²), solid angle (sr) and spread (W/m²)."},
    {"cells_step_map", py_cells_step_map, METH_VARARGS,
     "cells_step_map(ctx, rgb, mask, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out, "
     "spread_out): cells_step on the float32 (H, W, 3) radiance map, rgb·Ω and the mask (bool "
     "(H, W) or None: pixels taken out) applied in C."},
    {"cells_step_frame", py_cells_step_frame, METH_VARARGS,
     "cells_step_frame(ctx, sums, dirs_in, iterations, soft, dirs_out, rgb_out, solid_out, "
     "spread_out): cells_step on (P, 6) rgb·Ω and first moments per field pixel (a block level)."},
    {"cells_step_shared", py_cells_step_shared, METH_VARARGS,
     "cells_step_shared(ctx, rgb, held, dirs_in, iterations, soft, same_frame, dirs_out, rgb_out, "
     "solid_out, spread_out): cells_step_map on the map the cells share with the sources (held: "
     "float64 (H, W) share of each pixel the sources hold, or None); same_frame: the previous "
     "call's map again, its read reused."},
    {"cells_set_simd", py_cells_set_simd, METH_VARARGS,
     "cells_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."},
    {NULL, NULL, 0, NULL},
};
