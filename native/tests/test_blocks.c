/* Standalone C tests of the map blocks (vem_blocks_*) against brute-force references: block sums
 * and first moments, bright pixels and their seam-joined 8-connected components (flood fill),
 * exclusion, bad pixels and bad arguments; and vem_cells_step_frame against vem_cells_step. */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

#define PI 3.14159265358979323846

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static double urand(void)
{
    rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

/* A heavy-tailed map with bright spots, some on column 0 / W−1 so the seam matters. */
static float *make_map(size_t w, size_t h)
{
    float *m = malloc(w * h * 3 * sizeof(float));
    for (size_t i = 0; i < 3 * w * h; ++i) m[i] = (float)(0.1 * exp(3.0 * (urand() - 0.5)));
    for (int k = 0; k < 6; ++k) {
        size_t y = (size_t)(urand() * h), x = k < 2 ? (k ? w - 1 : 0) : (size_t)(urand() * w);
        for (int c = 0; c < 3; ++c) m[3 * (w * y + x) + c] = (float)(100.0 + 1000.0 * urand());
    }
    return m;
}

static void pixel_dir(vem_map_layout lay, size_t w, size_t h, size_t y, size_t x, double *d, double *om)
{
    const double span = lay == VEM_MAP_POLAR_HEMI ? 0.5 * PI : PI;
    const double t0 = span * (double)y / (double)h, t1 = span * (double)(y + 1) / (double)h;
    *om = 4.0 * PI * sin(0.5 * (t1 - t0)) * sin(0.5 * (t1 + t0)) / (double)w;
    const double t = ((double)y + 0.5) / (double)h * span;
    const double phi = 2.0 * PI * (0.5 - ((double)x + 0.5) / (double)w);
    d[0] = sin(t) * cos(phi); d[1] = sin(t) * sin(phi); d[2] = cos(t);
}

static double lum(const float *p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }

/* Brute-force block sums (6 per block) and total, skipping pixels where skip[i]. */
static double ref_sums(const float *m, vem_map_layout lay, size_t w, size_t h, size_t f,
                       const uint8_t *skip, double *out)
{
    const size_t bw = (w + f - 1) / f, bh = (h + f - 1) / f;
    memset(out, 0, bw * bh * 6 * sizeof(double));
    double total = 0;
    for (size_t y = 0; y < h; ++y)
        for (size_t x = 0; x < w; ++x) {
            double d[3], om;
            pixel_dir(lay, w, h, y, x, d, &om);
            const float *p = m + 3 * (w * y + x);
            total += lum(p) * om;
            if (skip && skip[w * y + x]) continue;
            double *o = out + 6 * (bw * (y / f) + x / f);
            for (int c = 0; c < 3; ++c) { o[c] += p[c] * om; o[3 + c] += lum(p) * om * d[c]; }
        }
    return total;
}

static int close_rel(double a, double b, double tol, double scale)
{
    return fabs(a - b) <= tol * (fabs(b) > scale ? fabs(b) : scale);
}

/* Flood-fill labels (−1 = not bright) numbered by first pixel, 8-connected plus the seam. */
static void ref_components(const float *m, size_t w, size_t h, double thr, int *lab)
{
    const size_t n = w * h;
    size_t *stack = malloc(n * sizeof(size_t));
    for (size_t i = 0; i < n; ++i) lab[i] = -1;
    int k = 0;
    for (size_t i = 0; i < n; ++i) {
        if (lab[i] >= 0 || !(lum(m + 3 * i) >= thr)) continue;
        size_t top = 0;
        stack[top++] = i;
        lab[i] = k;
        while (top) {
            const size_t q = stack[--top], y = q / w, x = q % w;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const long yy = (long)y + dy;
                    long xx = (long)x + dx;
                    if (yy < 0 || yy >= (long)h) continue;
                    if (xx < 0 || xx >= (long)w) {
                        /* the seam: column 0 touches column W−1 */
                        if (w < 2) continue;
                        xx = xx < 0 ? (long)w - 1 : 0;
                    }
                    const size_t j = (size_t)yy * w + (size_t)xx;
                    if (lab[j] < 0 && lum(m + 3 * j) >= thr) { lab[j] = k; stack[top++] = j; }
                }
        }
        ++k;
    }
    free(stack);
}

