/* Binding of the pixel-weight routines (vem_pixel_pdf, vem_pixel_solid_angle). */
#include "bind_common.h"

/* pixel_pdf(rgb, pdf_out, layout, sanitize) -> (total, changed) */
static PyObject *py_pixel_pdf(PyObject *module, PyObject *args)
{
    PyObject *rgb_obj, *pdf_obj;
    long layout_l;
    int sanitize;
    if (!PyArg_ParseTuple(args, "OOlp", &rgb_obj, &pdf_obj, &layout_l, &sanitize))
        return NULL;
    vem_map_layout layout;
    if (vem_bind_layout(module, layout_l, &layout) != 0) return NULL;

    Py_buffer rgb, pdf;
    if (vem_bind_get_array(module, rgb_obj, &rgb, "rgb", 'f', 3, 3, sanitize) != 0) return NULL;
    if (vem_bind_get_array(module, pdf_obj, &pdf, "pdf_out", 'd', 2, 0, 1) != 0) {
        PyBuffer_Release(&rgb);
        return NULL;
    }
    PyObject *result = NULL;
    if (pdf.shape[0] != rgb.shape[0] || pdf.shape[1] != rgb.shape[1]) {
        vem_bind_error(module, "pdf_out must have shape (H, W) of rgb");
        goto done;
    }
    if (rgb.shape[0] > (Py_ssize_t)VEM_MAX_MAP_SIDE || rgb.shape[1] > (Py_ssize_t)VEM_MAX_MAP_SIDE) {
        vem_bind_raise(module, VEM_ERR_SHAPE, "map side exceeds 65536 pixels");
        goto done;
    }
    uint32_t h = (uint32_t)rgb.shape[0], w = (uint32_t)rgb.shape[1];
    double total = 0.0;
    size_t changed = 0, bad = 0;
    vem_result r;
    Py_BEGIN_ALLOW_THREADS
    r = vem_pixel_pdf((float *)rgb.buf, w, h, layout,
                      sanitize ? VEM_SANITIZE_ZERO : VEM_SANITIZE_NONE,
                      (double *)pdf.buf, &total, &changed, &bad);
    Py_END_ALLOW_THREADS
    if (r == VEM_ERR_NONFINITE || r == VEM_ERR_NEGATIVE) {
        vem_bind_raise_pixel(module, r, w, bad);
        goto done;
    }
    if (r != VEM_OK) { vem_bind_raise(module, r, NULL); goto done; }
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
    if (vem_bind_layout(module, layout_l, &layout) != 0) return NULL;
    if (w == 0 || h == 0 || row >= h || w > VEM_MAX_MAP_SIDE || h > VEM_MAX_MAP_SIDE)
        return vem_bind_raise(module, VEM_ERR_SHAPE, "row outside the map or unusable map size");
    return PyFloat_FromDouble(vem_pixel_solid_angle(layout, (uint32_t)w, (uint32_t)h, (uint32_t)row));
}

PyMethodDef vem_bind_pdf_methods[] = {
    {"pixel_pdf", py_pixel_pdf, METH_VARARGS,
     "pixel_pdf(rgb, pdf_out, layout, sanitize) -> (total, changed): luminance x solid angle."},
    {"pixel_solid_angle", py_pixel_solid_angle, METH_VARARGS,
     "pixel_solid_angle(layout, width, height, row) -> exact pixel solid angle in sr."},
    {NULL, NULL, 0, NULL},
};
