/*
 * Fuzz target of the map blocks: map shape, block side, layout, the float bits of the map
 * (NaN, Inf, negative, huge values come from the input) and the threshold. A reduce either
 * fails naming a pixel that is bad, or succeeds; then the bright pixels must be ascending with
 * components numbered by first pixel, and an exclusion of them must leave finite sums. Aborts
 * on any broken property.
 */
#include "vem.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 8) return 0;
    const size_t w = 1 + data[0] % 40, h = 1 + data[1] % 24, f = 1 + data[2] % 12;
    const vem_map_layout lay = (data[3] & 1) ? VEM_MAP_POLAR_HEMI : VEM_MAP_LATLONG;
    const double thr = (double)data[4] * (double)data[4] / 16.0;
    data += 8; size -= 8;
    const size_t n = w * h;
    float *m = malloc(3 * n * sizeof(float));
    uint32_t *px = malloc(n * sizeof(uint32_t)), *cp = malloc(n * sizeof(uint32_t));
    double *s = NULL;
    vem_blocks *b = NULL;
    if (!m || !px || !cp) goto done;
    for (size_t i = 0; i < 3 * n; ++i) {
        if (size >= 4 && (i * 4 + 4) <= size && data[i % size] > 230) memcpy(m + i, data + 4 * i, 4);
        else m[i] = size ? (float)data[i % size] * 0.01f : 0.0f;
    }
    const vem_blocks_params p = {sizeof p, lay, w, h, f};
    if (vem_blocks_alloc(&p, &b) != VEM_OK) abort();
    s = malloc(vem_blocks_count(b, NULL, NULL) * 6 * sizeof(double));
    if (!s) goto done;
    size_t bad = 0, cnt = 0, k = 0;
    double tot = 0;
    const vem_result r = vem_blocks_reduce(b, m, s, &tot, &bad);
    if (r != VEM_OK) {
        if (bad >= n) abort();
        const float *q = m + 3 * bad;
        int any = 0;
        for (int c = 0; c < 3; ++c) any |= !(isfinite(q[c]) && q[c] >= 0.0f);
        if (!any) abort();
        if (vem_blocks_bright(b, m, thr, px, cp, n, &cnt, &k) != VEM_ERR_ARGUMENT) abort();
        goto done;
    }
    if (!isfinite(tot) || tot < 0) abort();
    if (vem_blocks_bright(b, m, thr, px, cp, n, &cnt, &k) != VEM_OK) abort();
    uint32_t next = 0;
    for (size_t q = 0; q < cnt; ++q) {
        if (q && px[q] <= px[q - 1]) abort();
        if (cp[q] > next || cp[q] >= k) abort();      /* first pixels number the components */
        if (cp[q] == next) ++next;
    }
    if (next != k) abort();
    if (vem_blocks_exclude(b, m, px, cnt, s) != VEM_OK) abort();
    for (size_t i = 0; i < 6 * vem_blocks_count(b, NULL, NULL); ++i)
        if (!isfinite(s[i])) abort();
done:
    vem_blocks_free(b);
    free(m); free(px); free(cp); free(s);
    return 0;
}
