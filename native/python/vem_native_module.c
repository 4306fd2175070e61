/*
 * vem_native — CPython binding of the vem-lights native core (stable ABI, Python >= 3.11).
 *
 * Takes numpy arrays (or any buffer) through the buffer protocol, checks dtype, shape and
 * contiguity, releases the GIL around each C call and raises one error type, VemError.
 * Output arrays are allocated by the Python caller (vem_lights.core) and passed in.
 * Each bind_*.c file contributes one method table; they are added in module_exec.
 */
#include "bind_common.h"

static PyObject *py_version(PyObject *module, PyObject *unused)
{
    (void)module; (void)unused;
    return PyUnicode_FromString(vem_version());
}

static PyObject *py_simd_best(PyObject *module, PyObject *unused)
{
    (void)module; (void)unused;
    return PyLong_FromLong((long)vem_simd_best());
}

static PyMethodDef module_methods[] = {
    {"version", py_version, METH_NOARGS, "Native library version string."},
    {"simd_best", py_simd_best, METH_NOARGS, "simd_best() -> the best SIMD build this CPU runs: 0 generic, 1 AVX2."},
    {NULL, NULL, 0, NULL},
};

/* The method tables of the binding files. Add a new bind_*.c table here. */
static PyMethodDef *const method_tables[] = {
    vem_bind_pdf_methods,
    vem_bind_temporal_methods,
    vem_bind_cluster_methods,
    vem_bind_sampler_methods,
    vem_bind_frame_methods,
    vem_bind_tracked_methods,
    vem_bind_blocks_methods,
    vem_bind_loghist_methods,
};

static int module_exec(PyObject *module)
{
    vem_module_state *st = (vem_module_state *)PyModule_GetState(module);
    st->error = PyErr_NewExceptionWithDoc("vem_native.VemError",
                                          "Error raised by the vem-lights native core.",
                                          PyExc_ValueError, NULL);
    if (!st->error) return -1;
    Py_INCREF(st->error);
    if (PyModule_AddObject(module, "VemError", st->error) != 0) {
        Py_DECREF(st->error);
        return -1;
    }
    for (size_t i = 0; i < sizeof method_tables / sizeof method_tables[0]; ++i)
        if (PyModule_AddFunctions(module, method_tables[i]) != 0) return -1;
    if (PyModule_AddIntConstant(module, "LAYOUT_LATLONG", VEM_MAP_LATLONG) != 0) return -1;
    if (PyModule_AddIntConstant(module, "LAYOUT_POLAR_HEMI", VEM_MAP_POLAR_HEMI) != 0) return -1;
    if (PyModule_AddIntConstant(module, "LOG_HIST_BINS", VEM_LOG_HIST_BINS) != 0) return -1;
    return 0;
}

static int module_traverse(PyObject *module, visitproc visit, void *arg)
{
    vem_module_state *st = (vem_module_state *)PyModule_GetState(module);
    Py_VISIT(st->error);
    return 0;
}

static int module_clear(PyObject *module)
{
    vem_module_state *st = (vem_module_state *)PyModule_GetState(module);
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
    sizeof(vem_module_state), module_methods, slots, module_traverse, module_clear, module_free,
};

PyMODINIT_FUNC PyInit_vem_native(void) { return PyModuleDef_Init(&moduledef); }
