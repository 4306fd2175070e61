/* The HDS warp (vem_sampler_warp.c) with lights in AVX2 lanes: four doubles a register, four
 * registers in flight, so the dependent gathers of the three searches of one group overlap with
 * the others'. Every operation is the generic warp's, in its order and in double precision (no
 * FMA contraction: the target is AVX2 alone), so both give the same directions, pixels and
 * densities; float32 lanes would lose the dim pixels of a row holding the sun (their CDF steps
 * fall below float resolution at the sun's total). Built only where vem_cpu.h has AVX2 kernels;
 * a context runs it when the CPU does (vem_sampler_set_simd). */
#include "vem_sampler_internal.h"

#if VEM_HAVE_AVX2
#include <float.h>
#include <immintrin.h>

#define GROUPS 4            /* registers of four lights in flight */
#define STEP (4 * GROUPS)   /* lights per step of the kernel */
#define QUARTER (0.25 * VEM_PI)
typedef char vem_block_of_eight[VEM_BLOCK == 8 ? 1 : -1];   /* block_weights transposes 8 */

typedef __m256d vd;
typedef __m256i vi;

#define SPLAT(x) _mm256_set1_pd(x)
#define ADD _mm256_add_pd
#define SUB _mm256_sub_pd
#define MUL _mm256_mul_pd
#define DIV _mm256_div_pd
#define LT(a, b) _mm256_cmp_pd(a, b, _CMP_LT_OQ)
#define LE(a, b) _mm256_cmp_pd(a, b, _CMP_LE_OQ)
#define GT(a, b) _mm256_cmp_pd(a, b, _CMP_GT_OQ)
#define GE(a, b) _mm256_cmp_pd(a, b, _CMP_GE_OQ)
#define EQ(a, b) _mm256_cmp_pd(a, b, _CMP_EQ_OQ)
/* m ? a : b per lane. */
#define SEL(m, a, b) _mm256_blendv_pd(b, a, m)
#define SELI(m, a, b) _mm256_blendv_epi8(b, a, _mm256_castpd_si256(m))
#define GATHER(base, idx) _mm256_i64gather_pd(base, idx, 8)
/* Float weights at idx, widened exactly to double. */
#define GATHER_F(base, idx) _mm256_cvtps_pd(_mm256_i64gather_ps(base, idx, 4))

/* Exact int64 ↔ double for 0 ≤ v < 2^51 (no AVX2 instruction converts 64-bit integers). */
VEM_TARGET_AVX2 static inline vd to_double(vi v)
{
    const vi magic = _mm256_set1_epi64x(0x4330000000000000LL);   /* 2^52 */
    return SUB(_mm256_castsi256_pd(_mm256_or_si256(v, magic)), SPLAT(4503599627370496.0));
}

/* Integer-valued 0 ≤ v < 2^51 → int64. */
VEM_TARGET_AVX2 static inline vi to_index(vd v)
{
    const vd big = SPLAT(4503599627370496.0);
    return _mm256_sub_epi64(_mm256_castpd_si256(ADD(v, big)), _mm256_castpd_si256(big));
}

/* clamp01 of the generic warp (v < 0 → 0, v > 1 → 1, −0 kept). */
VEM_TARGET_AVX2 static inline vd clamp01(vd v)
{
    v = SEL(GT(v, SPLAT(1.0)), SPLAT(1.0), v);
    return SEL(LT(v, SPLAT(0.0)), SPLAT(0.0), v);
}

/* Truncation of 0 ≤ v < 2^31 → int64. */
VEM_TARGET_AVX2 static inline vi trunc_index(vd v)
{
    return _mm256_cvtepi32_epi64(_mm256_cvttpd_epi32(v));
}

/* Eight points (x, y pairs) → lanes: x[g], y[g] for lights 4g … 4g + 3. */
VEM_TARGET_AVX2 static inline void load_points(const double *p, vd *x, vd *y)
{
    const vd p0 = _mm256_loadu_pd(p), p1 = _mm256_loadu_pd(p + 4);   /* x0 y0 x1 y1 | x2 y2 x3 y3 */
    *x = _mm256_permute4x64_pd(_mm256_unpacklo_pd(p0, p1), 0xD8);
    *y = _mm256_permute4x64_pd(_mm256_unpackhi_pd(p0, p1), 0xD8);
}

