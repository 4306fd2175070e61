/*
 * vem_native — CPython binding of the vem-lights native core (stable ABI, Python ≥ 3.11).
 *
 * Takes numpy arrays (or any buffer) through the buffer protocol, checks dtype, shape and
 * contiguity, releases the GIL around the C call and raises one error type, VemError.
 * Output arrays are allocated by the Python caller (vem_lights.core) and passed in.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "vem.h"

typedef struct { PyObject *error; } module_state;

static module_state *get_state(PyObject *module) { return (module_state *)PyModule_GetState(module); }

/* Raise VemError(code, message) with the code kept as the exception's `code` attribute. */
static PyObject *raise_vem(PyObject *module, vem_result r, const char *context)
{
    PyObject *exc = PyObject_CallFunction(get_state(module)->error, "s",
                                          context ? context : vem_result_string(r));
    if (!exc) return NULL;
    PyObject *code = PyLong_FromLong((long)r);
    if (code) { PyObject_SetAttrString(exc, "code", code); Py_DECREF(code); }
    PyErr_SetObject(get_state(module)->error, exc);
    Py_DECREF(exc);
    return NULL;
}

/*
 * Get a C-contiguous buffer of `itemfmt` items ('f' float32, 'd' float64) with `ndim`
 * dimensions; `last` > 0 demands that size for the last dimension. Writable if asked.
 */
static int get_array(PyObject *module, PyObject *obj, Py_buffer *view, const char *name,
                     char itemfmt, int ndim, Py_ssize_t last, int writable)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) != 0) {
        PyErr_Clear();
        PyErr_Format(get_state(module)->error, "%s must be a C-contiguous %s%s array", name,
                     itemfmt == 'f' ? "float32" : "float64", writable ? " writable" : "");
        return -1;
    }
    const char *fmt = view->format ? view->format : "B";
    if (fmt[0] == '<' || fmt[0] == '=' || fmt[0] == '@') fmt++;
    Py_ssize_t want = itemfmt == 'f' ? 4 : 8;
    if (fmt[0] != itemfmt || fmt[1] != '\0' || view->itemsize != want) {
        PyErr_Format(get_state(module)->error, "%s must have dtype %s, got format '%s'", name,
                     itemfmt == 'f' ? "float32" : "float64", view->format ? view->format : "B");
        PyBuffer_Release(view);
        return -1;
    }
    if (view->ndim != ndim || (last > 0 && view->shape[ndim - 1] != last)) {
        PyErr_Format(get_state(module)->error, "%s must have %d dimensions%s, got %d", name,
                     ndim, last == 3 ? " with 3 channels last (H, W, 3)" : "", view->ndim);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

static int layout_from_long(PyObject *module, long v, vem_map_layout *out)
{
    if (v != VEM_MAP_LATLONG && v != VEM_MAP_POLAR_HEMI) {
        PyErr_Format(get_state(module)->error, "unknown map layout %ld", v);
        return -1;
    }
    *out = (vem_map_layout)v;
    return 0;
}

/* pixel_pdf(rgb, pdf_out, layout, sanitize) -> (total, changed) */
static PyObject *py_pixel_pdf(PyObject *module, PyObject *args)
{
    PyObject *rgb_obj, *pdf_obj;
    long layout_l;
    int sanitize;
    if (!PyArg_ParseTuple(args, "OOlp", &rgb_obj, &pdf_obj, &layout_l, &sanitize))
        return NULL;
    vem_map_layout layout;
    if (layout_from_long(module, layout_l, &layout) != 0) return NULL;

    Py_buffer rgb, pdf;
    if (get_array(module, rgb_obj, &rgb, "rgb", 'f', 3, 3, sanitize) != 0) return NULL;
    if (get_array(module, pdf_obj, &pdf, "pdf_out", 'd', 2, 0, 1) != 0) {
        PyBuffer_Release(&rgb);
        return NULL;
    }
    PyObject *result = NULL;
    if (pdf.shape[0] != rgb.shape[0] || pdf.shape[1] != rgb.shape[1]) {
        PyErr_SetString(get_state(module)->error, "pdf_out must have shape (H, W) of rgb");
        goto done;
    }
    if (rgb.shape[0] > (Py_ssize_t)VEM_MAX_MAP_SIDE || rgb.shape[1] > (Py_ssize_t)VEM_MAX_MAP_SIDE) {
        raise_vem(module, VEM_ERR_SHAPE, "map side exceeds 65536 pixels");
        goto done;
    }
    uint32_t h = (uint32_t)rgb.shape[0], w = (uint32_t)rgb.shape[1];
    double total = 0.0;
    uint64_t changed = 0, bad = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_pixel_pdf((float *)rgb.buf, w, h, layout,
                      sanitize ? VEM_SANITIZE_ZERO : VEM_SANITIZE_NONE,
                      (double *)pdf.buf, &total, &changed, &bad);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_NONFINITE || r == VEM_ERR_NEGATIVE) {
        char msg[160];
        PyOS_snprintf(msg, sizeof msg, "%s at pixel (row %llu, column %llu)", vem_result_string(r),
                      (unsigned long long)(w ? bad / w : 0), (unsigned long long)(w ? bad % w : 0));
        raise_vem(module, r, msg);
        goto done;
    }
    if (r != VEM_OK) { raise_vem(module, r, NULL); goto done; }
    result = Py_BuildValue("(dK)", total, (unsigned long long)changed);
done:
    PyBuffer_Release(&pdf);
    PyBuffer_Release(&rgb);
    return result;
}

