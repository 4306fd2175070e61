/* Standalone C tests of the greedy light clustering (run plain and under ASan + UBSan). */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

static uint64_t rng = 0x243F6A8885A308D3ull;
static double urand(void)
{
    rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

/* Random unit vector; with clumps > 0, points bunch around a few centres (and the poles). */
static void random_dirs(double *d, uint32_t n, int clumps)
{
    double c[4][3] = {{0, 0, 1}, {-1, 1e-7, 0}, {-1, -1e-7, 0}, {0.6, 0.0, 0.8}};
    for (uint32_t i = 0; i < n; ++i) {
        double z = 2 * urand() - 1, p = 2 * 3.14159265358979 * urand(), s = sqrt(1 - z * z);
        double v[3] = {s * cos(p), s * sin(p), z};
        if (clumps && urand() < 0.6) {
            const double *m = c[(uint32_t)(urand() * 4) % 4];
            for (int e = 0; e < 3; ++e) v[e] = m[e] + 0.05 * v[e];
        }
        double nr = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        for (int e = 0; e < 3; ++e) d[3 * i + e] = v[e] / nr;
    }
}

/* Brute-force greedy labels, the oracle of the grid search. */
static uint32_t brute_labels(const double *d, uint32_t n, double eps, uint32_t q, uint32_t *lab)
{
    uint32_t first[4096], k = 0;
    const double ce = cos(eps);
    for (uint32_t i = 0; i < n; ++i) lab[i] = UINT32_MAX;
    for (uint32_t i = 0; i < n; ++i) {
        if (lab[i] != UINT32_MAX) continue;
        const double *a = d + 3 * i;
        if (k == q) {
            uint32_t best = 0; double bd = -INFINITY;
            for (uint32_t c = 0; c < k; ++c) {
                const double *b = d + 3 * first[c];
                double v = b[0] * a[0] + b[1] * a[1] + b[2] * a[2];
                if (v > bd) { bd = v; best = c; }
            }
            lab[i] = best;
            continue;
        }
        first[k] = i; lab[i] = k;
        for (uint32_t j = i + 1; j < n; ++j) {
            const double *b = d + 3 * j;
            if (lab[j] == UINT32_MAX && b[0] * a[0] + b[1] * a[1] + b[2] * a[2] >= ce) lab[j] = k;
        }
        ++k;
    }
    return k;
}

static void test_grid_equals_brute_force(void)
{
    enum { N = 700 };
    static double d[3 * N], rgb[3 * N], solid[N], cd[3 * N], crgb[3 * N], cs[N];
    static uint32_t lab[N], want[N], first[N];
    vem_clusterer *cl = NULL;
    CHECK(vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), N}, &cl) == VEM_OK && cl);
    const double eps_list[] = {0.0, 0.01, 0.1, 0.33, 0.8, 1.6, 3.14159265358979};
    const uint32_t q_list[] = {1, 7, 64, 300, N};
    for (int clumps = 0; clumps < 2; ++clumps)
        for (size_t e = 0; e < sizeof eps_list / sizeof eps_list[0]; ++e)
            for (size_t qq = 0; qq < sizeof q_list / sizeof q_list[0]; ++qq) {
                uint32_t n = 1 + (uint32_t)(urand() * (N - 1));
                random_dirs(d, n, clumps);
                for (uint32_t i = 0; i < 3 * n; ++i) rgb[i] = urand();
                for (uint32_t i = 0; i < n; ++i) solid[i] = urand();
                size_t k = 0;
                CHECK(vem_cluster_lights(cl, n, d, rgb, solid, eps_list[e], q_list[qq], lab, first,
                                         cd, crgb, cs, &k, NULL) == VEM_OK);
                uint32_t kw = brute_labels(d, n, eps_list[e], q_list[qq], want);
                CHECK(k == kw && k <= q_list[qq] && k >= 1);
                CHECK(memcmp(lab, want, sizeof(uint32_t) * n) == 0);
                /* Sums conserve rgb and solid angle; directions are unit; first opens its cluster. */
                double s_in = 0, s_out = 0, a_in = 0, a_out = 0;
                for (uint32_t i = 0; i < 3 * n; ++i) s_in += rgb[i];
                for (uint32_t i = 0; i < 3 * k; ++i) s_out += crgb[i];
                for (uint32_t i = 0; i < n; ++i) a_in += solid[i];
                for (uint32_t i = 0; i < k; ++i) a_out += cs[i];
                CHECK(fabs(s_in - s_out) < 1e-9 * s_in && fabs(a_in - a_out) < 1e-9 * a_in);
                int unit = 1, opens = 1;
                for (uint32_t c = 0; c < k; ++c) {
                    double nr = sqrt(cd[3 * c] * cd[3 * c] + cd[3 * c + 1] * cd[3 * c + 1] + cd[3 * c + 2] * cd[3 * c + 2]);
                    unit &= fabs(nr - 1) < 1e-12;
                    opens &= lab[first[c]] == c && (c == 0 || first[c] > first[c - 1]);
                }
                CHECK(unit && opens);
            }
    vem_clusterer_free(cl);
}

