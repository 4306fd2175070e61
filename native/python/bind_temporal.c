/* Binding of the temporal filter bank (vem_filter_bank_*): the handle is a PyCapsule. */
#include "bind_common.h"

static const char BANK_CAPSULE[] = "vem_native.filter_bank";

static void bank_destructor(PyObject *capsule)
{
    vem_filter_bank_free((vem_filter_bank *)PyCapsule_GetPointer(capsule, BANK_CAPSULE));
}

static vem_filter_bank *get_bank(PyObject *module, PyObject *obj)
{
    if (!PyCapsule_IsValid(obj, BANK_CAPSULE)) {
        vem_bind_error(module, "bank must be a handle from filter_bank_alloc");
        return NULL;
    }
    return (vem_filter_bank *)PyCapsule_GetPointer(obj, BANK_CAPSULE);
}

/* filter_bank_alloc(b, a, capacity, channels) -> handle */
static PyObject *py_filter_bank_alloc(PyObject *module, PyObject *args)
{
    PyObject *b_obj, *a_obj;
    unsigned long capacity, channels;
    if (!PyArg_ParseTuple(args, "OOkk", &b_obj, &a_obj, &capacity, &channels)) return NULL;
    Py_buffer b, a;
    if (vem_bind_get_array(module, b_obj, &b, "b", 'd', 1, 0, 0) != 0) return NULL;
    if (vem_bind_get_array(module, a_obj, &a, "a", 'd', 1, 0, 0) != 0) { PyBuffer_Release(&b); return NULL; }
    PyObject *result = NULL;
    if (b.shape[0] < 1 || b.shape[0] > VEM_FILTER_MAX_COEFFS || a.shape[0] < 1 ||
        a.shape[0] > VEM_FILTER_MAX_COEFFS || capacity < 1 || capacity > VEM_FILTER_MAX_CAPACITY ||
        channels < 1 || channels > VEM_FILTER_MAX_CHANNELS) {
        vem_bind_error(module, "filter bank needs 1..%d coefficients in b and a, capacity 1..%u, "
                       "channels 1..%d", VEM_FILTER_MAX_COEFFS, VEM_FILTER_MAX_CAPACITY,
                       VEM_FILTER_MAX_CHANNELS);
        goto done;
    }
    vem_filter_bank *bank = NULL;
    const vem_filter_bank_options opt = {sizeof opt, (const double *)b.buf, (size_t)b.shape[0],
                                         (const double *)a.buf, (size_t)a.shape[0], capacity, channels};
    vem_result r = vem_filter_bank_alloc(&opt, &bank);
    if (r != VEM_OK) {
        vem_bind_raise(module, r, r == VEM_ERR_ARGUMENT ? "filter coefficients must be finite with a[0] != 0" : NULL);
        goto done;
    }
    result = PyCapsule_New(bank, BANK_CAPSULE, bank_destructor);
    if (!result) vem_filter_bank_free(bank);
done:
    PyBuffer_Release(&a);
    PyBuffer_Release(&b);
    return result;
}

/* filter_bank_step(bank, ids, values, restart_or_None, out) -> None */
static PyObject *py_filter_bank_step(PyObject *module, PyObject *args)
{
    PyObject *bank_obj, *ids_obj, *in_obj, *restart_obj, *out_obj;
    if (!PyArg_ParseTuple(args, "OOOOO", &bank_obj, &ids_obj, &in_obj, &restart_obj, &out_obj))
        return NULL;
    vem_filter_bank *bank = get_bank(module, bank_obj);
    if (!bank) return NULL;
    Py_buffer ids, in, out, rs;
    int have_rs = restart_obj != Py_None;
    if (vem_bind_get_array(module, ids_obj, &ids, "ids", 'q', 1, 0, 0) != 0) return NULL;
    if (vem_bind_get_array(module, in_obj, &in, "values", 'd', 2, 0, 0) != 0) {
        PyBuffer_Release(&ids); return NULL;
    }
    if (vem_bind_get_array(module, out_obj, &out, "out", 'd', 2, 0, 1) != 0) {
        PyBuffer_Release(&in); PyBuffer_Release(&ids); return NULL;
    }
    if (have_rs && vem_bind_get_array(module, restart_obj, &rs, "restart", 'i', 1, 0, 0) != 0) {
        PyBuffer_Release(&out); PyBuffer_Release(&in); PyBuffer_Release(&ids); return NULL;
    }
    PyObject *result = NULL;
    Py_ssize_t n = ids.shape[0];
    if (in.shape[0] != n || out.shape[0] != n || in.shape[1] != out.shape[1] ||
        (have_rs && rs.shape[0] != n) || n > (Py_ssize_t)VEM_FILTER_MAX_CAPACITY ||
        in.shape[1] != (Py_ssize_t)vem_filter_bank_channels(bank)) {
        vem_bind_error(module, "ids (n,), values (n, %u), out (n, %u) and restart (n,) must agree",
                       vem_filter_bank_channels(bank), vem_filter_bank_channels(bank));
        goto done;
    }
    if (in.buf == out.buf && n > 0) { vem_bind_error(module, "out must not alias values"); goto done; }
    size_t bad = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_filter_bank_step(bank, (uint32_t)n, (const int64_t *)ids.buf, (const double *)in.buf,
                             have_rs ? (const int32_t *)rs.buf : NULL, (double *)out.buf, &bad);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_ARGUMENT) {
        vem_bind_error(module, "light id at index %zu is out of range or repeated in this frame", bad);
        goto done;
    }
    if (r == VEM_ERR_NONFINITE) { vem_bind_error(module, "non-finite value for the light at index %zu", bad); goto done; }
    if (r != VEM_OK) { vem_bind_raise(module, r, NULL); goto done; }
    result = Py_NewRef(Py_None);
