/* Standalone C tests of the temporal filter bank (run plain and under ASan + UBSan). */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

/* The paper's 9 taps normalised to unit DC gain. */
static const double PAPER[9] = {0.06216, 0.01296, -0.13816, 0.28315, 0.65223,
                                0.28315, -0.13816, 0.01296, 0.06216};
static double taps[9];
static const double ONE = 1.0;

static void init_taps(void)
{
    double s = 0.0;
    for (int k = 0; k < 9; ++k) s += PAPER[k];
    for (int k = 0; k < 9; ++k) taps[k] = PAPER[k] / s;
}

/* A constant input comes out unchanged from the first frame on (priming, unit DC gain). */
static void test_constant_passes(void)
{
    vem_filter_bank *f = NULL;
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 16, 2}, &f) == VEM_OK && f);
    int64_t ids[2] = {3, 15};
    double in[4] = {2.5, -1.0, 7.0, 0.125}, out[4];
    for (int t = 0; t < 20; ++t) {
        CHECK(vem_filter_bank_step(f, 2, ids, in, NULL, out, NULL) == VEM_OK);
        for (int c = 0; c < 4; ++c) CHECK(fabs(out[c] - in[c]) < 1e-12);
    }
    CHECK(vem_filter_bank_length(f) == 9);
    vem_filter_bank_free(f);
}

/* After priming at 0, an impulse yields the taps one per frame (FIR impulse response). */
static void test_impulse_response(void)
{
    vem_filter_bank *f = NULL;
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 4, 1}, &f) == VEM_OK);
    int64_t id = 1;
    double x = 0.0, y;
    CHECK(vem_filter_bank_step(f, 1, &id, &x, NULL, &y, NULL) == VEM_OK && y == 0.0);
    for (int t = 0; t < 12; ++t) {
        x = t == 0 ? 1.0 : 0.0;
        CHECK(vem_filter_bank_step(f, 1, &id, &x, NULL, &y, NULL) == VEM_OK);
        CHECK(fabs(y - (t < 9 ? taps[t] : 0.0)) < 1e-15);
    }
    vem_filter_bank_free(f);
}

/* A 2nd-order IIR matches its recurrence computed here, including the primed start. */
static void test_iir_recurrence(void)
{
    const double b[3] = {0.2, 0.4, 0.2}, a[3] = {1.0, -0.5, 0.3};
    /* unit DC gain: (0.8) / (0.8) */
    vem_filter_bank *f = NULL;
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), b, 3, a, 3, 2, 1}, &f) == VEM_OK);
    double xs[3] = {1.0, 1.0, 1.0}, ys[3] = {1.0, 1.0, 1.0};   /* primed with 1.0 */
    int64_t id = 0;
    for (int t = 0; t < 30; ++t) {
        double x = t == 0 ? 1.0 : sin(0.7 * t) + 2.0, y;
        CHECK(vem_filter_bank_step(f, 1, &id, &x, NULL, &y, NULL) == VEM_OK);
        xs[2] = xs[1]; xs[1] = xs[0]; xs[0] = x;
        double want = b[0] * xs[0] + b[1] * xs[1] + b[2] * xs[2] - a[1] * ys[0] - a[2] * ys[1];
        ys[2] = ys[1]; ys[1] = ys[0]; ys[0] = want;
        CHECK(fabs(y - want) < 1e-12);
    }
    vem_filter_bank_free(f);
}

/* An id absent for a frame, or flagged restart, is primed afresh with its current value. */
static void test_absence_and_restart(void)
{
    vem_filter_bank *f = NULL;
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 8, 1}, &f) == VEM_OK);
    int64_t ids[2] = {0, 5};
    double in[2] = {1.0, 1.0}, out[2];
    for (int t = 0; t < 10; ++t) CHECK(vem_filter_bank_step(f, 2, ids, in, NULL, out, NULL) == VEM_OK);
    in[0] = 4.0; in[1] = 4.0;
    CHECK(vem_filter_bank_step(f, 1, ids, in, NULL, out, NULL) == VEM_OK);   /* id 5 skipped */
    CHECK(fabs(out[0] - (1.0 + 3.0 * taps[0])) < 1e-12);                   /* filtered step */
    CHECK(vem_filter_bank_step(f, 2, ids, in, NULL, out, NULL) == VEM_OK);
    CHECK(fabs(out[1] - 4.0) < 1e-12);                                     /* 5 re-primed */
    vem_filter_bank_reset(f);
    in[1] = 9.0;
    CHECK(vem_filter_bank_step(f, 2, ids, in, NULL, out, NULL) == VEM_OK && fabs(out[1] - 9.0) < 1e-12);
    vem_filter_bank_free(f);
}

