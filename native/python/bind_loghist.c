/* Binding of the log-luminance histogram (vem_log_histogram): numpy arrays through the buffer
 * protocol, the GIL released, VemError naming the array at fault. */
#include "bind_common.h"

/* log_histogram(rgb (H, W, 3) float32, row_weight (H,) float64, hist (BINS,) float64) -> top */
static PyObject *py_log_histogram(PyObject *module, PyObject *args)
{
    PyObject *om, *ow, *oh;
    if (!PyArg_ParseTuple(args, "OOO", &om, &ow, &oh)) return NULL;
    Py_buffer v[3];
    int held = 0;
    PyObject *result = NULL;
    if (vem_bind_get_array(module, om, &v[0], "rgb", 'f', 3, 3, 0) != 0) goto out;
    held = 1;
    if (vem_bind_get_array(module, ow, &v[1], "row_weight", 'd', 1, 0, 0) != 0) goto out;
    held = 2;
    if (vem_bind_get_array(module, oh, &v[2], "hist", 'd', 1, 0, 1) != 0) goto out;
    held = 3;
    if (v[1].shape[0] != v[0].shape[0]) {
        vem_bind_error(module, "row_weight must have one value per row (%zd), got %zd", v[0].shape[0], v[1].shape[0]);
        goto out;
    }
    if (v[2].shape[0] != VEM_LOG_HIST_BINS) {
        vem_bind_error(module, "hist must have %d bins, got %zd", VEM_LOG_HIST_BINS, v[2].shape[0]);
        goto out;
    }
    float top = 0.0f;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_log_histogram((const float *)v[0].buf, (size_t)v[0].shape[1], (size_t)v[0].shape[0],
                          (const double *)v[1].buf, (double *)v[2].buf, &top);
    Py_END_ALLOW_THREADS
    if (r != VEM_OK) {
        vem_bind_raise(module, r, r == VEM_ERR_NONFINITE ? "log_histogram: a luminance is NaN, negative or Inf" : NULL);
        goto out;
    }
    result = PyFloat_FromDouble((double)top);
out:
    for (int i = 0; i < held; ++i) PyBuffer_Release(&v[i]);
    return result;
}

PyMethodDef vem_bind_loghist_methods[] = {
    {"log_histogram", py_log_histogram, METH_VARARGS,
     "log_histogram(rgb, row_weight, hist) -> top: adds each pixel's row weight to its absolute "
     "1/64-stop log2-luminance bin; the largest luminance."},
    {NULL, NULL, 0, NULL},
};