static void test_random_maps(void)
{
    for (int trial = 0; trial < 60; ++trial) {
        const size_t w = 1 + (size_t)(urand() * 70), h = 1 + (size_t)(urand() * 40);
        const size_t f = 1 + (size_t)(urand() * 9);
        const vem_map_layout lay = trial % 3 == 2 ? VEM_MAP_POLAR_HEMI : VEM_MAP_LATLONG;
        float *m = make_map(w, h);
        const vem_blocks_params p = {sizeof p, lay, w, h, f};
        vem_blocks *b = NULL;
        CHECK(vem_blocks_alloc(&p, &b) == VEM_OK && b);
        size_t bw, bh;
        const size_t nb = vem_blocks_count(b, &bw, &bh);
        CHECK(nb == ((w + f - 1) / f) * ((h + f - 1) / f) && bw * bh == nb);
        double *s = malloc(nb * 6 * sizeof(double)), *r = malloc(nb * 6 * sizeof(double)), tot = 0;
        CHECK(vem_blocks_reduce(b, m, s, &tot, NULL) == VEM_OK);
        const double rt = ref_sums(m, lay, w, h, f, NULL, r);
        CHECK(close_rel(tot, rt, 1e-12, 0));
        double scale = 0;
        for (size_t i = 0; i < 6 * nb; ++i) scale = fabs(r[i]) > scale ? fabs(r[i]) : scale;
        int ok = 1;
        for (size_t i = 0; i < 6 * nb; ++i) ok &= close_rel(s[i], r[i], 1e-12, scale);
        CHECK(ok);
        if (!ok) for (size_t i = 0; i < 6 * nb; ++i) if (!close_rel(s[i], r[i], 1e-12, scale))
            fprintf(stderr, "w %zu h %zu f %zu block %zu.%zu: %.17g vs %.17g (scale %g)\n", w, h, f, i / 6, i % 6, s[i], r[i], scale);
        /* Bright pixels and components at a few thresholds. */
        const double thrs[3] = {0.0, 0.3, 150.0};
        uint32_t *px = malloc(w * h * sizeof(uint32_t)), *cp = malloc(w * h * sizeof(uint32_t));
        int *lab = malloc(w * h * sizeof(int));
        uint8_t *skip = calloc(w * h, 1);
        for (int t = 0; t < 3; ++t) {
            size_t cnt = 9, k = 9;
            CHECK(vem_blocks_bright(b, m, thrs[t], px, cp, w * h, &cnt, &k) == VEM_OK);
            ref_components(m, w, h, thrs[t], lab);
            size_t want = 0;
            int kmax = -1;
            for (size_t i = 0; i < w * h; ++i) if (lab[i] >= 0) { ++want; kmax = lab[i] > kmax ? lab[i] : kmax; }
            CHECK(cnt == want && k == (size_t)(kmax + 1));
            int same = 1;
            for (size_t q = 0; q < cnt; ++q) {
                same &= q == 0 || px[q] > px[q - 1];
                same &= lab[px[q]] == (int)cp[q];
            }
            CHECK(same);
            if (t == 2) {   /* exclude the brightest pixels */
                for (size_t q = 0; q < cnt; ++q) skip[px[q]] = 1;
                CHECK(vem_blocks_exclude(b, m, px, cnt, s) == VEM_OK);
                ref_sums(m, lay, w, h, f, skip, r);
                ok = 1;
                for (size_t i = 0; i < 6 * nb; ++i) ok &= close_rel(s[i], r[i], 1e-12, scale);
                CHECK(ok);
                if (!ok) for (size_t i = 0; i < 6 * nb; ++i) if (!close_rel(s[i], r[i], 1e-12, scale))
                    fprintf(stderr, "exclude w %zu h %zu f %zu block %zu.%zu: %.17g vs %.17g\n", w, h, f, i / 6, i % 6, s[i], r[i]);
                /* Too small a capacity is refused and leaves nothing behind. */
                if (cnt > 1) {
                    CHECK(vem_blocks_bright(b, m, thrs[t], px, cp, cnt - 1, &cnt, &k) == VEM_ERR_ARGUMENT && cnt == 0);
                    CHECK(vem_blocks_bright(b, m, thrs[t], px, cp, w * h, &cnt, &k) == VEM_OK && cnt == want);
                }
            }
        }
        free(px); free(cp); free(lab); free(skip); free(s); free(r); free(m);
        vem_blocks_free(b);
    }
}

