/* Standalone C tests of the log-luminance histogram (vem_log_histogram, and its use in
 * vem_blocks_read): every bin against floor(64·log2 L) in double, bad luminances
 * (NaN, Inf, negative) refused without a write outside the histogram (run under ASan), weights
 * and top, and the read's histogram against its own pass. */
#include "vem.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

static uint64_t rng = 0x2545F4914F6CDD1Dull;
static double urand(void)
{
    rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

/* The bin of a grey pixel of value v (its luminance, as the kernel computes it), by log2. */
static long slow_bin(float l)
{
    if (!(l >= 0x1p-126f)) return 0;
    return 1 + (long)floor(VEM_LOG_HIST_PER_STOP * (log2((double)l) - VEM_LOG_HIST_MIN_EXP));
}

/* Rec.709 luminance in float32 as the kernel rounds it (vem_constants.h). */
static float lum32(const float *p)
{
    return (p[0] * (float)0.2126 + p[1] * (float)0.7152) + p[2] * (float)0.0722;
}

static void test_bins(void)
{
    double *hist = malloc(VEM_LOG_HIST_BINS * sizeof(double));
    int wrong = 0;
    for (int t = 0; t < 20000; ++t) {
        float px[3];
        const double e = -130.0 + 257.0 * urand();
        for (int c = 0; c < 3; ++c) px[c] = (float)(exp2(e) * (0.5 + urand()));
        if (t % 97 == 0) px[0] = px[1] = px[2] = 0.0f;
        const float l = lum32(px);
        if (!(l <= FLT_MAX)) continue;
        memset(hist, 0, VEM_LOG_HIST_BINS * sizeof(double));
        const double om = 0.25;
        float top = 0.0f;
        CHECK(vem_log_histogram(px, 1, 1, &om, hist, &top) == VEM_OK);
        const long b = slow_bin(l);
        wrong += !(hist[b] == 0.25) || top != l;
    }
    CHECK(wrong == 0);
    free(hist);
}

static void test_bad(void)
{
    /* The histogram alone in its allocation, so that ASan sees any write past it. */
    double *hist = malloc(VEM_LOG_HIST_BINS * sizeof(double));
    const float bad[4] = {NAN, INFINITY, -1.0f, -INFINITY};
    const double om[2] = {1.0, 1.0};
    for (int k = 0; k < 4; ++k) {
        float px[6] = {1, 1, 1, 1, 1, 1};
        px[4] = bad[k];                      /* green: its sign decides the luminance's */
        memset(hist, 0, VEM_LOG_HIST_BINS * sizeof(double));
        float top = 0.0f;
        CHECK(vem_log_histogram(px, 2, 1, om, hist, &top) == VEM_ERR_NONFINITE);
        CHECK(top == 0.0f);
    }
    float px[3] = {FLT_MAX, FLT_MAX, FLT_MAX};   /* finite channels, luminance rounding past FLT_MAX or not */
    float top = 0.0f;
    const vem_result r = vem_log_histogram(px, 1, 1, om, hist, &top);
    CHECK(r == VEM_OK || r == VEM_ERR_NONFINITE);
    CHECK(vem_log_histogram(NULL, 1, 1, om, hist, &top) == VEM_ERR_ARGUMENT);
    CHECK(vem_log_histogram(px, 0, 1, om, hist, &top) == VEM_ERR_ARGUMENT);
    CHECK(vem_log_histogram(px, 1, 1, om, hist, NULL) == VEM_ERR_ARGUMENT);
    free(hist);
}

static void test_read(void)
{
    const size_t w = 37, h = 19;
    float *m = malloc(w * h * 3 * sizeof(float));
    for (size_t i = 0; i < 3 * w * h; ++i) m[i] = (float)exp(8.0 * (urand() - 0.5));
    double *om = malloc(h * sizeof(double));
    for (size_t y = 0; y < h; ++y) om[y] = 0.01 * (1.0 + (double)y);
    double *a = calloc(VEM_LOG_HIST_BINS, sizeof(double)), *b = calloc(VEM_LOG_HIST_BINS, sizeof(double));
    for (size_t f = 1; f <= 8; f *= 2) {
        const vem_blocks_params p = {sizeof p, VEM_MAP_LATLONG, w, h, f};
        vem_blocks *ctx = NULL;
        CHECK(vem_blocks_alloc(&p, &ctx) == VEM_OK);
        const size_t nb = vem_blocks_count(ctx, NULL, NULL);
        double *s1 = malloc(nb * 6 * sizeof(double)), *s2 = malloc(nb * 6 * sizeof(double));
        double t1 = 0, t2 = 0;
        float top1 = 0, top2 = 0;
        memset(a, 0, VEM_LOG_HIST_BINS * sizeof(double));
        memset(b, 0, VEM_LOG_HIST_BINS * sizeof(double));
        float *cp = malloc(w * h * 3 * sizeof(float));
        CHECK(vem_blocks_read(ctx, m, s1, &t1, om, a, &top1, cp, NULL) == VEM_OK);
        CHECK(memcmp(cp, m, w * h * 3 * sizeof(float)) == 0);
        CHECK(vem_blocks_read(ctx, m, s1, &t1, om, a, &top1, m, NULL) == VEM_ERR_ARGUMENT);
        free(cp);
        CHECK(vem_blocks_reduce(ctx, m, s2, &t2, NULL) == VEM_OK);
        CHECK(vem_log_histogram(m, w, h, om, b, &top2) == VEM_OK);
        CHECK(t1 == t2 && top1 == top2);
        CHECK(memcmp(s1, s2, nb * 6 * sizeof(double)) == 0);
        CHECK(memcmp(a, b, VEM_LOG_HIST_BINS * sizeof(double)) == 0);
        CHECK(vem_blocks_read(ctx, m, s1, &t1, NULL, a, &top1, NULL, NULL) == VEM_ERR_ARGUMENT);
        m[3 * (w * 5 + 7) + 1] = NAN;
        size_t bad = VEM_NO_INDEX;
        CHECK(vem_blocks_read(ctx, m, s1, &t1, om, a, &top1, NULL, &bad) == VEM_ERR_NONFINITE);
        CHECK(bad == w * 5 + 7);
        m[3 * (w * 5 + 7) + 1] = 1.0f;
        free(s1); free(s2);
        vem_blocks_free(ctx);
    }
    free(a); free(b); free(om); free(m);
}

int main(void)
{
    test_bins();
    test_bad();
    test_read();
    return check_summary("test_loghist");
}
