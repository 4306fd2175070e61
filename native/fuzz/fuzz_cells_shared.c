/*
 * Fuzz target of vem_cells_step_shared: a field (lat-long or polar rings, or scattered
 * directions), then a sequence of up to five calls whose map bits (NaN, Inf, negative,
 * denormal, huge), held shares (0, 1, between, or raw bits: NaN, negative, above 1), mask,
 * lights (unit, coincident, raw bits), light count, iterations, soft flag and same_frame flag all
 * come from the input; same_frame calls pass the previous call's map again, as the caller
 * promises. Each call must:
 *   - give the same result, bits and named light/pixel in the AVX2 and generic builds;
 *   - on a clean map, equal vem_cells_step_map on the float map rgb · (1 − held) rounded to
 *     float, bit for bit (a context fed the same sequence of lights);
 *   - on a refused one, name a pixel or light that is really at fault;
 *   - leave finite, non-negative rgb, solid angles and spread.
 * abort() otherwise.
 */
#include "vem.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_CALLS 5

/* The input read as a stream; past its end, zeros. */
typedef struct stream { const uint8_t *d; size_t n, at; } stream;
static uint8_t take(stream *s) { return s->at < s->n ? s->d[s->at++] : 0; }
static void take_bits(stream *s, void *out, size_t k)
{
    uint8_t *o = out;
    for (size_t i = 0; i < k; ++i) o[i] = take(s);
}

static void unit_from(stream *s, double *v)
{
    for (int e = 0; e < 3; ++e) v[e] = ((double)take(s) - 127.5) / 64.0;
    if (take(s) < 40)                   /* exact axes and diagonals: ties, coincident lights */
        for (int e = 0; e < 3; ++e) v[e] = (double)(int)v[e];
    const double nr = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (nr == 0) { v[0] = 0; v[1] = 0; v[2] = 1; return; }
    for (int e = 0; e < 3; ++e) v[e] /= nr;
}

static int clean_float(float v) { return v >= 0.0f && v <= FLT_MAX; }

/* One frame's inputs: map, held (or NULL), mask (or NULL). */
typedef struct frame { float *rgb; double *held; uint8_t *mask; int has_held, has_mask; } frame;

static void make_frame(stream *s, size_t n, int raw, frame *f)
{
    const uint8_t mode = take(s);
    f->has_held = mode & 1;
    f->has_mask = (mode >> 1) & 1;
    const int raw_held = raw && ((mode >> 2) & 1);
    for (size_t i = 0; i < n; ++i) {
        for (int e = 0; e < 3; ++e) {
            const uint8_t b = take(s);
            if (raw && b > 245) take_bits(s, &f->rgb[3 * i + e], 4);   /* any float: NaN, Inf, -x */
            else f->rgb[3 * i + e] = (float)(pow((double)b / 255.0, 6) * 1e3);
        }
        const uint8_t h = take(s);
        f->held[i] = h < 150 ? 0.0 : (h < 180 ? 1.0 : (double)(h - 180) / 75.0);
        if (raw_held && h > 250) take_bits(s, &f->held[i], 8);
        f->mask[i] = take(s) < 20;
    }
}