static void test_bad_input(void)
{
    const size_t w = 13, h = 7;
    float *m = make_map(w, h);
    vem_blocks_params p = {sizeof p, VEM_MAP_LATLONG, w, h, 4};
    vem_blocks *b = NULL;
    CHECK(vem_blocks_alloc(&p, &b) == VEM_OK);
    double s[6 * 8], tot;
    size_t bad = 0, cnt, k;
    uint32_t px[100], cp[100];
    m[3 * (w * 3 + 5) + 1] = -1.0f;
    CHECK(vem_blocks_reduce(b, m, s, &tot, &bad) == VEM_ERR_NEGATIVE && bad == w * 3 + 5);
    CHECK(vem_blocks_bright(b, m, 1.0, px, cp, 100, &cnt, &k) == VEM_ERR_ARGUMENT);   /* no frame */
    CHECK(vem_blocks_exclude(b, m, px, 0, s) == VEM_ERR_ARGUMENT);
    m[3 * (w * 3 + 5) + 1] = -0.0f;            /* −0 is a valid zero */
    CHECK(vem_blocks_reduce(b, m, s, &tot, &bad) == VEM_OK && bad == VEM_NO_INDEX);
    m[3 * (w * 1 + 2)] = NAN;
    m[3 * (w * 4 + 2)] = INFINITY;
    CHECK(vem_blocks_reduce(b, m, s, &tot, &bad) == VEM_ERR_NONFINITE && bad == w * 1 + 2);
    m[3 * (w * 1 + 2)] = 1.0f;
    CHECK(vem_blocks_reduce(b, m, s, &tot, &bad) == VEM_ERR_NONFINITE && bad == w * 4 + 2);
    m[3 * (w * 4 + 2)] = 1.0f;
    CHECK(vem_blocks_reduce(b, m, s, &tot, &bad) == VEM_OK);
    CHECK(vem_blocks_bright(b, m, NAN, px, cp, 100, &cnt, &k) == VEM_ERR_ARGUMENT);
    const uint32_t past = (uint32_t)(w * h);
    CHECK(vem_blocks_exclude(b, m, &past, 1, s) == VEM_ERR_ARGUMENT);
    CHECK(vem_blocks_reduce(NULL, m, s, &tot, &bad) == VEM_ERR_ARGUMENT);
    vem_blocks_free(b);
    vem_blocks_free(NULL);
    p.block = 0;
    CHECK(vem_blocks_alloc(&p, &b) == VEM_ERR_ARGUMENT && b == NULL);
    p.block = 2; p.struct_size = 4;
    CHECK(vem_blocks_alloc(&p, &b) == VEM_ERR_ARGUMENT);
    p.struct_size = sizeof p; p.width = 0;
    CHECK(vem_blocks_alloc(&p, &b) == VEM_ERR_SHAPE);
    p.width = 3; p.layout = (vem_map_layout)7;
    CHECK(vem_blocks_alloc(&p, &b) == VEM_ERR_SHAPE);
    CHECK(vem_blocks_alloc(NULL, &b) == VEM_ERR_ARGUMENT);
    free(m);
}

