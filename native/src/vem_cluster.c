/* Greedy light clustering in sequence order (paper 4.3) over a spherical grid of our own. */
#include "vem.h"
#include "vem_constants.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define GRID_ROWS_MAX 64     /* bands uniform in z (equal area) */
#define GRID_COLS_MAX 128    /* sectors uniform in azimuth */
#define MARGIN 1e-9          /* widens cap bounds past rounding of acos/atan2 */

struct vem_clusterer {
    uint32_t capacity;
    uint32_t *cell_of;       /* capacity: grid cell of each light */
    uint32_t *items;         /* capacity: light indices sorted by cell, ascending in each */
    uint32_t *start;         /* GRID_ROWS_MAX·GRID_COLS_MAX + 1: first item of each cell */
    double *phi;             /* capacity: pseudo-azimuth in [0, 4) */
    double *acc;             /* capacity × 7: weighted sum xyz, plain sum xyz, weight */
};

vem_result vem_clusterer_alloc(const vem_clusterer_options *options, vem_clusterer **out)
{
    if (!out) return VEM_ERR_ARGUMENT;
    *out = NULL;
    if (!options || options->struct_size != sizeof *options) return VEM_ERR_ARGUMENT;
    const size_t capacity = options->capacity;
    if (capacity < 1 || capacity > VEM_CLUSTER_MAX_LIGHTS) return VEM_ERR_ARGUMENT;
    vem_clusterer *c = calloc(1, sizeof *c);
    if (!c) return VEM_ERR_NOMEM;
    c->capacity = (uint32_t)capacity;   /* ≤ VEM_CLUSTER_MAX_LIGHTS */
    c->cell_of = malloc(sizeof(uint32_t) * capacity);
    c->items = malloc(sizeof(uint32_t) * capacity);
    c->start = malloc(sizeof(uint32_t) * (GRID_ROWS_MAX * GRID_COLS_MAX + 1));
    c->phi = malloc(sizeof(double) * capacity);
    c->acc = malloc(sizeof(double) * 7 * capacity);
    if (!c->cell_of || !c->items || !c->start || !c->phi || !c->acc) {
        vem_clusterer_free(c);
        return VEM_ERR_NOMEM;
    }
    *out = c;
    return VEM_OK;
}

void vem_clusterer_free(vem_clusterer *c)
{
    if (!c) return;
    free(c->cell_of); free(c->items); free(c->start); free(c->phi); free(c->acc);
    free(c);
}

static uint32_t clamp_index(double v, uint32_t n)
{
    if (!(v > 0.0)) return 0;
    if (v >= (double)n) return n - 1;
    return (uint32_t)v;
}

static uint32_t row_of(double z, uint32_t rows) { return clamp_index((1.0 - z) * 0.5 * rows, rows); }

/* Pseudo-azimuth in [0, 4): strictly increasing with atan2(y, x) over [0, 2π), no trig.
 * Sectors are uniform in it (so up to √2 uneven in angle), and cap bounds are mapped
 * through the same function, which keeps the search conservative. */
static double pseudo_azimuth(double x, double y)
{
    const double s = fabs(x) + fabs(y);
    if (!(s > 0.0)) return 0.0;
    return y >= 0.0 ? 1.0 - x / s : 3.0 + x / s;
}

static uint32_t col_of(double p, uint32_t cols) { return clamp_index(p * 0.25 * cols, cols); }

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

