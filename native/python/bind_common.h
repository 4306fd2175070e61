/* Shared helpers of the vem_native binding files (bind_*.c): buffers, errors, layouts. */
#ifndef VEM_BIND_COMMON_H
#define VEM_BIND_COMMON_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "vem.h"

/* Per-module state: the error type. */
typedef struct { PyObject *error; } vem_module_state;

/* Raise vem_native.VemError with `context` (or the result's text) and `code` = r. Returns NULL. */
PyObject *vem_bind_raise(PyObject *module, vem_result r, const char *context);

/* Raise VemError for a bad pixel (r = VEM_ERR_NONFINITE or VEM_ERR_NEGATIVE) at flat index
 * `bad` of a map `w` pixels wide, naming its row and column. Returns NULL. */
PyObject *vem_bind_raise_pixel(PyObject *module, vem_result r, uint32_t w, uint64_t bad);

/* Raise VemError with a formatted message. Returns NULL. */
PyObject *vem_bind_error(PyObject *module, const char *fmt, ...);

/* Get a C-contiguous buffer of float32 ('f'), float64 ('d'), int64 ('q') or int32 ('i')
 * items with `ndim` dimensions; `last` > 0 demands that size of the last dimension.
 * Returns 0, or -1 with VemError set (the view is then not held). */
int vem_bind_get_array(PyObject *module, PyObject *obj, Py_buffer *view, const char *name,
                       char itemfmt, int ndim, Py_ssize_t last, int writable);

/* Map layout from a Python int; -1 with VemError set when unknown. */
int vem_bind_layout(PyObject *module, long v, vem_map_layout *out);

/* Method tables of the binding files, added to the module at import. */
extern PyMethodDef vem_bind_pdf_methods[];
extern PyMethodDef vem_bind_temporal_methods[];
extern PyMethodDef vem_bind_cluster_methods[];
extern PyMethodDef vem_bind_sampler_methods[];
extern PyMethodDef vem_bind_tracked_methods[];
extern PyMethodDef vem_bind_frame_methods[];
extern PyMethodDef vem_bind_blocks_methods[];
extern PyMethodDef vem_bind_loghist_methods[];

#endif
