/* One frame of the paper's pipeline (vem.h, "frame"): sampler → restart detection → filter
 * banks → clustering, with every buffer owned by the context. The numbers follow
 * vem_lights/core/temporal/temporal_sampler.py and light_filter.py operation for operation,
 * so that the Python pipeline stays the oracle within rounding. */
#include "vem.h"
#include "vem_constants.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FRAME_CHANNELS 8   /* power, direction xyz, colour rgb, solid angle */

static const double LUM[3] = {VEM_LUM_R, VEM_LUM_G, VEM_LUM_B};

struct vem_frame {
    uint32_t max_w, max_h, max_n, capacity;
    vem_sampler *sampler;
    vem_simd simd;                        /* asked of every sampler the context holds */
    vem_clusterer *clusterer;
    vem_filter_bank *bank, *total_bank;   /* NULL: unfiltered */
    double delay;
    uint32_t prev_n;                      /* raw lights of the previous input (0: none) */
    double *prev_dirs, *prev_lum;         /* max_n × 3, max_n */
    /* scratch, max_n lights */
    int64_t *ids;
    int32_t *restart;
    double *lum, *dirs, *rgb, *solid, *x, *y, *fdirs, *frgb, *fsolid;   /* lum: raw luminous power */
    uint32_t *labels, *first;
};

/* Per-light arrays of one size, allocated or freed together (so a failed grow changes nothing). */
typedef struct {
    double *prev_dirs, *prev_lum, *lum, *dirs, *rgb, *solid, *x, *y, *fdirs, *frgb, *fsolid;
    int64_t *ids;
    int32_t *restart;
    uint32_t *labels, *first;
} light_arrays;

static void arrays_free(light_arrays *a)
{
    free(a->prev_dirs); free(a->prev_lum); free(a->lum); free(a->dirs); free(a->rgb); free(a->solid); free(a->x);
    free(a->y); free(a->fdirs); free(a->frgb); free(a->fsolid); free(a->ids); free(a->restart);
    free(a->labels); free(a->first);
    memset(a, 0, sizeof *a);
}

static int arrays_alloc(light_arrays *a, size_t n)
{
    a->prev_dirs = malloc(sizeof(double) * 3 * n);
    a->prev_lum = malloc(sizeof(double) * n);
    a->lum = malloc(sizeof(double) * n);
    a->dirs = malloc(sizeof(double) * 3 * n);
    a->rgb = malloc(sizeof(double) * 3 * n);
    a->solid = malloc(sizeof(double) * n);
    a->x = malloc(sizeof(double) * FRAME_CHANNELS * n);
    a->y = malloc(sizeof(double) * FRAME_CHANNELS * n);
    a->fdirs = malloc(sizeof(double) * 3 * n);
    a->frgb = malloc(sizeof(double) * 3 * n);
    a->fsolid = malloc(sizeof(double) * n);
    a->ids = malloc(sizeof(int64_t) * n);
    a->restart = malloc(sizeof(int32_t) * n);
    a->labels = malloc(sizeof(uint32_t) * n);
    a->first = malloc(sizeof(uint32_t) * n);
    if (a->prev_dirs && a->prev_lum && a->lum && a->dirs && a->rgb && a->solid && a->x && a->y && a->fdirs &&
        a->frgb && a->fsolid && a->ids && a->restart && a->labels && a->first) {
        for (size_t i = 0; i < n; ++i) a->ids[i] = (int64_t)i;   /* ids never change */
        return 1;
    }
    arrays_free(a);
    return 0;
}

static void arrays_put(vem_frame *f, const light_arrays *a)
{
    f->prev_dirs = a->prev_dirs; f->prev_lum = a->prev_lum; f->lum = a->lum; f->dirs = a->dirs; f->rgb = a->rgb;
    f->solid = a->solid; f->x = a->x; f->y = a->y; f->fdirs = a->fdirs; f->frgb = a->frgb;
    f->fsolid = a->fsolid; f->ids = a->ids; f->restart = a->restart; f->labels = a->labels;
    f->first = a->first;
}

static light_arrays arrays_get(const vem_frame *f)
{
    light_arrays a = {f->prev_dirs, f->prev_lum, f->lum, f->dirs, f->rgb, f->solid, f->x, f->y, f->fdirs,
                      f->frgb, f->fsolid, f->ids, f->restart, f->labels, f->first};
    return a;
}

