/* The conventions vem.h states for every routine: version numbers, options structs checked by
 * their struct_size, and one bad-index rule (VEM_NO_INDEX unless one element is at fault). */
#include "vem.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

static void test_version(void)
{
    char want[32];
    snprintf(want, sizeof want, "%d.%d.", VEM_VERSION_MAJOR, VEM_VERSION_MINOR);
    CHECK(strncmp(vem_version(), want, strlen(want)) == 0);
    CHECK(strcmp(vem_version(), VEM_VERSION_STRING) == 0);
    CHECK(vem_version_number() == (size_t)VEM_VERSION_MAJOR * 65536u + VEM_VERSION_MINOR);
}

/* Each context refuses an options struct of another size, and a NULL one, leaving *out NULL. */
static void test_struct_size(void)
{
    const double b[1] = {1.0}, a[1] = {1.0};
    for (int delta = -1; delta <= 1; delta += 2) {
        vem_filter_bank *fb = (vem_filter_bank *)1;
        vem_filter_bank_options fo = {sizeof fo + delta, b, 1, a, 1, 4, 1};
        CHECK(vem_filter_bank_alloc(&fo, &fb) == VEM_ERR_ARGUMENT && fb == NULL);
        vem_clusterer *cl = (vem_clusterer *)1;
        vem_clusterer_options co = {sizeof co + delta, 4};
        CHECK(vem_clusterer_alloc(&co, &cl) == VEM_ERR_ARGUMENT && cl == NULL);
        vem_sampler *s = (vem_sampler *)1;
        vem_sampler_options so = {sizeof so + delta, 8, 4, 4};
        CHECK(vem_sampler_alloc(&so, &s) == VEM_ERR_ARGUMENT && s == NULL);
        vem_frame *f = (vem_frame *)1;
        vem_frame_options fro = {sizeof fro + delta, 8, 4, 4, 4, b, 1, a, 1, 0.0};
        CHECK(vem_frame_alloc(&fro, &f) == VEM_ERR_ARGUMENT && f == NULL);
        double pix[3] = {0, 0, 1}, size[1] = {1.0}, omega[1] = {1.0};
        vem_cells *c = (vem_cells *)1;
        size_t bad = 0;
        vem_cells_options ceo = {sizeof ceo + delta, 1, 1, pix, size, omega, 2};
        CHECK(vem_cells_alloc(&ceo, &c, &bad) == VEM_ERR_ARGUMENT && c == NULL && bad == VEM_NO_INDEX);
    }
    vem_sampler *s = (vem_sampler *)1;
    CHECK(vem_sampler_alloc(NULL, &s) == VEM_ERR_ARGUMENT && s == NULL);
}

/* A count above 2^32 is refused, not truncated into range. */
static void test_wide_counts(void)
{
    vem_sampler *s = NULL;
    vem_sampler_options so = {sizeof so, 8, 4, ((size_t)1 << 32) + 4};
    if (sizeof(size_t) > 4) CHECK(vem_sampler_alloc(&so, &s) != VEM_OK && s == NULL);
    vem_clusterer *cl = NULL;
    vem_clusterer_options co = {sizeof co, ((size_t)1 << 32) + 1};
    if (sizeof(size_t) > 4) CHECK(vem_clusterer_alloc(&co, &cl) == VEM_ERR_ARGUMENT && cl == NULL);
    const double b[1] = {1.0}, a[1] = {1.0};
    vem_filter_bank *fb = NULL;
    vem_filter_bank_options fo = {sizeof fo, b, 1, a, 1, 2, 1};
    CHECK(vem_filter_bank_alloc(&fo, &fb) == VEM_OK);
    /* More ids than the capacity: two are repeated, the first repeat is named. */
    int64_t ids[3] = {0, 1, 1};
    double in[3] = {1, 2, 3}, out[3];
    size_t bad = 0;
    CHECK(vem_filter_bank_step(fb, 3, ids, in, NULL, out, &bad) == VEM_ERR_ARGUMENT && bad == 2);
    CHECK(vem_filter_bank_step(fb, 2, ids, in, NULL, out, &bad) == VEM_OK && bad == VEM_NO_INDEX);
    vem_filter_bank_free(fb);
}

/* The bad index: the element at fault, VEM_NO_INDEX on success and for errors about no element. */
static void test_bad_index(void)
{
    float map[4 * 2 * 3];
    for (int i = 0; i < 24; ++i) map[i] = 1.0f;
    double pdf[8], total;
    size_t changed, bad = 0;
    CHECK(vem_pixel_pdf(map, 4, 2, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, &total, &changed, &bad) == VEM_OK);
    CHECK(bad == VEM_NO_INDEX);
    map[3 * 6 + 1] = -1.0f;
    CHECK(vem_pixel_pdf(map, 4, 2, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, &total, &changed, &bad) == VEM_ERR_NEGATIVE);
    CHECK(bad == 6);
    bad = 0;
    CHECK(vem_pixel_pdf(NULL, 4, 2, VEM_MAP_LATLONG, VEM_SANITIZE_NONE, pdf, &total, &changed, &bad) == VEM_ERR_ARGUMENT);
    CHECK(bad == VEM_NO_INDEX);
    map[3 * 6 + 1] = 1.0f;

    vem_sampler *s = NULL;
    vem_sampler_options so = {sizeof so, 4, 2, 4};
    CHECK(vem_sampler_alloc(&so, &s) == VEM_OK);
    CHECK(vem_sampler_build(s, map, 4, 2, VEM_MAP_LATLONG, VEM_WARP_HDS, VEM_SANITIZE_NONE, &total, &changed, &bad) == VEM_OK);
    CHECK(bad == VEM_NO_INDEX);
    double pts[6] = {0.1, 0.2, 0.3, NAN, 0.5, 0.5}, dirs[9], back[6];
    CHECK(vem_sampler_warp(s, pts, 3, dirs, NULL, &bad) == VEM_ERR_NONFINITE && bad == 1);
    CHECK(vem_sampler_warp(s, pts, 1, dirs, NULL, &bad) == VEM_OK && bad == VEM_NO_INDEX);
    double d[9] = {0, 0, 1, 0, 0, 0, 1, 0, 0};
    CHECK(vem_sampler_invert(s, d, 3, back, &bad) == VEM_ERR_ARGUMENT && bad == 1);
    d[3] = INFINITY;
    CHECK(vem_sampler_invert(s, d, 3, back, &bad) == VEM_ERR_NONFINITE && bad == 1);
    vem_sampler_free(s);

    vem_clusterer *cl = NULL;
    vem_clusterer_options co = {sizeof co, 4};
    CHECK(vem_clusterer_alloc(&co, &cl) == VEM_OK);
    double cd[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0}, rgb[9] = {1, 1, 1, 1, NAN, 1, 1, 1, 1};
    double od[9], orgb[9], os[3];
    uint32_t lab[3], first[3];
    size_t k = 0;
    CHECK(vem_cluster_lights(cl, 3, cd, rgb, NULL, 0.1, 3, lab, first, od, orgb, os, &k, &bad) == VEM_ERR_NONFINITE);
    CHECK(bad == 1);
    rgb[4] = 1.0;
    CHECK(vem_cluster_lights(cl, 3, cd, rgb, NULL, 0.1, 3, lab, first, od, orgb, os, &k, &bad) == VEM_OK);
    CHECK(bad == VEM_NO_INDEX && k == 3);
    vem_clusterer_free(cl);
}

int main(void)
{
    test_version();
    test_struct_size();
    test_wide_counts();
    test_bad_index();
    return check_summary("test_api");
}
