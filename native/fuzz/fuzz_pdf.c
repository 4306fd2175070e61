/*
 * Fuzz target of the pixel-weight routines over frame shapes and pixel values.
 * Built with libFuzzer when clang is available (-fsanitize=fuzzer), otherwise linked with
 * driver.c, a bounded deterministic random driver, under ASan + UBSan with gcc.
 */
#include "vem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 4) return 0;
    /* First bytes pick the shape and options; the rest are the pixel bits, repeated. */
    uint32_t w = (uint32_t)data[0] % 67;       /* 0 included on purpose */
    uint32_t h = (uint32_t)data[1] % 37;
    vem_map_layout layout = (vem_map_layout)(data[2] % 3); /* 2 is invalid on purpose */
    vem_sanitize mode = (vem_sanitize)(data[3] % 3);
    data += 4; size -= 4;
    size_t n = (size_t)w * h;
    float *rgb = malloc(sizeof(float) * (n * 3 + 1));
    double *pdf = malloc(sizeof(double) * (n + 1));
    if (!rgb || !pdf) { free(rgb); free(pdf); return 0; }
    for (size_t i = 0; i < n * 3; ++i) {
        uint32_t bits = 0;
        if (size >= 4) memcpy(&bits, data + (4 * i) % (size - 3), 4);
        memcpy(&rgb[i], &bits, sizeof bits);
    }
    double total;
    uint64_t changed, bad;
    (void)vem_pixel_pdf(rgb, w, h, layout, mode, pdf, &total, &changed, &bad);
    for (uint32_t j = 0; j < h + 1; ++j) (void)vem_pixel_solid_angle(layout, w, h, j);
    free(rgb);
    free(pdf);
    return 0;
}
