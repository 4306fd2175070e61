/* Binding of the per-frame pipeline context (vem_frame_*): a capsule owns one context and the
 * parameters set by frame_configure; frame_step takes numpy arrays through the buffer protocol,
 * releases the GIL and raises VemError. A context used by two threads at once is refused. */
#include "bind_common.h"

#include <math.h>

#define CAPSULE_NAME "vem_native.frame"

typedef struct { vem_frame *f; vem_frame_params p; int busy; } frame_box;

static void box_free(PyObject *cap)
{
    frame_box *b = PyCapsule_GetPointer(cap, CAPSULE_NAME);
    if (!b) { PyErr_Clear(); return; }
    vem_frame_free(b->f);
    PyMem_Free(b);
}

/* Take the context out of its capsule and mark it busy; NULL with VemError set. */
static frame_box *box_acquire(PyObject *module, PyObject *cap)
{
    frame_box *b = PyCapsule_IsValid(cap, CAPSULE_NAME) ? PyCapsule_GetPointer(cap, CAPSULE_NAME) : NULL;
    if (!b) { PyErr_Clear(); vem_bind_error(module, "frame must be a context from frame_alloc"); return NULL; }
    if (b->busy) { vem_bind_error(module, "frame context is in use by another thread"); return NULL; }
    b->busy = 1;
    return b;
}

/* frame_alloc(max_width, max_height, max_lights, capacity, b|None, a|None, delay_frames) -> context */
static PyObject *py_frame_alloc(PyObject *module, PyObject *args)
{
    unsigned long w, h, n, cap;
    PyObject *b_obj, *a_obj;
    double delay;
    if (!PyArg_ParseTuple(args, "kkkkOOd", &w, &h, &n, &cap, &b_obj, &a_obj, &delay)) return NULL;
    if (w == 0 || h == 0 || w > VEM_MAX_MAP_SIDE || h > VEM_MAX_MAP_SIDE)
        return vem_bind_raise(module, VEM_ERR_SHAPE, "frame map size must be 1 … 65536 per side");
    if (cap == 0 || cap > VEM_FILTER_MAX_CAPACITY || n == 0 || n > cap || n > VEM_SAMPLER_MAX_LIGHTS)
        return vem_bind_error(module, "frame needs 1 <= max_lights (%lu) <= capacity (%lu) <= %u", n, cap,
                              VEM_FILTER_MAX_CAPACITY);
    int filtered = b_obj != Py_None;
    if (filtered != (a_obj != Py_None)) return vem_bind_error(module, "filter b and a must both be given or both None");
    Py_buffer bb, ab;
    if (filtered) {
        if (vem_bind_get_array(module, b_obj, &bb, "b", 'd', 1, 0, 0) != 0) return NULL;
        if (vem_bind_get_array(module, a_obj, &ab, "a", 'd', 1, 0, 0) != 0) { PyBuffer_Release(&bb); return NULL; }
    }
    PyObject *result = NULL;
    frame_box *box = NULL;
    if (filtered && (bb.shape[0] < 1 || bb.shape[0] > VEM_FILTER_MAX_COEFFS || ab.shape[0] < 1 ||
                     ab.shape[0] > VEM_FILTER_MAX_COEFFS)) {
        vem_bind_error(module, "filter needs 1 … %d coefficients in b and in a", VEM_FILTER_MAX_COEFFS);
        goto done;
    }
    if (filtered && !(delay >= 0.0 && isfinite(delay))) { vem_bind_error(module, "filter delay must be finite and >= 0"); goto done; }
    box = PyMem_Malloc(sizeof *box);
    if (!box) { PyErr_NoMemory(); goto done; }
    box->busy = 0;
    box->f = NULL;
    /* Defaults until frame_configure: the paper's estimator, automatic restarts, no clustering. */
    vem_frame_params p0 = {sizeof(vem_frame_params), VEM_MAP_LATLONG, VEM_WARP_HDS, VEM_ESTIMATOR_PAPER, VEM_SANITIZE_NONE, 4,
                           VEM_RESTART_AUTO, 0.0, 4.0, 0, 1.85};
    box->p = p0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    const vem_frame_options opt = {sizeof opt, w, h, n, cap, filtered ? bb.buf : NULL,
                                   filtered ? (size_t)bb.shape[0] : 0, filtered ? ab.buf : NULL,
                                   filtered ? (size_t)ab.shape[0] : 0, delay};
    r = vem_frame_alloc(&opt, &box->f);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        PyMem_Free(box);
        vem_bind_raise(module, r, r == VEM_ERR_ARGUMENT ? "frame filter coefficients unusable (a[0] must be non-zero)" : NULL);
        goto done;
    }
    result = PyCapsule_New(box, CAPSULE_NAME, box_free);
    if (!result) { vem_frame_free(box->f); PyMem_Free(box); }
