/*
 * Fuzz target of the per-frame pipeline context: map shapes (growing mid-stream), pixel values,
 * light counts, parameters (some invalid on purpose), filters, restarts, clustering, resets.
 * On success the outputs must be well formed (counts, ids, finite unit directions, powers ≥ 0);
 * anything else aborts.
 */
#include "vem.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAXW 40
#define MAXH 22
#define MAXN 32

static const double PAPER[9] = {0.06216, 0.01296, -0.13816, 0.28315, 0.65223,
                                0.28315, -0.13816, 0.01296, 0.06216};

static void check_out(const vem_frame_out *o, uint32_t n, int clustered)
{
    if (o->count < 1 || o->count > n || o->restarted > n) abort();
    for (uint32_t i = 0; i < o->count; ++i) {
        if (o->ids[i] < 0 || o->ids[i] >= (int64_t)n) abort();
        const double *d = o->dirs + 3 * i;
        if (!(fabs(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - 1.0) < 1e-6)) abort();
        for (int k = 0; k < 3; ++k) if (!(o->rgb[3 * i + k] >= 0.0) || !isfinite(o->rgb[3 * i + k])) abort();
        if (!(o->solid[i] >= 0.0) || !isfinite(o->solid[i])) abort();
    }
    if (clustered)
        for (uint32_t i = 0; i < n; ++i) if (o->labels[i] >= o->count) abort();
    if (!isfinite(o->total) || !isfinite(o->filtered_total)) abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 8) return 0;
    static const double one = 1.0, iir_b[1] = {0.5}, iir_a[2] = {1.0, -0.5};
    const int filt = data[0] % 3;   /* none, paper FIR, one-pole IIR */
    const uint32_t cap = (uint32_t)data[1] % 40 + 1, frames = data[2] % 6 + 1;
    uint32_t w0 = (uint32_t)data[3] % 20 + 1, h0 = (uint32_t)data[4] % 11 + 1;
    uint32_t n0 = (uint32_t)data[5] % (cap < MAXN ? cap : MAXN) + 1;
    data += 6; size -= 6;
    vem_frame *f = NULL;
    vem_result r = filt == 1 ? vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), w0, h0, n0, cap, PAPER, 9, &one, 1, 4.0}, &f)
                 : filt == 2 ? vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), w0, h0, n0, cap, iir_b, 1, iir_a, 2, 1.0}, &f)
                 : vem_frame_alloc(&(vem_frame_options){sizeof(vem_frame_options), w0, h0, n0, cap, NULL, 0, NULL, 0, 0.0}, &f);
    if (r != VEM_OK) return 0;
    static float rgb[MAXW * MAXH * 3];
    static double pts[2 * MAXN], dirs[3 * MAXN], col[3 * MAXN], sol[MAXN], rd[3 * MAXN], rr[3 * MAXN], rs[MAXN];
    static int64_t ids[MAXN];
    static uint32_t labels[MAXN];
    for (uint32_t t = 0; t < frames && size >= 8; ++t) {
        const uint8_t *c = data;
        data += 8; size -= 8;
        uint32_t w = (uint32_t)c[0] % MAXW + 1, h = (uint32_t)c[1] % MAXH + 1, n = (uint32_t)c[2] % MAXN + 1;
        if (c[3] & 1) (void)vem_frame_reserve(f, w, h, n);   /* may refuse n above the capacity */
        if (c[3] & 2) vem_frame_reset(f);
        vem_frame_params p = {sizeof(vem_frame_params), (vem_map_layout)(c[4] % 2), (vem_warp)(c[4] / 2 % 3), (vem_estimator)(c[5] % 2),
                              (vem_sanitize)(c[5] / 2 % 2), (uint32_t)c[5] / 4 % 6,
                              (vem_restart_mode)(c[6] % 4), (double)(c[6] / 4) - 8.0,
                              c[7] & 1 ? INFINITY : 1.0 + (double)(c[7] % 16) / 4.0,
                              (uint32_t)c[7] / 16, 0.5 + (double)(c[7] % 5) / 2.0};
        for (size_t i = 0; i < (size_t)w * h * 3; ++i) {
            uint32_t bits = 0;
            if (size >= 4) memcpy(&bits, data + (4 * i) % (size - 3), 4);
            /* Mostly small non-negative values (so steps succeed), some raw bit patterns. */
            if ((bits & 7u) != 0) rgb[i] = (float)((bits >> 8) & 0xffff) * (float)((bits >> 3) & 31);
            else memcpy(&rgb[i], &bits, 4);
        }
        for (uint32_t k = 0; k < n; ++k) {   /* Halton points, as the pipeline uses */
            double b2 = 0.0, b3 = 0.0, f2 = 0.5, f3 = 1.0 / 3.0;
            for (uint32_t i = k; i; i /= 2, f2 *= 0.5) b2 += f2 * (i % 2);
            for (uint32_t i = k; i; i /= 3, f3 /= 3.0) b3 += f3 * (i % 3);
            pts[2 * k] = b2; pts[2 * k + 1] = b3;
        }
        vem_frame_out o = {ids, dirs, col, sol, labels, rd, rr, rs, 0, 0, 0.0, 0.0, 0.0, 0.0, 0, 0, 0};
        if (c[3] & 4) o.raw_dirs = o.raw_rgb = o.raw_solid = NULL;
        size_t bad = 0;
        r = vem_frame_step(f, rgb, w, h, &p, pts, n, &o, &bad);
        /* The bad-index convention: VEM_NO_INDEX unless one pixel is at fault. */
        if (r == VEM_OK && bad != VEM_NO_INDEX) abort();
        if (r == VEM_OK) check_out(&o, n, p.cluster_q > 0);
        else if ((r == VEM_ERR_NEGATIVE) && bad >= (size_t)w * h) abort();
    }
    vem_frame_free(f);
    return 0;
}
