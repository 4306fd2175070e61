/* Standalone C tests of the tracked cells (vem_cells_*) against a brute-force reference: random
 * and adversarial lights (ties, coincident lights, m = 1, empty cells, a black map), bad input. */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

#define PI 3.14159265358979323846

static uint64_t rng = 0x243F6A8885A308D3ull;
static double urand(void)
{
    rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

static void normalise(double *v)
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    v[0] /= n; v[1] /= n; v[2] /= n;
}

static void random_unit(double *v)
{
    double z = 2 * urand() - 1, p = 2 * PI * urand(), s = sqrt(1 - z * z);
    v[0] = s * cos(p); v[1] = s * sin(p); v[2] = z;
    normalise(v);
}

/* A field: pixel directions, angular sizes, solid angles. */
typedef struct field { uint32_t w, h; double *pix, *size, *omega; } field;

static field make_field(uint32_t w, uint32_t h, int kind)
{
    field f = {w, h, malloc(sizeof(double) * 3 * w * h), malloc(sizeof(double) * w * h),
               malloc(sizeof(double) * w * h)};
    for (uint32_t r = 0; r < h; ++r)
        for (uint32_t c = 0; c < w; ++c) {
            size_t i = (size_t)r * w + c;
            double *p = f.pix + 3 * i;
            if (kind == 2) {                 /* scattered: tiles with wide caps */
                random_unit(p);
                f.omega[i] = 4 * PI / (w * h);
            } else {                         /* lat-long (0) or polar hemisphere (1) rings */
                vem_map_layout lay = kind ? VEM_MAP_POLAR_HEMI : VEM_MAP_LATLONG;
                double span = kind ? 0.5 * PI : PI;
                double t = (r + 0.5) / h * span, ph = 2 * PI * (0.5 - (c + 0.5) / w);
                p[0] = sin(t) * cos(ph); p[1] = sin(t) * sin(ph); p[2] = cos(t);
                f.omega[i] = vem_pixel_solid_angle(lay, w, h, r);
            }
            f.size[i] = sqrt(f.omega[i]);
        }
    return f;
}

static void free_field(field *f) { free(f->pix); free(f->size); free(f->omega); }

static double dot(const double *p, const double *l) { return p[0] * l[0] + p[1] * l[1] + p[2] * l[2]; }

/* Brute force, as numpy's soft_assign: argmax, then argmax with the first masked out. */
static void brute_assign(const field *f, const double *L, uint32_t m, int soft, int32_t *first,
                         int32_t *second, double *wt)
{
    for (size_t i = 0; i < (size_t)f->w * f->h; ++i) {
        const double *p = f->pix + 3 * i;
        uint32_t a = 0;
        for (uint32_t j = 1; j < m; ++j) if (dot(p, L + 3 * j) > dot(p, L + 3 * a)) a = j;
        first[i] = (int32_t)a; second[i] = (int32_t)a; wt[i] = 1.0;
        if (m == 1 || !soft) continue;
        int32_t b = -1;
        for (uint32_t j = 0; j < m; ++j)
            if (j != a && (b < 0 || dot(p, L + 3 * j) > dot(p, L + 3 * b))) b = (int32_t)j;
        second[i] = b;
        const double *A = L + 3 * a, *B = L + 3 * b;
        double e[3] = {A[0] - B[0], A[1] - B[1], A[2] - B[2]};
        double sep = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        if (sep > 0) {
            double w = 0.5 + ((dot(p, A) - dot(p, B)) / sep) / f->size[i];
            wt[i] = w < 0.5 ? 0.5 : (w > 1 ? 1 : w);
        }
    }
}

/* Brute-force frame: sums in pixel order (vec 3, rgb 3, Ω, luminance per cell). */
static void brute_step(const field *f, const double *rgb, const double *din, uint32_t m, uint32_t iters,
                       int soft, double *dout, double *rgb_out, double *solid, double *spread)
{
    size_t n = (size_t)f->w * f->h;
    int32_t *a = malloc(sizeof(int32_t) * n), *b = malloc(sizeof(int32_t) * n);
    double *w = malloc(sizeof(double) * n), *acc = malloc(sizeof(double) * 8 * m);
    memcpy(dout, din, sizeof(double) * 3 * m);
    for (uint32_t it = 0; it <= iters; ++it) {
        brute_assign(f, dout, m, soft, a, b, w);
        memset(acc, 0, sizeof(double) * 8 * m);
        for (size_t i = 0; i < n; ++i) {
            double om = f->omega[i], r = rgb[3 * i], g = rgb[3 * i + 1], bl = rgb[3 * i + 2];
            double lum = r * 0.2126 + g * 0.7152 + bl * 0.0722;
            double v[8] = {lum * f->pix[3 * i], lum * f->pix[3 * i + 1], lum * f->pix[3 * i + 2], r, g, bl, om, lum};
            for (int e = 0; e < 8; ++e) {
                acc[8 * a[i] + e] += v[e] * w[i];
                acc[8 * b[i] + e] += v[e] * (1 - w[i]);
            }
        }
        for (uint32_t j = 0; j < m; ++j) {
            double *v = acc + 8 * j, nr = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if (it < iters) {
                if (nr > 0) for (int e = 0; e < 3; ++e) dout[3 * j + e] = v[e] / nr;
            } else {
                for (int e = 0; e < 3; ++e) rgb_out[3 * j + e] = v[3 + e];
                solid[j] = v[6];
                spread[j] = v[7] - nr > 0 ? v[7] - nr : 0;
            }
        }
    }
    free(a); free(b); free(w); free(acc);
}

