/* Temporal filter bank: one IIR/FIR (direct form I) per light id and channel. */
#include "vem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct vem_filter_bank {
    double b[VEM_FILTER_MAX_COEFFS];
    double a[VEM_FILTER_MAX_COEFFS];
    uint32_t nb, na, L;          /* L = max(nb, na): ring length */
    uint32_t capacity, channels;
    uint64_t t;                  /* steps taken since alloc/reset */
    uint64_t epoch;              /* one per call, for duplicate-id checks */
    double *x, *y;               /* capacity × L × channels rings of inputs and outputs */
    uint64_t *last;              /* 1 + the step an id was last filtered at (0 = never) */
    uint64_t *seen;              /* epoch in which an id was last named by a call */
};

vem_result vem_filter_bank_alloc(const double *b, uint32_t nb, const double *a, uint32_t na,
                                 uint32_t capacity, uint32_t channels, vem_filter_bank **out)
{
    if (!out) return VEM_ERR_ARGUMENT;
    *out = NULL;
    if (!b || !a || nb < 1 || na < 1 || nb > VEM_FILTER_MAX_COEFFS || na > VEM_FILTER_MAX_COEFFS)
        return VEM_ERR_ARGUMENT;
    if (capacity < 1 || capacity > VEM_FILTER_MAX_CAPACITY || channels < 1 ||
        channels > VEM_FILTER_MAX_CHANNELS)
        return VEM_ERR_ARGUMENT;
    if (!isfinite(a[0]) || a[0] == 0.0) return VEM_ERR_ARGUMENT;
    for (uint32_t k = 0; k < nb; ++k) if (!isfinite(b[k])) return VEM_ERR_ARGUMENT;
    for (uint32_t k = 0; k < na; ++k) if (!isfinite(a[k])) return VEM_ERR_ARGUMENT;

    vem_filter_bank *f = calloc(1, sizeof *f);
    if (!f) return VEM_ERR_NOMEM;
    f->nb = nb; f->na = na; f->L = nb > na ? nb : na;
    f->capacity = capacity; f->channels = channels;
    for (uint32_t k = 0; k < nb; ++k) f->b[k] = b[k] / a[0];
    for (uint32_t k = 0; k < na; ++k) f->a[k] = a[k] / a[0];
    const size_t ring = (size_t)capacity * f->L * channels;   /* ≤ 2^20·64·16, no overflow */
    f->x = malloc(sizeof(double) * ring);
    f->y = malloc(sizeof(double) * ring);
    f->last = calloc(capacity, sizeof(uint64_t));
    f->seen = calloc(capacity, sizeof(uint64_t));
    if (!f->x || !f->y || !f->last || !f->seen) { vem_filter_bank_free(f); return VEM_ERR_NOMEM; }
    *out = f;
    return VEM_OK;
}

void vem_filter_bank_free(vem_filter_bank *bank)
{
    if (!bank) return;
    free(bank->x); free(bank->y); free(bank->last); free(bank->seen);
    free(bank);
}

void vem_filter_bank_reset(vem_filter_bank *bank)
{
    if (!bank) return;
    memset(bank->last, 0, sizeof(uint64_t) * bank->capacity);
    bank->t = 0;
}

uint32_t vem_filter_bank_length(const vem_filter_bank *bank) { return bank ? bank->L : 0; }

uint32_t vem_filter_bank_channels(const vem_filter_bank *bank) { return bank ? bank->channels : 0; }

vem_result vem_filter_bank_step(vem_filter_bank *bank, uint32_t n, const int64_t *ids,
                                const double *in, const int32_t *restart, double *out,
                                uint32_t *bad_index)
{
    if (!bank || (n > 0 && (!ids || !in || !out))) return VEM_ERR_ARGUMENT;
    const uint32_t C = bank->channels, L = bank->L;
    /* Validate the whole frame first, so that a bad frame leaves the state untouched. */
    const uint64_t epoch = ++bank->epoch;
    for (uint32_t j = 0; j < n; ++j) {
        const int64_t id = ids[j];
        if (id < 0 || id >= (int64_t)bank->capacity || bank->seen[id] == epoch) {
            if (bad_index) *bad_index = j;
            return VEM_ERR_ARGUMENT;
        }
        bank->seen[id] = epoch;
        for (uint32_t c = 0; c < C; ++c)
            if (!isfinite(in[(size_t)j * C + c])) {
                if (bad_index) *bad_index = j;
                return VEM_ERR_NONFINITE;
            }
    }
    /* Ring slot of step t − k, for every k. */
    uint32_t slot[VEM_FILTER_MAX_COEFFS];
    const uint32_t pos = (uint32_t)(bank->t % L);
    for (uint32_t k = 0; k < L; ++k) slot[k] = (pos + L - k) % L;

    for (uint32_t j = 0; j < n; ++j) {
        const size_t id = (size_t)ids[j];
        const double *xin = in + (size_t)j * C;
        double *xr = bank->x + id * L * C, *yr = bank->y + id * L * C;
        /* Prime a new, returning or restarted id with its current value (steady state). */
        if (bank->t == 0 || bank->last[id] != bank->t || (restart && restart[j])) {
            for (uint32_t k = 0; k < L; ++k) {
                memcpy(xr + (size_t)k * C, xin, sizeof(double) * C);
                memcpy(yr + (size_t)k * C, xin, sizeof(double) * C);
            }
        }
        memcpy(xr + (size_t)pos * C, xin, sizeof(double) * C);
        double acc[VEM_FILTER_MAX_CHANNELS] = {0};
        for (uint32_t k = 0; k < bank->nb; ++k) {
            const double bk = bank->b[k], *xk = xr + (size_t)slot[k] * C;
            for (uint32_t c = 0; c < C; ++c) acc[c] += bk * xk[c];
        }
        for (uint32_t k = 1; k < bank->na; ++k) {
            const double ak = bank->a[k], *yk = yr + (size_t)slot[k] * C;
            for (uint32_t c = 0; c < C; ++c) acc[c] -= ak * yk[c];
        }
        memcpy(yr + (size_t)pos * C, acc, sizeof(double) * C);
        memcpy(out + (size_t)j * C, acc, sizeof(double) * C);
        bank->last[id] = bank->t + 1;
    }
    ++bank->t;
    return VEM_OK;
}
