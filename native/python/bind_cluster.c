/* Binding of the greedy light clustering (vem_clusterer_*, vem_cluster_lights). */
#include "bind_common.h"

#include <string.h>

static const char CLUSTER_CAPSULE[] = "vem_native.clusterer";

static void clusterer_destructor(PyObject *capsule)
{
    vem_clusterer_free((vem_clusterer *)PyCapsule_GetPointer(capsule, CLUSTER_CAPSULE));
}

/* clusterer_alloc(capacity) -> handle */
static PyObject *py_clusterer_alloc(PyObject *module, PyObject *args)
{
    unsigned long capacity;
    if (!PyArg_ParseTuple(args, "k", &capacity)) return NULL;
    if (capacity < 1 || capacity > VEM_CLUSTER_MAX_LIGHTS)
        return vem_bind_error(module, "clusterer capacity must be 1..%u lights", VEM_CLUSTER_MAX_LIGHTS);
    vem_clusterer *c = NULL;
    vem_result r = vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), capacity}, &c);
    if (r != VEM_OK) return vem_bind_raise(module, r, NULL);
    PyObject *h = PyCapsule_New(c, CLUSTER_CAPSULE, clusterer_destructor);
    if (!h) vem_clusterer_free(c);
    return h;
}

/* cluster_lights(h, dirs, rgb, solid_or_None, eps, q, labels, first, dir_out, rgb_out, solid_out) -> k */
static PyObject *py_cluster_lights(PyObject *module, PyObject *args)
{
    PyObject *h_obj, *o[8];
    double eps;
    unsigned long q;
    if (!PyArg_ParseTuple(args, "OOOOdkOOOOO", &h_obj, &o[0], &o[1], &o[2], &eps, &q,
                          &o[3], &o[4], &o[5], &o[6], &o[7]))
        return NULL;
    if (!PyCapsule_IsValid(h_obj, CLUSTER_CAPSULE))
        return vem_bind_error(module, "clusterer must be a handle from clusterer_alloc");
    vem_clusterer *cl = (vem_clusterer *)PyCapsule_GetPointer(h_obj, CLUSTER_CAPSULE);
    static const char *names[8] = {"dirs", "rgb", "solid", "labels", "first", "dir_out", "rgb_out", "solid_out"};
    static const char fmts[8] = {'d', 'd', 'd', 'i', 'i', 'd', 'd', 'd'};
    static const int ndims[8] = {2, 2, 1, 1, 1, 2, 2, 1};
    static const Py_ssize_t lasts[8] = {3, 3, 0, 0, 0, 3, 3, 0};
    static const int writable[8] = {0, 0, 0, 1, 1, 1, 1, 1};
    Py_buffer v[8];
    int held = 0;
    PyObject *result = NULL;
    const int have_solid = o[2] != Py_None;
    for (; held < 8; ++held) {
        if (held == 2 && !have_solid) { memset(&v[2], 0, sizeof v[2]); continue; }
        if (vem_bind_get_array(module, o[held], &v[held], names[held], fmts[held], ndims[held],
                               lasts[held], writable[held]) != 0)
            goto done;
    }
    Py_ssize_t n = v[0].shape[0];
    Py_ssize_t room = (Py_ssize_t)q < n ? (Py_ssize_t)q : n;
    if (v[1].shape[0] != n || (have_solid && v[2].shape[0] != n) || v[3].shape[0] != n ||
        v[4].shape[0] < room || v[5].shape[0] < room || v[6].shape[0] < room || v[7].shape[0] < room) {
        vem_bind_error(module, "dirs, rgb, solid and labels need n rows; first, dir_out, rgb_out "
                       "and solid_out need min(n, q) = %zd", room);
        goto done;
    }
    if (n > (Py_ssize_t)VEM_CLUSTER_MAX_LIGHTS) { vem_bind_error(module, "too many lights"); goto done; }
    size_t k = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_cluster_lights(cl, (uint32_t)n, (const double *)v[0].buf, (const double *)v[1].buf,
                           have_solid ? (const double *)v[2].buf : NULL, eps, (uint32_t)q,
                           (uint32_t *)v[3].buf, (uint32_t *)v[4].buf, (double *)v[5].buf,
                           (double *)v[6].buf, (double *)v[7].buf, &k, NULL);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_ARGUMENT) {
        vem_bind_error(module, "clustering needs n <= the clusterer's capacity, q >= 1 and "
                       "0 <= eps <= pi (got n %zd, q %lu, eps %g)", n, q, eps);
        goto done;
    }
    if (r == VEM_ERR_NONFINITE) { vem_bind_error(module, "a light direction, rgb or solid angle is NaN or Inf"); goto done; }
    if (r != VEM_OK) { vem_bind_raise(module, r, NULL); goto done; }
    result = PyLong_FromSize_t(k);
done:
    for (int i = 0; i < held; ++i)
        if (i != 2 || have_solid) PyBuffer_Release(&v[i]);
    return result;
}

PyMethodDef vem_bind_cluster_methods[] = {
    {"clusterer_alloc", py_clusterer_alloc, METH_VARARGS,
     "clusterer_alloc(capacity) -> handle of a clustering workspace."},
    {"cluster_lights", py_cluster_lights, METH_VARARGS,
     "cluster_lights(h, dirs, rgb, solid, eps, q, labels, first, dir_out, rgb_out, solid_out) -> "
     "cluster count (greedy in sequence order, paper 4.3)."},
    {NULL, NULL, 0, NULL},
};
