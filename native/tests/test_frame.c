/* Standalone C tests of the per-frame pipeline context vem_frame (plain and ASan + UBSan). The
 * numbers themselves are checked against the Python pipeline in tests/test_frame_native.py;
 * here: agreement with the public pieces it chains, filter invariants, restarts, errors. */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

static const double PAPER[9] = {0.06216, 0.01296, -0.13816, 0.28315, 0.65223,
                                0.28315, -0.13816, 0.01296, 0.06216};
static double taps[9];
static const double ONE = 1.0;
static const double LUMW[3] = {0.2126, 0.7152, 0.0722};

#define W 72
#define H 36
#define NMAX 96
#define CAP 128

static double radical_inverse(unsigned base, unsigned i)
{
    double inv = 1.0 / base, f = inv, r = 0.0;
    for (; i; i /= base, f *= inv) r += f * (i % base);
    return r;
}

static void halton(double *pts, unsigned n)
{
    for (unsigned i = 0; i < n; ++i) { pts[2 * i] = radical_inverse(2, i); pts[2 * i + 1] = radical_inverse(3, i); }
}

/* A dim sky with a bright sun at column sx, row sy. */
static void make_map(float *rgb, int sx, int sy, float scale)
{
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            float *p = rgb + 3 * ((size_t)j * W + i);
            p[0] = scale * (0.2f + 0.01f * (float)j); p[1] = scale * 0.3f; p[2] = scale * (0.5f + 0.005f * (float)i);
            if (abs(i - sx) <= 1 && abs(j - sy) <= 1) { p[0] += scale * 400.0f; p[1] += scale * 380.0f; p[2] += scale * 300.0f; }
        }
}

static vem_frame_params params(vem_estimator est, uint32_t q)
{
    vem_frame_params p = {sizeof(vem_frame_params), VEM_MAP_LATLONG, VEM_WARP_HDS, est, VEM_SANITIZE_NONE, 4,
                          VEM_RESTART_AUTO, 0.0, 4.0, q, 1.85};
    return p;
}

typedef struct {
    int64_t ids[NMAX];
    double dirs[3 * NMAX], rgb[3 * NMAX], solid[NMAX], rd[3 * NMAX], rr[3 * NMAX], rs[NMAX];
    uint32_t labels[NMAX];
    vem_frame_out o;
} outbuf;

static vem_frame_out *bind_out(outbuf *b)
{
    memset(&b->o, 0, sizeof b->o);
    b->o.ids = b->ids; b->o.dirs = b->dirs; b->o.rgb = b->rgb; b->o.solid = b->solid;
    b->o.labels = b->labels; b->o.raw_dirs = b->rd; b->o.raw_rgb = b->rr; b->o.raw_solid = b->rs;
    return &b->o;
}

static vem_frame *make_frame(int filtered)
{
    vem_frame *f = NULL;
    vem_result r = vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), W, H, NMAX, CAP, taps, filtered ? 9 : 0, &ONE, 1, 4.0}, &f);
    CHECK(r == VEM_OK && f);
    return f;
}

/* Unfiltered and unclustered, the output is the sampler's lights for the same points. */
static void test_matches_sampler(void)
{
    static float rgb[W * H * 3];
    static double pts[2 * NMAX], d[3 * NMAX], c[3 * NMAX], s[NMAX];
    make_map(rgb, 10, 8, 1.0f);
    halton(pts, NMAX);
    for (int est = 0; est < 2; ++est) {
        vem_sampler *smp = NULL;
        CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), W, H, NMAX}, &smp) == VEM_OK);
        double total = 0.0;
        CHECK(vem_sampler_build(smp, rgb, W, H, VEM_MAP_LATLONG, VEM_WARP_HDS, VEM_SANITIZE_NONE, &total, NULL, NULL) == VEM_OK);
        int black = 1;
        CHECK(vem_sampler_lights(smp, rgb, (vem_estimator)est, pts, 50, 4, d, c, s, &black) == VEM_OK);
        vem_frame *f = make_frame(0);
        outbuf b;
        vem_frame_params p = params((vem_estimator)est, 0);
        CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 50, bind_out(&b), NULL) == VEM_OK);
        CHECK(b.o.count == 50 && b.o.restarted == 0 && b.o.delay_frames == 0.0);
        CHECK(b.o.total == total && b.o.filtered_total == total && !b.o.black && !b.o.raw_black);
        CHECK(memcmp(b.dirs, d, sizeof(double) * 150) == 0 && memcmp(b.rgb, c, sizeof(double) * 150) == 0);
        CHECK(memcmp(b.solid, s, sizeof(double) * 50) == 0 && memcmp(b.rd, d, sizeof(double) * 150) == 0);
        for (int i = 0; i < 50; ++i) CHECK(b.ids[i] == i);
        vem_frame_free(f);
        vem_sampler_free(smp);
    }
}