vem_result vem_frame_alloc(const vem_frame_options *options, vem_frame **out)
{
    if (!out) return VEM_ERR_ARGUMENT;
    *out = NULL;
    if (!options || options->struct_size != sizeof *options) return VEM_ERR_ARGUMENT;
    const size_t max_width = options->max_width, max_height = options->max_height,
                 max_lights = options->max_lights, capacity = options->capacity, nb = options->nb;
    const double *b = options->b, *a = options->a, delay_frames = options->delay_frames;
    if (max_width == 0 || max_height == 0 || max_width > VEM_MAX_MAP_SIDE || max_height > VEM_MAX_MAP_SIDE)
        return VEM_ERR_SHAPE;
    if (capacity < 1 || capacity > VEM_FILTER_MAX_CAPACITY || max_lights < 1 || max_lights > capacity ||
        max_lights > VEM_SAMPLER_MAX_LIGHTS)
        return VEM_ERR_ARGUMENT;
    if (nb > 0 && (!b || !a || !(delay_frames >= 0.0) || !isfinite(delay_frames))) return VEM_ERR_ARGUMENT;
    vem_frame *f = calloc(1, sizeof *f);
    if (!f) return VEM_ERR_NOMEM;
    /* All checked above against limits below 2^32. */
    f->max_w = (uint32_t)max_width; f->max_h = (uint32_t)max_height; f->max_n = (uint32_t)max_lights;
    f->capacity = (uint32_t)capacity;
    f->delay = nb > 0 ? delay_frames : 0.0;
    const vem_sampler_options so = {sizeof so, max_width, max_height, max_lights};
    const vem_clusterer_options co = {sizeof co, max_lights};
    const vem_filter_bank_options lo = {sizeof lo, b, nb, a, options->na, capacity, FRAME_CHANNELS};
    const vem_filter_bank_options to = {sizeof to, b, nb, a, options->na, 1, 1};
    f->simd = vem_simd_best();
    vem_result r = vem_sampler_alloc(&so, &f->sampler);
    if (r == VEM_OK) r = vem_clusterer_alloc(&co, &f->clusterer);
    if (r == VEM_OK && nb > 0) r = vem_filter_bank_alloc(&lo, &f->bank);
    if (r == VEM_OK && nb > 0) r = vem_filter_bank_alloc(&to, &f->total_bank);
    light_arrays arr;
    if (r == VEM_OK) {
        if (arrays_alloc(&arr, max_lights)) arrays_put(f, &arr);
        else r = VEM_ERR_NOMEM;
    }
    if (r != VEM_OK) { vem_frame_free(f); return r; }
    *out = f;
    return VEM_OK;
}

void vem_frame_free(vem_frame *f)
{
    if (!f) return;
    vem_sampler_free(f->sampler);
    vem_clusterer_free(f->clusterer);
    vem_filter_bank_free(f->bank);
    vem_filter_bank_free(f->total_bank);
    light_arrays a = arrays_get(f);
    arrays_free(&a);
    free(f);
}

vem_result vem_frame_reserve(vem_frame *f, size_t max_width, size_t max_height, size_t max_lights)
{
    if (!f) return VEM_ERR_ARGUMENT;
    if (max_width > VEM_MAX_MAP_SIDE || max_height > VEM_MAX_MAP_SIDE) return VEM_ERR_SHAPE;
    if (max_lights > f->capacity) return VEM_ERR_ARGUMENT;
    const uint32_t w = max_width > f->max_w ? (uint32_t)max_width : f->max_w;
    const uint32_t h = max_height > f->max_h ? (uint32_t)max_height : f->max_h;
    const uint32_t n = max_lights > f->max_n ? (uint32_t)max_lights : f->max_n;
    if (w == f->max_w && h == f->max_h && n == f->max_n) return VEM_OK;
    /* Allocate everything new first, then swap: a failure leaves the context as it was. */
    vem_sampler *s = NULL;
    vem_clusterer *c = NULL;
    light_arrays arr = {0};
    const vem_sampler_options so = {sizeof so, w, h, n};
    const vem_clusterer_options co = {sizeof co, n};
    vem_result r = vem_sampler_alloc(&so, &s);
    if (r == VEM_OK && n > f->max_n) r = vem_clusterer_alloc(&co, &c);
    if (r == VEM_OK && n > f->max_n && !arrays_alloc(&arr, n)) r = VEM_ERR_NOMEM;
    if (r != VEM_OK) { vem_sampler_free(s); vem_clusterer_free(c); return r; }
    vem_sampler_free(f->sampler);
    f->sampler = s;
    vem_sampler_set_simd(s, f->simd);
    if (n > f->max_n) {
        memcpy(arr.prev_dirs, f->prev_dirs, sizeof(double) * 3 * f->prev_n);
        memcpy(arr.prev_lum, f->prev_lum, sizeof(double) * f->prev_n);
        light_arrays old = arrays_get(f);
        arrays_free(&old);
        arrays_put(f, &arr);
        vem_clusterer_free(f->clusterer);
        f->clusterer = c;
    }
    f->max_w = w; f->max_h = h; f->max_n = n;
    return VEM_OK;
}

