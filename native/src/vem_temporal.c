/* Temporal filter bank: one IIR/FIR (direct form I) per light id and channel. */
#include "vem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* The C = 8 specialisation only pays if the compiler really inlines it. */
#if defined(__GNUC__) || defined(__clang__)
#define VEM_INLINE static inline __attribute__((always_inline))
#else
#define VEM_INLINE static inline
#endif

struct vem_filter_bank {
    double b[VEM_FILTER_MAX_COEFFS];
    double a[VEM_FILTER_MAX_COEFFS];
    uint32_t nb, na, L;          /* L = max(nb, na): ring length */
    uint32_t capacity, channels;
    uint64_t t;                  /* steps taken since alloc/reset */
    uint64_t epoch;              /* one per call, for duplicate-id checks */
    double *x, *y;               /* L × capacity × channels rings of inputs and outputs
                                    (y only for an IIR) */
    uint64_t *last;              /* 1 + the step an id was last filtered at (0 = never) */
    uint64_t *seg;               /* 1 + the step an FIR id was last restarted at (0 = none) */
    uint64_t *seen;              /* epoch in which an id was last named by a call */
};

vem_result vem_filter_bank_alloc(const vem_filter_bank_options *options, vem_filter_bank **out)
{
    if (!out) return VEM_ERR_ARGUMENT;
    *out = NULL;
    if (!options || options->struct_size != sizeof *options) return VEM_ERR_ARGUMENT;
    const double *b = options->b, *a = options->a;
    const size_t nb = options->nb, na = options->na, capacity = options->capacity,
                 channels = options->channels;
    if (!b || !a || nb < 1 || na < 1 || nb > VEM_FILTER_MAX_COEFFS || na > VEM_FILTER_MAX_COEFFS)
        return VEM_ERR_ARGUMENT;
    if (capacity < 1 || capacity > VEM_FILTER_MAX_CAPACITY || channels < 1 ||
        channels > VEM_FILTER_MAX_CHANNELS)
        return VEM_ERR_ARGUMENT;
    if (!isfinite(a[0]) || a[0] == 0.0) return VEM_ERR_ARGUMENT;
    for (size_t k = 0; k < nb; ++k) if (!isfinite(b[k])) return VEM_ERR_ARGUMENT;
    for (size_t k = 0; k < na; ++k) if (!isfinite(a[k])) return VEM_ERR_ARGUMENT;

    vem_filter_bank *f = calloc(1, sizeof *f);
    if (!f) return VEM_ERR_NOMEM;
    /* All checked against limits far below 2^32 above. */
    f->nb = (uint32_t)nb; f->na = (uint32_t)na; f->L = f->nb > f->na ? f->nb : f->na;
    f->capacity = (uint32_t)capacity; f->channels = (uint32_t)channels;
    for (size_t k = 0; k < nb; ++k) f->b[k] = b[k] / a[0];
    for (size_t k = 0; k < na; ++k) f->a[k] = a[k] / a[0];
    const size_t ring = (size_t)capacity * f->L * channels;   /* ≤ 2^20·64·16, no overflow */
    /* Zeroed, so that a saved state never holds bytes no step wrote. */
    f->x = calloc(ring, sizeof(double));
    f->y = na > 1 ? calloc(ring, sizeof(double)) : NULL;
    f->last = calloc(capacity, sizeof(uint64_t));
    f->seen = calloc(capacity, sizeof(uint64_t));
    f->seg = calloc(capacity, sizeof(uint64_t));
    if (!f->x || (na > 1 && !f->y) || !f->last || !f->seen || !f->seg) { vem_filter_bank_free(f); return VEM_ERR_NOMEM; }
    *out = f;
    return VEM_OK;
}

void vem_filter_bank_free(vem_filter_bank *bank)
{
    if (!bank) return;
    free(bank->x); free(bank->y); free(bank->last); free(bank->seen); free(bank->seg);
    free(bank);
}

void vem_filter_bank_reset(vem_filter_bank *bank)
{
    if (!bank) return;
    memset(bank->last, 0, sizeof(uint64_t) * bank->capacity);
    memset(bank->seg, 0, sizeof(uint64_t) * bank->capacity);
    bank->t = 0;
}

size_t vem_filter_bank_length(const vem_filter_bank *bank) { return bank ? bank->L : 0; }

size_t vem_filter_bank_channels(const vem_filter_bank *bank) { return bank ? bank->channels : 0; }

/* Filter one validated frame. Inlined twice: once with C = 8 as a constant, so that the
 * accumulators live in registers. Rings are slot-major (slot, id, channel). The restrict
 * qualifiers promise what the public contract states: out does not alias in or the state. */
