/* Standalone C tests of the native core (run plain and under ASan + UBSan by native/Makefile). */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

static const double PI = 3.14159265358979323846;

/* The pixel solid angles of a map add up to the sphere (4π) or hemisphere (2π). */
static void test_solid_angle_sums(void)
{
    const uint32_t sizes[][2] = {{1, 1}, {4, 2}, {360, 90}, {1024, 512}, {7, 3}};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; ++k) {
        uint32_t w = sizes[k][0], h = sizes[k][1];
        double sphere = 0.0, hemi = 0.0;
        for (uint32_t j = 0; j < h; ++j) {
            sphere += w * vem_pixel_solid_angle(VEM_MAP_LATLONG, w, h, j);
            hemi += w * vem_pixel_solid_angle(VEM_MAP_POLAR_HEMI, w, h, j);
        }
        CHECK(fabs(sphere - 4.0 * PI) < 1e-12);
        CHECK(fabs(hemi - 2.0 * PI) < 1e-12);
    }
    CHECK(vem_pixel_solid_angle(VEM_MAP_LATLONG, 4, 2, 2) == 0.0);
    CHECK(vem_pixel_solid_angle(VEM_MAP_LATLONG, 0, 2, 0) == 0.0);
}

/* A constant white map of radiance L gives total luminous weight 4πL (sphere). */
static void test_pdf_constant_map(void)
{
    const uint32_t w = 64, h = 32;
    float *rgb = malloc(sizeof(float) * w * h * 3);
    double *pdf = malloc(sizeof(double) * w * h);
    for (size_t i = 0; i < (size_t)w * h * 3; ++i) rgb[i] = 2.0f;
    double total = -1.0;
    uint64_t changed = 99;
    CHECK(vem_pixel_pdf(rgb, w, h, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, &total, &changed, NULL) == VEM_OK);
    CHECK(fabs(total - 8.0 * PI) < 1e-9);
    CHECK(changed == 0);
    /* Rows symmetric about the equator carry equal weight. */
    CHECK(fabs(pdf[0] - pdf[(size_t)(h - 1) * w]) < 1e-15);
    free(rgb);
    free(pdf);
}

/* Bad pixels: an error naming the first bad pixel, or zeroed and counted when asked. */
static void test_pdf_bad_pixels(void)
{
    const uint32_t w = 8, h = 4;
    float rgb[8 * 4 * 3];
    double pdf[8 * 4];
    for (size_t i = 0; i < sizeof rgb / sizeof rgb[0]; ++i) rgb[i] = 1.0f;
    rgb[3 * 10 + 1] = NAN;
    rgb[3 * 20 + 2] = -1.0f;
    rgb[3 * 21 + 0] = INFINITY;
    uint64_t bad = 0, changed = 0;
    CHECK(vem_pixel_pdf(rgb, w, h, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, NULL, NULL, &bad) == VEM_ERR_NONFINITE);
    CHECK(bad == 10);
    rgb[3 * 10 + 1] = 1.0f;
    CHECK(vem_pixel_pdf(rgb, w, h, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, NULL, NULL, &bad) == VEM_ERR_NEGATIVE);
    CHECK(bad == 20);
    double total = 0.0;
    CHECK(vem_pixel_pdf(rgb, w, h, VEM_MAP_LATLONG, VEM_SANITIZE_ZERO, pdf, &total, &changed, NULL) == VEM_OK);
    CHECK(changed == 2);
    CHECK(rgb[3 * 20 + 2] == 0.0f && rgb[3 * 21 + 0] == 0.0f);
    CHECK(isfinite(total) && total > 0.0);
}

static void test_pdf_arguments(void)
{
    float rgb[3] = {1, 1, 1};
    double pdf[1];
    CHECK(vem_pixel_pdf(NULL, 1, 1, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, NULL, NULL, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_pixel_pdf(rgb, 1, 1, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, NULL, NULL, NULL, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_pixel_pdf(rgb, 0, 1, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, NULL, NULL, NULL) == VEM_ERR_SHAPE);
    CHECK(vem_pixel_pdf(rgb, 1, 1, (vem_map_layout)7, VEM_SANITIZE_NONE, pdf, NULL, NULL, NULL) == VEM_ERR_ARGUMENT);
    CHECK(strcmp(vem_result_string(VEM_OK), "ok") == 0);
    CHECK(strcmp(vem_result_string((vem_result)1000), "unknown result code") == 0);
    CHECK(strcmp(vem_version(), VEM_VERSION_STRING) == 0);
}

int main(void)
{
    test_solid_angle_sums();
    test_pdf_constant_map();
    test_pdf_bad_pixels();
    test_pdf_arguments();
    return check_summary("test_pdf");
}
