/* Standalone C tests of the sampler context (run plain and under ASan + UBSan). */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"

static uint64_t rng_state = 0x2545F4914F6CDD1Dull;
static double rnd(void)
{
    rng_state ^= rng_state << 13; rng_state ^= rng_state >> 7; rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

/* A peaky random map: radiance rnd^8 · 100, with one bright "sun" pixel. */
static float *random_map(uint32_t w, uint32_t h)
{
    float *m = malloc(sizeof(float) * w * h * 3);
    for (size_t i = 0; i < (size_t)w * h * 3; ++i) m[i] = (float)(pow(rnd(), 8.0) * 100.0);
    size_t sun = (size_t)(h / 3) * w + w / 5;
    m[3 * sun] = m[3 * sun + 1] = m[3 * sun + 2] = 1e6f;
    return m;
}

static void test_alloc_and_arguments(void)
{
    vem_sampler *s = (vem_sampler *)1;
    CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), 0, 4, 4}, &s) == VEM_ERR_SHAPE && s == NULL);
    CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), 4, 4, 0}, &s) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), 4, 4, 4}, NULL) == VEM_ERR_ARGUMENT);
    vem_sampler_free(NULL);
    CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), 16, 8, 8}, &s) == VEM_OK && s != NULL);
    double pts[4] = {0.5, 0.5, 0.1, 0.9}, dirs[6], back[4], rgbo[6], sol[2];
    float m[32 * 8 * 3];
    for (int i = 0; i < 32 * 8 * 3; ++i) m[i] = 1.0f;
    /* No frame yet. */
    CHECK(vem_sampler_warp(s, pts, 2, dirs, NULL, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_invert(s, dirs, 2, back, NULL) == VEM_ERR_ARGUMENT);
    /* Larger than the context, bad enums. */
    CHECK(vem_sampler_build(s, m, 32, 8, VEM_MAP_LATLONG, VEM_WARP_HDS, VEM_SANITIZE_NONE, NULL, NULL, NULL) == VEM_ERR_SHAPE);
    CHECK(vem_sampler_build(s, m, 16, 8, (vem_map_layout)5, VEM_WARP_HDS, VEM_SANITIZE_NONE, NULL, NULL, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_build(s, m, 16, 8, VEM_MAP_LATLONG, (vem_warp)9, VEM_SANITIZE_NONE, NULL, NULL, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_build(NULL, m, 16, 8, VEM_MAP_LATLONG, VEM_WARP_HDS, VEM_SANITIZE_NONE, NULL, NULL, NULL) == VEM_ERR_ARGUMENT);
    double total = 0;
    CHECK(vem_sampler_build(s, m, 16, 8, VEM_MAP_LATLONG, VEM_WARP_HDS, VEM_SANITIZE_NONE, &total, NULL, NULL) == VEM_OK);
    /* Pixel weights are float (the total carries their rounding, ~1e-7 relative). */
    CHECK(fabs(total / (4.0 * 3.14159265358979323846) - 1.0) < 1e-6);
    pts[1] = NAN;
    CHECK(vem_sampler_warp(s, pts, 2, dirs, NULL, NULL) == VEM_ERR_NONFINITE);
    CHECK(vem_sampler_lights(s, m, VEM_ESTIMATOR_CELL, pts, 2, 1, dirs, rgbo, sol, NULL) == VEM_ERR_NONFINITE);
    pts[1] = 0.5;
    double zero[3] = {0, 0, 0}, inf[3] = {INFINITY, 0, 0};
    CHECK(vem_sampler_invert(s, zero, 1, back, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_invert(s, inf, 1, back, NULL) == VEM_ERR_NONFINITE);
    CHECK(vem_sampler_lights(s, m, VEM_ESTIMATOR_CELL, pts, 0, 1, dirs, rgbo, sol, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_lights(s, m, VEM_ESTIMATOR_CELL, pts, 9, 1, dirs, rgbo, sol, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_lights(s, m, (vem_estimator)4, pts, 2, 1, dirs, rgbo, sol, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_sampler_lights(s, m, VEM_ESTIMATOR_CELL, pts, 2, VEM_SAMPLER_MAX_ITERATIONS + 1, dirs, rgbo, sol, NULL) == VEM_ERR_ARGUMENT);
    /* Bad pixels: error with the first bad pixel, or zeroed and counted; a failed build drops the frame. */
    uint64_t bad = 0, changed = 0;
    m[3 * 21 + 1] = -2.0f;
    CHECK(vem_sampler_build(s, m, 16, 8, VEM_MAP_LATLONG, VEM_WARP_HDS, VEM_SANITIZE_NONE, NULL, NULL, &bad) == VEM_ERR_NEGATIVE && bad == 21);
    CHECK(vem_sampler_warp(s, pts, 2, dirs, NULL, NULL) == VEM_ERR_ARGUMENT);
    m[3 * 5 + 2] = NAN;
    CHECK(vem_sampler_build(s, m, 16, 8, VEM_MAP_LATLONG, VEM_WARP_STANDARD, VEM_SANITIZE_NONE, NULL, NULL, &bad) == VEM_ERR_NONFINITE && bad == 5);
    CHECK(vem_sampler_build(s, m, 16, 8, VEM_MAP_LATLONG, VEM_WARP_STANDARD, VEM_SANITIZE_ZERO, NULL, &changed, NULL) == VEM_OK && changed == 2);
    CHECK(m[3 * 5 + 2] == 0.0f && m[3 * 21 + 1] == 0.0f);
    vem_sampler_free(s);
}

/* Square → direction → square, unit directions, for both warps and layouts on a peaky map. */
static void test_round_trip(void)
{
    const uint32_t w = 64, h = 32;
    float *m = random_map(w, h);
    vem_sampler *s = NULL;
    CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), w, h, 16}, &s) == VEM_OK);
    enum { N = 2000 };
    double *pts = malloc(sizeof(double) * 2 * N), *dirs = malloc(sizeof(double) * 3 * N);
    double *back = malloc(sizeof(double) * 2 * N);
    uint32_t *pix = malloc(sizeof(uint32_t) * N);
    for (int k = 0; k < 2 * N; ++k) pts[k] = rnd();
    for (int layout = 0; layout < 2; ++layout)
        for (int warp = 0; warp < 2; ++warp) {
            CHECK(vem_sampler_build(s, m, w, h, (vem_map_layout)layout, (vem_warp)warp, VEM_SANITIZE_NONE, NULL, NULL, NULL) == VEM_OK);
            CHECK(vem_sampler_warp(s, pts, N, dirs, pix, NULL) == VEM_OK);
            CHECK(vem_sampler_invert(s, dirs, N, back, NULL) == VEM_OK);
            double worst = 0.0, len_err = 0.0;
            uint32_t max_pix = 0;
            for (int k = 0; k < N; ++k) {
                for (int c = 0; c < 2; ++c) worst = fmax(worst, fabs(back[2 * k + c] - pts[2 * k + c]));
                const double *d = dirs + 3 * k;
                len_err = fmax(len_err, fabs(sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - 1.0));
                if (pix[k] > max_pix) max_pix = pix[k];
                if (layout == VEM_MAP_POLAR_HEMI) CHECK(d[2] >= -1e-12);
            }
            CHECK(worst < 1e-9);
            CHECK(len_err < 1e-12);
            CHECK(max_pix < w * h);
        }
    free(pts); free(dirs); free(back); free(pix); free(m);
    vem_sampler_free(s);
}

/* Largest direction change (rad) per step along 16 lines across the square (even lines run
 * along y, across the rows; odd ones along x), and the worst ratio of output to input motion. */
static double walk_lines(const vem_sampler *s, double step, double *ratio)
{
    double jump = 0.0;
    *ratio = 0.0;
    for (int line = 0; line < 16; ++line) {
        const double fixed = (line + 0.37) / 16.0;
        double prev[3] = {0, 0, 0};
        for (int k = 0; k <= (int)(1.0 / step + 0.5); ++k) {
            double p[2] = {fixed, k * step}, d[3];
            if (line & 1) { p[0] = k * step; p[1] = fixed; }
            CHECK(vem_sampler_warp(s, p, 1, d, NULL, NULL) == VEM_OK);
            if (k) {
                const double mv = sqrt((d[0] - prev[0]) * (d[0] - prev[0]) + (d[1] - prev[1]) * (d[1] - prev[1]) +
                                       (d[2] - prev[2]) * (d[2] - prev[2]));
                jump = fmax(jump, mv);
                *ratio = fmax(*ratio, mv / step);
            }
            prev[0] = d[0]; prev[1] = d[1]; prev[2] = d[2];
        }
    }
    return jump;
}

/* HDS is continuous: its largest step shrinks at least like √step (Hölder-½ at the nadir,
 * where the lat-long disk's rim collapses; Lipschitz elsewhere). The standard inversion jumps
 * at row boundaries: its largest step does not shrink. Map: 0.1 + rnd² (density bounded below). */
static void test_continuity(void)
{
    const uint32_t w = 64, h = 32;
    float *m = malloc(sizeof(float) * w * h * 3);
    for (size_t i = 0; i < (size_t)w * h * 3; ++i) { double r = rnd(); m[i] = (float)(0.1 + r * r); }
    vem_sampler *s = NULL;
    CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), w, h, 1}, &s) == VEM_OK);
    for (int warp = 0; warp < 2; ++warp) {
        CHECK(vem_sampler_build(s, m, w, h, VEM_MAP_LATLONG, (vem_warp)warp, VEM_SANITIZE_NONE, NULL, NULL, NULL) == VEM_OK);
        double r_coarse, r_fine;
        const double coarse = walk_lines(s, 2e-4, &r_coarse), fine = walk_lines(s, 2e-5, &r_fine);
        printf("%s: largest step %.3g rad at step 2e-4, %.3g rad at 2e-5; worst output/input motion %.3g\n",
               warp == VEM_WARP_HDS ? "hds" : "standard", coarse, fine, r_fine);
        if (warp == VEM_WARP_HDS) CHECK(fine < coarse / sqrt(10.0) * 1.05);
        else CHECK(fine > 0.5 * coarse && fine > 0.3);
    }
    free(m);
    vem_sampler_free(s);
}

