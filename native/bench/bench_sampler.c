/* Timing of the sampler in C alone (thread CPU time, so a loaded machine disturbs it less):
 * CDF build and warp for a 360×90 hemisphere and a 1024×512 lat-long map of random HDR-like
 * pixels. Prints one JSON object. Built and run by benchmarks/bench_sampling.py. */
#define _POSIX_C_SOURCE 199309L
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double radical_inverse(unsigned base, unsigned i)
{
    double f = 1.0, r = 0.0;
    while (i) { f /= base; r += f * (double)(i % base); i /= base; }
    return r;
}

int main(int argc, char **argv)
{
    const unsigned n = 4096;
    const int reps = argc > 1 ? atoi(argv[1]) : 15;
    const unsigned sizes[2][3] = {{360, 90, VEM_MAP_POLAR_HEMI}, {1024, 512, VEM_MAP_LATLONG}};
    double *pts = malloc(sizeof(double) * 2 * n), *dirs = malloc(sizeof(double) * 3 * n);
    uint32_t *pix = malloc(sizeof(uint32_t) * n);
    for (unsigned k = 0; k < n; ++k) { pts[2 * k] = radical_inverse(2, k); pts[2 * k + 1] = radical_inverse(3, k); }
    printf("{");
    for (int m = 0; m < 2; ++m) {
        const unsigned w = sizes[m][0], h = sizes[m][1];
        float *rgb = malloc(sizeof(float) * 3 * w * h);
        srand(7);
        for (size_t i = 0; i < (size_t)3 * w * h; ++i) {
            const double u = (rand() + 0.5) / ((double)RAND_MAX + 1.0);
            rgb[i] = (float)pow(u, 12.0) * 1000.0f;   /* heavy-tailed, like an HDR sky */
        }
        vem_sampler *s = NULL;
        if (vem_sampler_alloc(&(vem_sampler_options){sizeof(vem_sampler_options), w, h, n}, &s) != VEM_OK) return 1;
        for (int warp = 0; warp < 2; ++warp) {
            const int inner = w < 500 ? 200 : 10;
            double best_build = 1e9, best_warp = 1e9;
            for (int r = 0; r < reps; ++r) {
                double t = now();
                for (int k = 0; k < inner; ++k)
                    vem_sampler_build(s, rgb, w, h, (vem_map_layout)sizes[m][2], (vem_warp)warp,
                                      VEM_SANITIZE_NONE, NULL, NULL, NULL);
                double dt = (now() - t) / inner;
                if (dt < best_build) best_build = dt;
                t = now();
                for (int k = 0; k < 5; ++k) vem_sampler_warp(s, pts, n, dirs, pix, NULL);
                dt = (now() - t) / 5;
                if (dt < best_warp) best_warp = dt;
            }
            printf("%s\"%ux%u_%s\": {\"cdf_us\": %.2f, \"warp_lights_per_ms\": %.0f}", (m || warp) ? ", " : "",
                   w, h, warp ? "standard" : "hds", best_build * 1e6, n / (best_warp * 1e3));
        }
        vem_sampler_free(s);
        free(rgb);
    }
    printf("}\n");
    free(pts); free(dirs); free(pix);
    return 0;
}