void vem_frame_reset(vem_frame *f)
{
    if (!f) return;
    vem_filter_bank_reset(f->bank);
    vem_filter_bank_reset(f->total_bank);
    f->prev_n = 0;
}

vem_simd vem_frame_set_simd(vem_frame *f, vem_simd simd)
{
    if (!f) return VEM_SIMD_GENERIC;
    f->simd = vem_sampler_set_simd(f->sampler, simd);
    return f->simd;
}

static double luminance(const double *rgb) { return rgb[0] * LUM[0] + rgb[1] * LUM[1] + rgb[2] * LUM[2]; }

static int params_ok(const vem_frame_params *p)
{
    if (p->struct_size != sizeof *p) return 0;
    if ((p->layout != VEM_MAP_LATLONG && p->layout != VEM_MAP_POLAR_HEMI) ||
        (p->warp != VEM_WARP_HDS && p->warp != VEM_WARP_STANDARD) ||
        (p->estimator != VEM_ESTIMATOR_PAPER && p->estimator != VEM_ESTIMATOR_CELL) ||
        (p->sanitize != VEM_SANITIZE_NONE && p->sanitize != VEM_SANITIZE_ZERO) ||
        p->iterations > VEM_SAMPLER_MAX_ITERATIONS || isnan(p->restart_power_ratio))
        return 0;
    if (p->restart != VEM_RESTART_OFF && p->restart != VEM_RESTART_AUTO && p->restart != VEM_RESTART_ANGLE)
        return 0;
    if (p->restart == VEM_RESTART_ANGLE && !isfinite(p->restart_deg)) return 0;
    if (p->cluster_q > 0 && !(isfinite(p->cluster_c_f) && p->cluster_c_f > 0.0)) return 0;
    return 1;
}

/* TemporalSampler.restart_mask: lights seen last frame (ids < prev_n) whose raw direction
 * turned past the limit or whose power changed by more than the ratio. Returns the count. */
static uint32_t restart_mask(vem_frame *f, const vem_frame_params *p, uint32_t n, const double *lum)
{
    memset(f->restart, 0, sizeof(int32_t) * n);
    if (f->prev_n == 0 || p->restart == VEM_RESTART_OFF) return 0;
    /* Degrees → radians as numpy's degrees/radians do, so the limit rounds the same way. */
    const double lim = p->restart == VEM_RESTART_AUTO ? sqrt(4.0 * VEM_PI / (double)n) * (180.0 / VEM_PI) : p->restart_deg;
    const double cos_lim = cos(lim * (VEM_PI / 180.0));
    const double r = p->restart_power_ratio;
    const uint32_t m = n < f->prev_n ? n : f->prev_n;
    uint32_t count = 0;
    for (uint32_t i = 0; i < m; ++i) {
        const double *d = f->dirs + 3 * i, *q = f->prev_dirs + 3 * i;
        const double cosang = d[0] * q[0] + d[1] * q[1] + d[2] * q[2];
        const double pn = lum[i], po = f->prev_lum[i];
        const int hit = cosang < cos_lim || pn > r * po || po > r * pn;
        f->restart[i] = hit;
        count += (uint32_t)hit;
    }
    return count;
}

