/* Sampler context: allocation and the per-frame CDF tables of both warps. */
#include "vem_sampler_internal.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

vem_result vem_sampler_alloc(const vem_sampler_options *options, vem_sampler **out)
{
    if (!out) return VEM_ERR_ARGUMENT;
    *out = NULL;
    if (!options || options->struct_size != sizeof *options) return VEM_ERR_ARGUMENT;
    const size_t max_width = options->max_width, max_height = options->max_height,
                 max_lights = options->max_lights;
    if (max_width == 0 || max_height == 0 || max_width > VEM_MAX_MAP_SIDE || max_height > VEM_MAX_MAP_SIDE)
        return VEM_ERR_SHAPE;
    if (max_lights == 0 || max_lights > VEM_SAMPLER_MAX_LIGHTS) return VEM_ERR_ARGUMENT;
    vem_sampler *s = calloc(1, sizeof *s);
    if (!s) return VEM_ERR_NOMEM;
    const size_t w = max_width, h = max_height, n = max_lights;
    s->simd = vem_simd_best();
    s->max_w = (uint32_t)max_width; s->max_h = (uint32_t)max_height; s->max_n = (uint32_t)max_lights;   /* checked above */
    /* VEM_BLOCK floats past the end: the AVX2 warp reads whole blocks (vem_sampler_warp_avx2.c). */
    s->wpx = calloc(h * w + VEM_BLOCK, sizeof(float));
    s->bcum = malloc(sizeof(double) * h * ((w + VEM_BLOCK - 1) / VEM_BLOCK + 1));
    s->marg = malloc(sizeof(double) * (h + 1));
    s->ring_edges = malloc(sizeof(double) * (h + 1));
    s->knots = malloc(sizeof(double) * (2 * h + 1));
    s->knot_a = malloc(sizeof(double) * (2 * h + 1));
    s->knot_z = malloc(sizeof(double) * (2 * h + 1));
    s->knot_guide = malloc(sizeof(uint32_t) * (4 * h + 1));
    s->row_cos = malloc(sizeof(double) * h);
    s->row_sin = malloc(sizeof(double) * h);
    s->row_omega = malloc(sizeof(double) * h);
    s->col_cos = malloc(sizeof(double) * w);
    s->col_sin = malloc(sizeof(double) * w);
    s->edge_z = malloc(sizeof(double) * (h + 1));
    s->labels = malloc(sizeof(uint32_t) * w * h);
    s->acc = malloc(sizeof(double) * 8 * n);
    s->cand = malloc(sizeof(uint32_t) * n);
    s->lpix = malloc(sizeof(uint32_t) * n);
    s->lpdf = malloc(sizeof(double) * n);
    if (!s->wpx || !s->bcum || !s->marg || !s->ring_edges || !s->knots || !s->knot_a || !s->knot_z || !s->knot_guide ||
        !s->row_cos || !s->row_sin || !s->row_omega || !s->col_cos || !s->col_sin || !s->edge_z ||
        !s->labels || !s->acc || !s->cand || !s->lpix || !s->lpdf) {
        vem_sampler_free(s);
        return VEM_ERR_NOMEM;
    }
    *out = s;
    return VEM_OK;
}

vem_simd vem_sampler_set_simd(vem_sampler *s, vem_simd simd)
{
    if (!s) return VEM_SIMD_GENERIC;
    s->simd = vem_simd_clamp(simd);
    return s->simd;
}

void vem_sampler_free(vem_sampler *s)
{
    if (!s) return;
    free(s->wpx); free(s->bcum); free(s->marg); free(s->ring_edges); free(s->knots); free(s->knot_a); free(s->knot_guide);
    free(s->knot_z); free(s->row_cos); free(s->row_sin); free(s->row_omega); free(s->col_cos);
    free(s->col_sin); free(s->edge_z); free(s->labels); free(s->acc); free(s->cand); free(s->lpix); free(s->lpdf);
    free(s);
}