/* square_to_disk: area coordinate r² and angle fraction φ_d / 2π. */
VEM_TARGET_AVX2 static inline void square_to_disk(vd px, vd py, vd *area, vd *angle)
{
    const vd a = SUB(MUL(SPLAT(2.0), px), SPLAT(1.0)), b = SUB(MUL(SPLAT(2.0), py), SPLAT(1.0));
    const vd abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
    const vd wide = GT(_mm256_and_pd(a, abs_mask), _mm256_and_pd(b, abs_mask));
    vd r = SEL(wide, a, b);
    const vd q = MUL(SPLAT(QUARTER), DIV(SEL(wide, b, a), r));   /* 0/0 only where centre: replaced */
    vd phi = SEL(wide, q, SUB(SPLAT(2.0 * QUARTER), q));
    const vd centre = _mm256_andnot_pd(wide, EQ(b, SPLAT(0.0)));
    r = SEL(centre, SPLAT(0.0), r);
    phi = SEL(centre, SPLAT(0.0), phi);
    phi = SEL(LT(r, SPLAT(0.0)), ADD(phi, SPLAT(VEM_PI)), phi);
    vd f = DIV(phi, SPLAT(2.0 * VEM_PI));
    f = SUB(f, _mm256_floor_pd(f));
    *angle = SEL(GE(f, SPLAT(1.0)), SPLAT(0.0), f);
    *area = MUL(r, r);
}

/* cos and sin of the azimuth at x, column i = ⌊x w⌋ (azimuth_cos_sin, w ≥ 16). */
VEM_TARGET_AVX2 static inline void azimuth(const vem_sampler *s, vd x, vi i, vd *c, vd *sn)
{
    const vd fi = to_double(i);
    const vd d = MUL(SPLAT(-2.0 * VEM_PI), SUB(x, MUL(ADD(fi, SPLAT(0.5)), SPLAT(s->inv_w))));
    const vd d2 = MUL(d, d), one = SPLAT(1.0);
#define TERM(k, inner) SUB(one, MUL(MUL(d2, SPLAT(k)), inner))
    const vd cd = TERM(0.5, TERM(1.0 / 12.0, TERM(1.0 / 30.0, TERM(1.0 / 56.0, SUB(one, MUL(d2, SPLAT(1.0 / 90.0)))))));
    const vd sd = MUL(d, TERM(1.0 / 6.0, TERM(1.0 / 20.0, TERM(1.0 / 42.0, TERM(1.0 / 72.0, SUB(one, MUL(d2, SPLAT(1.0 / 110.0))))))));
#undef TERM
    const vd cc = GATHER(s->col_cos, i), ss = GATHER(s->col_sin, i);
    *c = SUB(MUL(cc, cd), MUL(ss, sd));
    *sn = ADD(MUL(ss, cd), MUL(cc, sd));
}

/* The VEM_BLOCK float weights from each lane's index (rows of the wpx array, padded at its end
 * so that a short last block reads inside it), transposed into one register per pixel. */
VEM_TARGET_AVX2 static inline void block_weights(const float *wpx, vi idx, vd *out)
{
    int64_t at[4];
    _mm256_storeu_si256((vi *)at, idx);
    const __m256 r0 = _mm256_loadu_ps(wpx + at[0]), r1 = _mm256_loadu_ps(wpx + at[1]);
    const __m256 r2 = _mm256_loadu_ps(wpx + at[2]), r3 = _mm256_loadu_ps(wpx + at[3]);
    const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
    const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
    const __m256 s0 = _mm256_shuffle_ps(t0, t2, 0x44), s1 = _mm256_shuffle_ps(t0, t2, 0xEE);
    const __m256 s2 = _mm256_shuffle_ps(t1, t3, 0x44), s3 = _mm256_shuffle_ps(t1, t3, 0xEE);
    out[0] = _mm256_cvtps_pd(_mm256_castps256_ps128(s0));
    out[1] = _mm256_cvtps_pd(_mm256_castps256_ps128(s1));
    out[2] = _mm256_cvtps_pd(_mm256_castps256_ps128(s2));
    out[3] = _mm256_cvtps_pd(_mm256_castps256_ps128(s3));
    out[4] = _mm256_cvtps_pd(_mm256_extractf128_ps(s0, 1));
    out[5] = _mm256_cvtps_pd(_mm256_extractf128_ps(s1, 1));
    out[6] = _mm256_cvtps_pd(_mm256_extractf128_ps(s2, 1));
    out[7] = _mm256_cvtps_pd(_mm256_extractf128_ps(s3, 1));
}

/* Block sums of fill_rows (vem_sampler.c), four blocks a step with the same additions in the same
 * order ((q0 + q1) + (q2 + q3)) + ((q4 + q5) + (q6 + q7)); the running total stays serial. */
