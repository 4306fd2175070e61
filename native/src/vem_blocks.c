/*
 * Map blocks (vem_blocks_*): one read of a frame gives its luminous total, an energy-preserving
 * block level (per block Σ rgb·Ω and the first moment Σ L·Ω·direction) and each block's largest
 * luminance, so that the bright pixels of compact sources are found by revisiting only the
 * blocks that can hold one, and taken out of the level by re-reading those blocks alone.
 * Oracle: vem_lights/core/sampling/map_blocks_reference.py (block_sums, bright_pixels).
 */
#include "vem.h"
#include "vem_constants.h"
#include "vem_cpu.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Pixels of a row reduced together (their sums stay in L1 across a block row). */
#define CHUNK 256u

/* Lanes of the reduce (GNU vector types: one AVX2 register, or two SSE2 ones in the baseline). */
typedef double blk_v4d __attribute__((vector_size(32)));
typedef float blk_v4f __attribute__((vector_size(16)));
typedef int32_t blk_v4i __attribute__((vector_size(16)));
/* m ? a : b per lane (a macro: a function taking vector arguments would change the ABI). */
#define BLK_SEL(m, a, b) ((blk_v4f)(((m) & (blk_v4i)(a)) | (~(m) & (blk_v4i)(b))))

/* The reduce has two builds picked per context at alloc (vem_simd_best, vem_cpu.h): eight
 * floats a step in AVX2 registers, four in the baseline, whose sixteen SSE2 registers would
 * spill the eight-wide sums. Lane by lane they do the same operations, so the same bits. */

struct vem_blocks {
    size_t w, h, f, bw, bh;
    double *row_omega, *row_sin, *row_cos;  /* h: pixel Ω (sr), sin θ, cos θ of the centre */
    double *row_so, *row_co;                /* h: Ω sin θ, Ω cos θ */
    double *col_cos, *col_sin;              /* w: cos φ, sin φ of the centre */
    double *bmax;                           /* bw · bh: largest luminance of the last reduce */
    int32_t *label;                         /* w · h: union-find parent + 1 of bright pixels, 0 elsewhere */
    uint8_t *mark;                          /* w · h: pixels being excluded (cleared after) */
    uint8_t *visit;                         /* bw · bh: blocks redone by an exclude (cleared after) */
    uint32_t *hot;                          /* bw: hot blocks of one block row */
    uint32_t *root_rank;                    /* scratch for component numbering */
    double *col_acc;                        /* one chunk's column sums and maxima */
    int reduced;                            /* a reduce succeeded on this context */
    vem_simd simd;                          /* build of the reduce (vem_blocks_set_simd) */
};

static double lum_of(const float *p)
{
    return VEM_LUM_R * (double)p[0] + VEM_LUM_G * (double)p[1] + VEM_LUM_B * (double)p[2];
}

void vem_blocks_free(vem_blocks *b)
{
    if (!b) return;
    free(b->row_omega); free(b->row_sin); free(b->row_cos); free(b->row_so); free(b->row_co); free(b->col_cos); free(b->col_sin);
    free(b->bmax); free(b->label); free(b->mark); free(b->visit); free(b->hot); free(b->root_rank); free(b->col_acc);
    free(b);
}