/* rgb·Ω per pixel: black (0), uniform (1) or peaky with holes (2), as removed sources leave. */
static double *random_map(const field *f, int kind)
{
    size_t n = (size_t)f->w * f->h;
    double *m = malloc(sizeof(double) * 3 * n);
    for (size_t i = 0; i < 3 * n; ++i) {
        double u = urand();
        m[i] = kind == 0 ? 0.0 : (kind == 1 ? u : pow(u, 12) * 1e4) * f->omega[i / 3];
        if (kind == 2 && urand() < 0.3) m[i] = 0.0;
    }
    return m;
}

static double rel(double x, double y, double scale) { return fabs(x - y) / (scale > 0 ? scale : 1); }

/* Kernel vs brute force on one field, light set and map; exact assignment, sums to rounding. */
static void compare(const field *f, const double *L, uint32_t m, const double *rgb, uint32_t iters, double tol)
{
    size_t n = (size_t)f->w * f->h;
    vem_cells *c = NULL;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), f->w, f->h, f->pix, f->size, f->omega, m + 3}, &c, NULL) == VEM_OK);
    if (!c) return;
    CHECK(vem_cells_capacity(c) == m + 3 && vem_cells_pixels(c) == n);
    int32_t *a = malloc(sizeof(int32_t) * n), *b = malloc(sizeof(int32_t) * n);
    int32_t *ra = malloc(sizeof(int32_t) * n), *rb = malloc(sizeof(int32_t) * n);
    double *w = malloc(sizeof(double) * n), *rw = malloc(sizeof(double) * n);
    double *o = malloc(sizeof(double) * 12 * m), *ro = malloc(sizeof(double) * 12 * m);
    for (int soft = 0; soft <= 1; ++soft) {
        CHECK(vem_cells_assign(c, L, m, soft, a, b, w, NULL) == VEM_OK);
        brute_assign(f, L, m, soft, ra, rb, rw);
        size_t bad = 0;
        for (size_t i = 0; i < n; ++i) bad += a[i] != ra[i] || b[i] != rb[i] || w[i] != rw[i];
        CHECK(bad == 0);
        if (bad) fprintf(stderr, "  %zu of %zu pixels differ (m %u, soft %d, %ux%u)\n", bad, n, m, soft, f->w, f->h);
        CHECK(vem_cells_step(c, rgb, L, m, iters, soft, o, o + 3 * m, o + 6 * m, o + 7 * m, NULL, NULL) == VEM_OK);
        brute_step(f, rgb, L, m, iters, soft, ro, ro + 3 * m, ro + 6 * m, ro + 7 * m);
        double tot = 0, tom = 0, worst_d = 0, worst_p = 0;
        for (uint32_t j = 0; j < m; ++j) { tot += ro[3 * m + 3 * j] + ro[3 * m + 3 * j + 1] + ro[3 * m + 3 * j + 2]; tom += ro[6 * m + j]; }
        for (uint32_t j = 0; j < 3 * m; ++j) worst_d = fmax(worst_d, fabs(o[j] - ro[j]));
        for (uint32_t j = 0; j < 3 * m; ++j) worst_p = fmax(worst_p, rel(o[3 * m + j], ro[3 * m + j], tot));
        for (uint32_t j = 0; j < m; ++j) worst_p = fmax(worst_p, rel(o[6 * m + j], ro[6 * m + j], tom));
        for (uint32_t j = 0; j < m; ++j) worst_p = fmax(worst_p, rel(o[7 * m + j], ro[7 * m + j], tot));
        CHECK(worst_d <= tol && worst_p <= tol);
        if (!(worst_d <= tol && worst_p <= tol))
            fprintf(stderr, "  step differs: dirs %g, sums %g (m %u, soft %d)\n", worst_d, worst_p, m, soft);
        for (uint32_t j = 0; j < m; ++j) CHECK(o[7 * m + j] >= 0);
    }
    /* dirs_out may alias dirs_in. */
    double *io = malloc(sizeof(double) * 3 * m);
    memcpy(io, L, sizeof(double) * 3 * m);
    CHECK(vem_cells_step(c, rgb, io, m, iters, 1, io, o + 3 * m, o + 6 * m, o + 7 * m, NULL, NULL) == VEM_OK);
    CHECK(vem_cells_step(c, rgb, L, m, iters, 1, o, o + 3 * m, o + 6 * m, o + 7 * m, NULL, NULL) == VEM_OK);
    CHECK(memcmp(io, o, sizeof(double) * 3 * m) == 0);
    free(io);
    free(a); free(b); free(ra); free(rb); free(w); free(rw); free(o); free(ro);
    vem_cells_free(c);
}

