/* Binding of the map blocks (vem_blocks_*): a capsule owns one
 * blocks context and its map's shape; calls take numpy arrays through the buffer protocol,
 * release the GIL and raise VemError naming the array or pixel at fault. A context used by
 * two threads at once is refused. */
#include "bind_common.h"

#define BLOCKS_CAPSULE "vem_native.blocks"

typedef struct { vem_blocks *b; size_t w, h, nb; int busy; } blocks_box;

static void blocks_box_free(PyObject *cap)
{
    blocks_box *x = PyCapsule_GetPointer(cap, BLOCKS_CAPSULE);
    if (!x) { PyErr_Clear(); return; }
    vem_blocks_free(x->b);
    PyMem_Free(x);
}

static blocks_box *blocks_acquire(PyObject *module, PyObject *cap)
{
    blocks_box *x = PyCapsule_IsValid(cap, BLOCKS_CAPSULE) ? PyCapsule_GetPointer(cap, BLOCKS_CAPSULE) : NULL;
    if (!x) { PyErr_Clear(); vem_bind_error(module, "blocks must be a context from blocks_new"); return NULL; }
    if (x->busy) { vem_bind_error(module, "blocks context is in use by another thread"); return NULL; }
    x->busy = 1;
    return x;
}

/* blocks_new(layout, width, height, block) -> context */
static PyObject *py_blocks_new(PyObject *module, PyObject *args)
{
    long layout;
    unsigned long w, h, f;
    if (!PyArg_ParseTuple(args, "lkkk", &layout, &w, &h, &f)) return NULL;
    vem_map_layout lay;
    if (vem_bind_layout(module, layout, &lay) != 0) return NULL;
    const vem_blocks_params p = {sizeof p, lay, w, h, f};
    blocks_box *x = PyMem_Malloc(sizeof *x);
    if (!x) return PyErr_NoMemory();
    vem_result r = vem_blocks_alloc(&p, &x->b);
    if (r != VEM_OK) {
        PyMem_Free(x);
        return vem_bind_raise(module, r, r == VEM_ERR_SHAPE ? "blocks: map must be 1 … 65536 per side"
                              : (r == VEM_ERR_ARGUMENT ? "blocks: block side must be 1 … 65536" : NULL));
    }
    x->w = w; x->h = h; x->busy = 0;
    x->nb = vem_blocks_count(x->b, NULL, NULL);
    PyObject *capsule = PyCapsule_New(x, BLOCKS_CAPSULE, blocks_box_free);
    if (!capsule) { vem_blocks_free(x->b); PyMem_Free(x); }
    return capsule;
}

/* The (H, W, 3) float32 map of the context's shape into *v; 0, or -1 with the error set. */
static int get_map(PyObject *module, const blocks_box *x, PyObject *o, Py_buffer *v)
{
    if (vem_bind_get_array(module, o, v, "rgb", 'f', 3, 3, 0) != 0) return -1;
    if (v->shape[0] != (Py_ssize_t)x->h || v->shape[1] != (Py_ssize_t)x->w) {
        vem_bind_error(module, "rgb must be %zu × %zu × 3 (the context's map), got %zd × %zd × 3",
                       x->h, x->w, v->shape[0], v->shape[1]);
        PyBuffer_Release(v);
        return -1;
    }
    return 0;
}

static int get_sums(PyObject *module, const blocks_box *x, PyObject *o, Py_buffer *v)
{
    if (vem_bind_get_array(module, o, v, "sums", 'd', 2, 6, 1) != 0) return -1;
    if (v->shape[0] != (Py_ssize_t)x->nb) {
        vem_bind_error(module, "sums must have one row per block (%zu), got %zd", x->nb, v->shape[0]);
        PyBuffer_Release(v);
        return -1;
    }
    return 0;
}

/* blocks_reduce(ctx, rgb, sums (B, 6)) -> total luminous irradiance (W/m²) */
static PyObject *py_blocks_reduce(PyObject *module, PyObject *args)
{
    PyObject *cap, *om, *os;
    if (!PyArg_ParseTuple(args, "OOO", &cap, &om, &os)) return NULL;
    blocks_box *x = blocks_acquire(module, cap);
    if (!x) return NULL;
    PyObject *result = NULL;
    Py_buffer vm, vs;
    if (get_map(module, x, om, &vm) != 0) goto out;
    if (get_sums(module, x, os, &vs) != 0) { PyBuffer_Release(&vm); goto out; }
    double total = 0.0;
    size_t bad = SIZE_MAX;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_blocks_reduce(x->b, (const float *)vm.buf, (double *)vs.buf, &total, &bad);
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&vm);
    PyBuffer_Release(&vs);
    if (r != VEM_OK) {
        if (bad != SIZE_MAX) vem_bind_raise_pixel(module, r, (uint32_t)x->w, bad);
        else vem_bind_raise(module, r, NULL);
        goto out;
    }
    result = PyFloat_FromDouble(total);