vem_result vem_blocks_alloc(const vem_blocks_params *p, vem_blocks **out)
{
    if (!out) return VEM_ERR_ARGUMENT;
    *out = NULL;
    if (!p || p->struct_size != sizeof(vem_blocks_params) || p->block < 1 || p->block > VEM_MAX_MAP_SIDE)
        return VEM_ERR_ARGUMENT;
    if (p->layout != VEM_MAP_LATLONG && p->layout != VEM_MAP_POLAR_HEMI) return VEM_ERR_SHAPE;
    if (p->width < 1 || p->height < 1 || p->width > VEM_MAX_MAP_SIDE || p->height > VEM_MAX_MAP_SIDE ||
        (uint64_t)p->width * p->height >= INT32_MAX)
        return VEM_ERR_SHAPE;
    vem_blocks *b = calloc(1, sizeof *b);
    if (!b) return VEM_ERR_NOMEM;
    const size_t w = p->width, h = p->height, f = p->block;
    b->w = w; b->h = h; b->f = f;
    b->bw = (w + f - 1) / f; b->bh = (h + f - 1) / f;
    b->row_omega = malloc(h * sizeof(double)); b->row_sin = malloc(h * sizeof(double));
    b->row_cos = malloc(h * sizeof(double));
    b->row_so = malloc(h * sizeof(double)); b->row_co = malloc(h * sizeof(double)); b->col_cos = malloc(w * sizeof(double));
    b->col_sin = malloc(w * sizeof(double)); b->bmax = malloc(b->bw * b->bh * sizeof(double));
    b->label = calloc(w * h, sizeof(int32_t)); b->mark = calloc(w * h, 1);
    b->visit = calloc(b->bw * b->bh, 1);
    b->hot = malloc(b->bw * sizeof(uint32_t)); b->root_rank = malloc(w * h * sizeof(uint32_t));
    b->col_acc = malloc(11 * CHUNK * sizeof(double));   /* 9 CHUNK doubles + 3 CHUNK floats */
    if (!b->row_omega || !b->row_sin || !b->row_cos || !b->row_so || !b->row_co || !b->col_cos || !b->col_sin || !b->bmax ||
        !b->label || !b->mark || !b->visit || !b->hot || !b->root_rank || !b->col_acc) {
        vem_blocks_free(b);
        return VEM_ERR_NOMEM;
    }
    /* The numbers of envmap.pixel_solid_angles and estimators.pixel_centre_directions. */
    const double span = p->layout == VEM_MAP_POLAR_HEMI ? 0.5 * VEM_PI : VEM_PI;
    for (size_t j = 0; j < h; ++j) {
        const double t0 = span * (double)j / (double)h, t1 = span * (double)(j + 1) / (double)h;
        b->row_omega[j] = 4.0 * VEM_PI * sin(0.5 * (t1 - t0)) * sin(0.5 * (t1 + t0)) / (double)w;
        const double t = ((double)j + 0.5) / (double)h * span;
        b->row_sin[j] = sin(t); b->row_cos[j] = cos(t);
        b->row_so[j] = b->row_omega[j] * b->row_sin[j]; b->row_co[j] = b->row_omega[j] * b->row_cos[j];
    }
    for (size_t i = 0; i < w; ++i) {
        const double phi = 2.0 * VEM_PI * (0.5 - ((double)i + 0.5) / (double)w);
        b->col_cos[i] = cos(phi); b->col_sin[i] = sin(phi);
    }
    b->simd = vem_simd_best();
    *out = b;
    return VEM_OK;
}

vem_simd vem_blocks_set_simd(vem_blocks *b, vem_simd simd)
{
    if (!b) return VEM_SIMD_GENERIC;
    b->simd = vem_simd_clamp(simd);
    return b->simd;
}

size_t vem_blocks_count(const vem_blocks *b, size_t *bw, size_t *bh)
{
    if (bw) *bw = b ? b->bw : 0;
    if (bh) *bh = b ? b->bh : 0;
    return b ? b->bw * b->bh : 0;
}

/*
 * Sums of blocks bx0 … bx1 − 1 of one block row (pixel rows y0 … y1) into sums (6 each, from
 * the first), their largest luminances into bmax, skipping pixels whose mark is set when mark is given; nonzero when a channel read
 * is negative, NaN or Inf. Per pixel row the column sums come first, then they are weighted by
 * the row's Ω, sin θ, cos θ, so the moment costs two products a pixel.
 */