/* A still map through the FIR comes out unchanged (priming, unit DC gain) and the filtered
 * powers sum to the filtered total. */
static void check_passes(const outbuf *b, uint32_t n, uint32_t from)
{
    for (uint32_t i = from; i < n; ++i) {
        for (int k = 0; k < 3; ++k) {
            CHECK(fabs(b->dirs[3 * i + k] - b->rd[3 * i + k]) < 1e-12);
            CHECK(fabs(b->rgb[3 * i + k] - b->rr[3 * i + k]) <= 1e-9 * (1.0 + fabs(b->rr[3 * i + k])));
        }
        CHECK(fabs(b->solid[i] - b->rs[i]) < 1e-12);
    }
}

static double power_sum(const double *rgb, uint32_t n)
{
    double s = 0.0;
    for (uint32_t i = 0; i < 3 * n; ++i) s += LUMW[i % 3] * rgb[i];
    return s;
}

static void test_still_map_passes(void)
{
    static float rgb[W * H * 3];
    static double pts[2 * NMAX];
    make_map(rgb, 30, 20, 2.0f);
    halton(pts, NMAX);
    outbuf b;
    for (int est = 0; est < 2; ++est) {
        vem_frame *f = make_frame(1);
        vem_frame_params p = params((vem_estimator)est, 0);
        for (int t = 0; t < 7; ++t) {
            CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 40, bind_out(&b), NULL) == VEM_OK);
            CHECK(b.o.count == 40 && b.o.restarted == 0 && b.o.delay_frames == 4.0);
            check_passes(&b, 40, 0);
            CHECK(fabs(power_sum(b.rgb, 40) - b.o.filtered_total) <= 1e-9 * b.o.filtered_total);
            /* The lights' power is exact, the map's total is summed from float weights. */
            CHECK(fabs(power_sum(b.rr, 40) - b.o.total) <= 1e-6 * b.o.total);
        }
        vem_frame_free(f);
    }
}

/* N changes mid-shot (paper estimator: light i keeps its direction for every N): the added
 * lights start at their raw values, the total moves smoothly, and after the filter's length
 * everything equals the raw lights again. */
static void test_n_changes(void)
{
    static float rgb[W * H * 3];
    static double pts[2 * NMAX];
    make_map(rgb, 30, 20, 2.0f);
    halton(pts, NMAX);
    outbuf b;
    vem_frame *f = make_frame(1);
    vem_frame_params p = params(VEM_ESTIMATOR_PAPER, 0);
    for (int t = 0; t < 3; ++t) CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 40, bind_out(&b), NULL) == VEM_OK);
    for (int t = 0; t < 12; ++t) {
        CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK);
        CHECK(b.o.count == 64 && b.o.restarted == 0);
        for (uint32_t i = 0; i < 3 * 64; ++i) CHECK(fabs(b.dirs[i] - b.rd[i]) < 1e-12);
        CHECK(fabs(power_sum(b.rgb, 64) - b.o.filtered_total) <= 1e-9 * b.o.filtered_total);
        if (t >= 9) check_passes(&b, 64, 0);
    }
    /* Back to fewer lights: the remaining ones keep their ids and directions. */
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 20, bind_out(&b), NULL) == VEM_OK && b.o.count == 20);
    for (uint32_t i = 0; i < 3 * 20; ++i) CHECK(fabs(b.dirs[i] - b.rd[i]) < 1e-12);
    vem_frame_free(f);
}

/* A sun that jumps restarts the lights that hop; a brightness step restarts by power; OFF
 * restarts none; a filtered sun jump lands D frames late, never blended. */
