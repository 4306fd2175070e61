/*
 * Fuzz target of the sampler context over frame shapes, layouts, warps, estimators, pixel
 * values and points (libFuzzer with clang, else driver.c under ASan + UBSan with gcc).
 */
#include "vem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static double unit_from(const uint8_t *p)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return (double)v / 4294967295.0 * 1.2 - 0.1;   /* a little outside [0, 1] on purpose */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 8) return 0;
    uint32_t w = (uint32_t)data[0] % 41 + 1, h = (uint32_t)data[1] % 23 + 1;
    vem_map_layout layout = (vem_map_layout)(data[2] % 2);
    vem_warp warp = (vem_warp)(data[3] % 3);            /* 2 is invalid on purpose */
    vem_sanitize mode = (vem_sanitize)(data[4] % 2);
    vem_estimator est = (vem_estimator)(data[5] % 2);
    uint32_t n = (uint32_t)data[6] % 24 + 1, iters = data[7] % 4;
    data += 8; size -= 8;
    vem_sampler *s = NULL;
    if (vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), w, h, n}, &s) != VEM_OK) return 0;
    size_t np = (size_t)w * h;
    float *rgb = malloc(sizeof(float) * np * 3);
    double *pts = malloc(sizeof(double) * 2 * n), *dirs = malloc(sizeof(double) * 3 * n);
    double *back = malloc(sizeof(double) * 2 * n), *out = malloc(sizeof(double) * 3 * n);
    double *sol = malloc(sizeof(double) * n);
    uint32_t *pix = malloc(sizeof(uint32_t) * n);
    if (!rgb || !pts || !dirs || !back || !out || !sol || !pix) goto done;
    for (size_t i = 0; i < np * 3; ++i) {
        uint32_t bits = 0;
        if (size >= 4) memcpy(&bits, data + (4 * i) % (size - 3), 4);
        /* Mostly small non-negative values (so builds succeed), some raw bit patterns. */
        if ((bits & 7u) != 0) { float v = (float)((bits >> 8) & 0xffff) * (float)((bits >> 3) & 31); memcpy(&rgb[i], &v, 4); }
        else memcpy(&rgb[i], &bits, 4);
    }
    for (uint32_t k = 0; k < 2 * n; ++k) pts[k] = size >= 4 ? unit_from(data + (4 * (k + 7)) % (size - 3)) : 0.5;
    if (vem_sampler_build(s, rgb, w, h, layout, warp, mode, NULL, NULL, NULL) == VEM_OK) {
        if (vem_sampler_warp(s, pts, n, dirs, pix, NULL) == VEM_OK) {
            for (uint32_t k = 0; k < n; ++k) if (pix[k] >= np) abort();
            (void)vem_sampler_invert(s, dirs, n, back, NULL);
        }
        int black;
        (void)vem_sampler_lights(s, rgb, est, pts, n, iters, dirs, out, sol, &black);
    }
done:
    free(rgb); free(pts); free(dirs); free(back); free(out); free(sol); free(pix);
    vem_sampler_free(s);
    return 0;
}