/* Two tight groups: two clusters at the weighted means, ids from their first members. */
static void test_two_groups(void)
{
    double d[4 * 3] = {1, 0, 0, 0, 0, 1, 0.99995, 0.01, 0, 0, 0.01, 0.99995};
    double rgb[4 * 3] = {1, 1, 1, 2, 2, 2, 3, 3, 3, 0, 0, 0};
    double cd[12], crgb[12], cs[4];
    uint32_t lab[4], first[4];
    size_t k = 0;
    vem_clusterer *cl = NULL;
    CHECK(vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), 4}, &cl) == VEM_OK);
    CHECK(vem_cluster_lights(cl, 4, d, rgb, NULL, 0.1, 10, lab, first, cd, crgb, cs, &k, NULL) == VEM_OK);
    CHECK(k == 2 && lab[0] == 0 && lab[2] == 0 && lab[1] == 1 && lab[3] == 1);
    CHECK(first[0] == 0 && first[1] == 1);
    CHECK(crgb[0] == 4.0 && crgb[3] == 2.0 && cs[0] == 0.0);
    /* Weighted 1:3 toward light 2; the zero-power member of cluster 1 has no say. */
    CHECK(fabs(cd[1] / cd[0] - 0.03 / (1 + 3 * 0.99995)) < 1e-12);
    CHECK(fabs(cd[5] - 1.0) < 1e-15 && cd[3] == 0.0);
    /* Q = 1: everything in one cluster. */
    CHECK(vem_cluster_lights(cl, 4, d, rgb, NULL, 0.1, 1, lab, first, cd, crgb, cs, &k, NULL) == VEM_OK);
    CHECK(k == 1 && lab[1] == 0 && lab[3] == 0 && crgb[0] == 6.0);
    /* Zero power everywhere: the plain mean decides the direction. */
    memset(rgb, 0, sizeof rgb);
    CHECK(vem_cluster_lights(cl, 4, d, rgb, NULL, 0.1, 10, lab, first, cd, crgb, cs, &k, NULL) == VEM_OK);
    CHECK(fabs(cd[0] - 1.99995 / sqrt(1.99995 * 1.99995 + 0.0001)) < 1e-12);
    vem_clusterer_free(cl);
}

static void test_arguments(void)
{
    vem_clusterer *cl = NULL;
    double d[3] = {0, 0, 1}, rgb[3] = {1, 1, 1}, cd[3], crgb[3], cs[1];
    uint32_t lab[1], first[1];
    size_t k = 7;
    CHECK(vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), 0}, &cl) == VEM_ERR_ARGUMENT && cl == NULL);
    CHECK(vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), 1}, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), 1}, &cl) == VEM_OK);
    CHECK(vem_cluster_lights(cl, 2, d, rgb, NULL, 0.1, 1, lab, first, cd, crgb, cs, &k, NULL) == VEM_ERR_ARGUMENT && k == 0);
    CHECK(vem_cluster_lights(cl, 1, d, rgb, NULL, -0.1, 1, lab, first, cd, crgb, cs, &k, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_cluster_lights(cl, 1, d, rgb, NULL, NAN, 1, lab, first, cd, crgb, cs, &k, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_cluster_lights(cl, 1, d, rgb, NULL, 0.1, 0, lab, first, cd, crgb, cs, &k, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_cluster_lights(cl, 1, NULL, rgb, NULL, 0.1, 1, lab, first, cd, crgb, cs, &k, NULL) == VEM_ERR_ARGUMENT);
    CHECK(vem_cluster_lights(cl, 0, NULL, NULL, NULL, 0.1, 1, NULL, NULL, NULL, NULL, NULL, &k, NULL) == VEM_OK && k == 0);
    rgb[1] = INFINITY;
    CHECK(vem_cluster_lights(cl, 1, d, rgb, NULL, 0.1, 1, lab, first, cd, crgb, cs, &k, NULL) == VEM_ERR_NONFINITE);
    CHECK(vem_cluster_lights(NULL, 1, d, rgb, NULL, 0.1, 1, lab, first, cd, crgb, cs, &k, NULL) == VEM_ERR_ARGUMENT);
    vem_clusterer_free(cl);
    vem_clusterer_free(NULL);
}

int main(void)
{
    test_grid_equals_brute_force();
    test_two_groups();
    test_arguments();
    return check_summary("test_cluster");
}