/* Bad frames are refused with the offending index and leave the state unchanged. */
static void test_bad_frames(void)
{
    vem_filter_bank *f = NULL;
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 4, 1}, &f) == VEM_OK);
    int64_t ids[3] = {0, 1, 1};
    double in[3] = {1.0, 2.0, 3.0}, out[3];
    size_t bad = 99;
    CHECK(vem_filter_bank_step(f, 2, ids, in, NULL, out, NULL) == VEM_OK);
    CHECK(vem_filter_bank_step(f, 3, ids, in, NULL, out, &bad) == VEM_ERR_ARGUMENT && bad == 2);
    ids[2] = 4;
    CHECK(vem_filter_bank_step(f, 3, ids, in, NULL, out, &bad) == VEM_ERR_ARGUMENT && bad == 2);
    ids[2] = -1;
    CHECK(vem_filter_bank_step(f, 3, ids, in, NULL, out, &bad) == VEM_ERR_ARGUMENT && bad == 2);
    in[1] = NAN;
    CHECK(vem_filter_bank_step(f, 2, ids, in, NULL, out, &bad) == VEM_ERR_NONFINITE && bad == 1);
    /* The failed calls did not count as frames: ids 0 and 1 still filter continuously. */
    in[0] = 1.0; in[1] = 2.0;
    CHECK(vem_filter_bank_step(f, 2, ids, in, NULL, out, NULL) == VEM_OK);
    CHECK(fabs(out[0] - 1.0) < 1e-12 && fabs(out[1] - 2.0) < 1e-12);
    CHECK(vem_filter_bank_step(f, 0, NULL, NULL, NULL, NULL, NULL) == VEM_OK);
    CHECK(vem_filter_bank_step(NULL, 0, NULL, NULL, NULL, NULL, NULL) == VEM_ERR_ARGUMENT);
    vem_filter_bank_free(f);
}

/* A restart splits an FIR's input into two segments: the output holds the old value for
 * D = 4 more steps, then shows the new one, never a blend; an IIR is primed afresh. */
static void test_restart_splits_segments(void)
{
    vem_filter_bank *f = NULL;
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 2, 1}, &f) == VEM_OK);
    int64_t id = 1;
    for (int t = 0; t < 30; ++t) {
        double x = t < 12 ? -2.0 : 5.0 + 0.0 * t, y;
        int32_t rs = t == 12;
        CHECK(vem_filter_bank_step(f, 1, &id, &x, &rs, &y, NULL) == VEM_OK);
        CHECK(fabs(y - (t < 16 ? -2.0 : 5.0)) < 1e-12);
    }
    vem_filter_bank_free(f);
    const double b[3] = {0.25, 0.5, 0.25}, a[3] = {1.0, -0.2, 0.2};
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), b, 3, a, 3, 2, 1}, &f) == VEM_OK);
    for (int t = 0; t < 10; ++t) {
        double x = t < 5 ? 1.0 : 3.0, y;
        int32_t rs = t == 5;
        CHECK(vem_filter_bank_step(f, 1, &id, &x, &rs, &y, NULL) == VEM_OK);
        CHECK(fabs(y - x) < 1e-12);
    }
    vem_filter_bank_free(f);
}