VEM_TARGET_AVX2 static unsigned block_sums(const float *wp, unsigned full, double *bc, double *run)
{
    double r = *run, sum[4];
    unsigned b = 0;
    for (; b + 4 <= full; b += 4) {
        vd lo[4], hi[4];
        for (int k = 0; k < 4; ++k) {
            const __m256 q = _mm256_loadu_ps(wp + 8 * (b + (unsigned)k));
            lo[k] = _mm256_cvtps_pd(_mm256_castps256_ps128(q));
            hi[k] = _mm256_cvtps_pd(_mm256_extractf128_ps(q, 1));
        }
        /* hadd: [a0 + a1, b0 + b1, a2 + a3, b2 + b3] of two blocks' halves. */
        const vd a01 = _mm256_hadd_pd(lo[0], lo[1]), a23 = _mm256_hadd_pd(lo[2], lo[3]);
        const vd b01 = _mm256_hadd_pd(hi[0], hi[1]), b23 = _mm256_hadd_pd(hi[2], hi[3]);
        const vd left = ADD(_mm256_permute2f128_pd(a01, a23, 0x20), _mm256_permute2f128_pd(a01, a23, 0x31));
        const vd right = ADD(_mm256_permute2f128_pd(b01, b23, 0x20), _mm256_permute2f128_pd(b01, b23, 0x31));
        _mm256_storeu_pd(sum, ADD(left, right));
        for (int k = 0; k < 4; ++k) {
            r += sum[k];
            bc[b + (unsigned)k + 1] = r;
        }
    }
    *run = r;
    return b;
}