static int reduce_rows(const vem_blocks *b, const float *rgb, size_t y0, size_t y1, size_t bx0,
                       size_t bx1, const uint8_t *mark, double *sums, double *bmax, double *total)
{
    const size_t w = b->w, f = b->f;
    int bad = 0;
    for (size_t bx = bx0; bx < bx1; ++bx) {
        double *s = sums + 6 * (bx - bx0);
        for (int e = 0; e < 6; ++e) s[e] = 0.0;
        bmax[bx - bx0] = 0.0;
    }
    for (size_t y = y0; y < y1; ++y) {
        const double om = b->row_omega[y], so = om * b->row_sin[y], co = om * b->row_cos[y];
        const float *row = rgb + 3 * w * y;
        double row_l = 0.0;
        for (size_t bx = bx0; bx < bx1; ++bx) {
            const size_t x0 = bx * f, x1 = x0 + f < w ? x0 + f : w;
            double sr = 0, sg = 0, sb = 0, sl = 0, slc = 0, sls = 0, mx = bmax[bx - bx0];
            for (size_t x = x0; x < x1; ++x) {
                const float *p = row + 3 * x;
                bad |= !(p[0] >= 0.0f && p[0] <= FLT_MAX) | !(p[1] >= 0.0f && p[1] <= FLT_MAX) |
                       !(p[2] >= 0.0f && p[2] <= FLT_MAX);
                const int keep = !mark || !mark[w * y + x];
                const double r = keep ? (double)p[0] : 0.0, g = keep ? (double)p[1] : 0.0;
                const double bl = keep ? (double)p[2] : 0.0;
                const double l = VEM_LUM_R * r + VEM_LUM_G * g + VEM_LUM_B * bl;
                sr += r; sg += g; sb += bl; sl += l;
                slc += l * b->col_cos[x]; sls += l * b->col_sin[x];
                mx = l > mx ? l : mx;
            }
            double *s = sums + 6 * (bx - bx0);
            s[0] += om * sr; s[1] += om * sg; s[2] += om * sb;
            s[3] += so * slc; s[4] += so * sls; s[5] += co * sl;
            bmax[bx - bx0] = mx;
            row_l += sl;
        }
        *total += om * row_l;
    }
    return bad;
}


/*
 * One block row (pixel rows y0 … y1) of a whole map, no mask. Luminance is linear in the
 * channels, so the moment's sums over a column are taken per channel and weighted by the
 * Rec.709 weights once per column: per float of the row, three multiply-adds into Ω·v,
 * Ω sin θ·v and Ω cos θ·v (double) and a max, over contiguous arrays (vectorised across pixels, in chunks
 * of CHUNK pixels that stay in L1 across the block row's rows). A block is hot when the
 * luminance of its per-channel maxima — an upper bound of its pixels' — reaches the threshold.
 * The same sums as reduce_rows up to the order of the additions.
 */