static void test_restarts(void)
{
    static float a[W * H * 3], bmap[W * H * 3], bright[W * H * 3];
    static double pts[2 * NMAX];
    make_map(a, 10, 8, 1.0f);
    make_map(bmap, 50, 25, 1.0f);
    make_map(bright, 10, 8, 10.0f);
    halton(pts, NMAX);
    outbuf b;
    vem_frame_params p = params(VEM_ESTIMATOR_PAPER, 0);
    vem_frame *f = make_frame(1);
    CHECK(vem_frame_step(f, a, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK && b.o.restarted == 0);
    CHECK(vem_frame_step(f, bmap, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK && b.o.restarted > 0);
    uint32_t jumped = b.o.restarted;
    CHECK(vem_frame_step(f, bmap, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK && b.o.restarted == 0);
    /* Paper estimator: every light carries total/N, so ×10 everywhere is a power hop for all. */
    CHECK(vem_frame_step(f, bright, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK);
    CHECK(b.o.restarted >= 32);
    vem_frame_reset(f);
    p.restart = VEM_RESTART_OFF;
    CHECK(vem_frame_step(f, a, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK);
    CHECK(vem_frame_step(f, bmap, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK && b.o.restarted == 0);
    /* A huge angle limit and ratio: nothing restarts either. */
    vem_frame_reset(f);
    p.restart = VEM_RESTART_ANGLE; p.restart_deg = 180.0; p.restart_power_ratio = INFINITY;
    CHECK(vem_frame_step(f, a, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK);
    CHECK(vem_frame_step(f, bmap, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK && b.o.restarted == 0);
    /* A tight limit restarts at least as many as the automatic one. */
    vem_frame_reset(f);
    p.restart_deg = 0.5; p.restart_power_ratio = 4.0;
    CHECK(vem_frame_step(f, a, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK);
    CHECK(vem_frame_step(f, bmap, W, H, &p, pts, 64, bind_out(&b), NULL) == VEM_OK && b.o.restarted >= jumped);
    vem_frame_free(f);
}

/* Clustering gives what vem_cluster_lights gives on the same (unfiltered) lights. */
static void test_cluster_matches(void)
{
    static float rgb[W * H * 3];
    static double pts[2 * NMAX], cd[3 * NMAX], cr[3 * NMAX], cs[NMAX];
    static uint32_t lab[NMAX], first[NMAX];
    make_map(rgb, 40, 12, 1.0f);
    halton(pts, NMAX);
    vem_frame *f = make_frame(0);
    outbuf b;
    vem_frame_params p = params(VEM_ESTIMATOR_CELL, 16);
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 80, bind_out(&b), NULL) == VEM_OK);
    const double eps = 1.85 * asin(sqrt(4.0 / 16.0));
    CHECK(fabs(b.o.eps - eps) < 1e-15);
    vem_clusterer *c = NULL;
    CHECK(vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), NMAX}, &c) == VEM_OK);
    size_t k = 0;
    CHECK(vem_cluster_lights(c, 80, b.rd, b.rr, b.rs, eps, 16, lab, first, cd, cr, cs, &k, NULL) == VEM_OK);
    CHECK(k == b.o.count && k <= 16 && k >= 1);
    CHECK(memcmp(cd, b.dirs, sizeof(double) * 3 * k) == 0 && memcmp(cr, b.rgb, sizeof(double) * 3 * k) == 0);
    CHECK(memcmp(lab, b.labels, sizeof(uint32_t) * 80) == 0);
    for (uint32_t i = 0; i < k; ++i) CHECK(b.ids[i] == (int64_t)first[i]);
    double in = 0.0, outp = 0.0;
    for (int i = 0; i < 80 * 3; ++i) in += b.rr[i];
    for (uint32_t i = 0; i < 3 * k; ++i) outp += b.rgb[i];
    CHECK(fabs(in - outp) <= 1e-12 * in);
    /* Polar hemisphere: A = 2. */
    p.layout = VEM_MAP_POLAR_HEMI;
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 80, bind_out(&b), NULL) == VEM_OK);
    CHECK(fabs(b.o.eps - 1.85 * asin(sqrt(2.0 / 16.0))) < 1e-15);
    /* Q = 1: one cluster holding everything; a large c_f caps ε at π. */
    p.layout = VEM_MAP_LATLONG; p.cluster_q = 1;
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 80, bind_out(&b), NULL) == VEM_OK);
    CHECK(b.o.count == 1 && b.o.eps == 1.85 * asin(1.0) && b.ids[0] == 0);
    CHECK(fabs(power_sum(b.rgb, 1) - power_sum(b.rr, 80)) <= 1e-12 * power_sum(b.rr, 80));
    p.cluster_c_f = 3.0;
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 80, bind_out(&b), NULL) == VEM_OK);
    CHECK(b.o.count == 1 && b.o.eps == 3.14159265358979323846);
    vem_clusterer_free(c);
    vem_frame_free(f);
}