/* Sixteen lights: the searches of all four groups step together. */
VEM_TARGET_AVX2 static void hds_step(const vem_sampler *s, const double *points, double *dirs,
                                     uint32_t *pixel, double *pdf)
{
    const uint32_t h = s->h, w = s->w, nb = s->nb;
    const vd total = SPLAT(s->table_total), zero = SPLAT(0.0), one = SPLAT(1.0);
    vd area[GROUPS], angle[GROUPS], tg[GROUPS];
    vi k[GROUPS];
    for (int g = 0; g < GROUPS; ++g) {
        vd px, py;
        load_points(points + 8 * g, &px, &py);
        square_to_disk(clamp01(px), clamp01(py), &area[g], &angle[g]);
        tg[g] = MUL(area[g], total);
        k[g] = _mm256_setzero_si256();
    }
    /* Radial: the last knot at or below the target, searched between the guide's answers at
     * the edges of the target's bucket (area · m is exact, m a power of two). */
    const vd vm = SPLAT((double)s->guide_m);
    const vi one_i = _mm256_set1_epi64x(1), m1 = _mm256_set1_epi64x((long long)s->guide_m - 1);
    vi len[GROUPS];
    for (int g = 0; g < GROUPS; ++g) {
        vi b = trunc_index(MUL(area[g], vm));
        b = SELI(_mm256_castsi256_pd(_mm256_cmpgt_epi64(b, m1)), m1, b);
        const vi lo = _mm256_cvtepu32_epi64(_mm256_i64gather_epi32((const int *)s->knot_guide, b, 4));
        const vi hi = _mm256_cvtepu32_epi64(_mm256_i64gather_epi32((const int *)s->knot_guide, _mm256_add_epi64(b, one_i), 4));
        k[g] = lo;
        len[g] = _mm256_add_epi64(_mm256_sub_epi64(hi, lo), one_i);
    }
    for (;;) {
        int more = 0;
        for (int g = 0; g < GROUPS; ++g) more |= _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpgt_epi64(len[g], one_i)));
        if (!more) break;
        for (int g = 0; g < GROUPS; ++g) {
            const vi half = _mm256_srli_epi64(len[g], 1);
            const vi c = _mm256_add_epi64(k[g], half);
            k[g] = SELI(LE(GATHER(s->knots, c), tg[g]), c, k[g]);
            len[g] = _mm256_sub_epi64(len[g], half);
        }
    }
    vd a[GROUPS], t[GROUPS], u[GROUPS], target[GROUPS], angular[GROUPS];
    vi j[GROUPS], o0[GROUPS], o1[GROUPS], p0[GROUPS], p1[GROUPS], blk[GROUPS];
    for (int g = 0; g < GROUPS; ++g) {
        /* hds_radius */
        const vi k1 = _mm256_add_epi64(k[g], one_i);
        const vd ka0 = GATHER(s->knot_a, k[g]), wa = SUB(GATHER(s->knot_a, k1), ka0);
        const vd z0 = GATHER(s->knot_z, k[g]), z1 = GATHER(s->knot_z, k1);
        vd delta = SUB(tg[g], GATHER(s->knots, k[g]));
        delta = SEL(LT(delta, zero), zero, delta);
        const vd q = SEL(GT(wa, zero), DIV(delta, wa), delta);
        vd disc = ADD(MUL(z0, z0), MUL(MUL(SPLAT(2.0), SUB(z1, z0)), q));
        disc = SEL(GT(disc, zero), _mm256_sqrt_pd(disc), zero);
        const vd den = ADD(z0, disc);
        const vd tau = SEL(GT(den, zero), DIV(MUL(SPLAT(2.0), q), den), zero);
        a[g] = ADD(ka0, MUL(wa, clamp01(tau)));
        /* Ring: knots 2j and 2j + 1 start inside ring j, so the ring search of the generic warp
         * lands on j, or on j + 1 when a rounded up onto that ring's first edge. */
        vi jr = _mm256_srli_epi64(k[g], 1);
        vi jn = _mm256_add_epi64(jr, one_i);
        const vd e1 = GATHER(s->ring_edges, jn);
        const vd up = _mm256_and_pd(LE(e1, a[g]), _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(h), jn)));
        jr = SELI(up, jn, jr);
        jn = _mm256_add_epi64(jr, one_i);
        j[g] = jr;
        /* hds_after_radius and blend_of: the two rings blended and the weight t of the second. */
        const vd lo = GATHER(s->ring_edges, jr), hi = GATHER(s->ring_edges, jn);
        const vd y = ADD(to_double(jr), clamp01(DIV(SUB(a[g], lo), SUB(hi, lo))));
        vd sy = SUB(y, SPLAT(0.5));
        sy = SEL(LT(sy, zero), zero, sy);
        sy = SEL(GT(sy, SPLAT((double)h - 1.0)), SPLAT((double)h - 1.0), sy);
        vd kd = _mm256_floor_pd(sy);
        const vd kmax = SPLAT(h >= 2 ? (double)(h - 2) : 0.0);
        kd = SEL(GT(kd, kmax), kmax, kd);
        const vd k1d = ADD(kd, one);
        const vi j0 = to_index(kd), j1 = to_index(SEL(LT(k1d, SPLAT((double)h)), k1d, SPLAT((double)h - 1.0)));
        t[g] = SUB(sy, kd);
        u[g] = SUB(one, t[g]);
        const vi stride = _mm256_set1_epi64x(nb + 1), vw = _mm256_set1_epi64x(w), last = _mm256_set1_epi64x(nb);
        o0[g] = _mm256_mul_epu32(j0, stride);
        o1[g] = _mm256_mul_epu32(j1, stride);
        p0[g] = _mm256_mul_epu32(j0, vw);
        p1[g] = _mm256_mul_epu32(j1, vw);
        const vd tot = ADD(MUL(u[g], GATHER(s->bcum, _mm256_add_epi64(o0[g], last))),
                           MUL(t[g], GATHER(s->bcum, _mm256_add_epi64(o1[g], last))));
        angular[g] = GT(tot, zero);
        target[g] = MUL(angle[g], tot);
        blk[g] = _mm256_setzero_si256();
    }
    /* Angular: the last block whose start lies at or below the target in the blended row
     * (lanes without weight search too, in bounds, and keep their uniform angle below). */
    for (uint32_t len = nb; len > 1;) {
        const uint32_t half = len / 2;
        const vi vh = _mm256_set1_epi64x(half);
        for (int g = 0; g < GROUPS; ++g) {
            const vi c = _mm256_add_epi64(blk[g], vh);
            const vd v = ADD(MUL(u[g], GATHER(s->bcum, _mm256_add_epi64(o0[g], c))),
                             MUL(t[g], GATHER(s->bcum, _mm256_add_epi64(o1[g], c))));
            blk[g] = SELI(LE(v, target[g]), c, blk[g]);
        }
        len -= half;
    }
    const vi vw = _mm256_set1_epi64x(w), wmax = _mm256_set1_epi64x((long long)w - 1);
    const double pdf_den = s->table_total * s->full;
    for (int g = 0; g < GROUPS; ++g) {
        /* vem_row_walk, all VEM_BLOCK pixels of each lane's block at once: the blended weights
         * summed in the walk's order, and the walk's stop (its condition is monotone in the
         * pixel, the weights being ≥ 0) found by counting where it holds. */
        vd v = ADD(MUL(u[g], GATHER(s->bcum, _mm256_add_epi64(o0[g], blk[g]))),
                   MUL(t[g], GATHER(s->bcum, _mm256_add_epi64(o1[g], blk[g]))));
        const vi i0 = _mm256_slli_epi64(blk[g], 3);   /* · VEM_BLOCK */
        vd w0[VEM_BLOCK], w1[VEM_BLOCK];
        block_weights(s->wpx, _mm256_add_epi64(p0[g], i0), w0);
        block_weights(s->wpx, _mm256_add_epi64(p1[g], i0), w1);
        vi end = _mm256_add_epi64(i0, _mm256_set1_epi64x(VEM_BLOCK));
        end = SELI(_mm256_castsi256_pd(_mm256_cmpgt_epi64(end, vw)), vw, end);
        const vd room = to_double(_mm256_sub_epi64(end, i0));   /* pixels of the block, ≥ 1 */
        vd step = ADD(MUL(u[g], w0[0]), MUL(t[g], w1[0]));
        vd vlo = v, slo = step, m = SPLAT(0.0);
        for (int q = 1; q < (int)VEM_BLOCK; ++q) {
            v = ADD(v, step);
            step = ADD(MUL(u[g], w0[q]), MUL(t[g], w1[q]));
            const vd go = _mm256_and_pd(LT(SPLAT((double)q), room), LE(v, target[g]));
            vlo = SEL(go, v, vlo);
            slo = SEL(go, step, slo);
            m = SEL(go, SPLAT((double)q), m);
        }
        v = vlo;
        step = slo;
        const vi i = _mm256_add_epi64(i0, to_index(m));
        /* hds_finish */
        const vd vhi = ADD(v, step);
        const vd frac = SEL(GT(vhi, v), DIV(SUB(target[g], v), SUB(vhi, v)), SPLAT(0.5));
        vd x = SEL(angular[g], DIV(ADD(to_double(i), clamp01(frac)), SPLAT((double)w)), angle[g]);
        x = SEL(GE(x, one), SPLAT(1.0 - DBL_EPSILON / 2.0), x);
        x = SEL(LT(x, zero), zero, x);
        vi col = trunc_index(MUL(x, SPLAT((double)w)));
        col = SELI(_mm256_castsi256_pd(_mm256_cmpgt_epi64(col, wmax)), wmax, col);
        if (pixel) {
            int64_t pix[4];
            _mm256_storeu_si256((vi *)pix, _mm256_add_epi64(_mm256_mul_epu32(j[g], vw), col));
            for (int l = 0; l < 4; ++l) pixel[4 * g + l] = (uint32_t)pix[l];
        }
        if (pdf) {
            const vd f = MUL(ADD(MUL(u[g], GATHER_F(s->wpx, _mm256_add_epi64(p0[g], col))),
                                 MUL(t[g], GATHER_F(s->wpx, _mm256_add_epi64(p1[g], col)))), SPLAT((double)w));
            _mm256_storeu_pd(pdf + 4 * g, DIV(f, SPLAT(pdf_den)));
        }
        /* area_to_direction */
        const vd om = DIV(a[g], SPLAT(s->area_scale));
        const vd st2 = MUL(om, SUB(SPLAT(2.0), om));
        const vd st = SEL(GT(st2, zero), _mm256_sqrt_pd(st2), zero);
        vd c, sn;
        azimuth(s, x, col, &c, &sn);
        double dx[4], dy[4], dz[4];
        _mm256_storeu_pd(dx, MUL(st, c));
        _mm256_storeu_pd(dy, MUL(st, sn));
        _mm256_storeu_pd(dz, SUB(one, om));
        double *d = dirs + 12 * g;
        for (int l = 0; l < 4; ++l) { d[3 * l] = dx[l]; d[3 * l + 1] = dy[l]; d[3 * l + 2] = dz[l]; }
    }
}

unsigned vem_block_sums_avx2(const float *wp, unsigned full, double *bc, double *run)
{
    return block_sums(wp, full, bc, run);
}

size_t vem_hds_warp_avx2(const vem_sampler *s, const double *points, size_t n, double *dirs,
                         uint32_t *pixel, double *pdf)
{
    const size_t m = n - n % STEP;
    for (size_t k = 0; k < m; k += STEP)
        hds_step(s, points + 2 * k, dirs + 3 * k, pixel ? pixel + k : NULL, pdf ? pdf + k : NULL);
    return m;
}
#else
typedef int vem_no_avx2_kernels;   /* ISO C wants a declaration in every translation unit */
#endif