done:
    if (filtered) { PyBuffer_Release(&ab); PyBuffer_Release(&bb); }
    return result;
}

/* frame_configure(ctx, layout, warp, estimator, sanitize, iterations, restart_mode, restart_deg,
 *                 restart_power_ratio, cluster_q, cluster_c_f): the parameters of every later step. */
static PyObject *py_frame_configure(PyObject *module, PyObject *args)
{
    PyObject *cap;
    long layout_l, warp_l, est_l, mode_l;
    int sanitize;
    unsigned long iters, q;
    double deg, ratio, c_f;
    if (!PyArg_ParseTuple(args, "Olllpklddkd", &cap, &layout_l, &warp_l, &est_l, &sanitize, &iters,
                          &mode_l, &deg, &ratio, &q, &c_f)) return NULL;
    vem_map_layout layout;
    if (vem_bind_layout(module, layout_l, &layout) != 0) return NULL;
    if (warp_l != VEM_WARP_HDS && warp_l != VEM_WARP_STANDARD) return vem_bind_error(module, "unknown warp %ld", warp_l);
    if (est_l != VEM_ESTIMATOR_PAPER && est_l != VEM_ESTIMATOR_CELL) return vem_bind_error(module, "unknown estimator %ld", est_l);
    if (iters > VEM_SAMPLER_MAX_ITERATIONS) return vem_bind_error(module, "iterations must be 0 … %u", VEM_SAMPLER_MAX_ITERATIONS);
    if (mode_l != VEM_RESTART_OFF && mode_l != VEM_RESTART_AUTO && mode_l != VEM_RESTART_ANGLE)
        return vem_bind_error(module, "unknown restart mode %ld", mode_l);
    if (mode_l == VEM_RESTART_ANGLE && !isfinite(deg)) return vem_bind_error(module, "restart angle must be finite, got %g", deg);
    if (isnan(ratio)) return vem_bind_error(module, "restart power ratio must not be NaN");
    if (q > VEM_CLUSTER_MAX_LIGHTS) return vem_bind_error(module, "cluster count Q must be 0 … %u", VEM_CLUSTER_MAX_LIGHTS);
    if (q > 0 && !(isfinite(c_f) && c_f > 0.0)) return vem_bind_error(module, "cluster c_f must be finite and > 0, got %g", c_f);
    frame_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    vem_frame_params p = {sizeof(vem_frame_params), layout, (vem_warp)warp_l, (vem_estimator)est_l,
                          sanitize ? VEM_SANITIZE_ZERO : VEM_SANITIZE_NONE, (uint32_t)iters,
                          (vem_restart_mode)mode_l, deg, ratio, (uint32_t)q, c_f};
    b->p = p;
    b->busy = 0;
    Py_RETURN_NONE;
}

/* frame_reserve(ctx, max_width, max_height, max_lights): grow, keeping the filter state. */
static PyObject *py_frame_reserve(PyObject *module, PyObject *args)
{
    PyObject *cap;
    unsigned long w, h, n;
    if (!PyArg_ParseTuple(args, "Okkk", &cap, &w, &h, &n)) return NULL;
    if (w > VEM_MAX_MAP_SIDE || h > VEM_MAX_MAP_SIDE) return vem_bind_raise(module, VEM_ERR_SHAPE, "map side exceeds 65536 pixels");
    if (n > UINT32_MAX) return vem_bind_error(module, "light count %lu too large", n);
    frame_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_frame_reserve(b->f, (uint32_t)w, (uint32_t)h, (uint32_t)n);
    Py_END_ALLOW_THREADS
    b->busy = 0;
    if (r == VEM_ERR_ARGUMENT) return vem_bind_error(module, "frame cannot hold %lu lights (above its capacity)", n);
    if (r != VEM_OK) return vem_bind_raise(module, r, NULL);
    Py_RETURN_NONE;
}