/* Geometry of the grid: ring edges in disk area, pixel-centre trig, pixel solid angles.
 * Depends only on the shape and layout, so it is rebuilt only when they change. */
static void build_geometry(vem_sampler *s)
{
    const uint32_t w = s->w, h = s->h;
    if (s->geo_valid && s->geo_w == w && s->geo_h == h && s->geo_layout == s->layout) return;
    const double span = s->layout == VEM_MAP_POLAR_HEMI ? 0.5 * VEM_PI : VEM_PI;
    for (uint32_t j = 0; j <= h; ++j) {
        const double sh = sin(0.5 * span * (double)j / (double)h);
        s->ring_edges[j] = s->area_scale * 2.0 * sh * sh;   /* 1 − cos θ = 2 sin²(θ/2) */
        s->edge_z[j] = cos(span * (double)j / (double)h);
    }
    for (uint32_t j = 0; j < h; ++j) {
        const double t = ((double)j + 0.5) / (double)h * span;
        s->row_cos[j] = cos(t);
        s->row_sin[j] = sin(t);
        s->row_omega[j] = vem_pixel_solid_angle(s->layout, w, h, j);
    }
    for (uint32_t i = 0; i < w; ++i) {
        const double phi = 2.0 * VEM_PI * (0.5 - ((double)i + 0.5) / (double)w);
        s->col_cos[i] = cos(phi);
        s->col_sin[i] = sin(phi);
    }
    s->geo_w = w; s->geo_h = h; s->geo_layout = s->layout; s->geo_valid = 1;
}

/* Bits of a float that is NaN, ±Inf or negative (−0 included) are ≥ 0x7f800000. */
#define VEM_BAD_BITS 0x7f800000u

/* Row j holds a bad channel: zero it (and count) or report the first one. */
static vem_result fix_row(float *row, uint32_t w, uint32_t j, vem_sanitize mode,
                          size_t *n_changed, size_t *bad_index)
{
    for (uint32_t i = 0; i < w; ++i) {
        for (int ch = 0; ch < 3; ++ch) {
            float *p = row + 3 * (size_t)i + ch;
            if (isfinite(*p) && *p >= 0.0f) continue;   /* −0 passes */
            if (mode == VEM_SANITIZE_NONE) {
                if (bad_index) *bad_index = (size_t)j * w + i;
                return isfinite(*p) ? VEM_ERR_NEGATIVE : VEM_ERR_NONFINITE;
            }
            *p = 0.0f;
            ++*n_changed;
        }
    }
    return VEM_OK;
}

/* Validate pixels, fill each row's pixel weights (luminance × k_j, k_j = Ω_j / Δa_j for HDS,
 * Ω_j for the standard inversion) and their block cumulative sums; returns the map's luminous
 * irradiance Σ luminance × Ω (W/m²) through *lum_total. */