done:
    if (have_rs) PyBuffer_Release(&rs);
    PyBuffer_Release(&out);
    PyBuffer_Release(&in);
    PyBuffer_Release(&ids);
    return result;
}

/* filter_bank_reset(bank) -> None */
static PyObject *py_filter_bank_reset(PyObject *module, PyObject *bank_obj)
{
    vem_filter_bank *bank = get_bank(module, bank_obj);
    if (!bank) return NULL;
    vem_filter_bank_reset(bank);
    return Py_NewRef(Py_None);
}

/* filter_bank_state(bank) -> bytes of the whole state (vem_filter_bank_state_save) */
static PyObject *py_filter_bank_state(PyObject *module, PyObject *bank_obj)
{
    vem_filter_bank *bank = get_bank(module, bank_obj);
    if (!bank) return NULL;
    const size_t size = vem_filter_bank_state_size(bank);
    PyObject *out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)size);
    if (!out) return NULL;
    vem_result r = vem_filter_bank_state_save(bank, PyBytes_AsString(out), size);
    if (r != VEM_OK) { Py_DECREF(out); return vem_bind_raise(module, r, NULL); }
    return out;
}

/* filter_bank_set_state(bank, state) -> None; refuses a state of a bank of another shape */
static PyObject *py_filter_bank_set_state(PyObject *module, PyObject *args)
{
    PyObject *bank_obj;
    Py_buffer st;
    if (!PyArg_ParseTuple(args, "Oy*", &bank_obj, &st)) return NULL;
    vem_filter_bank *bank = get_bank(module, bank_obj);
    PyObject *result = NULL;
    if (bank) {
        vem_result r = vem_filter_bank_state_load(bank, st.buf, (size_t)st.len);
        if (r == VEM_ERR_ARGUMENT)
            vem_bind_error(module, "filter state of %zd bytes does not belong to this bank "
                           "(other coefficients, capacity or channels; it needs %zu)",
                           st.len, vem_filter_bank_state_size(bank));
        else if (r != VEM_OK) vem_bind_raise(module, r, NULL);
        else result = Py_NewRef(Py_None);
    }
    PyBuffer_Release(&st);
    return result;
}

PyMethodDef vem_bind_temporal_methods[] = {
    {"filter_bank_state", py_filter_bank_state, METH_O,
     "filter_bank_state(bank) -> bytes: the whole filter state, for a checkpoint."},
    {"filter_bank_set_state", py_filter_bank_set_state, METH_VARARGS,
     "filter_bank_set_state(bank, state): continue from a state filter_bank_state returned."},
    {"filter_bank_alloc", py_filter_bank_alloc, METH_VARARGS,
     "filter_bank_alloc(b, a, capacity, channels) -> handle of a per-id IIR/FIR filter bank."},
    {"filter_bank_step", py_filter_bank_step, METH_VARARGS,
     "filter_bank_step(bank, ids, values, restart, out): filter one frame (restart may be None)."},
    {"filter_bank_reset", py_filter_bank_reset, METH_O,
     "filter_bank_reset(bank): forget every id."},
    {NULL, NULL, 0, NULL},
};