VEM_KERNEL_BODY int
reduce_block_row_t(const vem_blocks *b, const float *rgb, size_t y0, size_t y1, double *sums,
                   double *bmax, double *total, const int wide)
{
    const size_t w = b->w, f = b->f;
    double *R = b->col_acc, *S = R + 3 * CHUNK, *C = S + 3 * CHUNK;
    float *M = (float *)(C + 3 * CHUNK);
    const double *om_y = b->row_omega, *so_y = b->row_so, *co_y = b->row_co;
    float mn = 0.0f;
    int bad = 0;
    double tl = 0.0;
    for (size_t bx = 0; bx < b->bw; ++bx) {
        for (int e = 0; e < 6; ++e) sums[6 * bx + e] = 0.0;
        bmax[bx] = 0.0;
    }
    /* Chunks hold whole blocks (CHUNK is a multiple of f when f ≤ CHUNK), else part of one. */
    const size_t step = f <= CHUNK ? CHUNK / f * f : CHUNK;
    for (size_t x0 = 0; x0 < w; x0 += step) {
        const size_t nx = x0 + step < w ? step : w - x0, nk = 3 * nx;
        const float *v0 = rgb + 3 * (w * y0 + x0);
        const size_t stride = 3 * w;
        size_t k = 0;
        /* Eight (four) floats at a time through the block row's rows, the sums in registers. */
        for (; wide && k + 8 <= nk; k += 8) {
            blk_v4d r0 = {0}, r1 = {0}, s0 = {0}, s1 = {0}, c0 = {0}, c1 = {0};
            blk_v4f m0 = {0}, m1 = {0}, n0 = {0}, n1 = {0};
            const float *v = v0 + k;
            for (size_t y = y0; y < y1; ++y, v += stride) {
                blk_v4f q0, q1;
                memcpy(&q0, v, sizeof q0);
                memcpy(&q1, v + 4, sizeof q1);
                const blk_v4d d0 = __builtin_convertvector(q0, blk_v4d), d1 = __builtin_convertvector(q1, blk_v4d);
                const double om = om_y[y], so = so_y[y], co = co_y[y];
                r0 += om * d0; r1 += om * d1; s0 += so * d0; s1 += so * d1; c0 += co * d0; c1 += co * d1;
                m0 = BLK_SEL(q0 > m0, q0, m0); m1 = BLK_SEL(q1 > m1, q1, m1);
                n0 = BLK_SEL(q0 < n0, q0, n0); n1 = BLK_SEL(q1 < n1, q1, n1);
            }
            memcpy(R + k, &r0, sizeof r0); memcpy(R + k + 4, &r1, sizeof r1);
            memcpy(S + k, &s0, sizeof s0); memcpy(S + k + 4, &s1, sizeof s1);
            memcpy(C + k, &c0, sizeof c0); memcpy(C + k + 4, &c1, sizeof c1);
            memcpy(M + k, &m0, sizeof m0); memcpy(M + k + 4, &m1, sizeof m1);
            for (int e = 0; e < 4; ++e) { mn = n0[e] < mn ? n0[e] : mn; mn = n1[e] < mn ? n1[e] : mn; }
        }
        for (; !wide && k + 4 <= nk; k += 4) {
            blk_v4d r0 = {0}, s0 = {0}, c0 = {0};
            blk_v4f m0 = {0}, n0 = {0};
            const float *v = v0 + k;
            for (size_t y = y0; y < y1; ++y, v += stride) {
                blk_v4f q0;
                memcpy(&q0, v, sizeof q0);
                const blk_v4d d0 = __builtin_convertvector(q0, blk_v4d);
                const double om = om_y[y], so = so_y[y], co = co_y[y];
                r0 += om * d0; s0 += so * d0; c0 += co * d0;
                m0 = BLK_SEL(q0 > m0, q0, m0);
                n0 = BLK_SEL(q0 < n0, q0, n0);
            }
            memcpy(R + k, &r0, sizeof r0); memcpy(S + k, &s0, sizeof s0);
            memcpy(C + k, &c0, sizeof c0); memcpy(M + k, &m0, sizeof m0);
            for (int e = 0; e < 4; ++e) mn = n0[e] < mn ? n0[e] : mn;
        }
        for (; k < nk; ++k) {
            double r = 0, sa = 0, ca = 0;
            float mx = 0.0f;
            const float *v = v0 + k;
            for (size_t y = y0; y < y1; ++y, v += stride) {
                const float q = *v;
                const double d = q;
                r += om_y[y] * d; sa += so_y[y] * d; ca += co_y[y] * d;
                mx = q > mx ? q : mx;
                mn = q < mn ? q : mn;
            }
            R[k] = r; S[k] = sa; C[k] = ca; M[k] = mx;
        }
        /* Per block (its columns in this chunk): the column sums, the moment's column weights,
         * and the luminance of the per-channel maxima, a bound on its pixels' luminance. */
        for (size_t xa = 0; xa < nx;) {
            const size_t bx = (x0 + xa) / f, xe0 = (bx + 1) * f - x0, xe = xe0 < nx ? xe0 : nx;
            double t[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
            float mr = 0.0f, mg = 0.0f, mb = 0.0f;
            for (size_t x = xa; x < xe; ++x) {
                const double *r = R + 3 * x, *sa = S + 3 * x;
                const double cx = b->col_cos[x0 + x], sx = b->col_sin[x0 + x];
                for (int e = 0; e < 3; ++e) {
                    t[e] += r[e]; t[3 + e] += sa[e] * cx; t[6 + e] += sa[e] * sx;
                }
                const float *m = M + 3 * x;
                mr = m[0] > mr ? m[0] : mr; mg = m[1] > mg ? m[1] : mg; mb = m[2] > mb ? m[2] : mb;
            }
            double z = 0.0;
            for (size_t x = xa; x < xe; ++x) {
                const double *ca = C + 3 * x;
                z += VEM_LUM_R * ca[0] + VEM_LUM_G * ca[1] + VEM_LUM_B * ca[2];
            }
            double *o = sums + 6 * bx;
            o[0] += t[0]; o[1] += t[1]; o[2] += t[2];
            o[3] += VEM_LUM_R * t[3] + VEM_LUM_G * t[4] + VEM_LUM_B * t[5];
            o[4] += VEM_LUM_R * t[6] + VEM_LUM_G * t[7] + VEM_LUM_B * t[8];
            o[5] += z;
            tl += VEM_LUM_R * t[0] + VEM_LUM_G * t[1] + VEM_LUM_B * t[2];
            bad |= !isfinite(t[0] + t[1] + t[2]);   /* NaN or Inf read (finite sums cannot overflow) */
            const double lm = VEM_LUM_R * (double)mr + VEM_LUM_G * (double)mg + VEM_LUM_B * (double)mb;
            bmax[bx] = lm > bmax[bx] ? lm : bmax[bx];
            xa = xe;
        }
    }
    *total += tl;
    return bad || !(mn >= 0.0f);
}

static int reduce_block_row_base(const vem_blocks *b, const float *rgb, size_t y0, size_t y1,
                                 double *sums, double *bmax, double *total)
{
    return reduce_block_row_t(b, rgb, y0, y1, sums, bmax, total, 0);
}

#if VEM_HAVE_AVX2
VEM_TARGET_AVX2
static int reduce_block_row_avx2(const vem_blocks *b, const float *rgb, size_t y0, size_t y1,
                               double *sums, double *bmax, double *total)
{
    return reduce_block_row_t(b, rgb, y0, y1, sums, bmax, total, 1);
}
#endif

static int reduce_block_row(const vem_blocks *b, const float *rgb, size_t y0, size_t y1,
                            double *sums, double *bmax, double *total)
{
#if VEM_HAVE_AVX2
    if (b->simd == VEM_SIMD_AVX2) return reduce_block_row_avx2(b, rgb, y0, y1, sums, bmax, total);
#endif
    return reduce_block_row_base(b, rgb, y0, y1, sums, bmax, total);
}

/* First bad pixel (row-major) and its kind. */
static vem_result first_bad(const vem_blocks *b, const float *rgb, size_t *bad_pixel)
{
    for (size_t i = 0; i < 3 * b->w * b->h; ++i) {
        const float v = rgb[i];
        if (isfinite(v) && v >= 0.0f) continue;
        if (bad_pixel) *bad_pixel = i / 3;
        return isfinite(v) ? VEM_ERR_NEGATIVE : VEM_ERR_NONFINITE;
    }
    return VEM_ERR_NONFINITE;
}

vem_result vem_blocks_reduce(vem_blocks *b, const float *rgb, double *sums, double *total,
                             size_t *bad_pixel)
{
    if (bad_pixel) *bad_pixel = VEM_NO_INDEX;
    if (!b || !rgb || !sums) return VEM_ERR_ARGUMENT;
    b->reduced = 0;
    double tot = 0.0;
    int bad = 0;
    for (size_t by = 0; by < b->bh; ++by) {
        const size_t y0 = by * b->f, y1 = y0 + b->f < b->h ? y0 + b->f : b->h;
        bad |= reduce_block_row(b, rgb, y0, y1, sums + 6 * b->bw * by, b->bmax + b->bw * by, &tot);
    }
    if (bad) return first_bad(b, rgb, bad_pixel);
    if (total) *total = tot;
    b->reduced = 1;
    return VEM_OK;
}

/* Union-find over label[] (parent index + 1; 0 = not bright): root of pixel i. */
static uint32_t find_root(int32_t *label, uint32_t i)
{
    uint32_t r = i;
    while ((uint32_t)(label[r] - 1) != r) r = (uint32_t)(label[r] - 1);
    while ((uint32_t)(label[i] - 1) != r) {      /* path compression */
        const uint32_t next = (uint32_t)(label[i] - 1);
        label[i] = (int32_t)r + 1;
        i = next;
    }
    return r;
}

/* Join the sets of bright pixels i and j; the root is the earlier pixel (row-major). */
static void join(int32_t *label, uint32_t i, uint32_t j)
{
    uint32_t a = find_root(label, i), c = find_root(label, j);
    if (a == c) return;
    if (a < c) label[c] = (int32_t)a + 1;
    else label[a] = (int32_t)c + 1;
}

vem_result vem_blocks_bright(vem_blocks *b, const float *rgb, double threshold, uint32_t *pixels,
                             uint32_t *component, size_t capacity, size_t *count, size_t *components)
{
    if (count) *count = 0;
    if (components) *components = 0;
    if (!b || !rgb || !pixels || !component || !count || !components || !b->reduced ||
        isnan(threshold))
        return VEM_ERR_ARGUMENT;
    const size_t w = b->w, h = b->h, f = b->f, bw = b->bw;
    size_t n = 0;
    /* Bright pixels in row-major order: per pixel row, the hot blocks of its block row. */
    for (size_t by = 0; by < b->bh; ++by) {
        size_t nh = 0;
        for (size_t bx = 0; bx < bw; ++bx)
            if (b->bmax[bw * by + bx] >= threshold) b->hot[nh++] = (uint32_t)bx;
        if (!nh) continue;
        const size_t y0 = by * f, y1 = y0 + f < h ? y0 + f : h;
        for (size_t y = y0; y < y1; ++y)
            for (size_t k = 0; k < nh; ++k) {
                const size_t x0 = b->hot[k] * f, x1 = x0 + f < w ? x0 + f : w;
                for (size_t x = x0; x < x1; ++x) {
                    if (!(lum_of(rgb + 3 * (w * y + x)) >= threshold)) continue;
                    if (n == capacity) {              /* clear what was marked, then refuse */
                        for (size_t q = 0; q < n; ++q) b->label[pixels[q]] = 0;
                        return VEM_ERR_ARGUMENT;
                    }
                    const uint32_t i = (uint32_t)(w * y + x);
                    pixels[n++] = i;
                    b->label[i] = (int32_t)i + 1;
                }
            }
    }
    /* 8-connected on the grid (no wrap), then column 0 joined to column W−1 in rows r−1 … r+1. */
    for (size_t q = 0; q < n; ++q) {
        const uint32_t i = pixels[q];
        const size_t y = i / w, x = i % w;
        if (x > 0 && b->label[i - 1]) join(b->label, i, i - 1);
        if (y > 0) {
            const size_t up = i - w;
            if (x > 0 && b->label[up - 1]) join(b->label, i, (uint32_t)(up - 1));
            if (b->label[up]) join(b->label, i, (uint32_t)up);
            if (x + 1 < w && b->label[up + 1]) join(b->label, i, (uint32_t)(up + 1));
        }
    }
    if (w > 1)
        for (size_t q = 0; q < n; ++q) {
            const uint32_t i = pixels[q];
            if (i % w) continue;
            const size_t y = i / w;
            for (size_t yy = y ? y - 1 : 0; yy <= y + 1 && yy < h; ++yy) {
                const size_t j = w * yy + w - 1;
                if (b->label[j]) join(b->label, i, (uint32_t)j);
            }
        }
    /* Components numbered by their first pixel (row-major): a root is its set's first pixel. */
    size_t k = 0;
    for (size_t q = 0; q < n; ++q) {
        const uint32_t i = pixels[q];
        if (find_root(b->label, i) == i) b->root_rank[i] = (uint32_t)k++;
    }
    for (size_t q = 0; q < n; ++q) component[q] = b->root_rank[find_root(b->label, pixels[q])];
    for (size_t q = 0; q < n; ++q) b->label[pixels[q]] = 0;
    *count = n;
    *components = k;
    return VEM_OK;
}

vem_result vem_blocks_exclude(vem_blocks *b, const float *rgb, const uint32_t *pixels, size_t count,
                              double *sums)
{
    if (!b || !rgb || !sums || (count && !pixels) || !b->reduced) return VEM_ERR_ARGUMENT;
    const size_t w = b->w, f = b->f, bw = b->bw, n = w * b->h;
    for (size_t q = 0; q < count; ++q)
        if (pixels[q] >= n) return VEM_ERR_ARGUMENT;
    for (size_t q = 0; q < count; ++q) b->mark[pixels[q]] = 1;
    /* Each block holding a marked pixel once: its sums again from the map, without them. */
    double scratch_max, scratch_tot = 0.0;
    for (size_t q = 0; q < count; ++q) {
        const size_t y = pixels[q] / w, x = pixels[q] % w, bx = x / f, by = y / f;
        if (b->visit[bw * by + bx]) continue;
        b->visit[bw * by + bx] = 1;
        const size_t y0 = by * f, y1 = y0 + f < b->h ? y0 + f : b->h;
        reduce_rows(b, rgb, y0, y1, bx, bx + 1, b->mark, sums + 6 * (bw * by + bx), &scratch_max,
                    &scratch_tot);
    }
    for (size_t q = 0; q < count; ++q) {
        const size_t y = pixels[q] / w, x = pixels[q] % w;
        b->visit[bw * (y / f) + x / f] = 0;
    }
    for (size_t q = 0; q < count; ++q) b->mark[pixels[q]] = 0;
    return VEM_OK;
}