/* Cells partition the map: Σ rgb = Σ radiance·Ω exactly, Σ solid angle = 4π; black frames. */
static void test_lights(void)
{
    const uint32_t w = 48, h = 24;
    float *m = random_map(w, h);
    vem_sampler *s = NULL;
    CHECK(vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), w, h, 32}, &s) == VEM_OK);
    double pts[64], dirs[96], rgb[96], sol[32];
    for (int k = 0; k < 64; ++k) pts[k] = rnd();
    double exact[3] = {0, 0, 0};
    for (uint32_t j = 0; j < h; ++j)
        for (uint32_t i = 0; i < w; ++i)
            for (int c = 0; c < 3; ++c)
                exact[c] += m[3 * ((size_t)j * w + i) + c] * vem_pixel_solid_angle(VEM_MAP_LATLONG, w, h, j);
    for (int warp = 0; warp < 2; ++warp) {
        double total = 0;
        CHECK(vem_sampler_build(s, m, w, h, VEM_MAP_LATLONG, (vem_warp)warp, VEM_SANITIZE_NONE, &total, NULL, NULL) == VEM_OK);
        int black = 7;
        CHECK(vem_sampler_lights(s, m, VEM_ESTIMATOR_CELL, pts, 32, 3, dirs, rgb, sol, &black) == VEM_OK);
        CHECK(black == 0);
        double sum[3] = {0, 0, 0}, om = 0;
        for (int k = 0; k < 32; ++k) {
            for (int c = 0; c < 3; ++c) sum[c] += rgb[3 * k + c];
            om += sol[k];
            CHECK(fabs(sqrt(dirs[3 * k] * dirs[3 * k] + dirs[3 * k + 1] * dirs[3 * k + 1] + dirs[3 * k + 2] * dirs[3 * k + 2]) - 1) < 1e-12);
        }
        for (int c = 0; c < 3; ++c) CHECK(fabs(sum[c] / exact[c] - 1.0) < 1e-12);
        CHECK(fabs(om - 4.0 * 3.14159265358979323846) < 1e-9);
        CHECK(vem_sampler_lights(s, m, VEM_ESTIMATOR_PAPER, pts, 32, 0, dirs, rgb, sol, &black) == VEM_OK);
        double lum = 0;
        for (int k = 0; k < 32; ++k) lum += 0.2126 * rgb[3 * k] + 0.7152 * rgb[3 * k + 1] + 0.0722 * rgb[3 * k + 2];
        CHECK(fabs(lum / total - 1.0) < 1e-12);
    }
    for (size_t i = 0; i < (size_t)w * h * 3; ++i) m[i] = 0.0f;
    for (int est = 0; est < 2; ++est) {
        int black = 0;
        CHECK(vem_sampler_build(s, m, w, h, VEM_MAP_POLAR_HEMI, VEM_WARP_HDS, VEM_SANITIZE_NONE, NULL, NULL, NULL) == VEM_OK);
        CHECK(vem_sampler_lights(s, m, (vem_estimator)est, pts, 32, 2, dirs, rgb, sol, &black) == VEM_OK);
        CHECK(black == 1);
        int finite = 1, zero = 1;
        for (int k = 0; k < 96; ++k) { finite &= isfinite(rgb[k]) && isfinite(dirs[k]); zero &= rgb[k] == 0.0; }
        CHECK(finite && zero);
    }
    free(m);
    vem_sampler_free(s);
}

int main(void)
{
    test_alloc_and_arguments();
    test_round_trip();
    test_continuity();
    test_lights();
    return check_summary("test_sampler");
}