static void test_random(void)
{
    static const uint32_t ms[] = {1, 2, 3, 17, 64, 300};
    static const uint32_t dims[][2] = {{64, 32}, {37, 19}, {360, 90}, {5, 3}};
    for (int kind = 0; kind < 3; ++kind)
        for (size_t di = 0; di < sizeof dims / sizeof dims[0]; ++di) {
            field f = make_field(dims[di][0], dims[di][1], kind);
            double *map = random_map(&f, 2);
            for (size_t mi = 0; mi < sizeof ms / sizeof ms[0]; ++mi) {
                uint32_t m = ms[mi];
                if (kind == 2 && m > 64 && dims[di][0] > 100) continue;   /* slow brute force */
                double *L = malloc(sizeof(double) * 3 * m);
                for (uint32_t j = 0; j < m; ++j) random_unit(L + 3 * j);
                compare(&f, L, m, map, mi % 3, 1e-9);
                free(L);
            }
            free(map); free_field(&f);
        }
}

/* Lights sitting on pixel centres and their exact copies: ties in first and in second place. */
static void test_ties_and_coincident(void)
{
    field f = make_field(48, 24, 0);
    double *map = random_map(&f, 1);
    uint32_t m = 40;
    double *L = malloc(sizeof(double) * 3 * m);
    for (uint32_t j = 0; j < m; ++j) {
        if (j % 4 == 3) memcpy(L + 3 * j, L + 3 * (j - 1), 3 * sizeof(double));   /* coincident */
        else memcpy(L + 3 * j, f.pix + 3 * ((j * 97u) % (48 * 24)), 3 * sizeof(double));
    }
    compare(&f, L, m, map, 0, 1e-12);
    compare(&f, L, m, map, 2, 1e-9);
    /* All lights the same direction: every pixel has weight 1 to light 0. */
    for (uint32_t j = 0; j < m; ++j) { L[3 * j] = 0; L[3 * j + 1] = 0; L[3 * j + 2] = 1; }
    compare(&f, L, m, map, 1, 1e-12);
    free(L); free(map); free_field(&f);

    /* Exactly representable field: the pixels on the diagonal tie between ±x and ±y lights. */
    field g = make_field(8, 8, 2);
    const double s = sqrt(0.5);
    for (uint32_t i = 0; i < 64; ++i) {
        double *p = g.pix + 3 * i;
        int k = i % 4;
        p[0] = (k == 0 || k == 3) ? s : (k == 1 ? 1 : 0);   /* (s,s,0) (1,0,0) (0,s,s) (s,0,s) */
        p[1] = (k == 0 || k == 2) ? s : 0;
        p[2] = (k == 2 || k == 3) ? s : 0;
        if (i >= 32) p[0] = -p[0];
    }
    double T[12] = {1, 0, 0, 0, 1, 0, -1, 0, 0, 0, 0, 1};
    double *gm = random_map(&g, 1);
    compare(&g, T, 4, gm, 0, 1e-12);
    compare(&g, T, 4, gm, 3, 1e-9);
    int32_t a[64], b[64];
    double w[64];
    vem_cells *c = NULL;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 8, 8, g.pix, g.size, g.omega, 4}, &c, NULL) == VEM_OK);
    CHECK(vem_cells_assign(c, T, 4, 1, a, b, w, NULL) == VEM_OK);
    CHECK(a[0] == 0 && b[0] == 1 && w[0] == 0.5);      /* (s, s, 0): tie, lowest index first */
    CHECK(a[32] == 1 && b[32] == 2 && w[32] == 0.5);   /* (−s, s, 0) */
    vem_cells_free(c);
    free(gm); free_field(&g);
}