static int same_bits(const double *a, const double *b, size_t k) { return memcmp(a, b, k * sizeof(double)) == 0; }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 8) return 0;
    stream s = {data, size, 0};
    const uint32_t w = 1 + take(&s) % 40, h = 1 + take(&s) % 24;
    const uint8_t kind = take(&s) % 3, flags = take(&s);
    const uint32_t cap = 1 + take(&s) % 40;
    const int raw = flags & 1, calls = 1 + (flags >> 1) % MAX_CALLS;
    const size_t n = (size_t)w * h;
    double *pix = malloc(sizeof(double) * 3 * n), *sz = malloc(sizeof(double) * n);
    double *om = malloc(sizeof(double) * n);
    frame fr[2];
    for (int k = 0; k < 2; ++k) {
        fr[k].rgb = calloc(3 * n, sizeof(float));
        fr[k].held = calloc(n, sizeof(double));
        fr[k].mask = calloc(n, 1);
    }
    float *cm = malloc(sizeof(float) * 3 * n);
    const size_t m_max = cap + 2;
    double *L = malloc(sizeof(double) * 3 * m_max);
    double *o[3];
    for (int k = 0; k < 3; ++k) o[k] = calloc(8 * m_max, sizeof(double));
    vem_cells *cv = NULL, *cg = NULL, *cb = NULL;
    if (!pix || !sz || !om || !cm || !L || !o[0] || !o[1] || !o[2]) goto done;
    for (int k = 0; k < 2; ++k) if (!fr[k].rgb || !fr[k].held || !fr[k].mask) goto done;
    for (uint32_t r = 0; r < h; ++r)
        for (uint32_t c = 0; c < w; ++c) {
            const size_t i = (size_t)r * w + c;
            double *p = pix + 3 * i;
            if (kind == 2) {
                unit_from(&s, p);
                om[i] = (1.0 + take(&s)) / (64.0 * (double)n);
            } else {
                const double span = kind ? 0.5 * 3.14159265358979323846 : 3.14159265358979323846;
                const double t = (r + 0.5) / h * span, ph = 2 * 3.14159265358979323846 * (0.5 - (c + 0.5) / w);
                p[0] = sin(t) * cos(ph); p[1] = sin(t) * sin(ph); p[2] = cos(t);
                om[i] = vem_pixel_solid_angle(kind ? VEM_MAP_POLAR_HEMI : VEM_MAP_LATLONG, w, h, r);
            }
            sz[i] = sqrt(om[i]);
        }
    const vem_cells_options opt = {sizeof opt, w, h, pix, sz, om, cap};
    if (vem_cells_alloc(&opt, &cv, NULL) != VEM_OK) goto done;
    if (vem_cells_alloc(&opt, &cg, NULL) != VEM_OK || vem_cells_alloc(&opt, &cb, NULL) != VEM_OK) abort();
    vem_cells_set_simd(cv, VEM_SIMD_AVX2);   /* the best this CPU runs; generic without AVX2 */
    if (vem_cells_set_simd(cg, VEM_SIMD_GENERIC) != VEM_SIMD_GENERIC) abort();
    int cur = 0, have_map = 0;
    for (int call = 0; call < calls; ++call) {
        const uint8_t cf = take(&s);
        const int soft = cf & 1, same = have_map && ((cf >> 1) & 1), fresh_lights = (cf >> 2) & 1;
        size_t iters = (cf >> 3) % 4;
        if (raw && cf > 250) iters = VEM_CELLS_MAX_ITERATIONS + 1;
        size_t m = (size_t)take(&s) % (cap + 2);          /* 0 and cap + 1 are refused */
        if (!same) { cur ^= 1; make_frame(&s, n, raw, &fr[cur]); }
        have_map = 1;
        const frame *f = &fr[cur];
        /* Lights: fresh, or the last call's output (a tracked frame reusing its assignment). */
        if (call == 0 || fresh_lights) {
            for (size_t j = 0; j < m; ++j) {
                unit_from(&s, L + 3 * j);
                if (j && take(&s) < 30) memcpy(L + 3 * j, L + 3 * (j - 1), 3 * sizeof(double));
                if (raw && take(&s) > 250) take_bits(&s, L + 3 * j + take(&s) % 3, 8);
            }
        } else {
            memcpy(L, o[0], sizeof(double) * 3 * (m < cap ? m : cap));
            for (size_t j = cap; j < m; ++j) unit_from(&s, L + 3 * j);
        }
        const vem_cells_map mp = {sizeof mp, f->rgb, f->has_mask ? f->mask : NULL,
                                  f->has_held ? f->held : NULL, iters, soft, same};
        size_t lv = 7, pv = 7, lg = 8, pg = 8;
        const vem_result rv = vem_cells_step_shared(cv, &mp, L, m, o[0], o[0] + 3 * m, o[0] + 6 * m,
                                                    o[0] + 7 * m, &lv, &pv);
        const vem_result rg = vem_cells_step_shared(cg, &mp, L, m, o[1], o[1] + 3 * m, o[1] + 6 * m,
                                                    o[1] + 7 * m, &lg, &pg);
        if (rv != rg || lv != lg || pv != pg) abort();
        if (rv == VEM_OK && !same_bits(o[0], o[1], 8 * m)) abort();
        /* Now and then a step on another map between (the next same_frame must not reuse it). */
        if ((cf >> 5) & 1) {
            const frame *g = &fr[cur ^ 1];
            size_t l1 = 0, l2 = 0;
            double *t1 = o[1];   /* scratch: the generic outputs are compared already */
            const vem_result a1 = vem_cells_step_map(cv, g->rgb, NULL, L, 1, 0, soft, t1, t1 + 3, t1 + 6, t1 + 7, &l1, NULL);
            const vem_result a2 = vem_cells_step_map(cg, g->rgb, NULL, L, 1, 0, soft, t1, t1 + 3, t1 + 6, t1 + 7, &l2, NULL);
            if (a1 != a2 || l1 != l2) abort();
        }
        /* The oracle: step_map on the map the cells see (pixels clean, shares in [0, 1]). */
        int clean = 1;
        for (size_t i = 0; i < n; ++i) {
            const int keep = !(f->has_mask && f->mask[i]);
            const double hv = f->has_held ? f->held[i] : 0.0;
            clean &= !keep || (clean_float(f->rgb[3 * i]) && clean_float(f->rgb[3 * i + 1]) &&
                               clean_float(f->rgb[3 * i + 2]) && hv >= 0.0 && hv <= 1.0);
            for (int e = 0; e < 3; ++e) {
                volatile float q = f->has_held ? (float)((double)f->rgb[3 * i + e] * (1.0 - hv)) : f->rgb[3 * i + e];
                cm[3 * i + e] = q;   /* volatile: GCC 12's vectoriser drops this rounding (vem_tracked.c) */
            }
        }
        size_t lb = 9, pb = 9;
        const vem_result rb = vem_cells_step_map(cb, cm, f->has_mask ? f->mask : NULL, L, m, iters, soft,
                                                 o[2], o[2] + 3 * m, o[2] + 6 * m, o[2] + 7 * m, &lb, &pb);
        if (clean) {
            /* (Too many iterations is refused by each entry point at its own time.) */
            const int checks_alike = iters <= VEM_CELLS_MAX_ITERATIONS;
            if (checks_alike ? rv != rb || lv != lb : rv == VEM_OK || rb == VEM_OK) { if (getenv("FUZZ_DEBUG")) fprintf(stderr, "call %d rv %d rb %d lv %zu lb %zu m %zu cap %u iters %zu same %d\n", call, rv, rb, lv, lb, m, cap, iters, same); abort(); }
            if (rv == VEM_OK && !same_bits(o[0], o[2], 8 * m)) {
                if (getenv("FUZZ_DEBUG")) {
                    fprintf(stderr, "call %d m %zu iters %zu soft %d same %d held %d mask %d kind %d %ux%u\n", call, m, iters, soft, same, f->has_held, f->has_mask, kind, w, h);
                    for (size_t j = 0; j < 8 * m; ++j) if (o[0][j] != o[2][j]) fprintf(stderr, "  [%zu] %.17g vs %.17g\n", j, o[0][j], o[2][j]);
                }
                abort();
            }
        }
        if (rv == VEM_OK) {
            for (size_t j = 0; j < 3 * m; ++j) if (!isfinite(o[0][j])) abort();
            for (size_t j = 3 * m; j < 8 * m; ++j) if (!(o[0][j] >= 0.0 && o[0][j] <= DBL_MAX)) abort();
            if (!clean) abort();                   /* a bad pixel or share went unnoticed */
        } else if (pv != VEM_NO_INDEX) {
            /* The named pixel is at fault: a bad channel or share where it is not masked. */
            if (pv >= n || (f->has_mask && f->mask[pv])) abort();
            const double hv = f->has_held ? f->held[pv] : 0.0;
            const int fault = !clean_float(f->rgb[3 * pv]) || !clean_float(f->rgb[3 * pv + 1]) ||
                              !clean_float(f->rgb[3 * pv + 2]) || !(hv >= 0.0 && hv <= 1.0);
            if (!fault) abort();
        } else if (lv != VEM_NO_INDEX) {
            if (lv >= m) abort();
            const double *v = L + 3 * lv;
            const double q = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            if (isfinite(q) && fabs(q - 1.0) < 1e-12) abort();
        } else if (rv != VEM_ERR_ARGUMENT || (m >= 1 && m <= cap && iters <= VEM_CELLS_MAX_ITERATIONS)) {
            abort();   /* refused with nothing named: only a bad count or iteration number */
        }
    }
done:
    vem_cells_free(cv); vem_cells_free(cg); vem_cells_free(cb);
    free(pix); free(sz); free(om); free(cm); free(L);
    for (int k = 0; k < 2; ++k) { free(fr[k].rgb); free(fr[k].held); free(fr[k].mask); }
    for (int k = 0; k < 3; ++k) free(o[k]);
    return 0;
}
