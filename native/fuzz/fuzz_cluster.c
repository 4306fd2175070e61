/*
 * Fuzz target of the greedy clustering: light count, ε, Q, and the direction / rgb / solid
 * bits (NaN, Inf, unnormalised and zero vectors included) all come from the input.
 */
#include "vem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 12) return 0;
    uint32_t n = data[0] % 200, q = data[1] % 70;   /* q = 0 is invalid on purpose */
    double eps;
    memcpy(&eps, data + 2, sizeof eps);
    if (data[10] & 1) eps = (double)data[11] / 64.0;   /* mostly a usable radius */
    data += 12; size -= 12;
    double *v = malloc(sizeof(double) * (7 * (size_t)n + 1));
    double *cd = malloc(sizeof(double) * (3 * (size_t)n + 1));
    double *crgb = malloc(sizeof(double) * (3 * (size_t)n + 1));
    double *cs = malloc(sizeof(double) * ((size_t)n + 1));
    uint32_t *lab = malloc(sizeof(uint32_t) * ((size_t)n + 1));
    uint32_t *first = malloc(sizeof(uint32_t) * ((size_t)n + 1));
    vem_clusterer *cl = NULL;
    if (v && cd && crgb && cs && lab && first && vem_clusterer_alloc(&(vem_clusterer_options){sizeof(vem_clusterer_options), n ? n : 1}, &cl) == VEM_OK) {
        for (size_t i = 0; i < 7 * (size_t)n; ++i) {
            uint8_t b = size ? data[i % size] : 0;
            /* Small signed values mostly, raw bit patterns sometimes. */
            v[i] = ((int)b - 128) / 64.0;
            if (size >= 8 && b == 0xff) memcpy(&v[i], data + (i * 8) % (size - 7), 8);
        }
        size_t k;
        (void)vem_cluster_lights(cl, n, v, v + 3 * (size_t)n, (q & 1) ? v + 6 * (size_t)n : NULL,
                                 eps, q, lab, first, cd, crgb, cs, &k, NULL);
    }
    vem_clusterer_free(cl);
    free(v); free(cd); free(crgb); free(cs); free(lab); free(first);
    return 0;
}