/* A bad frame is refused with the pixel named and changes nothing: the stream that saw it
 * continues exactly like one that never did. Sanitizing zeroes and counts. */
static void test_bad_frame_changes_nothing(void)
{
    static float a[W * H * 3], bmap[W * H * 3], bad[W * H * 3];
    static double pts[2 * NMAX];
    make_map(a, 10, 8, 1.0f);
    make_map(bmap, 14, 9, 1.0f);
    memcpy(bad, a, sizeof bad);
    bad[3 * (5 * W + 7) + 1] = NAN;
    halton(pts, NMAX);
    vem_frame *f = make_frame(1), *g = make_frame(1);
    outbuf b1, b2;
    vem_frame_params p = params(VEM_ESTIMATOR_PAPER, 8);
    uint64_t where = 0;
    CHECK(vem_frame_step(f, a, W, H, &p, pts, 64, bind_out(&b1), NULL) == VEM_OK);
    CHECK(vem_frame_step(g, a, W, H, &p, pts, 64, bind_out(&b2), NULL) == VEM_OK);
    CHECK(vem_frame_step(f, bad, W, H, &p, pts, 64, bind_out(&b1), &where) == VEM_ERR_NONFINITE);
    CHECK(where == 5 * W + 7);
    bad[3 * (5 * W + 7) + 1] = -1.0f;
    CHECK(vem_frame_step(f, bad, W, H, &p, pts, 64, bind_out(&b1), &where) == VEM_ERR_NEGATIVE);
    CHECK(vem_frame_step(f, a, W, H, &p, pts, 65, bind_out(&b1), NULL) == VEM_OK);
    CHECK(vem_frame_step(g, a, W, H, &p, pts, 65, bind_out(&b2), NULL) == VEM_OK);
    for (int t = 0; t < 6; ++t) {
        CHECK(vem_frame_step(f, bmap, W, H, &p, pts, 65, bind_out(&b1), NULL) == VEM_OK);
        CHECK(vem_frame_step(g, bmap, W, H, &p, pts, 65, bind_out(&b2), NULL) == VEM_OK);
        CHECK(b1.o.count == b2.o.count && memcmp(b1.rgb, b2.rgb, sizeof(double) * 3 * b1.o.count) == 0);
        CHECK(memcmp(b1.dirs, b2.dirs, sizeof(double) * 3 * b1.o.count) == 0);
    }
    p.sanitize = VEM_SANITIZE_ZERO;
    CHECK(vem_frame_step(f, bad, W, H, &p, pts, 65, bind_out(&b1), NULL) == VEM_OK);
    CHECK(b1.o.sanitized == 1 && bad[3 * (5 * W + 7) + 1] == 0.0f);
    vem_frame_free(f);
    vem_frame_free(g);
}

