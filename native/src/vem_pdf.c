/* Pixel weights of an environment map: luminance × exact solid angle. */
#include "vem.h"
#include "vem_constants.h"

#include <math.h>


static const char *const result_text[] = {
    "ok",
    "invalid argument",
    "unusable map shape",
    "non-finite pixel (NaN or Inf)",
    "negative pixel",
    "out of memory",
};

const char *vem_result_string(vem_result r)
{
    if ((unsigned)r < sizeof(result_text) / sizeof(result_text[0]))
        return result_text[r];
    return "unknown result code";
}

const char *vem_version(void) { return VEM_VERSION_STRING; }

size_t vem_version_number(void) { return (size_t)VEM_VERSION_MAJOR * 65536u + VEM_VERSION_MINOR; }

/* Polar extent of the map: π for the full sphere, π/2 for the hemisphere. */
static double theta_span(vem_map_layout layout)
{
    return layout == VEM_MAP_POLAR_HEMI ? 0.5 * VEM_PI : VEM_PI;
}

double vem_pixel_solid_angle(vem_map_layout layout, size_t width, size_t height, size_t row)
{
    if (width == 0 || height == 0 || row >= height || width > VEM_MAX_MAP_SIDE || height > VEM_MAX_MAP_SIDE)
        return 0.0;
    const double span = theta_span(layout);
    const double t0 = span * (double)row / (double)height;
    const double t1 = span * (double)(row + 1) / (double)height;
    /* Ring area 2π(cos t0 − cos t1), written with sines to keep precision near the poles. */
    const double ring = 4.0 * VEM_PI * sin(0.5 * (t1 - t0)) * sin(0.5 * (t1 + t0));
    return ring / (double)width;
}

vem_result vem_pixel_pdf(float *rgb, size_t width, size_t height, vem_map_layout layout,
                         vem_sanitize mode, double *pdf_out, double *total,
                         size_t *changed, size_t *bad_index)
{
    if (changed) *changed = 0;
    if (total) *total = 0.0;
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (!rgb || !pdf_out)
        return VEM_ERR_ARGUMENT;
    if (layout != VEM_MAP_LATLONG && layout != VEM_MAP_POLAR_HEMI)
        return VEM_ERR_ARGUMENT;
    if (mode != VEM_SANITIZE_NONE && mode != VEM_SANITIZE_ZERO)
        return VEM_ERR_ARGUMENT;
    if (width == 0 || height == 0 || width > VEM_MAX_MAP_SIDE || height > VEM_MAX_MAP_SIDE)
        return VEM_ERR_SHAPE;

    size_t n_changed = 0;
    double sum = 0.0;
    for (size_t j = 0; j < height; ++j) {
        const double omega = vem_pixel_solid_angle(layout, width, height, j);
        float *row = rgb + (size_t)j * width * 3;
        double *out = pdf_out + (size_t)j * width;
        for (size_t i = 0; i < width; ++i) {
            float *p = row + 3 * (size_t)i;
            for (int c = 0; c < 3; ++c) {
                const float v = p[c];
                if (!isfinite(v) || v < 0.0f) {
                    if (mode == VEM_SANITIZE_NONE) {
                        if (bad_index) *bad_index = j * width + i;
                        return isfinite(v) ? VEM_ERR_NEGATIVE : VEM_ERR_NONFINITE;
                    }
                    p[c] = 0.0f;
                    ++n_changed;
                }
            }
            const double lum = VEM_LUM_R * p[0] + VEM_LUM_G * p[1] + VEM_LUM_B * p[2];
            out[i] = lum * omega;
            sum += out[i];
        }
    }
    if (changed) *changed = n_changed;
    if (total) *total = sum;
    return VEM_OK;
}