/* vem_cells_step_frame: moment = NULL is vem_cells_step bit for bit; stride 6 reads interleaved sums. */
static void test_cells_step_frame(void)
{
    const uint32_t w = 24, h = 12, m = 7;
    const size_t n = (size_t)w * h;
    double *pix = malloc(n * 3 * sizeof(double)), *size = malloc(n * sizeof(double)), *omega = malloc(n * sizeof(double));
    double *rgbw = malloc(n * 3 * sizeof(double)), *six = malloc(n * 6 * sizeof(double));
    for (size_t i = 0; i < n; ++i) {
        double om;
        pixel_dir(VEM_MAP_LATLONG, w, h, i / w, i % w, pix + 3 * i, &om);
        omega[i] = om; size[i] = sqrt(om);
        double l = 0;
        for (int c = 0; c < 3; ++c) { rgbw[3 * i + c] = om * exp(4.0 * urand()); six[6 * i + c] = rgbw[3 * i + c]; }
        l = 0.2126 * rgbw[3 * i] + 0.7152 * rgbw[3 * i + 1] + 0.0722 * rgbw[3 * i + 2];
        for (int c = 0; c < 3; ++c) six[6 * i + 3 + c] = l * pix[3 * i + c];
    }
    double dirs[3 * 7];
    for (uint32_t j = 0; j < m; ++j) {
        const double z = 2 * urand() - 1, ph = 2 * PI * urand(), st = sqrt(1 - z * z);
        dirs[3 * j] = st * cos(ph); dirs[3 * j + 1] = st * sin(ph); dirs[3 * j + 2] = z;
        const double nr = sqrt(dirs[3 * j] * dirs[3 * j] + dirs[3 * j + 1] * dirs[3 * j + 1] + z * z);
        for (int c = 0; c < 3; ++c) dirs[3 * j + c] /= nr;
    }
    vem_cells *a = NULL, *b = NULL;
    const vem_cells_options opt = {sizeof opt, w, h, pix, size, omega, m};
    CHECK(vem_cells_alloc(&opt, &a, NULL) == VEM_OK);
    CHECK(vem_cells_alloc(&opt, &b, NULL) == VEM_OK);
    double d0[21], r0[21], s0[7], p0[7], d1[21], r1[21], s1[7], p1[7], d2[21], r2[21], s2[7], p2[7];
    CHECK(vem_cells_step(a, rgbw, dirs, m, 2, 1, d0, r0, s0, p0, NULL, NULL) == VEM_OK);
    const vem_cells_frame fr = {sizeof fr, rgbw, NULL, 0, 2, 1};
    CHECK(vem_cells_step_frame(b, &fr, dirs, m, d1, r1, s1, p1, NULL, NULL) == VEM_OK);
    CHECK(memcmp(d0, d1, sizeof d0) == 0 && memcmp(r0, r1, sizeof r0) == 0 && memcmp(p0, p1, sizeof p0) == 0);
    /* Moments equal to luminance × direction, interleaved with rgb·Ω (stride 6). */
    vem_cells *c = NULL;
    CHECK(vem_cells_alloc(&opt, &c, NULL) == VEM_OK);
    const vem_cells_frame f6 = {sizeof f6, six, six + 3, 6, 2, 1};
    CHECK(vem_cells_step_frame(c, &f6, dirs, m, d2, r2, s2, p2, NULL, NULL) == VEM_OK);
    int ok = 1;
    for (int i = 0; i < 21; ++i) ok &= fabs(d2[i] - d0[i]) < 1e-12 && close_rel(r2[i], r0[i], 1e-12, 1e-300);
    CHECK(ok);
    /* A NaN moment is named at its pixel; a bad struct is refused. */
    six[6 * 37 + 4] = NAN;
    size_t bl = 0, bp = 0;
    CHECK(vem_cells_step_frame(c, &f6, dirs, m, d2, r2, s2, p2, &bl, &bp) == VEM_ERR_NONFINITE && bp == 37 && bl == VEM_NO_INDEX);
    vem_cells_frame bad = f6;
    bad.struct_size = 8;
    CHECK(vem_cells_step_frame(c, &bad, dirs, m, d2, r2, s2, p2, NULL, NULL) == VEM_ERR_ARGUMENT);
    bad = f6; bad.stride = 2;
    CHECK(vem_cells_step_frame(c, &bad, dirs, m, d2, r2, s2, p2, NULL, NULL) == VEM_ERR_ARGUMENT);
    vem_cells_free(a); vem_cells_free(b); vem_cells_free(c);
    free(pix); free(size); free(omega); free(rgbw); free(six);
}

/* The AVX2 and generic reduce give the same bits: sums, total, bright pixels and exclusion, on
 * seeded random maps of random size (widths across the eight- and four-float steps and the
 * CHUNK edge) and block sides, a bad pixel named alike. Skipped (said so) without AVX2. */