/* Arguments out of range, a map larger than the context, and growing it keeps the state. */
static void test_arguments_and_reserve(void)
{
    static float rgb[2 * W * 2 * H * 3];
    static double pts[2 * CAP];
    halton(pts, CAP);
    vem_frame *f = NULL;
    CHECK(vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), W, H, CAP + 1, CAP, taps, 9, &ONE, 1, 4.0}, &f) == VEM_ERR_ARGUMENT && !f);
    CHECK(vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), 0, H, NMAX, CAP, taps, 9, &ONE, 1, 4.0}, &f) == VEM_ERR_SHAPE && !f);
    CHECK(vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), W, H, NMAX, CAP, NULL, 9, &ONE, 1, 4.0}, &f) == VEM_ERR_ARGUMENT && !f);
    CHECK(vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), W, H, NMAX, CAP, taps, 9, &ONE, 1, NAN}, &f) == VEM_ERR_ARGUMENT && !f);
    CHECK(vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), W, H, NMAX, CAP, taps, 9, &ONE, 1, 4.0}, NULL) == VEM_ERR_ARGUMENT);
    vem_frame_free(NULL);
    vem_frame_reset(NULL);
    f = make_frame(1);
    vem_frame *big = NULL;
    CHECK(vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), 2 * W, 2 * H, CAP, CAP, taps, 9, &ONE, 1, 4.0}, &big) == VEM_OK);
    outbuf b;
    static outbuf b2;
    vem_frame_params p = params(VEM_ESTIMATOR_PAPER, 0);
    for (int j = 0; j < 2 * H; ++j)
        for (int i = 0; i < 2 * W; ++i)
            for (int k = 0; k < 3; ++k) rgb[3 * ((size_t)j * 2 * W + i) + k] = (float)(1 + (i * 7 + j * 3 + k) % 11);
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 0, bind_out(&b), NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, NMAX + 1, bind_out(&b), NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_frame_step(f, rgb, 2 * W, H, &p, pts, 8, bind_out(&b), NULL) == VEM_ERR_SHAPE);
    CHECK(vem_frame_step(f, rgb, 0, H, &p, pts, 8, bind_out(&b), NULL) == VEM_ERR_SHAPE);
    vem_frame_params q = p; q.estimator = (vem_estimator)7;
    CHECK(vem_frame_step(f, rgb, W, H, &q, pts, 8, bind_out(&b), NULL) == VEM_ERR_ARGUMENT);
    q = p; q.cluster_q = 4; q.cluster_c_f = 0.0;
    CHECK(vem_frame_step(f, rgb, W, H, &q, pts, 8, bind_out(&b), NULL) == VEM_ERR_ARGUMENT);
    q = p; q.restart = VEM_RESTART_ANGLE; q.restart_deg = NAN;
    CHECK(vem_frame_step(f, rgb, W, H, &q, pts, 8, bind_out(&b), NULL) == VEM_ERR_ARGUMENT);
    q = p; q.iterations = VEM_SAMPLER_MAX_ITERATIONS + 1;
    CHECK(vem_frame_step(f, rgb, W, H, &q, pts, 8, bind_out(&b), NULL) == VEM_ERR_ARGUMENT);
    bind_out(&b)->raw_dirs = NULL; b.o.ids = NULL;
    CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 8, &b.o, NULL) == VEM_ERR_ARGUMENT);
    /* Same stream in a small context grown mid-shot and in a big one from the start. */
    for (int t = 0; t < 8; ++t) {
        uint32_t w = t < 3 ? W : 2 * W, h = t < 3 ? H : 2 * H, n = t < 3 ? 64 : 100;
        if (t == 3) {
            CHECK(vem_frame_reserve(f, w, h, CAP + 1) == VEM_ERR_ARGUMENT);
            CHECK(vem_frame_reserve(f, w, h, n) == VEM_OK);
        }
        rgb[3 * (size_t)t] += 500.0f;   /* something that changes */
        CHECK(vem_frame_step(f, rgb, w, h, &p, pts, n, bind_out(&b), NULL) == VEM_OK);
        CHECK(vem_frame_step(big, rgb, w, h, &p, pts, n, bind_out(&b2), NULL) == VEM_OK);
        CHECK(b.o.count == n && b2.o.count == n && b.o.restarted == b2.o.restarted);
        CHECK(memcmp(b.rgb, b2.rgb, sizeof(double) * 3 * n) == 0 && memcmp(b.dirs, b2.dirs, sizeof(double) * 3 * n) == 0);
    }
    CHECK(vem_frame_reserve(f, 1, 1, 1) == VEM_OK);   /* never shrinks */
    CHECK(vem_frame_step(f, rgb, 2 * W, 2 * H, &p, pts, 100, bind_out(&b), NULL) == VEM_OK);
    vem_frame_free(f);
    vem_frame_free(big);
}

/* An all-black frame: no light, never NaN, filtered or not. */
static void test_black(void)
{
    static float rgb[W * H * 3];
    static double pts[2 * NMAX];
    halton(pts, NMAX);
    vem_frame *f = make_frame(1);
    outbuf b;
    vem_frame_params p = params(VEM_ESTIMATOR_CELL, 4);
    for (int t = 0; t < 3; ++t) {
        CHECK(vem_frame_step(f, rgb, W, H, &p, pts, 32, bind_out(&b), NULL) == VEM_OK);
        CHECK(b.o.black && b.o.raw_black && b.o.total == 0.0 && b.o.count >= 1);
        for (uint32_t i = 0; i < 3 * b.o.count; ++i) CHECK(b.rgb[i] == 0.0 && isfinite(b.dirs[i]));
    }
    vem_frame_free(f);
}

int main(void)
{
    double s = 0.0;
    for (int k = 0; k < 9; ++k) s += PAPER[k];
    for (int k = 0; k < 9; ++k) taps[k] = PAPER[k] / s;
    test_matches_sampler();
    test_still_map_passes();
    test_n_changes();
    test_restarts();
    test_cluster_matches();
    test_bad_frame_changes_nothing();
    test_arguments_and_reserve();
    test_black();
    return check_summary("test_frame");
}