VEM_INLINE void filter_frame(const vem_filter_bank *bank, double *restrict xs,
                                double *restrict ys, uint64_t *restrict last,
                                uint64_t *restrict seg, uint32_t n,
                                const int64_t *restrict ids, const double *restrict in,
                                const int32_t *restrict restart, double *restrict out,
                                const uint32_t *restrict slot, const uint32_t C)
{
    const uint32_t L = bank->L, nb = bank->nb, na = bank->na;
    const uint64_t t = bank->t;
    const int fir = na == 1;
    const uint32_t D = (nb - 1) / 2;   /* an FIR's delay (exact for the symmetric presets) */
    const size_t stride = (size_t)bank->capacity * C;   /* one slot's block */
    double b[VEM_FILTER_MAX_COEFFS], a[VEM_FILTER_MAX_COEFFS];
    size_t off[VEM_FILTER_MAX_COEFFS];
    for (uint32_t k = 0; k < L; ++k) {
        b[k] = k < nb ? bank->b[k] : 0.0;
        a[k] = k < na ? bank->a[k] : 0.0;
        off[k] = slot[k] * stride;
    }
    for (uint32_t j = 0; j < n; ++j) {
        const size_t id = (size_t)ids[j];
        const double *xin = in + (size_t)j * C;
        double *xr = xs + id * C, *yr = ys ? ys + id * C : NULL;
        /* Prime a new or returning id (and a restarted one under an IIR) with its current
         * value (steady state). */
        const int fresh = t == 0 || last[id] != t, split = restart && restart[j];
        if (fresh || (split && !fir)) {
            for (uint32_t k = 0; k < L; ++k)
                for (uint32_t c = 0; c < C; ++c) {
                    xr[k * stride + c] = xin[c];
                    if (yr) yr[k * stride + c] = xin[c];
                }
            seg[id] = 0;
        } else if (split) {
            seg[id] = t + 1;
        }
        for (uint32_t c = 0; c < C; ++c) xr[off[0] + c] = xin[c];
        /* A restarted FIR id is filtered as two segments, each held constant beyond its end:
         * outputs describing frames before the restart step h (t − D < h) see frames ≥ h as
         * frame h − 1, later ones see frames < h as frame h. The switch thus lands exactly
         * D steps late, like the rest of the stream, and no output blends the two regions. */
        const size_t *o = off;
        size_t off2[VEM_FILTER_MAX_COEFFS];
        if (fir && seg[id] && t - (seg[id] - 1) < L) {
            const uint64_t h = seg[id] - 1;
            const int before = t < h + D;
            for (uint32_t k = 0; k < L; ++k) {   /* frame t − k may be "negative": compare k */
                off2[k] = off[k];
                if (before && k <= t - h) off2[k] = (size_t)((h - 1) % L) * stride;
                else if (!before && k > t - h) off2[k] = (size_t)(h % L) * stride;
            }
            o = off2;
        }
        double acc[VEM_FILTER_MAX_CHANNELS];
        /* Terms in k order per channel, as the numpy reference sums them (SSE2 lanes round
         * exactly like scalar code: no FMA, so results stay bit-identical). */
#if defined(__SSE2__)
        if (C == 8) {
            __m128d a0 = _mm_setzero_pd(), a1 = a0, a2 = a0, a3 = a0;
            for (uint32_t k = 0; k < nb; ++k) {
                const __m128d bk = _mm_set1_pd(b[k]);
                const double *xk = xr + o[k];
                a0 = _mm_add_pd(a0, _mm_mul_pd(bk, _mm_loadu_pd(xk)));
                a1 = _mm_add_pd(a1, _mm_mul_pd(bk, _mm_loadu_pd(xk + 2)));
                a2 = _mm_add_pd(a2, _mm_mul_pd(bk, _mm_loadu_pd(xk + 4)));
                a3 = _mm_add_pd(a3, _mm_mul_pd(bk, _mm_loadu_pd(xk + 6)));
            }
            _mm_storeu_pd(acc, a0); _mm_storeu_pd(acc + 2, a1);
            _mm_storeu_pd(acc + 4, a2); _mm_storeu_pd(acc + 6, a3);
        } else
#endif
        {
            for (uint32_t c = 0; c < C; ++c) acc[c] = 0.0;
            for (uint32_t k = 0; k < nb; ++k)
                for (uint32_t c = 0; c < C; ++c) acc[c] += b[k] * xr[o[k] + c];
        }
        if (yr) {
            for (uint32_t k = 1; k < na; ++k)
                for (uint32_t c = 0; c < C; ++c) acc[c] -= a[k] * yr[off[k] + c];
            for (uint32_t c = 0; c < C; ++c) yr[off[0] + c] = acc[c];
        }
        for (uint32_t c = 0; c < C; ++c) out[(size_t)j * C + c] = acc[c];
        last[id] = t + 1;
    }
}