static void test_simd_builds(void)
{
    vem_blocks *probe = NULL;
    const vem_blocks_params pp = {sizeof pp, VEM_MAP_LATLONG, 8, 4, 2};
    CHECK(vem_blocks_alloc(&pp, &probe) == VEM_OK);
    const int wide = vem_blocks_set_simd(probe, VEM_SIMD_AVX2) == VEM_SIMD_AVX2;
    CHECK(vem_blocks_set_simd(probe, VEM_SIMD_GENERIC) == VEM_SIMD_GENERIC);
    CHECK(vem_blocks_set_simd(probe, (vem_simd)7) == VEM_SIMD_GENERIC);
    CHECK(vem_blocks_set_simd(NULL, VEM_SIMD_AVX2) == VEM_SIMD_GENERIC);
    vem_blocks_free(probe);
    if (!wide) { printf("test_blocks: no AVX2 reduce in this build or CPU, SIMD builds not compared\n"); return; }
    for (int trial = 0; trial < 80; ++trial) {
        const uint64_t seed = rng;
        const size_t w = 1 + (size_t)(urand() * (trial % 4 == 0 ? 700 : 90)), h = 1 + (size_t)(urand() * 30);
        const size_t f = 1 + (size_t)(urand() * (trial % 5 == 0 ? 300 : 9));
        const vem_map_layout lay = trial % 3 == 2 ? VEM_MAP_POLAR_HEMI : VEM_MAP_LATLONG;
        float *m = make_map(w, h);
        const vem_blocks_params p = {sizeof p, lay, w, h, f};
        vem_blocks *g = NULL, *v = NULL;
        CHECK(vem_blocks_alloc(&p, &g) == VEM_OK && vem_blocks_alloc(&p, &v) == VEM_OK);
        CHECK(vem_blocks_set_simd(g, VEM_SIMD_GENERIC) == VEM_SIMD_GENERIC);
        CHECK(vem_blocks_set_simd(v, VEM_SIMD_AVX2) == VEM_SIMD_AVX2);
        const size_t nb = vem_blocks_count(g, NULL, NULL);
        double *sg = malloc(nb * 6 * sizeof(double)), *sv = malloc(nb * 6 * sizeof(double)), tg = 0, tv = 1;
        CHECK(vem_blocks_reduce(g, m, sg, &tg, NULL) == VEM_OK && vem_blocks_reduce(v, m, sv, &tv, NULL) == VEM_OK);
        int same = memcmp(sg, sv, nb * 6 * sizeof(double)) == 0 && memcmp(&tg, &tv, sizeof tg) == 0;
        uint32_t *pg = malloc(w * h * sizeof(uint32_t)), *pv = malloc(w * h * sizeof(uint32_t));
        uint32_t *cg = malloc(w * h * sizeof(uint32_t)), *cv = malloc(w * h * sizeof(uint32_t));
        size_t ng = 0, nv = 1, kg = 0, kv = 1;
        CHECK(vem_blocks_bright(g, m, 150.0, pg, cg, w * h, &ng, &kg) == VEM_OK);
        CHECK(vem_blocks_bright(v, m, 150.0, pv, cv, w * h, &nv, &kv) == VEM_OK);
        same &= ng == nv && kg == kv && memcmp(pg, pv, ng * sizeof(uint32_t)) == 0 && memcmp(cg, cv, ng * sizeof(uint32_t)) == 0;
        CHECK(vem_blocks_exclude(g, m, pg, ng, sg) == VEM_OK && vem_blocks_exclude(v, m, pv, nv, sv) == VEM_OK);
        same &= memcmp(sg, sv, nb * 6 * sizeof(double)) == 0;
        /* A bad pixel: the same error at the same pixel. */
        const size_t bad = (size_t)(urand() * (double)(w * h));
        m[3 * bad + (size_t)(urand() * 3)] = trial % 2 ? -1.0f : NAN;
        size_t bg = 0, bv = 1;
        const vem_result rg = vem_blocks_reduce(g, m, sg, &tg, &bg), rv = vem_blocks_reduce(v, m, sv, &tv, &bv);
        same &= rg == rv && rg != VEM_OK && bg == bv && bg == bad;
        CHECK(same);
        if (!same) fprintf(stderr, "  SIMD builds differ: seed %#llx, w %zu h %zu f %zu\n", (unsigned long long)seed, w, h, f);
        free(pg); free(pv); free(cg); free(cv); free(sg); free(sv); free(m);
        vem_blocks_free(g); vem_blocks_free(v);
    }
}

int main(void)
{
    test_random_maps();
    test_simd_builds();
    test_bad_input();
    test_cells_step_frame();
    return check_summary("test_blocks");
}
