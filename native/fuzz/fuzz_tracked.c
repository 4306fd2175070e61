/*
 * Fuzz target of the tracked cells: field shape, pixel and light directions (unit, clumped,
 * coincident, or raw bits: NaN, Inf, non-unit), the rgb·Ω bits, iterations and the soft flag all
 * come from the input. Whenever the kernel accepts the lights, its assignment must equal the
 * brute-force search (abort otherwise), and a step (and a tracking step after it, reusing its
 * assignment) must not crash or leave negative spread.
 */
#include "vem.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static double byte_at(const uint8_t *d, size_t n, size_t i) { return n ? d[i % n] : 0; }

/* A direction from three bytes, normalised, snapped to a few exact values now and then so that
 * ties and coincident vectors are common. */
static void make_dir(const uint8_t *d, size_t n, size_t i, double *v)
{
    for (int e = 0; e < 3; ++e) v[e] = (byte_at(d, n, i + e) - 127.5) / 64.0;
    if ((uint8_t)byte_at(d, n, i + 3) < 40) {
        for (int e = 0; e < 3; ++e) v[e] = (double)((int)v[e]);
    }
    double nr = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (nr == 0) { v[0] = 0; v[1] = 0; v[2] = 1; return; }
    for (int e = 0; e < 3; ++e) v[e] /= nr;
}

static double dot(const double *p, const double *l) { return p[0] * l[0] + p[1] * l[1] + p[2] * l[2]; }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 8) return 0;
    const uint32_t w = 1 + data[0] % 24, h = 1 + data[1] % 24, m = data[2] % 40;
    const uint32_t iters = data[3] % 4;
    const int soft = data[4] & 1, raw = (data[4] >> 1) & 1, same = (data[4] >> 2) & 1;
    data += 8; size -= 8;
    const size_t n = (size_t)w * h;
    double *pix = malloc(sizeof(double) * 3 * n), *sz = malloc(sizeof(double) * n);
    double *om = malloc(sizeof(double) * n), *rgb = malloc(sizeof(double) * 3 * n);
    double *L = malloc(sizeof(double) * 3 * (m + 1)), *out = malloc(sizeof(double) * 8 * (m + 1));
    int32_t *a = malloc(sizeof(int32_t) * n), *b = malloc(sizeof(int32_t) * n);
    double *wt = malloc(sizeof(double) * n);
    float *fm = malloc(sizeof(float) * 3 * n);
    double *fr = malloc(sizeof(double) * 3 * n);
    uint8_t *fmask = malloc(n);
    double *fo1 = malloc(sizeof(double) * 8 * (m + 1)), *fo2 = malloc(sizeof(double) * 8 * (m + 1));
    vem_cells *c = NULL;
    if (!pix || !sz || !om || !rgb || !L || !out || !a || !b || !wt) goto done;
    for (size_t i = 0; i < n; ++i) {
        make_dir(data, size, 7 * i, pix + 3 * i);
        om[i] = (1 + byte_at(data, size, 7 * i + 4)) / (4.0 * n);
        sz[i] = sqrt(om[i]);
        for (int e = 0; e < 3; ++e) rgb[3 * i + e] = byte_at(data, size, 5 * i + e) * om[i];
    }
    for (uint32_t j = 0; j < m; ++j) {
        if (same && j) { memcpy(L + 3 * j, L, 3 * sizeof(double)); continue; }
        make_dir(data, size, 11 * j + 3, L + 3 * j);
        if (raw && size >= 8 && byte_at(data, size, j) > 200)     /* raw bits: NaN, Inf, junk */
            memcpy(L + 3 * j + j % 3, data + (j * 8) % (size - 7), 8);
    }
    if (raw && size >= 8) memcpy(rgb + (data[0] % (3 * n)), data + size - 8, 8);
    if (vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), w, h, pix, sz, om, m ? m : 1}, &c, NULL) != VEM_OK) goto done;
    if (vem_cells_assign(c, L, m, soft, a, b, wt, NULL) == VEM_OK) {
        /* Brute force: argmax, then argmax without the first (lowest index on ties). */
        for (size_t i = 0; i < n; ++i) {
            const double *p = pix + 3 * i;
            uint32_t f = 0;
            for (uint32_t j = 1; j < m; ++j) if (dot(p, L + 3 * j) > dot(p, L + 3 * f)) f = j;
            if (a[i] != (int32_t)f) abort();
            if (!soft || m == 1) { if (b[i] != (int32_t)f || wt[i] != 1.0) abort(); continue; }
            int32_t s = -1;
            for (uint32_t j = 0; j < m; ++j)
                if (j != f && (s < 0 || dot(p, L + 3 * j) > dot(p, L + 3 * s))) s = (int32_t)j;
            if (b[i] != s || !(wt[i] >= 0.5 && wt[i] <= 1.0)) abort();
        }
    }
    if (vem_cells_step(c, rgb, L, m, iters, soft, out, out + 3 * m, out + 6 * m, out + 7 * m,
                       NULL, NULL) == VEM_OK) {
        for (uint32_t j = 0; j < m; ++j) if (!(out[7 * m + j] >= 0)) abort();
        /* Tracking: the next step starts from these lights and reuses their assignment. */
        if (vem_cells_step(c, rgb, out, m, iters + 1, soft, out, out + 3 * m, out + 6 * m,
                           out + 7 * m, NULL, NULL) == VEM_OK)
            for (uint32_t j = 0; j < m; ++j) if (!(out[7 * m + j] >= 0)) abort();
    }
    /* The float map with a mask: bit-identical to the double step on (double)rgb · Ω, masked 0. */
    if (fm && fr && fmask && fo1 && fo2) {
        for (size_t i = 0; i < n; ++i) {
            fmask[i] = (uint8_t)byte_at(data, size, 3 * i + 1) < 30;
            for (int e = 0; e < 3; ++e) {
                fm[3 * i + e] = (float)(byte_at(data, size, 5 * i + e + 2) / 7.0);
                fr[3 * i + e] = fmask[i] ? 0.0 : (double)fm[3 * i + e] * om[i];
            }
        }
        const vem_result r1 = vem_cells_step_map(c, fm, fmask, L, m, iters, soft, fo1, fo1 + 3 * m,
                                                 fo1 + 6 * m, fo1 + 7 * m, NULL, NULL);
        vem_cells *c2 = NULL;
        if (vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), w, h, pix, sz, om, m ? m : 1}, &c2, NULL) == VEM_OK) {
            const vem_result r2 = vem_cells_step(c2, fr, L, m, iters, soft, fo2, fo2 + 3 * m,
                                                 fo2 + 6 * m, fo2 + 7 * m, NULL, NULL);
            if (r1 != r2 || (r1 == VEM_OK && memcmp(fo1, fo2, sizeof(double) * 8 * m) != 0)) abort();
            vem_cells_free(c2);
        }
    }
done:
    vem_cells_free(c);
    free(pix); free(sz); free(om); free(rgb); free(L); free(out); free(a); free(b); free(wt);
    free(fm); free(fr); free(fmask); free(fo1); free(fo2);
    return 0;
}