/* frame_reset(ctx): forget every light and the previous frame. */
static PyObject *py_frame_reset(PyObject *module, PyObject *cap)
{
    frame_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    vem_frame_reset(b->f);
    b->busy = 0;
    Py_RETURN_NONE;
}

/* frame_state(ctx) -> bytes: previous frame and filter banks (vem_frame_state_save). */
static PyObject *py_frame_state(PyObject *module, PyObject *cap)
{
    frame_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    const size_t size = vem_frame_state_size(b->f);
    PyObject *out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)size);
    if (out) {
        vem_result r = vem_frame_state_save(b->f, PyBytes_AsString(out), size);
        if (r != VEM_OK) { Py_CLEAR(out); vem_bind_raise(module, r, NULL); }
    }
    b->busy = 0;
    return out;
}

/* frame_set_state(ctx, state): continue from a state frame_state returned. */
static PyObject *py_frame_set_state(PyObject *module, PyObject *args)
{
    PyObject *cap;
    Py_buffer st;
    if (!PyArg_ParseTuple(args, "Oy*", &cap, &st)) return NULL;
    frame_box *b = box_acquire(module, cap);
    PyObject *result = NULL;
    if (b) {
        vem_result r = vem_frame_state_load(b->f, st.buf, (size_t)st.len);
        b->busy = 0;
        if (r == VEM_ERR_ARGUMENT)
            vem_bind_error(module, "frame state of %zd bytes does not belong to this context "
                           "(other filter or capacity, or more lights than it holds)", st.len);
        else if (r != VEM_OK) vem_bind_raise(module, r, NULL);
        else result = Py_NewRef(Py_None);
    }
    PyBuffer_Release(&st);
    return result;
}

/* frame_step(ctx, rgb, points, ids_out, dirs_out, rgb_out, solid_out, labels_out|None,
 *            raw_dirs|None, raw_rgb|None, raw_solid|None)
 *   -> (count, restarted, delay_frames, total, filtered_total, eps, sanitized, raw_black, black) */
static PyObject *py_frame_step(PyObject *module, PyObject *args)
{
    PyObject *cap, *o[10];
    if (!PyArg_ParseTuple(args, "OOOOOOOOOOO", &cap, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                          &o[7], &o[8], &o[9])) return NULL;
    frame_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    const int sanitize = b->p.sanitize == VEM_SANITIZE_ZERO;
    static const struct { const char *name; char f; int nd; Py_ssize_t last; int wr; int optional; } spec[10] = {
        {"rgb", 'f', 3, 3, 0, 0}, {"points", 'd', 2, 2, 0, 0}, {"ids_out", 'q', 1, 0, 1, 0},
        {"dirs_out", 'd', 2, 3, 1, 0}, {"rgb_out", 'd', 2, 3, 1, 0}, {"solid_out", 'd', 1, 0, 1, 0},
        {"labels_out", 'i', 1, 0, 1, 1}, {"raw_dirs_out", 'd', 2, 3, 1, 1}, {"raw_rgb_out", 'd', 2, 3, 1, 1},
        {"raw_solid_out", 'd', 1, 0, 1, 1}};
    Py_buffer buf[10];
    int have[10] = {0};
    PyObject *result = NULL;
    for (int i = 0; i < 10; ++i) {
        if (spec[i].optional && o[i] == Py_None) continue;
        if (vem_bind_get_array(module, o[i], &buf[i], spec[i].name, spec[i].f, spec[i].nd, spec[i].last,
                               spec[i].wr || (i == 0 && sanitize)) != 0) goto done;
        have[i] = 1;
    }
    if (buf[0].shape[0] > (Py_ssize_t)VEM_MAX_MAP_SIDE || buf[0].shape[1] > (Py_ssize_t)VEM_MAX_MAP_SIDE) {
        vem_bind_raise(module, VEM_ERR_SHAPE, "map side exceeds 65536 pixels");
        goto done;
    }
    Py_ssize_t n = buf[1].shape[0];
    if (n < 1 || n > (Py_ssize_t)UINT32_MAX) { vem_bind_error(module, "frame needs at least one point, got %zd", n); goto done; }
    for (int i = 2; i < 10; ++i)
        if (have[i] && buf[i].shape[0] != n) {
            vem_bind_error(module, "%s must have one row per point (%zd), got %zd", spec[i].name, n, buf[i].shape[0]);
            goto done;
        }
    const uint32_t h = (uint32_t)buf[0].shape[0], w = (uint32_t)buf[0].shape[1];
    vem_frame_out out = {buf[2].buf, buf[3].buf, buf[4].buf, buf[5].buf,
                         have[6] ? buf[6].buf : NULL, have[7] ? buf[7].buf : NULL,
                         have[8] ? buf[8].buf : NULL, have[9] ? buf[9].buf : NULL,
                         0, 0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0};
    size_t bad = VEM_NO_INDEX;   /* a pixel's index only for a bad pixel */
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_frame_step(b->f, buf[0].buf, w, h, &b->p, buf[1].buf, (uint32_t)n, &out, &bad);
    Py_END_ALLOW_THREADS
    if ((r == VEM_ERR_NEGATIVE || r == VEM_ERR_NONFINITE) && bad != VEM_NO_INDEX) {
        vem_bind_raise_pixel(module, r, w, bad);
    } else if (r == VEM_ERR_SHAPE) {
        char msg[160];
        PyOS_snprintf(msg, sizeof msg, "map of %u x %u pixels (W x H) is larger than the frame context or empty", w, h);
        vem_bind_raise(module, r, msg);
    } else if (r == VEM_ERR_ARGUMENT) {
        vem_bind_error(module, "%zd lights: above the frame context's maximum", n);
    } else if (r == VEM_ERR_NONFINITE) {
        vem_bind_raise(module, r, "points hold NaN");
    } else if (r != VEM_OK) {
        vem_bind_raise(module, r, NULL);
    } else {
        result = Py_BuildValue("(nnddddnii)", (Py_ssize_t)out.count, (Py_ssize_t)out.restarted,
                               out.delay_frames, out.total, out.filtered_total, out.eps,
                               (Py_ssize_t)out.sanitized, out.raw_black, out.black);
    }
done:
    for (int i = 9; i >= 0; --i) if (have[i]) PyBuffer_Release(&buf[i]);
    b->busy = 0;
    return result;
}