static void test_alloc_arguments(void)
{
    vem_filter_bank *f = (vem_filter_bank *)&f;
    double zero = 0.0, inf = INFINITY;
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 0, 1}, &f) == VEM_ERR_ARGUMENT && f == NULL);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 4, 0}, &f) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 4, VEM_FILTER_MAX_CHANNELS + 1}, &f) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 0, &ONE, 1, 4, 1}, &f) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, VEM_FILTER_MAX_COEFFS + 1, &ONE, 1, 4, 1}, &f) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &zero, 1, 4, 1}, &f) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &inf, 1, 4, 1}, &f) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), NULL, 9, &ONE, 1, 4, 1}, &f) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, 4, 1}, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), taps, 9, &ONE, 1, VEM_FILTER_MAX_CAPACITY + 1, 1}, &f) == VEM_ERR_ARGUMENT);
    vem_filter_bank_free(NULL);
    vem_filter_bank_reset(NULL);
    CHECK(vem_filter_bank_length(NULL) == 0);
}


/* A bank loaded from a saved state continues bit-identically to the one it was saved from,
 * across priming, absences and FIR/IIR restarts; a state of another shape is refused. */
static void test_state_round_trip(void)
{
    const double b3[3] = {0.2, 0.4, 0.2}, a3[3] = {1.0, -0.5, 0.3};
    for (int iir = 0; iir < 2; ++iir) {
        vem_filter_bank *f = NULL, *g = NULL, *other = NULL;
        const double *b = iir ? b3 : taps, *a = iir ? a3 : &ONE;
        const uint32_t nb = iir ? 3 : 9, na = iir ? 3 : 1;
        CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), b, nb, a, na, 8, 2}, &f) == VEM_OK);
        CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), b, nb, a, na, 8, 2}, &g) == VEM_OK);
        CHECK(vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), b, nb, a, na, 9, 2}, &other) == VEM_OK);
        unsigned seed = 7;
        double in[16], out_f[16], out_g[16];
        int64_t ids[8];
        int32_t rs[8];
        unsigned char *state = NULL;
        size_t size = vem_filter_bank_state_size(f);
        CHECK(size > 0 && size == vem_filter_bank_state_size(g));
        CHECK(vem_filter_bank_state_size(other) != size);
        for (int t = 0; t < 40; ++t) {
            uint32_t n = 0;
            for (int64_t id = 0; id < 8; ++id) {
                seed = seed * 1103515245u + 12345u;
                if ((seed >> 16) % 4 == 0) continue;      /* absent this frame */
                ids[n] = id;
                rs[n] = (seed >> 8) % 7 == 0;
                in[2 * n] = (double)((seed >> 4) % 1000) / 7.0;
                in[2 * n + 1] = -(double)((seed >> 12) % 1000) / 3.0;
                ++n;
            }
            CHECK(vem_filter_bank_step(f, n, ids, in, rs, out_f, NULL) == VEM_OK);
            if (t == 17) {
                state = malloc(size);
                CHECK(state && vem_filter_bank_state_save(f, state, size) == VEM_OK);
                CHECK(vem_filter_bank_state_save(f, state, size - 1) == VEM_ERR_ARGUMENT);
                CHECK(vem_filter_bank_state_load(g, state, size - 1) == VEM_ERR_ARGUMENT);
                CHECK(vem_filter_bank_state_load(g, state, size) == VEM_OK);
            } else if (t > 17) {
                CHECK(vem_filter_bank_step(g, n, ids, in, rs, out_g, NULL) == VEM_OK);
                CHECK(memcmp(out_f, out_g, sizeof(double) * 2 * n) == 0);
            }
        }
        /* A corrupted header is refused and leaves the bank as it was. */
        state[0] ^= 1;
        CHECK(vem_filter_bank_state_load(g, state, size) == VEM_ERR_ARGUMENT);
        CHECK(vem_filter_bank_state_load(NULL, state, size) == VEM_ERR_ARGUMENT);
        CHECK(vem_filter_bank_state_size(NULL) == 0);
        free(state);
        vem_filter_bank_free(f);
        vem_filter_bank_free(g);
        vem_filter_bank_free(other);
    }
}

int main(void)
{
    init_taps();
    test_constant_passes();
    test_impulse_response();
    test_iir_recurrence();
    test_absence_and_restart();
    test_bad_frames();
    test_restart_splits_segments();
    test_alloc_arguments();
    test_state_round_trip();
    return check_summary("test_temporal");
}
