/*
 * Fuzz target of the temporal filter bank: coefficients, sizes, ids (out of range and
 * repeated on purpose), restart flags and values (NaN, Inf, huge) all come from the input.
 */
#include "vem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static double take_double(const uint8_t **p, size_t *n)
{
    double v = 0.0;
    if (*n >= sizeof v) { memcpy(&v, *p, sizeof v); *p += sizeof v; *n -= sizeof v; }
    return v;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 5) return 0;
    uint32_t nb = data[0] % (VEM_FILTER_MAX_COEFFS + 2);    /* 0 and max+1 invalid on purpose */
    uint32_t na = data[1] % 4;
    uint32_t capacity = data[2] % 40;
    uint32_t channels = data[3] % (VEM_FILTER_MAX_CHANNELS + 2);
    uint32_t frames = data[4] % 12;
    data += 5; size -= 5;
    double b[VEM_FILTER_MAX_COEFFS + 1], a[4];
    for (uint32_t k = 0; k < nb; ++k) b[k] = take_double(&data, &size);
    for (uint32_t k = 0; k < na; ++k) a[k] = take_double(&data, &size);
    vem_filter_bank *f = NULL;
    if (vem_filter_bank_alloc(&(vem_filter_bank_options){sizeof(vem_filter_bank_options), b, nb, a, na, capacity, channels}, &f) != VEM_OK) return 0;
    int64_t ids[48];
    int32_t restart[48];
    double in[48 * VEM_FILTER_MAX_CHANNELS], out[48 * VEM_FILTER_MAX_CHANNELS];
    for (uint32_t t = 0; t < frames && size > 0; ++t) {
        uint32_t n = data[0] % 48;
        ++data; --size;
        for (uint32_t j = 0; j < n; ++j) {
            ids[j] = size ? (int64_t)(int8_t)data[0] : 0;
            restart[j] = size > 1 ? data[1] & 1 : 0;
            if (size >= 2) { data += 2; size -= 2; }
        }
        for (uint32_t i = 0; i < n * channels; ++i) in[i] = take_double(&data, &size);
        size_t bad;
        (void)vem_filter_bank_step(f, n, ids, in, (t & 1) ? restart : NULL, out, &bad);
        if (t == 7) vem_filter_bank_reset(f);
        if (t == 9) {
            /* A saved state with its body overwritten by the input loads and steps safely. */
            size_t ss = vem_filter_bank_state_size(f);
            unsigned char *st = malloc(ss);
            if (st && vem_filter_bank_state_save(f, st, ss) == VEM_OK) {
                size_t keep = 48, m = size < ss - keep ? size : ss - keep;
                memcpy(st + keep, data, m);
                (void)vem_filter_bank_state_load(f, st, ss);
                st[0] ^= (unsigned char)(size & 1);
                (void)vem_filter_bank_state_load(f, st, ss);
            }
            free(st);
        }
    }
    vem_filter_bank_free(f);
    return 0;
}