/* frame_set_simd(ctx, simd) -> simd in effect */
static PyObject *py_frame_set_simd(PyObject *module, PyObject *args)
{
    PyObject *cap;
    long simd;
    if (!PyArg_ParseTuple(args, "Ol", &cap, &simd)) return NULL;
    if (simd != VEM_SIMD_GENERIC && simd != VEM_SIMD_AVX2) return vem_bind_error(module, "unknown SIMD build %ld", simd);
    frame_box *b = box_acquire(module, cap);
    if (!b) return NULL;
    const vem_simd r = vem_frame_set_simd(b->f, (vem_simd)simd);
    b->busy = 0;
    return PyLong_FromLong((long)r);
}

PyMethodDef vem_bind_frame_methods[] = {
    {"frame_alloc", py_frame_alloc, METH_VARARGS,
     "frame_alloc(max_width, max_height, max_lights, capacity, b|None, a|None, delay_frames) -> context."},
    {"frame_configure", py_frame_configure, METH_VARARGS,
     "frame_configure(ctx, layout, warp, estimator, sanitize, iterations, restart_mode, restart_deg, "
     "restart_power_ratio, cluster_q, cluster_c_f): parameters of the following steps."},
    {"frame_reserve", py_frame_reserve, METH_VARARGS,
     "frame_reserve(ctx, max_width, max_height, max_lights): grow the context, keeping its state."},
    {"frame_reset", py_frame_reset, METH_O, "frame_reset(ctx): forget every light (a new shot)."},
    {"frame_set_simd", py_frame_set_simd, METH_VARARGS,
     "frame_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."},
    {"frame_state", py_frame_state, METH_O, "frame_state(ctx) -> bytes: the temporal state, for a checkpoint."},
    {"frame_set_state", py_frame_set_state, METH_VARARGS,
     "frame_set_state(ctx, state): continue from a state frame_state returned."},
    {"frame_step", py_frame_step, METH_VARARGS,
     "frame_step(ctx, rgb, points, ids_out, dirs_out, rgb_out, solid_out, labels_out|None, raw_dirs|None, "
     "raw_rgb|None, raw_solid|None) -> (count, restarted, delay_frames, total, filtered_total, eps, "
     "sanitized, raw_black, black)."},
    {NULL, NULL, 0, NULL},
};