/* LightFilter.step on the raw lights in f->dirs/rgb/solid (powers in lum) into f->fdirs/frgb/fsolid. */
static vem_result filter_lights(vem_frame *f, uint32_t n, const double *lum, int raw_black,
                                double *filtered_total, int *black)
{
    double power_sum = 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        double *x = f->x + (size_t)FRAME_CHANNELS * i;
        const double *c = f->rgb + 3 * i, s = lum[i];
        x[0] = s;
        x[1] = f->dirs[3 * i]; x[2] = f->dirs[3 * i + 1]; x[3] = f->dirs[3 * i + 2];
        for (int k = 0; k < 3; ++k) x[4 + k] = s > 0.0 ? c[k] / s : 1.0;
        x[7] = f->solid[i];
        power_sum += s;
    }
    /* Checked before either bank moves, so that a failure leaves both untouched. */
    if (!isfinite(power_sum)) return VEM_ERR_NONFINITE;
    vem_result r = vem_filter_bank_step(f->bank, n, f->ids, f->x, f->restart, f->y, NULL);
    if (r != VEM_OK) return r;
    double total;
    r = vem_filter_bank_step(f->total_bank, 1, f->ids, &power_sum, NULL, &total, NULL);
    if (r != VEM_OK) return r;
    double s = 0.0;
    for (uint32_t i = 0; i < n; ++i) {
        double *y = f->y + (size_t)FRAME_CHANNELS * i;
        if (!(y[0] >= 0.0)) y[0] = 0.0;
        s += y[0];
    }
    const double scale = s > 0.0 ? (total > 0.0 ? total : 0.0) / s : 1.0;
    for (uint32_t i = 0; i < n; ++i) {
        const double *y = f->y + (size_t)FRAME_CHANNELS * i;
        const double p = s > 0.0 ? y[0] * scale : y[0];
        double *d = f->fdirs + 3 * i;
        const double norm = sqrt(y[1] * y[1] + y[2] * y[2] + y[3] * y[3]);
        /* A direction filtered through a near-antipodal swing has no length left: keep the input. */
        for (int k = 0; k < 3; ++k) d[k] = norm > 1e-9 ? y[1 + k] / norm : f->dirs[3 * i + k];
        double col[3];
        for (int k = 0; k < 3; ++k) col[k] = y[4 + k] > 0.0 ? y[4 + k] : 0.0;
        const double cl = luminance(col);
        for (int k = 0; k < 3; ++k) f->frgb[3 * i + k] = p * (cl > 0.0 ? col[k] / cl : 1.0);
        f->fsolid[i] = y[7] > 0.0 ? y[7] : 0.0;
    }
    *filtered_total = total;
    *black = raw_black && total <= 0.0;
    return VEM_OK;
}

vem_result vem_frame_step(vem_frame *f, float *rgb, size_t width, size_t height,
                          const vem_frame_params *p, const double *points, size_t n_lights,
                          vem_frame_out *out, size_t *bad_index)
{
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (!f || !rgb || !p || !points || !out || !out->ids || !out->dirs || !out->rgb || !out->solid)
        return VEM_ERR_ARGUMENT;
    if (n_lights < 1 || n_lights > f->max_n || !params_ok(p)) return VEM_ERR_ARGUMENT;
    if (width == 0 || height == 0 || width > f->max_w || height > f->max_h) return VEM_ERR_SHAPE;
    const uint32_t n = (uint32_t)n_lights;   /* ≤ max_n */
    double total = 0.0;
    size_t changed = 0;
    vem_result r = vem_sampler_build(f->sampler, rgb, width, height, p->layout, p->warp, p->sanitize,
                                     &total, &changed, bad_index);
    if (r != VEM_OK) return r;
    int raw_black = 0;
    r = vem_sampler_lights(f->sampler, rgb, p->estimator, points, n, p->iterations, f->dirs, f->rgb,
                           f->solid, &raw_black);
    if (r != VEM_OK) return r;
    double *lum = f->lum;
    for (uint32_t i = 0; i < n; ++i) {
        lum[i] = luminance(f->rgb + 3 * i);
        if (!isfinite(lum[i])) return VEM_ERR_NONFINITE;
    }
    const uint32_t restarted = restart_mask(f, p, n, lum);
    double filtered_total = total;
    int black = raw_black;
    const double *ld = f->dirs, *lr = f->rgb, *ls = f->solid;
    if (f->bank) {
        r = filter_lights(f, n, lum, raw_black, &filtered_total, &black);
        if (r != VEM_OK) return r;
        ld = f->fdirs; lr = f->frgb; ls = f->fsolid;
    }
    /* This frame's raw lights are the next frame's reference (committed once filtering worked). */
    memcpy(f->prev_lum, lum, sizeof(double) * n);
    memcpy(f->prev_dirs, f->dirs, sizeof(double) * 3 * n);
    f->prev_n = n;
    if (out->raw_dirs) memcpy(out->raw_dirs, f->dirs, sizeof(double) * 3 * n);
    if (out->raw_rgb) memcpy(out->raw_rgb, f->rgb, sizeof(double) * 3 * n);
    if (out->raw_solid) memcpy(out->raw_solid, f->solid, sizeof(double) * n);
    size_t count = n;
    double eps = 0.0;
    if (p->cluster_q > 0) {
        const double area = p->layout == VEM_MAP_POLAR_HEMI ? 2.0 : 4.0;
        const double sq = sqrt(area / (double)p->cluster_q);
        eps = p->cluster_c_f * asin(sq < 1.0 ? sq : 1.0);
        if (eps > VEM_PI) eps = VEM_PI;
        uint32_t *labels = out->labels ? out->labels : f->labels;
        r = vem_cluster_lights(f->clusterer, n, ld, lr, ls, eps, p->cluster_q, labels, f->first,
                               out->dirs, out->rgb, out->solid, &count, NULL);
        if (r != VEM_OK) return r;
        for (size_t c = 0; c < count; ++c) out->ids[c] = (int64_t)f->first[c];
    } else {
        for (uint32_t i = 0; i < n; ++i) out->ids[i] = (int64_t)i;
        memcpy(out->dirs, ld, sizeof(double) * 3 * n);
        memcpy(out->rgb, lr, sizeof(double) * 3 * n);
        memcpy(out->solid, ls, sizeof(double) * n);
    }
    out->count = count;
    out->restarted = restarted;
    out->delay_frames = f->delay;
    out->total = total;
    out->filtered_total = filtered_total;
    out->eps = eps;
    out->sanitized = changed;
    out->raw_black = raw_black;
    out->black = black;
    return VEM_OK;
}