/* Empty cells (lights under a hemisphere field) keep their direction; a black map moves nothing. */
static void test_empty_and_black(void)
{
    field f = make_field(60, 20, 1);
    uint32_t m = 12;
    double L[36];
    for (uint32_t j = 0; j < m; ++j) { random_unit(L + 3 * j); if (j >= 8) L[3 * j + 2] = -fabs(L[3 * j + 2]); }
    L[3 * 11] = 0; L[3 * 11 + 1] = 0; L[3 * 11 + 2] = -1;    /* the nadir: no pixel anywhere near */
    double *map = random_map(&f, 1);
    compare(&f, L, m, map, 3, 1e-9);
    double o[12 * 12];
    vem_cells *c = NULL;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 60, 20, f.pix, f.size, f.omega, m}, &c, NULL) == VEM_OK);
    CHECK(vem_cells_step(c, map, L, m, 2, 1, o, o + 3 * m, o + 6 * m, o + 7 * m, NULL, NULL) == VEM_OK);
    CHECK(memcmp(o + 33, L + 33, 3 * sizeof(double)) == 0 && o[6 * m + 11] == 0 && o[3 * m + 33] == 0);
    double *black = random_map(&f, 0);
    compare(&f, L, m, black, 2, 1e-12);
    CHECK(vem_cells_step(c, black, L, m, 3, 1, o, o + 3 * m, o + 6 * m, o + 7 * m, NULL, NULL) == VEM_OK);
    CHECK(memcmp(o, L, sizeof L) == 0);
    double om = 0, tot = 0;
    for (uint32_t j = 0; j < m; ++j) { om += o[6 * m + j]; tot += o[3 * m + 3 * j] + o[7 * m + j]; }
    double want = 0;
    for (uint32_t i = 0; i < 1200; ++i) want += f.omega[i];
    CHECK(fabs(om - want) < 1e-12 && tot == 0);
    vem_cells_free(c);
    free(black); free(map); free_field(&f);
}

static void test_bad_input(void)
{
    field f = make_field(10, 6, 0);
    double *map = random_map(&f, 1);
    vem_cells *c = NULL;
    uint64_t bp = 0;
    size_t bl = 0;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 10, 6, f.pix, f.size, f.omega, 0}, &c, NULL) == VEM_ERR_ARGUMENT && !c);
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 0, 6, f.pix, f.size, f.omega, 4}, &c, NULL) == VEM_ERR_SHAPE && !c);
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 10, 6, NULL, f.size, f.omega, 4}, &c, NULL) == VEM_ERR_ARGUMENT && !c);
    f.pix[3 * 7 + 2] *= 1.01;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 10, 6, f.pix, f.size, f.omega, 4}, &c, &bp) == VEM_ERR_ARGUMENT && bp == 7);
    f.pix[3 * 7 + 2] /= 1.01;
    f.size[9] = NAN;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 10, 6, f.pix, f.size, f.omega, 4}, &c, &bp) == VEM_ERR_NONFINITE && bp == 9);
    f.size[9] = 0;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 10, 6, f.pix, f.size, f.omega, 4}, &c, &bp) == VEM_ERR_ARGUMENT && bp == 9);
    f.size[9] = sqrt(f.omega[9]);
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 10, 6, f.pix, f.size, f.omega, 4}, &c, &bp) == VEM_OK && c);
    double L[15] = {1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0}, o[60];
    int32_t a[60], b[60];
    double w[60];
    CHECK(vem_cells_assign(c, L, 0, 1, a, b, w, &bl) == VEM_ERR_ARGUMENT && bl == VEM_NO_INDEX);
    CHECK(vem_cells_assign(c, L, 5, 1, a, b, w, &bl) == VEM_ERR_ARGUMENT);   /* over capacity */
    CHECK(vem_cells_step(c, map, L, 0, 1, 1, o, o + 12, o + 24, o + 36, &bl, &bp) == VEM_ERR_ARGUMENT);
    L[4] = NAN;
    CHECK(vem_cells_step(c, map, L, 4, 1, 1, o, o + 12, o + 24, o + 36, &bl, &bp) == VEM_ERR_NONFINITE && bl == 1);
    L[4] = 2;
    CHECK(vem_cells_assign(c, L, 4, 1, a, b, w, &bl) == VEM_ERR_ARGUMENT && bl == 1);
    L[4] = 1;
    CHECK(vem_cells_step(c, map, L, 4, VEM_CELLS_MAX_ITERATIONS + 1, 1, o, o + 12, o + 24, o + 36, &bl, &bp) == VEM_ERR_ARGUMENT);
    map[3 * 13 + 1] = -1e-30;
    for (int e = 0; e < 60; ++e) o[e] = 7;
    CHECK(vem_cells_step(c, map, L, 4, 1, 1, o, o + 12, o + 24, o + 36, &bl, &bp) == VEM_ERR_NEGATIVE && bp == 13);
    CHECK(o[0] == 7 && o[59] == 7);    /* nothing written on an error */
    map[3 * 11 + 2] = INFINITY;
    CHECK(vem_cells_step(c, map, L, 4, 1, 1, o, o + 12, o + 24, o + 36, &bl, &bp) == VEM_ERR_NONFINITE && bp == 11);
    map[3 * 11 + 2] = NAN;
    CHECK(vem_cells_step(c, map, L, 4, 0, 0, o, o + 12, o + 24, o + 36, &bl, &bp) == VEM_ERR_NONFINITE && bp == 11);
    vem_cells_free(c);
    vem_cells_free(NULL);
    CHECK(vem_cells_capacity(NULL) == 0 && vem_cells_pixels(NULL) == 0);
    free(map); free_field(&f);
}

