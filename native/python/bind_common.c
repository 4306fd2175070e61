/* Shared helpers of the binding: the module's error type, buffer checks, layouts. */
#include "bind_common.h"

#include <stdarg.h>

static PyObject *error_type(PyObject *module)
{
    return ((vem_module_state *)PyModule_GetState(module))->error;
}

PyObject *vem_bind_raise(PyObject *module, vem_result r, const char *context)
{
    PyObject *exc = PyObject_CallFunction(error_type(module), "s",
                                          context ? context : vem_result_string(r));
    if (!exc) return NULL;
    PyObject *code = PyLong_FromLong((long)r);
    if (code) { PyObject_SetAttrString(exc, "code", code); Py_DECREF(code); }
    PyErr_SetObject(error_type(module), exc);
    Py_DECREF(exc);
    return NULL;
}

PyObject *vem_bind_raise_pixel(PyObject *module, vem_result r, uint32_t w, uint64_t bad)
{
    char msg[160];
    PyOS_snprintf(msg, sizeof msg, "%s at pixel (row %llu, column %llu)", vem_result_string(r),
                  (unsigned long long)(w ? bad / w : 0), (unsigned long long)(w ? bad % w : 0));
    return vem_bind_raise(module, r, msg);
}

PyObject *vem_bind_error(PyObject *module, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    PyOS_vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    PyErr_SetString(error_type(module), msg);
    return NULL;
}

static const char *fmt_name(char f)
{
    switch (f) {
    case 'f': return "float32";
    case '?': return "bool";
    case 'd': return "float64";
    case 'q': return "int64";
    case 'i': return "int32";
    default: return "?";
    }
}

static Py_ssize_t fmt_size(char f) { return (f == 'd' || f == 'q') ? 8 : (f == '?' ? 1 : 4); }

int vem_bind_get_array(PyObject *module, PyObject *obj, Py_buffer *view, const char *name,
                       char itemfmt, int ndim, Py_ssize_t last, int writable)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) != 0) {
        PyErr_Clear();
        vem_bind_error(module, "%s must be a C-contiguous %s%s array", name, fmt_name(itemfmt),
                       writable ? " writable" : "");
        return -1;
    }
    const char *fmt = view->format ? view->format : "B";
    if (fmt[0] == '<' || fmt[0] == '=' || fmt[0] == '@') fmt++;
    char got = fmt[0];
    if (got == 'l' && view->itemsize == 8) got = 'q';   /* numpy int64 is 'l' on LP64 */
    if (got != itemfmt || fmt[1] != '\0' || view->itemsize != fmt_size(itemfmt)) {
        vem_bind_error(module, "%s must have dtype %s, got format '%s'", name, fmt_name(itemfmt),
                       view->format ? view->format : "B");
        PyBuffer_Release(view);
        return -1;
    }
    if (view->ndim != ndim || (last > 0 && view->shape[ndim - 1] != last)) {
        if (last > 0)
            vem_bind_error(module, "%s must have %d dimensions with last size %zd, got ndim %d", name,
                           ndim, last, view->ndim);
        else
            vem_bind_error(module, "%s must have %d dimensions, got %d", name, ndim, view->ndim);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

int vem_bind_layout(PyObject *module, long v, vem_map_layout *out)
{
    if (v != VEM_MAP_LATLONG && v != VEM_MAP_POLAR_HEMI) {
        vem_bind_error(module, "unknown map layout %ld", v);
        return -1;
    }
    *out = (vem_map_layout)v;
    return 0;
}