/* Saved state: header, the previous frame's raw lights, then each bank's own saved state. */
#define FRAME_STATE_MAGIC 0x53524656u   /* "VFRS" */
#define FRAME_STATE_VERSION 1u

typedef struct {
    uint32_t magic, version, capacity, prev_n;
    uint64_t bank_size, total_size;
} frame_state_header;

size_t vem_frame_state_size(const vem_frame *f)
{
    if (!f) return 0;
    return sizeof(frame_state_header) + sizeof(double) * 4 * (size_t)f->prev_n +
           vem_filter_bank_state_size(f->bank) + vem_filter_bank_state_size(f->total_bank);
}

vem_result vem_frame_state_save(const vem_frame *f, void *buf, size_t size)
{
    if (!f || !buf || size != vem_frame_state_size(f)) return VEM_ERR_ARGUMENT;
    frame_state_header h = {FRAME_STATE_MAGIC, FRAME_STATE_VERSION, f->capacity, f->prev_n,
                            vem_filter_bank_state_size(f->bank), vem_filter_bank_state_size(f->total_bank)};
    unsigned char *p = buf;
    memcpy(p, &h, sizeof h); p += sizeof h;
    memcpy(p, f->prev_dirs, sizeof(double) * 3 * f->prev_n); p += sizeof(double) * 3 * f->prev_n;
    memcpy(p, f->prev_lum, sizeof(double) * f->prev_n); p += sizeof(double) * f->prev_n;
    vem_result r = VEM_OK;
    if (f->bank) r = vem_filter_bank_state_save(f->bank, p, h.bank_size);
    p += h.bank_size;
    if (r == VEM_OK && f->total_bank) r = vem_filter_bank_state_save(f->total_bank, p, h.total_size);
    return r;
}

vem_result vem_frame_state_load(vem_frame *f, const void *buf, size_t size)
{
    if (!f || !buf || size < sizeof(frame_state_header)) return VEM_ERR_ARGUMENT;
    frame_state_header h;
    const unsigned char *p = buf;
    memcpy(&h, p, sizeof h); p += sizeof h;
    if (h.magic != FRAME_STATE_MAGIC || h.version != FRAME_STATE_VERSION || h.capacity != f->capacity ||
        h.prev_n > f->max_n || h.bank_size != vem_filter_bank_state_size(f->bank) ||
        h.total_size != vem_filter_bank_state_size(f->total_bank))
        return VEM_ERR_ARGUMENT;
    const size_t lights = sizeof(double) * 4 * (size_t)h.prev_n;
    if (size != sizeof h + lights + h.bank_size + h.total_size) return VEM_ERR_ARGUMENT;
    const unsigned char *banks = p + lights;
    /* The banks check their own headers: load them first so a refused state changes nothing. */
    unsigned char *undo = NULL;
    if (f->bank) {
        undo = malloc(h.bank_size);
        if (!undo) return VEM_ERR_NOMEM;
        vem_filter_bank_state_save(f->bank, undo, h.bank_size);
        if (vem_filter_bank_state_load(f->bank, banks, h.bank_size) != VEM_OK) { free(undo); return VEM_ERR_ARGUMENT; }
        if (vem_filter_bank_state_load(f->total_bank, banks + h.bank_size, h.total_size) != VEM_OK) {
            vem_filter_bank_state_load(f->bank, undo, h.bank_size);
            free(undo);
            return VEM_ERR_ARGUMENT;
        }
        free(undo);
    }
    memcpy(f->prev_dirs, p, sizeof(double) * 3 * h.prev_n);
    memcpy(f->prev_lum, p + sizeof(double) * 3 * h.prev_n, sizeof(double) * h.prev_n);
    f->prev_n = h.prev_n;
    return VEM_OK;
}