VEM_KERNEL_BODY vem_result fill_rows_body(vem_sampler *s, float *rgb, vem_sanitize mode, const int hds,
                                          size_t *changed, size_t *bad_index, double *lum_total)
{
    const uint32_t w = s->w, h = s->h, nb = s->nb;
    size_t n_changed = 0;
    double total = 0.0;
    for (uint32_t j = 0; j < h; ++j) {
        float *row = rgb + (size_t)j * w * 3;
        const double da = s->ring_edges[j + 1] - s->ring_edges[j];
        const double k = hds ? s->row_omega[j] / da : s->row_omega[j];
        const float kr = (float)(VEM_LUM_R * k), kg = (float)(VEM_LUM_G * k), kb = (float)(VEM_LUM_B * k);
        float *wp = s->wpx + (size_t)j * w;
        /* One vectorisable pass: weights, and the largest bit pattern to catch bad channels. */
        uint32_t worst = 0;
        for (uint32_t i = 0; i < w; ++i) {
            const float *p = row + 3 * (size_t)i;
            uint32_t b0, b1, b2;
            memcpy(&b0, p, 4); memcpy(&b1, p + 1, 4); memcpy(&b2, p + 2, 4);
            const uint32_t m = b0 > b1 ? b0 : b1;
            worst = worst > m ? worst : m;
            worst = worst > b2 ? worst : b2;
            wp[i] = kr * p[0] + kg * p[1] + kb * p[2];
        }
        if (worst >= VEM_BAD_BITS) {
            vem_result r = fix_row(row, w, j, mode, &n_changed, bad_index);
            if (r != VEM_OK) return r;
            for (uint32_t i = 0; i < w; ++i) {
                const float *p = row + 3 * (size_t)i;
                wp[i] = kr * p[0] + kg * p[1] + kb * p[2];
            }
        }
        /* Block sums are independent of each other; only the short chain over blocks is serial,
         * and it runs in a register (through bc[b] it would wait on a store each block). */
        double *bc = s->bcum + (size_t)j * (nb + 1);
        double run = 0.0;
        bc[0] = 0.0;
        uint32_t b = 0;
#if VEM_HAVE_AVX2
        if (s->simd == VEM_SIMD_AVX2) b = vem_block_sums_avx2(wp, w / VEM_BLOCK, bc, &run);
#endif
        for (; b < nb; ++b) {
            const uint32_t i0 = b * VEM_BLOCK;
            double sum;
            if (i0 + VEM_BLOCK <= w) {
                const float *q = wp + i0;
                sum = (((double)q[0] + q[1]) + ((double)q[2] + q[3])) + (((double)q[4] + q[5]) + ((double)q[6] + q[7]));
            } else {
                sum = 0.0;
                for (uint32_t i = i0; i < w; ++i) sum += (double)wp[i];
            }
            run += sum;
            bc[b + 1] = run;
        }
        /* Σ luminance × Ω of the row (k = Ω / Δa or Ω): the float weights summed in double,
         * so the total carries only their rounding (≈ 1e-8 relative, far below capture noise). */
        total += hds ? bc[nb] * da : bc[nb];
    }
    if (changed) *changed = n_changed;
    *lum_total = total;
    return VEM_OK;
}

/* fill_rows built twice, picked by s->simd: the weights' pass vectorises eight pixels a step in
 * AVX2 registers; lane by lane the same operations (no FMA enabled), so the same bits. */
static vem_result fill_rows_generic(vem_sampler *s, float *rgb, vem_sanitize mode, const int hds,
                                    size_t *changed, size_t *bad_index, double *lum_total)
{
    return fill_rows_body(s, rgb, mode, hds, changed, bad_index, lum_total);
}

#if VEM_HAVE_AVX2
VEM_TARGET_AVX2
static vem_result fill_rows_avx2(vem_sampler *s, float *rgb, vem_sanitize mode, const int hds,
                                 size_t *changed, size_t *bad_index, double *lum_total)
{
    return fill_rows_body(s, rgb, mode, hds, changed, bad_index, lum_total);
}
#endif

static vem_result fill_rows(vem_sampler *s, float *rgb, vem_sanitize mode, const int hds,
                            size_t *changed, size_t *bad_index, double *lum_total)
{
#if VEM_HAVE_AVX2
    if (s->simd == VEM_SIMD_AVX2) return fill_rows_avx2(s, rgb, mode, hds, changed, bad_index, lum_total);
#endif
    return fill_rows_generic(s, rgb, mode, hds, changed, bad_index, lum_total);
}