vem_result vem_cluster_lights(vem_clusterer *cl, size_t n_lights, const double *dirs, const double *rgb,
                              const double *solid, double eps, size_t max_clusters_in,
                              uint32_t *labels, uint32_t *first, double *dir_out, double *rgb_out,
                              double *solid_out, size_t *n_clusters, size_t *bad_index)
{
    if (n_clusters) *n_clusters = 0;
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (!cl || !n_clusters || max_clusters_in < 1 || !(eps >= 0.0 && eps <= VEM_PI)) return VEM_ERR_ARGUMENT;
    if (n_lights > cl->capacity) return VEM_ERR_ARGUMENT;
    /* n ≤ capacity < 2^32; more clusters than lights can never be opened. */
    const uint32_t n = (uint32_t)n_lights;
    const uint32_t max_clusters = max_clusters_in > n ? n : (uint32_t)max_clusters_in;
    if (n == 0) return VEM_OK;
    if (!dirs || !rgb || !labels || !first || !dir_out || !rgb_out || !solid_out) return VEM_ERR_ARGUMENT;
    for (size_t i = 0; i < (size_t)n * 3; ++i)
        if (!isfinite(dirs[i]) || !isfinite(rgb[i])) {
            if (bad_index) *bad_index = i / 3;
            return VEM_ERR_NONFINITE;
        }
    if (solid)
        for (uint32_t i = 0; i < n; ++i) if (!isfinite(solid[i])) {
            if (bad_index) *bad_index = i;
            return VEM_ERR_NONFINITE;
        }

    /* Grid with cells about ε wide: bands uniform in z, sectors uniform in azimuth. */
    const double eps_g = eps > 1e-3 ? eps : 1e-3;
    uint32_t rows = (uint32_t)ceil(2.0 / eps_g), cols = (uint32_t)ceil(2.0 * VEM_PI / eps_g);
    if (rows > GRID_ROWS_MAX) rows = GRID_ROWS_MAX;
    if (cols > GRID_COLS_MAX) cols = GRID_COLS_MAX;
    if (rows < 1) rows = 1;
    if (cols < 1) cols = 1;
    const uint32_t cells = rows * cols;
    memset(cl->start, 0, sizeof(uint32_t) * (cells + 1));
    for (uint32_t i = 0; i < n; ++i) {
        const double *d = dirs + 3 * (size_t)i;
        cl->phi[i] = pseudo_azimuth(d[0], d[1]);
        cl->cell_of[i] = row_of(d[2], rows) * cols + col_of(cl->phi[i], cols);
        ++cl->start[cl->cell_of[i] + 1];
        labels[i] = UINT32_MAX;
    }
    for (uint32_t k = 0; k < cells; ++k) cl->start[k + 1] += cl->start[k];
    /* Counting sort, stable (ascending light order inside a cell); start[] is the cursor,
     * then shifted back to cell starts. */
    for (uint32_t i = 0; i < n; ++i) cl->items[cl->start[cl->cell_of[i]]++] = i;
    for (uint32_t k = cells; k > 0; --k) cl->start[k] = cl->start[k - 1];
    cl->start[0] = 0;

    const double cos_eps = cos(eps), sin_eps = sin(eps);
    uint32_t k = 0;
    for (uint32_t i = 0; i < n; ++i) {
        if (labels[i] != UINT32_MAX) continue;
        const double *d = dirs + 3 * (size_t)i;
        if (k == max_clusters) {
            /* No cluster left to open: join the one whose opening light is nearest. */
            uint32_t best = 0;
            double bd = -INFINITY;
            for (uint32_t c = 0; c < k; ++c) {
                const double v = dot3(dirs + 3 * (size_t)first[c], d);
                if (v > bd) { bd = v; best = c; }
            }
            labels[i] = best;
            continue;
        }
        first[k] = i;
        labels[i] = k;
        /* Cells that can hold a direction within ε, without trig: the z range of the cap is
         * cos(θ ± ε) = z cos ε ∓ sin θ sin ε; its azimuth range is ±Δφ with sin Δφ = sin ε / sin θ
         * unless the cap reaches a pole (θ ≤ ε or θ ≥ π − ε). Both widened by MARGIN. */
        const double zc = d[2] > 1.0 ? 1.0 : (d[2] < -1.0 ? -1.0 : d[2]);
        const double st = sqrt(1.0 - zc * zc);
        const int pole = zc >= cos_eps - MARGIN || zc <= -cos_eps + MARGIN;
        const double z_hi = pole && zc > 0 ? 1.0 : zc * cos_eps + st * sin_eps + MARGIN;
        const double z_lo = pole && zc < 0 ? -1.0 : zc * cos_eps - st * sin_eps - MARGIN;
        const uint32_t r0 = row_of(z_hi, rows), r1 = row_of(z_lo, rows);
        uint32_t c0 = 0, span = cols;
        const double rho = sqrt(d[0] * d[0] + d[1] * d[1]);
        const double sd = pole || !(rho > 0.0) ? 2.0 : sin_eps / st * (1.0 + MARGIN) + MARGIN;
        if (sd < 0.7 && cos_eps > 0.0) {   /* Δφ below ~44°: worth narrowing */
            const double cd = sqrt(1.0 - sd * sd), cx = d[0] / rho, cy = d[1] / rho;
            const double p_lo = pseudo_azimuth(cx * cd + cy * sd, cy * cd - cx * sd);
            const double p_hi = pseudo_azimuth(cx * cd - cy * sd, cy * cd + cx * sd);
            const uint32_t k0 = col_of(p_lo, cols), k1 = col_of(p_hi, cols);
            span = (p_hi >= p_lo ? k1 - k0 : k1 + cols - k0) + 1;
            c0 = k0;
            if (span >= cols) { span = cols; c0 = 0; }
        }
        for (uint32_t r = r0; r <= r1; ++r)
            for (uint32_t s = 0; s < span; ++s) {
                const uint32_t cell = r * cols + (c0 + s) % cols;
                for (uint32_t q = cl->start[cell]; q < cl->start[cell + 1]; ++q) {
                    const uint32_t j = cl->items[q];
                    if (j > i && labels[j] == UINT32_MAX && dot3(dirs + 3 * (size_t)j, d) >= cos_eps)
                        labels[j] = k;
                }
            }
        ++k;
    }

    /* Sums over members in light order: weighted and plain direction, rgb, solid angle. */
    memset(cl->acc, 0, sizeof(double) * 7 * k);
    memset(rgb_out, 0, sizeof(double) * 3 * k);
    memset(solid_out, 0, sizeof(double) * k);
    for (uint32_t j = 0; j < n; ++j) {
        const uint32_t c = labels[j];
        const double *d = dirs + 3 * (size_t)j, *p = rgb + 3 * (size_t)j;
        const double w = VEM_LUM_R * p[0] + VEM_LUM_G * p[1] + VEM_LUM_B * p[2];
        double *a = cl->acc + 7 * (size_t)c;
        for (int e = 0; e < 3; ++e) { a[e] += w * d[e]; a[3 + e] += d[e]; rgb_out[3 * c + e] += p[e]; }
        if (solid) solid_out[c] += solid[j];
    }
    for (uint32_t c = 0; c < k; ++c) {
        const double *a = cl->acc + 7 * (size_t)c;
        const double *cand[3] = {a, a + 3, dirs + 3 * (size_t)first[c]};
        double *o = dir_out + 3 * (size_t)c;
        o[0] = cand[2][0]; o[1] = cand[2][1]; o[2] = cand[2][2];
        for (int v = 0; v < 3; ++v) {
            const double nrm = sqrt(dot3(cand[v], cand[v]));
            if (nrm > 1e-12) {
                for (int e = 0; e < 3; ++e) o[e] = cand[v][e] / nrm;
                break;
            }
        }
    }
    *n_clusters = k;
    return VEM_OK;
}