vem_result vem_filter_bank_step(vem_filter_bank *bank, size_t n_ids, const int64_t *ids,
                                const double *in, const int32_t *restart, double *out,
                                size_t *bad_index)
{
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (!bank || (n_ids > 0 && (!ids || !in || !out))) return VEM_ERR_ARGUMENT;
    /* More than capacity ids cannot all be distinct and in range: the check below meets the
     * first offender within capacity + 1 of them, so n fits the kernel's 32-bit counts. */
    const uint32_t n = n_ids > bank->capacity ? bank->capacity + 1 : (uint32_t)n_ids;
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
    }
    /* NaN and ±Inf have an all-ones exponent: one cheap integer pass, then find the culprit. */
    uint64_t special = 0;
    for (size_t i = 0; i < (size_t)n * C; ++i) {
        uint64_t bits;
        memcpy(&bits, in + i, sizeof bits);
        special |= (~bits & 0x7ff0000000000000ull) == 0;
    }
    if (special)
        for (uint32_t j = 0; j < n; ++j)
            for (uint32_t c = 0; c < C; ++c)
                if (!isfinite(in[(size_t)j * C + c])) {
                    if (bad_index) *bad_index = j;
                    return VEM_ERR_NONFINITE;
                }
    /* Ring slot of step t − k, for every k. */
    uint32_t slot[VEM_FILTER_MAX_COEFFS];
    const uint32_t pos = (uint32_t)(bank->t % L);
    for (uint32_t k = 0; k < L; ++k) slot[k] = (pos + L - k) % L;
    /* The light filter's 8 channels get a copy with C known at compile time (registers). */
    if (C == 8) filter_frame(bank, bank->x, bank->y, bank->last, bank->seg, n, ids, in, restart, out, slot, 8);
    else filter_frame(bank, bank->x, bank->y, bank->last, bank->seg, n, ids, in, restart, out, slot, C);
    ++bank->t;
    return VEM_OK;
}

/* Saved state: a header naming the bank's shape, then the rings and the per-id bookkeeping
 * exactly as the bank holds them, so a loaded bank continues bit-identically. */
#define BANK_STATE_MAGIC 0x53424656u   /* "VFBS" */
#define BANK_STATE_VERSION 1u

typedef struct {
    uint32_t magic, version, L, nb, na, capacity, channels, pad;
    uint64_t t, epoch;
} bank_state_header;

static size_t ring_items(const vem_filter_bank *bank)
{
    return (size_t)bank->capacity * bank->L * bank->channels;
}

size_t vem_filter_bank_state_size(const vem_filter_bank *bank)
{
    if (!bank) return 0;
    const size_t rings = ring_items(bank) * (bank->y ? 2 : 1);
    return sizeof(bank_state_header) + sizeof(double) * rings + sizeof(uint64_t) * 3 * bank->capacity;
}

vem_result vem_filter_bank_state_save(const vem_filter_bank *bank, void *buf, size_t size)
{
    if (!bank || !buf || size != vem_filter_bank_state_size(bank)) return VEM_ERR_ARGUMENT;
    bank_state_header h = {BANK_STATE_MAGIC, BANK_STATE_VERSION, bank->L, bank->nb, bank->na,
                           bank->capacity, bank->channels, 0, bank->t, bank->epoch};
    unsigned char *p = buf;
    const size_t ring = sizeof(double) * ring_items(bank), ids = sizeof(uint64_t) * bank->capacity;
    memcpy(p, &h, sizeof h); p += sizeof h;
    memcpy(p, bank->x, ring); p += ring;
    if (bank->y) { memcpy(p, bank->y, ring); p += ring; }
    memcpy(p, bank->last, ids); p += ids;
    memcpy(p, bank->seg, ids); p += ids;
    memcpy(p, bank->seen, ids);
    return VEM_OK;
}

vem_result vem_filter_bank_state_load(vem_filter_bank *bank, const void *buf, size_t size)
{
    if (!bank || !buf || size != vem_filter_bank_state_size(bank)) return VEM_ERR_ARGUMENT;
    bank_state_header h;
    const unsigned char *p = buf;
    memcpy(&h, p, sizeof h); p += sizeof h;
    if (h.magic != BANK_STATE_MAGIC || h.version != BANK_STATE_VERSION || h.L != bank->L ||
        h.nb != bank->nb || h.na != bank->na || h.capacity != bank->capacity ||
        h.channels != bank->channels)
        return VEM_ERR_ARGUMENT;
    const size_t ring = sizeof(double) * ring_items(bank), ids = sizeof(uint64_t) * bank->capacity;
    memcpy(bank->x, p, ring); p += ring;
    if (bank->y) { memcpy(bank->y, p, ring); p += ring; }
    memcpy(bank->last, p, ids); p += ids;
    memcpy(bank->seg, p, ids); p += ids;
    memcpy(bank->seen, p, ids);
    bank->t = h.t;
    bank->epoch = h.epoch;
    return VEM_OK;
}
