/* Lights from points: the paper's equal-power estimator and the cell estimator (exact RGB power
 * and energy centroid of the pixels nearest to each light, refined by power-weighted Lloyd
 * steps on the sphere). Mirrors vem_lights/core/sampling/estimators_reference.py. */
#include "vem_sampler_internal.h"

#include <math.h>
#include <string.h>

#define TILE 8u

static void pixel_direction(const vem_sampler *s, uint32_t j, uint32_t i, double *d)
{
    d[0] = s->row_sin[j] * s->col_cos[i];
    d[1] = s->row_sin[j] * s->col_sin[i];
    d[2] = s->row_cos[j];
}

/* Equal luminous power total/N, colour of the pixel landed in, solid angle 1/(N p(ω)). */
static void lights_paper(vem_sampler *s, const float *rgb, const double *points, size_t n,
                         double *dirs, double *rgb_out, double *solid)
{
    const double share = s->lum_total / (double)n;
    vem_sampler_warp_many(s, points, n, dirs, s->lpix, s->lpdf);
    for (size_t k = 0; k < n; ++k) {
        const uint32_t pix = s->lpix[k];
        const double p = s->lpdf[k];
        const float *px = rgb + 3 * (size_t)pix;
        const double lum = VEM_LUM_R * px[0] + VEM_LUM_G * px[1] + VEM_LUM_B * px[2];
        for (int c = 0; c < 3; ++c)
            rgb_out[3 * k + c] = s->uniform ? 0.0 : (lum > 0.0 ? share * px[c] / lum : share);
        if (s->uniform) solid[k] = s->full / (double)n;
        else solid[k] = p > 0.0 ? 1.0 / ((double)n * p) : 0.0;
    }
}

/* Label every pixel with its nearest light (largest dot, lowest index on ties). Tiles of
 * TILE × TILE pixels keep only the lights that can be nearest to some pixel of the tile: with
 * the tile inside a cap of radius ρ around its centre c, a light farther than
 * min_k ∠(c, L_k) + 2ρ from c is never the nearest. */
static void assign(vem_sampler *s, const double *dirs, uint32_t n)
{
    const uint32_t w = s->w, h = s->h;
    const double span = s->layout == VEM_MAP_POLAR_HEMI ? 0.5 * VEM_PI : VEM_PI;
    for (uint32_t r0 = 0; r0 < h; r0 += TILE) {
        const uint32_t r1 = r0 + TILE < h ? r0 + TILE : h;
        const double tc = span * 0.5 * (double)(r0 + r1) / (double)h;
        const double dth = span * (double)(r1 - r0) / (double)h;
        for (uint32_t c0 = 0; c0 < w; c0 += TILE) {
            const uint32_t c1 = c0 + TILE < w ? c0 + TILE : w;
            const double phc = 2.0 * VEM_PI * (0.5 - 0.5 * (double)(c0 + c1) / (double)w);
            double dph = 2.0 * VEM_PI * (double)(c1 - c0) / (double)w;
            if (dph > VEM_PI) dph = 2.0 * VEM_PI;   /* wide tile: the parallel bound still holds */
            const double cen[3] = {sin(tc) * cos(phc), sin(tc) * sin(phc), cos(tc)};
            /* Meridian leg Δθ/2 plus the parallel leg sin θc · Δφ/2 bound every pixel's angle. */
            const double rho = 0.5 * dth + sin(tc) * 0.5 * dph + 1e-9;
            double best = -2.0;
            for (uint32_t k = 0; k < n; ++k) {
                const double dt = cen[0] * dirs[3 * k] + cen[1] * dirs[3 * k + 1] + cen[2] * dirs[3 * k + 2];
                if (dt > best) best = dt;
            }
            const double dmin = acos(best > 1.0 ? 1.0 : (best < -1.0 ? -1.0 : best));
            const double lim = dmin + 2.0 * rho;
            const double cos_lim = lim >= VEM_PI ? -2.0 : cos(lim) - 1e-12;
            uint32_t m = 0;
            for (uint32_t k = 0; k < n; ++k) {
                const double dt = cen[0] * dirs[3 * k] + cen[1] * dirs[3 * k + 1] + cen[2] * dirs[3 * k + 2];
                if (dt >= cos_lim) s->cand[m++] = k;
            }
            for (uint32_t j = r0; j < r1; ++j)
                for (uint32_t i = c0; i < c1; ++i) {
                    double d[3];
                    pixel_direction(s, j, i, d);
                    uint32_t arg = s->cand[0];
                    double bd = -3.0;
                    for (uint32_t q = 0; q < m; ++q) {
                        const uint32_t k = s->cand[q];
                        const double dt = d[0] * dirs[3 * k] + d[1] * dirs[3 * k + 1] + d[2] * dirs[3 * k + 2];
                        if (dt > bd) { bd = dt; arg = k; }
                    }
                    s->labels[(size_t)j * w + i] = arg;
                }
        }
    }
}