/* A step from the lights the last step returned reuses its assignment: bit-identical to a
 * fresh context, soft and hard, m = 1 included, and a changed light set is not mistaken. */
static void test_tracking_reuse(void)
{
    field f = make_field(72, 36, 0);
    double *map = random_map(&f, 2), *map2 = random_map(&f, 1);
    static const uint32_t ms[] = {1, 5, 40};
    for (size_t mi = 0; mi < 3; ++mi)
        for (int soft = 0; soft <= 1; ++soft) {
            uint32_t m = ms[mi];
            double *L = malloc(sizeof(double) * 3 * m), *o1 = malloc(sizeof(double) * 12 * m);
            double *o2 = malloc(sizeof(double) * 12 * m);
            for (uint32_t j = 0; j < m; ++j) random_unit(L + 3 * j);
            vem_cells *a = NULL, *b = NULL;
            CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 72, 36, f.pix, f.size, f.omega, 64}, &a, NULL) == VEM_OK);
            CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 72, 36, f.pix, f.size, f.omega, 64}, &b, NULL) == VEM_OK);
            CHECK(vem_cells_step(a, map, L, m, 1, soft, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
            for (int frame = 0; frame < 3; ++frame) {
                const double *mp = frame == 1 ? map2 : map;
                memcpy(L, o1, sizeof(double) * 3 * m);           /* tracking: last frame's lights */
                CHECK(vem_cells_step(a, mp, L, m, 1 + frame % 2, soft, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
                vem_cells *fresh = NULL;
                CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 72, 36, f.pix, f.size, f.omega, 64}, &fresh, NULL) == VEM_OK);
                CHECK(vem_cells_step(fresh, mp, L, m, 1 + frame % 2, soft, o2, o2 + 3 * m, o2 + 6 * m, o2 + 7 * m, NULL, NULL) == VEM_OK);
                CHECK(memcmp(o1, o2, sizeof(double) * 8 * m) == 0);
                vem_cells_free(fresh);
            }
            /* One light moved by an ulp: no reuse, still the brute-force answer. */
            memcpy(L, o1, sizeof(double) * 3 * m);
            L[0] = nextafter(L[0], 2.0);
            compare(&f, L, m, map, 1, 1e-9);
            CHECK(vem_cells_step(a, map, L, m, 1, soft, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
            CHECK(vem_cells_step(b, map, L, m, 1, soft, o2, o2 + 3 * m, o2 + 6 * m, o2 + 7 * m, NULL, NULL) == VEM_OK);
            CHECK(memcmp(o1, o2, sizeof(double) * 8 * m) == 0);
            vem_cells_free(a); vem_cells_free(b);
            free(L); free(o1); free(o2);
        }
    free(map); free(map2); free_field(&f);
}

/* vem_cells_step_map equals vem_cells_step on (double)rgb · Ω with the masked pixels zeroed,
 * bit for bit, tracking included; masked pixels are not read; a bad unmasked one is named. */
static void test_step_map(void)
{
    static const uint32_t dims[][3] = {{72, 36, 0}, {90, 22, 1}, {13, 7, 0}};
    for (size_t di = 0; di < 3; ++di) {
        field f = make_field(dims[di][0], dims[di][1], (int)dims[di][2]);
        const size_t n = (size_t)f.w * f.h;
        float *map = malloc(sizeof(float) * 3 * n);
        uint8_t *mask = malloc(n);
        double *rw = malloc(sizeof(double) * 3 * n);
        for (size_t i = 0; i < n; ++i) {
            mask[i] = urand() < 0.05;
            for (int e = 0; e < 3; ++e) {
                map[3 * i + e] = (float)(pow(urand(), 8) * 50);
                rw[3 * i + e] = mask[i] ? 0.0 : (double)map[3 * i + e] * f.omega[i];
            }
            if (mask[i] && i % 2) map[3 * i] = NAN;      /* never read */
        }
        mask[1] = 1; map[3] = NAN; rw[3] = rw[4] = rw[5] = 0.0;
        for (int soft = 0; soft <= 1; ++soft) {
            const uint32_t m = 23;
            double L[3 * 23], o1[8 * 23], o2[8 * 23];
            for (uint32_t j = 0; j < m; ++j) random_unit(L + 3 * j);
            vem_cells *a = NULL, *b = NULL;
            CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), f.w, f.h, f.pix, f.size, f.omega, m}, &a, NULL) == VEM_OK);
            CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), f.w, f.h, f.pix, f.size, f.omega, m}, &b, NULL) == VEM_OK);
            const double *in1 = L, *in2 = L;
            for (int frame = 0; frame < 3; ++frame) {
                CHECK(vem_cells_step_map(a, map, mask, in1, m, 1, soft, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
                CHECK(vem_cells_step(b, rw, in2, m, 1, soft, o2, o2 + 3 * m, o2 + 6 * m, o2 + 7 * m, NULL, NULL) == VEM_OK);
                CHECK(memcmp(o1, o2, sizeof o1) == 0);
                in1 = o1; in2 = o2;
            }
            /* Without a mask the NaN is read. */
            uint64_t bp = 0;
            CHECK(vem_cells_step_map(a, map, NULL, L, m, 1, soft, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, &bp) == VEM_ERR_NONFINITE && bp == 1);
            const float keep_v = map[3 * 4 + 2];
            const uint8_t keep_m = mask[4];
            map[3 * 4 + 2] = -1.0f;
            mask[4] = 0;
            CHECK(vem_cells_step_map(a, map, mask, L, m, 1, soft, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, &bp) == VEM_ERR_NEGATIVE && bp == 4);
            map[3 * 4 + 2] = keep_v;
            mask[4] = keep_m;
            CHECK(vem_cells_step_map(a, NULL, mask, L, m, 1, soft, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, &bp) == VEM_ERR_ARGUMENT);
            vem_cells_free(a); vem_cells_free(b);
        }
        free(map); free(mask); free(rw); free_field(&f);
    }
}