/* pixel_solid_angle(layout, width, height, row) -> steradians */
static PyObject *py_pixel_solid_angle(PyObject *module, PyObject *args)
{
    long layout_l;
    unsigned long w, h, row;
    if (!PyArg_ParseTuple(args, "lkkk", &layout_l, &w, &h, &row)) return NULL;
    vem_map_layout layout;
    if (layout_from_long(module, layout_l, &layout) != 0) return NULL;
    if (w == 0 || h == 0 || row >= h || w > VEM_MAX_MAP_SIDE || h > VEM_MAX_MAP_SIDE)
        return raise_vem(module, VEM_ERR_SHAPE, "row outside the map or unusable map size");
    return PyFloat_FromDouble(vem_pixel_solid_angle(layout, (uint32_t)w, (uint32_t)h, (uint32_t)row));
}

static PyObject *py_version(PyObject *module, PyObject *unused)
{
    (void)module; (void)unused;
    return PyUnicode_FromString(vem_version());
}

static PyMethodDef methods[] = {
    {"version", py_version, METH_NOARGS, "Native library version string."},
    {"pixel_pdf", py_pixel_pdf, METH_VARARGS,
     "pixel_pdf(rgb, pdf_out, layout, sanitize) -> (total, changed): luminance x solid angle."},
    {"pixel_solid_angle", py_pixel_solid_angle, METH_VARARGS,
     "pixel_solid_angle(layout, width, height, row) -> exact pixel solid angle in sr."},
    {NULL, NULL, 0, NULL},
};

static int module_exec(PyObject *module)
{
    module_state *st = get_state(module);
    st->error = PyErr_NewExceptionWithDoc("vem_native.VemError",
                                          "Error raised by the vem-lights native core.",
                                          PyExc_ValueError, NULL);
    if (!st->error) return -1;
    Py_INCREF(st->error);
    if (PyModule_AddObject(module, "VemError", st->error) != 0) {
        Py_DECREF(st->error);
        return -1;
    }
    if (PyModule_AddIntConstant(module, "LAYOUT_LATLONG", VEM_MAP_LATLONG) != 0) return -1;
    if (PyModule_AddIntConstant(module, "LAYOUT_POLAR_HEMI", VEM_MAP_POLAR_HEMI) != 0) return -1;
    return 0;
}

static int module_traverse(PyObject *module, visitproc visit, void *arg)
{
    module_state *st = get_state(module);
    Py_VISIT(st->error);
    return 0;
}

static int module_clear(PyObject *module)
{
    module_state *st = get_state(module);
    Py_CLEAR(st->error);
    return 0;
}

static void module_free(void *module) { module_clear((PyObject *)module); }

static PyModuleDef_Slot slots[] = {
    {Py_mod_exec, (void *)module_exec},
    {0, NULL},
};

static struct PyModuleDef moduledef = {
    PyModuleDef_HEAD_INIT, "vem_native", "vem-lights native core (sampling, temporal filtering).",
    sizeof(module_state), methods, slots, module_traverse, module_clear, module_free,
};

PyMODINIT_FUNC PyInit_vem_native(void) { return PyModuleDef_Init(&moduledef); }