/* Per light: Σ P (luminous W/m²), Σ rgb Ω (3), Σ P d (3), Σ Ω, in s->acc (8 per light). */
static void accumulate(vem_sampler *s, const float *rgb, uint32_t n)
{
    const uint32_t w = s->w, h = s->h;
    memset(s->acc, 0, sizeof(double) * 8 * n);
    for (uint32_t j = 0; j < h; ++j) {
        const double om = s->row_omega[j];
        for (uint32_t i = 0; i < w; ++i) {
            const size_t p = (size_t)j * w + i;
            const float *px = rgb + 3 * p;
            double *a = s->acc + 8 * (size_t)s->labels[p];
            const double r = px[0] * om, g = px[1] * om, b = px[2] * om;
            const double lum = VEM_LUM_R * r + VEM_LUM_G * g + VEM_LUM_B * b;
            double d[3];
            pixel_direction(s, j, i, d);
            a[0] += lum;
            a[1] += r; a[2] += g; a[3] += b;
            a[4] += lum * d[0]; a[5] += lum * d[1]; a[6] += lum * d[2];
            a[7] += om;
        }
    }
}

/* Each light to its cell's energy centroid (kept when the cell carries no light). */
static void move_to_centroids(const vem_sampler *s, double *dirs, uint32_t n)
{
    for (uint32_t k = 0; k < n; ++k) {
        const double *a = s->acc + 8 * (size_t)k;
        const double len = sqrt(a[4] * a[4] + a[5] * a[5] + a[6] * a[6]);
        if (len > 0.0)
            for (int c = 0; c < 3; ++c) dirs[3 * k + c] = a[4 + c] / len;
    }
}

static void lights_cell(vem_sampler *s, const float *rgb, const double *points, uint32_t n,
                        uint32_t iterations, double *dirs, double *rgb_out, double *solid)
{
    for (uint32_t k = 0; k < n; ++k)
        vem_sampler_warp_one(s, points[2 * k], points[2 * k + 1], dirs + 3 * k, NULL, NULL);
    for (uint32_t it = 0; it <= iterations; ++it) {
        assign(s, dirs, n);
        accumulate(s, rgb, n);
        move_to_centroids(s, dirs, n);
    }
    for (uint32_t k = 0; k < n; ++k) {
        const double *a = s->acc + 8 * (size_t)k;
        for (int c = 0; c < 3; ++c) rgb_out[3 * k + c] = s->uniform ? 0.0 : a[1 + c];
        solid[k] = a[7];
    }
}

vem_result vem_sampler_lights(vem_sampler *s, const float *rgb, vem_estimator estimator,
                              const double *points, size_t n, size_t iterations,
                              double *dirs, double *rgb_out, double *solid, int *black)
{
    if (black) *black = 0;
    if (!s || !s->built || !rgb) return VEM_ERR_ARGUMENT;
    if (n == 0 || n > s->max_n) return VEM_ERR_ARGUMENT;
    if (!points || !dirs || !rgb_out || !solid) return VEM_ERR_ARGUMENT;
    if (estimator != VEM_ESTIMATOR_PAPER && estimator != VEM_ESTIMATOR_CELL) return VEM_ERR_ARGUMENT;
    if (iterations > VEM_SAMPLER_MAX_ITERATIONS) return VEM_ERR_ARGUMENT;
    for (size_t k = 0; k < 2 * n; ++k)
        if (isnan(points[k])) return VEM_ERR_NONFINITE;
    if (estimator == VEM_ESTIMATOR_PAPER) lights_paper(s, rgb, points, n, dirs, rgb_out, solid);
    else lights_cell(s, rgb, points, (uint32_t)n, (uint32_t)iterations, dirs, rgb_out, solid);
    if (black) *black = s->uniform;
    return VEM_OK;
}