/* vem_cells_step_shared equals vem_cells_step_map on the float map rgb · (1 − held) rounded
 * to float, bit for bit, frame after frame; same_frame reuses the read with the same bits; a
 * share outside [0, 1] or NaN is named. */
static void test_step_shared(void)
{
    static const uint32_t dims[][3] = {{72, 36, 0}, {90, 22, 1}, {13, 7, 0}, {131, 61, 0}};
    for (size_t di = 0; di < 4; ++di) {
        field f = make_field(dims[di][0], dims[di][1], (int)dims[di][2]);
        const size_t n = (size_t)f.w * f.h;
        float *map = malloc(sizeof(float) * 3 * n), *cm = malloc(sizeof(float) * 3 * n);
        double *held = malloc(sizeof(double) * n);
        for (size_t i = 0; i < n; ++i) {
            const double u = urand();
            held[i] = u < 0.7 ? 0.0 : (u < 0.8 ? 1.0 : urand());
            for (int e = 0; e < 3; ++e) {
                map[3 * i + e] = (float)(pow(urand(), 8) * 50);
                /* Through a volatile float: GCC 12's vectoriser drops this rounding (vem_tracked.c). */
                volatile float q = (float)((double)map[3 * i + e] * (1.0 - held[i]));
                cm[3 * i + e] = q;
            }
        }
        for (int soft = 0; soft <= 1; ++soft)
            for (uint32_t m = 1; m <= 41; m += 20) {
                double L[3 * 41], o1[8 * 41], o2[8 * 41];
                for (uint32_t j = 0; j < m; ++j) random_unit(L + 3 * j);
                vem_cells *a = NULL, *b = NULL;
                CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), f.w, f.h, f.pix, f.size, f.omega, m}, &a, NULL) == VEM_OK);
                CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), f.w, f.h, f.pix, f.size, f.omega, m}, &b, NULL) == VEM_OK);
                const double *in1 = L, *in2 = L;
                for (int frame = 0; frame < 4; ++frame) {
                    const vem_cells_map mp = {sizeof mp, map, NULL, held, 1, soft, frame == 3};
                    CHECK(vem_cells_step_shared(a, &mp, in1, m, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
                    CHECK(vem_cells_step_map(b, cm, NULL, in2, m, 1, soft, o2, o2 + 3 * m, o2 + 6 * m, o2 + 7 * m, NULL, NULL) == VEM_OK);
                    CHECK(memcmp(o1, o2, sizeof(double) * 8 * m) == 0);
                    in1 = o1; in2 = o2;
                }
                size_t bp = 0;
                const double keep = held[5];
                held[5] = 1.5;
                vem_cells_map bad = {sizeof bad, map, NULL, held, 1, soft, 0};
                CHECK(vem_cells_step_shared(a, &bad, L, m, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, &bp) == VEM_ERR_ARGUMENT && bp == 5);
                held[5] = NAN;
                CHECK(vem_cells_step_shared(a, &bad, L, m, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, &bp) == VEM_ERR_NONFINITE && bp == 5);
                held[5] = keep;
                bad.struct_size = 0;
                CHECK(vem_cells_step_shared(a, &bad, L, m, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, &bp) == VEM_ERR_ARGUMENT);
                vem_cells_free(a); vem_cells_free(b);
            }
        free(map); free(cm); free(held); free_field(&f);
    }
}