out:
    x->busy = 0;
    return result;
}

/* blocks_bright(ctx, rgb, threshold, pixels int32 (cap,), component int32 (cap,))
 * -> (count, components) */
static PyObject *py_blocks_bright(PyObject *module, PyObject *args)
{
    PyObject *cap, *om, *op, *oc;
    double thr;
    if (!PyArg_ParseTuple(args, "OOdOO", &cap, &om, &thr, &op, &oc)) return NULL;
    blocks_box *x = blocks_acquire(module, cap);
    if (!x) return NULL;
    PyObject *result = NULL;
    Py_buffer v[3];
    int held = 0;
    if (get_map(module, x, om, &v[0]) != 0) goto out;
    held = 1;
    if (vem_bind_get_array(module, op, &v[1], "pixels", 'i', 1, 0, 1) != 0) goto out;
    held = 2;
    if (vem_bind_get_array(module, oc, &v[2], "component", 'i', 1, 0, 1) != 0) goto out;
    held = 3;
    if (v[1].shape[0] != v[2].shape[0]) {
        vem_bind_error(module, "pixels and component need the same length");
        goto out;
    }
    size_t n = 0, k = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_blocks_bright(x->b, (const float *)v[0].buf, thr, (uint32_t *)v[1].buf, (uint32_t *)v[2].buf,
                          (size_t)v[1].shape[0], &n, &k);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        vem_bind_error(module, "blocks_bright: no reduced frame, a NaN threshold or more than %zd "
                       "bright pixels", v[1].shape[0]);
        goto out;
    }
    result = Py_BuildValue("nn", (Py_ssize_t)n, (Py_ssize_t)k);
out:
    for (int i = 0; i < held; ++i) PyBuffer_Release(&v[i]);
    x->busy = 0;
    return result;
}

/* blocks_exclude(ctx, rgb, pixels int32 (k,), sums (B, 6)) -> None */
static PyObject *py_blocks_exclude(PyObject *module, PyObject *args)
{
    PyObject *cap, *om, *op, *os;
    if (!PyArg_ParseTuple(args, "OOOO", &cap, &om, &op, &os)) return NULL;
    blocks_box *x = blocks_acquire(module, cap);
    if (!x) return NULL;
    PyObject *result = NULL;
    Py_buffer v[3];
    int held = 0;
    if (get_map(module, x, om, &v[0]) != 0) goto out;
    held = 1;
    if (vem_bind_get_array(module, op, &v[1], "pixels", 'i', 1, 0, 0) != 0) goto out;
    held = 2;
    if (get_sums(module, x, os, &v[2]) != 0) goto out;
    held = 3;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_blocks_exclude(x->b, (const float *)v[0].buf, (const uint32_t *)v[1].buf,
                           (size_t)v[1].shape[0], (double *)v[2].buf);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        vem_bind_error(module, "blocks_exclude: no reduced frame or a pixel index past the map");
        goto out;
    }
    result = Py_NewRef(Py_None);
out:
    for (int i = 0; i < held; ++i) PyBuffer_Release(&v[i]);
    x->busy = 0;
    return result;
}

/* blocks_set_simd(ctx, simd) -> simd in effect */
static PyObject *py_blocks_set_simd(PyObject *module, PyObject *args)
{
    PyObject *cap;
    long simd;
    if (!PyArg_ParseTuple(args, "Ol", &cap, &simd)) return NULL;
    if (simd != VEM_SIMD_GENERIC && simd != VEM_SIMD_AVX2) return vem_bind_error(module, "unknown SIMD build %ld", simd);
    blocks_box *x = blocks_acquire(module, cap);
    if (!x) return NULL;
    const vem_simd r = vem_blocks_set_simd(x->b, (vem_simd)simd);
    x->busy = 0;
    return PyLong_FromLong((long)r);
}

PyMethodDef vem_bind_blocks_methods[] = {
    {"blocks_new", py_blocks_new, METH_VARARGS,
     "blocks_new(layout, width, height, block) -> context of a map's block level."},
    {"blocks_reduce", py_blocks_reduce, METH_VARARGS,
     "blocks_reduce(ctx, rgb, sums) -> total: one read of the map into per-block rgb·Ω and first moments."},
    {"blocks_bright", py_blocks_bright, METH_VARARGS,
     "blocks_bright(ctx, rgb, threshold, pixels, component) -> (count, components): bright pixels "
     "and their seam-joined 8-connected components."},
    {"blocks_exclude", py_blocks_exclude, METH_VARARGS,
     "blocks_exclude(ctx, rgb, pixels, sums): the blocks holding pixels summed again without them."},
    {"blocks_set_simd", py_blocks_set_simd, METH_VARARGS,
     "blocks_set_simd(ctx, simd) -> simd in effect: 0 generic, 1 AVX2 (where the CPU runs it)."},
    {NULL, NULL, 0, NULL},
};