/* HDS marginal: knots at ring edges and centres, the density linear in between. */
static void build_hds_marginal(vem_sampler *s)
{
    const uint32_t h = s->h;
    for (uint32_t j = 0; j < h; ++j) {
        s->knot_a[2 * j] = s->ring_edges[j];
        s->knot_a[2 * j + 1] = 0.5 * (s->ring_edges[j] + s->ring_edges[j + 1]);
        s->knot_z[2 * j + 1] = vem_row_total(s, j);
    }
    s->knot_a[2 * h] = s->ring_edges[h];
    for (uint32_t j = 1; j < h; ++j)
        s->knot_z[2 * j] = 0.5 * (s->knot_z[2 * j - 1] + s->knot_z[2 * j + 1]);
    s->knot_z[0] = s->knot_z[1];
    s->knot_z[2 * h] = s->knot_z[2 * h - 1];
    s->knots[0] = 0.0;
    for (uint32_t k = 0; k < 2 * h; ++k)
        s->knots[k + 1] = s->knots[k] + 0.5 * (s->knot_z[k] + s->knot_z[k + 1]) * (s->knot_a[k + 1] - s->knot_a[k]);
    s->table_total = s->knots[2 * h];
    /* The radial search's answer at each bucket edge (a merge of the two sorted sequences): a
     * target in bucket b lies between edges b and b + 1, so its knot between their answers. */
    uint32_t m = 1;
    while (m < 2 * h) m *= 2;
    s->guide_m = m;
    const double inv_m = 1.0 / (double)m;   /* exact: m is a power of two */
    uint32_t k = 0;
    for (uint32_t b = 0; b <= m; ++b) {
        const double edge = s->table_total * ((double)b * inv_m);
        while (k + 1 < 2 * h && s->knots[k + 1] <= edge) ++k;
        s->knot_guide[b] = k;
    }
}

/* Standard marginal over rows; a black map falls back to rows weighted by solid angle. */
static void build_standard_marginal(vem_sampler *s)
{
    const uint32_t w = s->w, h = s->h;
    s->marg[0] = 0.0;
    for (uint32_t j = 0; j < h; ++j) {
        const double row = s->uniform ? s->row_omega[j] * w : vem_row_total(s, j);
        s->marg[j + 1] = s->marg[j] + row;
    }
    s->table_total = s->marg[h];
}

vem_result vem_sampler_build(vem_sampler *s, float *rgb, size_t width, size_t height,
                             vem_map_layout layout, vem_warp warp, vem_sanitize mode,
                             double *total, size_t *changed, size_t *bad_index)
{
    if (total) *total = 0.0;
    if (changed) *changed = 0;
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (!s) return VEM_ERR_ARGUMENT;
    s->built = 0;
    if (!rgb) return VEM_ERR_ARGUMENT;
    if (layout != VEM_MAP_LATLONG && layout != VEM_MAP_POLAR_HEMI) return VEM_ERR_ARGUMENT;
    if (warp != VEM_WARP_HDS && warp != VEM_WARP_STANDARD) return VEM_ERR_ARGUMENT;
    if (mode != VEM_SANITIZE_NONE && mode != VEM_SANITIZE_ZERO) return VEM_ERR_ARGUMENT;
    if (width == 0 || height == 0 || width > s->max_w || height > s->max_h) return VEM_ERR_SHAPE;
    s->w = (uint32_t)width; s->h = (uint32_t)height; s->layout = layout; s->warp = warp;   /* ≤ the maxima */
    s->nb = (s->w + VEM_BLOCK - 1) / VEM_BLOCK;
    s->inv_w = 1.0 / (double)width;
    s->area_scale = layout == VEM_MAP_POLAR_HEMI ? 1.0 : 0.5;
    s->full = layout == VEM_MAP_POLAR_HEMI ? 2.0 * VEM_PI : 4.0 * VEM_PI;
    build_geometry(s);
    double lum_total = 0.0;
    vem_result r = fill_rows(s, rgb, mode, warp == VEM_WARP_HDS, changed, bad_index, &lum_total);
    if (r != VEM_OK) return r;
    s->lum_total = lum_total;
    s->uniform = !(lum_total > 0.0);
    if (warp == VEM_WARP_HDS) build_hds_marginal(s);
    else build_standard_marginal(s);
    if (!(s->table_total > 0.0) || !isfinite(s->table_total)) s->uniform = 1;
    if (!isfinite(lum_total)) return VEM_ERR_NONFINITE;   /* float sums overflowed */
    if (total) *total = lum_total;
    s->built = 1;
    return VEM_OK;
}