/* same_frame reuses only the read of the call just before, through vem_cells_step_shared: after
 * a refused call on another map (no read made), or a vem_cells_step_map between, the map it
 * names is read, so the step equals vem_cells_step_map on it. */
static void test_same_frame_after_refusal(void)
{
    field f = make_field(40, 20, 0);
    const size_t n = (size_t)f.w * f.h;
    float *x = malloc(sizeof(float) * 3 * n), *y = malloc(sizeof(float) * 3 * n);
    for (size_t i = 0; i < 3 * n; ++i) { x[i] = (float)(pow(urand(), 8) * 50); y[i] = (float)(pow(urand(), 8) * 50); }
    const uint32_t m = 6;
    double L[3 * 6], o1[8 * 6], o2[8 * 6];
    for (uint32_t j = 0; j < m; ++j) random_unit(L + 3 * j);
    for (int between = 0; between < 2; ++between) {
        vem_cells *a = NULL, *b = NULL;
        CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), f.w, f.h, f.pix, f.size, f.omega, m}, &a, NULL) == VEM_OK);
        CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), f.w, f.h, f.pix, f.size, f.omega, m}, &b, NULL) == VEM_OK);
        const vem_cells_map mx = {sizeof mx, x, NULL, NULL, 1, 1, 0};
        CHECK(vem_cells_step_shared(a, &mx, L, m, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
        if (between) {   /* a step on y between: its read is not one same_frame may reuse */
            CHECK(vem_cells_step_map(a, y, NULL, L, m, 1, 1, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
        } else {         /* refused (no lights) before reading y */
            const vem_cells_map my = {sizeof my, y, NULL, NULL, 1, 1, 0};
            CHECK(vem_cells_step_shared(a, &my, L, 0, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_ERR_ARGUMENT);
        }
        const float *again = between ? x : y;
        const vem_cells_map ms = {sizeof ms, again, NULL, NULL, 1, 1, 1};
        CHECK(vem_cells_step_shared(a, &ms, L, m, o1, o1 + 3 * m, o1 + 6 * m, o1 + 7 * m, NULL, NULL) == VEM_OK);
        CHECK(vem_cells_step_map(b, again, NULL, L, m, 1, 1, o2, o2 + 3 * m, o2 + 6 * m, o2 + 7 * m, NULL, NULL) == VEM_OK);
        CHECK(memcmp(o1, o2, sizeof(double) * 8 * m) == 0);
        vem_cells_free(a); vem_cells_free(b);
    }
    free(x); free(y); free_field(&f);
}

/* The AVX2 and generic cells give the same bits: assignment, step, step_map and step_shared
 * over tracked frames, on seeded random fields (lat-long, polar, scattered), maps and light
 * counts; skipped (said so) without AVX2. */
static void test_simd_builds(void)
{
    field pf = make_field(8, 4, 0);
    vem_cells *probe = NULL;
    CHECK(vem_cells_alloc(&(vem_cells_options){sizeof(vem_cells_options), 8, 4, pf.pix, pf.size, pf.omega, 2}, &probe, NULL) == VEM_OK);
    const int wide = vem_cells_set_simd(probe, VEM_SIMD_AVX2) == VEM_SIMD_AVX2;
    CHECK(vem_cells_set_simd(probe, (vem_simd)7) == VEM_SIMD_GENERIC);
    CHECK(vem_cells_set_simd(NULL, VEM_SIMD_AVX2) == VEM_SIMD_GENERIC);
    vem_cells_free(probe);
    free_field(&pf);
    if (!wide) { printf("test_tracked: no AVX2 cells in this build or CPU, SIMD builds not compared\n"); return; }
    for (int trial = 0; trial < 24; ++trial) {
        const uint64_t seed = rng;
        const uint32_t w = 3 + (uint32_t)(urand() * 120), h = 2 + (uint32_t)(urand() * 50);
        const uint32_t m = 1 + (uint32_t)(urand() * (trial % 3 ? 40 : 300));
        field f = make_field(w, h, trial % 3);
        const size_t n = (size_t)w * h;
        double *rgbw = random_map(&f, 1 + trial % 2);
        float *map = malloc(sizeof(float) * 3 * n);
        double *held = malloc(sizeof(double) * n);
        uint8_t *mask = malloc(n);
        for (size_t i = 0; i < n; ++i) {
            const double u = urand();
            held[i] = u < 0.7 ? 0.0 : (u < 0.8 ? 1.0 : urand());
            mask[i] = urand() < 0.05;
            for (int e = 0; e < 3; ++e) map[3 * i + e] = (float)(pow(urand(), 8) * 50);
        }
        double *L = malloc(sizeof(double) * 3 * m), *og = malloc(sizeof(double) * 8 * m), *ov = malloc(sizeof(double) * 8 * m);
        int32_t *ag = malloc(sizeof(int32_t) * 2 * n), *av = malloc(sizeof(int32_t) * 2 * n);
        double *wg = malloc(sizeof(double) * n), *wv = malloc(sizeof(double) * n);
        for (uint32_t j = 0; j < m; ++j) random_unit(L + 3 * j);
        vem_cells *g = NULL, *v = NULL;
        const vem_cells_options opt = {sizeof opt, w, h, f.pix, f.size, f.omega, m};
        CHECK(vem_cells_alloc(&opt, &g, NULL) == VEM_OK && vem_cells_alloc(&opt, &v, NULL) == VEM_OK);
        CHECK(vem_cells_set_simd(g, VEM_SIMD_GENERIC) == VEM_SIMD_GENERIC && vem_cells_set_simd(v, VEM_SIMD_AVX2) == VEM_SIMD_AVX2);
        int same = 1;
        for (int soft = 0; soft <= 1; ++soft) {
            CHECK(vem_cells_assign(g, L, m, soft, ag, ag + n, wg, NULL) == VEM_OK);
            CHECK(vem_cells_assign(v, L, m, soft, av, av + n, wv, NULL) == VEM_OK);
            same &= memcmp(ag, av, sizeof(int32_t) * 2 * n) == 0 && memcmp(wg, wv, sizeof(double) * n) == 0;
            CHECK(vem_cells_step(g, rgbw, L, m, 2, soft, og, og + 3 * m, og + 6 * m, og + 7 * m, NULL, NULL) == VEM_OK);
            CHECK(vem_cells_step(v, rgbw, L, m, 2, soft, ov, ov + 3 * m, ov + 6 * m, ov + 7 * m, NULL, NULL) == VEM_OK);
            same &= memcmp(og, ov, sizeof(double) * 8 * m) == 0;
            CHECK(vem_cells_step_map(g, map, mask, L, m, 1, soft, og, og + 3 * m, og + 6 * m, og + 7 * m, NULL, NULL) == VEM_OK);
            CHECK(vem_cells_step_map(v, map, mask, L, m, 1, soft, ov, ov + 3 * m, ov + 6 * m, ov + 7 * m, NULL, NULL) == VEM_OK);
            same &= memcmp(og, ov, sizeof(double) * 8 * m) == 0;
            /* Tracked frames: each starts from the last one's lights (the cached assignment). */
            for (int frame = 0; frame < 3; ++frame) {
                const vem_cells_map mp = {sizeof mp, map, soft ? mask : NULL, held, 1, soft, frame == 2};
                CHECK(vem_cells_step_shared(g, &mp, og, m, og, og + 3 * m, og + 6 * m, og + 7 * m, NULL, NULL) == VEM_OK);
                CHECK(vem_cells_step_shared(v, &mp, ov, m, ov, ov + 3 * m, ov + 6 * m, ov + 7 * m, NULL, NULL) == VEM_OK);
                same &= memcmp(og, ov, sizeof(double) * 8 * m) == 0;
            }
        }
        CHECK(same);
        if (!same) fprintf(stderr, "  SIMD builds differ: seed %#llx, %ux%u kind %d, m %u\n", (unsigned long long)seed, w, h, trial % 3, m);
        vem_cells_free(g); vem_cells_free(v);
        free(L); free(og); free(ov); free(ag); free(av); free(wg); free(wv);
        free(rgbw); free(map); free(held); free(mask); free_field(&f);
    }
}

int main(void)
{
    test_random();
    test_ties_and_coincident();
    test_empty_and_black();
    test_bad_input();
    test_tracking_reuse();
    test_step_map();
    test_step_shared();
    test_same_frame_after_refusal();
    test_simd_builds();
    return check_summary("test_tracked");
}
