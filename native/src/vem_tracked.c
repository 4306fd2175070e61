/*
 * Soft power-weighted cells of the 'tracked' estimator (vem_cells_*): exact nearest-two search
 * through tile caps, soft shares, cell sums, Lloyd steps and cell spread.
 * Oracle: vem_lights/core/sampling/estimator_tracked.py (soft_assign, cell_sums, _relax, _spread).
 */
#include "vem.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Tiles: coarse ones pick candidates among all lights, fine ones among their coarse tile's. */
#define COARSE 16u
#define FINE 4u
/* |computed dot − true cosine| for vectors unit to VEM_CELLS_UNIT_TOLERANCE, with room. */
#define DOT_SLACK (2.0 * VEM_CELLS_UNIT_TOLERANCE + 1e-12)
/* Angle (rad) added to every candidate bound: a light beyond it is ≥ 1 − cos(1e-3) ≈ 5e-7 in
 * dot below two others at every pixel, far above DOT_SLACK, so it can never be first or second. */
#define ANGLE_MARGIN 1e-3

#define TRACK_PI 3.14159265358979323846

static const double LUM[3] = {0.2126, 0.7152, 0.0722};

typedef struct tile {
    double c[3];      /* unit centre */
    double r;         /* upper bound of the angle from c to any pixel centre of the tile */
    double cos_reach, sin_reach;   /* of R = min(π, 2r + ANGLE_MARGIN) */
    double cos_r, sin_r;
    double half_size; /* half the largest angular size of its pixels */
    uint32_t begin;   /* coarse: first fine tile; fine: first pixel (tile order) */
    uint32_t end;
} tile;

struct vem_cells {
    uint32_t w, h, cap;
    uint64_t n;                     /* pixels */
    /* Pixels in tile order (fine tiles contiguous, coarse tiles contiguous). */
    double *px, *py, *pz, *size, *size2, *omega;   /* size2 = size² */
    uint32_t *idx;                  /* row-major index of each tile-order pixel */
    tile *coarse, *fine;
    uint32_t n_coarse, n_fine;
    /* Per-frame work, cap lights each. */
    double *lx, *ly, *lz;           /* current directions, SoA */
    double *dots;
    uint32_t *clist, *flist;
    double *cx, *cy, *cz;           /* coarse candidates' directions, gathered */
    double *fx, *fy, *fz;           /* fine candidates' directions, gathered */
    double *acc;                    /* cap × 8 cell sums */
    double *tsum;                   /* n_fine × 8: the frame's sums over each fine tile */
    double *work;                   /* cap × 3 directions being relaxed */
    /* The last final assignment, for a next step that starts from its lights (the tracked
     * case): per fine tile its whole-tile light or UINT32_MAX, per pixel (tile order) first,
     * second, share; valid for cache_m lights cache_dirs with flag cache_soft. */
    uint32_t *cache_tile, *cache_a, *cache_b;
    double *cache_w, *cache_dirs;
    uint32_t cache_m;
    int cache_soft;
};

static int unit_ok(double x, double y, double z)
{
    double q = x * x + y * y + z * z;
    return fabs(q - 1.0) <= VEM_CELLS_UNIT_TOLERANCE;
}

static int finite3(double x, double y, double z) { return isfinite(x) && isfinite(y) && isfinite(z); }

static void reach(tile *t)
{
    const double R = 2.0 * t->r + ANGLE_MARGIN;
    t->cos_r = cos(t->r);
    t->sin_r = sin(t->r);
    t->cos_reach = R >= TRACK_PI ? -1.0 : cos(R);
    t->sin_reach = R >= TRACK_PI ? 0.0 : sin(R);
}

/* Bounding cap of pixels [b, e) (tile order): normalised mean, then the largest angle to it,
 * taken from a dot lowered by DOT_SLACK so that it bounds the true angle. */
static void cap_of(const vem_cells *c, uint32_t b, uint32_t e, tile *t)
{
    double s[3] = {0, 0, 0};
    for (uint32_t i = b; i < e; ++i) { s[0] += c->px[i]; s[1] += c->py[i]; s[2] += c->pz[i]; }
    double nr = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if (!(nr > 1e-6)) {         /* pixels spread all round: any unit centre with r = π */
        t->c[0] = 0; t->c[1] = 0; t->c[2] = 1; t->r = TRACK_PI;
        reach(t);
        return;
    }
    for (int k = 0; k < 3; ++k) t->c[k] = s[k] / nr;
    double lo = 1.0;
    for (uint32_t i = b; i < e; ++i) {
        double d = t->c[0] * c->px[i] + t->c[1] * c->py[i] + t->c[2] * c->pz[i];
        if (d < lo) lo = d;
    }
    lo -= DOT_SLACK;
    t->r = lo <= -1.0 ? TRACK_PI : acos(lo);
    reach(t);
}

void vem_cells_free(vem_cells *c)
{
    if (!c) return;
    free(c->px); free(c->py); free(c->pz); free(c->size); free(c->size2); free(c->omega); free(c->idx);
    free(c->coarse); free(c->fine);
    free(c->lx); free(c->ly); free(c->lz); free(c->dots); free(c->clist); free(c->flist);
    free(c->cx); free(c->cy); free(c->cz); free(c->fx); free(c->fy); free(c->fz); free(c->acc); free(c->tsum); free(c->work);
    free(c->cache_tile); free(c->cache_a); free(c->cache_b); free(c->cache_w); free(c->cache_dirs);
    free(c);
}

uint32_t vem_cells_capacity(const vem_cells *c) { return c ? c->cap : 0; }
uint64_t vem_cells_pixels(const vem_cells *c) { return c ? c->n : 0; }

vem_result vem_cells_alloc(uint32_t width, uint32_t height, const double *pix, const double *size,
                           const double *omega, uint32_t max_lights, vem_cells **out,
                           uint64_t *bad_pixel)
{
    if (bad_pixel) *bad_pixel = UINT64_MAX;
    if (!out) return VEM_ERR_ARGUMENT;
    *out = NULL;
    if (!pix || !size || !omega || max_lights < 1 || max_lights > VEM_CELLS_MAX_LIGHTS)
        return VEM_ERR_ARGUMENT;
    if (width < 1 || height < 1 || width > VEM_MAX_MAP_SIDE || height > VEM_MAX_MAP_SIDE)
        return VEM_ERR_SHAPE;
    const uint64_t n = (uint64_t)width * height;
    if (n >= UINT32_MAX) return VEM_ERR_SHAPE;
    for (uint64_t i = 0; i < n; ++i) {
        const double *p = pix + 3 * i;
        if (!finite3(p[0], p[1], p[2]) || !isfinite(size[i]) || !isfinite(omega[i])) {
            if (bad_pixel) *bad_pixel = i;
            return VEM_ERR_NONFINITE;
        }
        if (!unit_ok(p[0], p[1], p[2]) || !(size[i] > 0) || !(omega[i] >= 0)) {
            if (bad_pixel) *bad_pixel = i;
            return VEM_ERR_ARGUMENT;
        }
    }
    vem_cells *c = calloc(1, sizeof *c);
    if (!c) return VEM_ERR_NOMEM;
    c->w = width; c->h = height; c->n = n; c->cap = max_lights;
    const uint32_t ncr = (height + COARSE - 1) / COARSE, ncc = (width + COARSE - 1) / COARSE;
    const uint32_t nfr = (height + FINE - 1) / FINE, nfc = (width + FINE - 1) / FINE;
    c->n_coarse = ncr * ncc;
    const size_t nd = (size_t)n, nl = max_lights;
    c->px = malloc(nd * sizeof(double)); c->py = malloc(nd * sizeof(double));
    c->pz = malloc(nd * sizeof(double)); c->size = malloc(nd * sizeof(double));
    c->size2 = malloc(nd * sizeof(double));
    c->omega = malloc(nd * sizeof(double)); c->idx = malloc(nd * sizeof(uint32_t));
    c->coarse = malloc((size_t)c->n_coarse * sizeof(tile));
    c->fine = malloc((size_t)nfr * nfc * sizeof(tile));   /* bound: coarse edges cut no more */
    c->tsum = malloc((size_t)nfr * nfc * 8 * sizeof(double));
    c->lx = malloc(nl * sizeof(double)); c->ly = malloc(nl * sizeof(double));
    c->lz = malloc(nl * sizeof(double)); c->dots = malloc(nl * sizeof(double));
    c->clist = malloc(nl * sizeof(uint32_t)); c->flist = malloc(nl * sizeof(uint32_t));
    c->cx = malloc(nl * sizeof(double)); c->cy = malloc(nl * sizeof(double));
    c->cz = malloc(nl * sizeof(double)); c->fx = malloc(nl * sizeof(double)); c->fy = malloc(nl * sizeof(double));
    c->fz = malloc(nl * sizeof(double)); c->acc = malloc(nl * 8 * sizeof(double));
    c->work = malloc(nl * 3 * sizeof(double));
    c->cache_tile = malloc((size_t)nfr * nfc * sizeof(uint32_t));
    c->cache_a = malloc(nd * sizeof(uint32_t)); c->cache_b = malloc(nd * sizeof(uint32_t));
    c->cache_w = malloc(nd * sizeof(double)); c->cache_dirs = malloc(nl * 3 * sizeof(double));
    if (!c->px || !c->py || !c->pz || !c->size || !c->size2 || !c->omega || !c->idx || !c->coarse || !c->fine ||
        !c->lx || !c->ly || !c->lz || !c->dots || !c->clist || !c->flist || !c->cx || !c->cy || !c->cz || !c->fx || !c->fy ||
        !c->fz || !c->acc || !c->tsum || !c->work ||
        !c->cache_tile || !c->cache_a || !c->cache_b || !c->cache_w || !c->cache_dirs) {
        vem_cells_free(c);
        return VEM_ERR_NOMEM;
    }
    /* Lay the pixels out tile by tile; COARSE is a multiple of FINE so fine tiles nest. */
    uint32_t k = 0, nf = 0;
    for (uint32_t tr = 0; tr < ncr; ++tr)
        for (uint32_t tc = 0; tc < ncc; ++tc) {
            tile *ct = &c->coarse[tr * ncc + tc];
            ct->begin = nf;
            const uint32_t r0 = tr * COARSE, c0 = tc * COARSE;
            const uint32_t r1 = r0 + COARSE < height ? r0 + COARSE : height;
            const uint32_t c1 = c0 + COARSE < width ? c0 + COARSE : width;
            const uint32_t kc = k;
            for (uint32_t fr = r0; fr < r1; fr += FINE)
                for (uint32_t fc = c0; fc < c1; fc += FINE) {
                    tile *ft = &c->fine[nf++];
                    ft->begin = k;
                    const uint32_t rr = fr + FINE < r1 ? fr + FINE : r1;
                    const uint32_t cc = fc + FINE < c1 ? fc + FINE : c1;
                    for (uint32_t y = fr; y < rr; ++y)
                        for (uint32_t x = fc; x < cc; ++x) {
                            const uint64_t i = (uint64_t)y * width + x;
                            c->px[k] = pix[3 * i]; c->py[k] = pix[3 * i + 1]; c->pz[k] = pix[3 * i + 2];
                            c->size[k] = size[i]; c->size2[k] = size[i] * size[i]; c->omega[k] = omega[i]; c->idx[k] = (uint32_t)i;
                            ++k;
                        }
                    ft->end = k;
                    cap_of(c, ft->begin, ft->end, ft);
                    ft->half_size = 0;
                    for (uint32_t q = ft->begin; q < ft->end; ++q)
                        if (0.5 * c->size[q] > ft->half_size) ft->half_size = 0.5 * c->size[q];
                }
            ct->end = nf;
            cap_of(c, kc, k, ct);
        }
    c->n_fine = nf;
    *out = c;
    return VEM_OK;
}

/* Check m light directions; VEM_OK or the error with *bad set. */
static vem_result check_lights(const vem_cells *c, const double *d, uint32_t m, uint32_t *bad)
{
    if (bad) *bad = UINT32_MAX;
    if (!c || !d || m < 1 || m > c->cap) return VEM_ERR_ARGUMENT;
    for (uint32_t j = 0; j < m; ++j) {
        const double *v = d + 3 * (size_t)j;
        if (!finite3(v[0], v[1], v[2])) { if (bad) *bad = j; return VEM_ERR_NONFINITE; }
        if (!unit_ok(v[0], v[1], v[2])) { if (bad) *bad = j; return VEM_ERR_ARGUMENT; }
    }
    return VEM_OK;
}

static void load_lights(vem_cells *c, const double *d, uint32_t m)
{
    for (uint32_t j = 0; j < m; ++j) {
        c->lx[j] = d[3 * j]; c->ly[j] = d[3 * j + 1]; c->lz[j] = d[3 * j + 2];
    }
}

/*
 * Positions (ascending, into out) of the n lights X, Y, Z (SoA) that may be among the `rank`
 * (1 or 2) nearest at some pixel of tile t; returns the count. With a_k the angle from the
 * centre to the rank-th nearest of them, every pixel has `rank` lights within a_k + r, and a
 * light farther than a_k + 2r from the centre is farther than that from every pixel.
 */
static inline void top2_add(double d, double *b1, double *b2)
{
    const double lo = d < *b1 ? d : *b1;
    *b2 = lo > *b2 ? lo : *b2;
    *b1 = d > *b1 ? d : *b1;
}

static uint32_t candidates(double *dots, const tile *t, const double *X, const double *Y,
                           const double *Z, uint32_t n, int rank, uint32_t *out)
{
    const double cx = t->c[0], cy = t->c[1], cz = t->c[2];
    for (uint32_t i = 0; i < n; ++i) dots[i] = cx * X[i] + cy * Y[i] + cz * Z[i];
    /* The two largest values: min/max without branches, in four independent lanes so that the
     * chain latency overlaps, then merged. */
    double l1[4] = {-INFINITY, -INFINITY, -INFINITY, -INFINITY};
    double l2[4] = {-INFINITY, -INFINITY, -INFINITY, -INFINITY};
    uint32_t i = 0;
    for (; i + 4 <= n; i += 4)
        for (int e = 0; e < 4; ++e) top2_add(dots[i + e], &l1[e], &l2[e]);
    for (; i < n; ++i) top2_add(dots[i], &l1[0], &l2[0]);
    double b1 = -INFINITY, b2 = -INFINITY;
    for (int e = 0; e < 4; ++e) { top2_add(l1[e], &b1, &b2); top2_add(l2[e], &b1, &b2); }
    /* Bound: cos(a_k + R), R = 2r + margin, from cos a_k = dk and sin a_k (no trig per tile);
     * dk is lowered by DOT_SLACK so a_k bounds the true angle. */
    const double dk = (rank == 1 ? b1 : b2) - DOT_SLACK;
    uint32_t k = 0;
    if (dk <= -t->cos_reach) {          /* a_k + R ≥ π: every light may be near */
        for (i = 0; i < n; ++i) out[k++] = i;
        return k;
    }
    const double cl = dk * t->cos_reach - sqrt(1.0 - dk * dk) * t->sin_reach - DOT_SLACK;
    for (i = 0; i < n; ++i) { out[k] = i; k += dots[i] >= cl; }
    return k;
}

/* Share of the first light: clip(½ + d/size, ½, 1), d = (d1 − d2)/|a − b| the sine of the
 * angle to the bisector; 1 for coincident lights. Most pixels lie beyond the band: the test
 * (d1 − d2)² > ¼ |a − b|² size² (a relative margin far above rounding) gives them 1 without the
 * square root and divisions, whose latency would otherwise stall every pixel. */
static inline double share(const vem_cells *c, uint32_t a, uint32_t b, double d1, double d2, uint32_t k)
{
    const double ex = c->lx[a] - c->lx[b], ey = c->ly[a] - c->ly[b], ez = c->lz[a] - c->lz[b];
    const double sep2 = ex * ex + ey * ey + ez * ez, t = d1 - d2;
    if (t * t > 0.2500001 * sep2 * c->size2[k]) return 1.0;
    const double sep = sqrt(sep2);
    if (!(sep > 0)) return 1.0;
    const double w = 0.5 + (t / sep) / c->size[k];
    return w < 0.5 ? 0.5 : (w > 1.0 ? 1.0 : w);
}

/* What one pass does with each pixel's assignment. */
typedef enum pass_kind { PASS_RELAX, PASS_FINAL, PASS_ASSIGN } pass_kind;

typedef struct pass_io {
    const double *rgb;   /* P × 3, rgb·Ω per pixel (W/m²) */
    int32_t *first, *second;
    double *weight;
} pass_io;

/* Add pixel k (tile order) to cells a (share w) and b (1 − w), or record its assignment. */
static inline void emit(vem_cells *c, pass_kind kind, const pass_io *io, uint32_t k, uint32_t a,
                 uint32_t b, double w)
{
    const uint32_t i = c->idx[k];
    if (kind == PASS_ASSIGN) {
        io->first[i] = (int32_t)a; io->second[i] = (int32_t)b; io->weight[i] = w;
        return;
    }
    const double *p = io->rgb + 3 * (size_t)i;
    const double om = c->omega[k], r = p[0], g = p[1], bl = p[2];
    const double lum = r * LUM[0] + g * LUM[1] + bl * LUM[2];
    /* b's share is added even when it is 0 (adds nothing; a branch would mispredict). */
    const double u = 1.0 - w;
    if (kind == PASS_RELAX) {
        const double v0 = lum * c->px[k], v1 = lum * c->py[k], v2 = lum * c->pz[k];
        double *A = c->acc + 3 * (size_t)a;
        A[0] += v0 * w; A[1] += v1 * w; A[2] += v2 * w;
        double *B = c->acc + 3 * (size_t)b;
        B[0] += v0 * u; B[1] += v1 * u; B[2] += v2 * u;
        return;
    }
    const double v[8] = {lum * c->px[k], lum * c->py[k], lum * c->pz[k], r, g, bl, om, lum};
    double *A = c->acc + 8 * (size_t)a;
    for (int e = 0; e < 8; ++e) A[e] += v[e] * w;
    double *B = c->acc + 8 * (size_t)b;
    for (int e = 0; e < 8; ++e) B[e] += v[e] * u;
}

/*
 * The light that takes every pixel of fine tile t wholly (first, share 1), or UINT32_MAX when
 * that is not certain. With a the candidate nearest the centre, each other candidate j must
 * leave every pixel p beyond the soft band: p·(a − j) ≥ s·h with s = |a − j|, h half a pixel
 * size (0 for hard cells). Over the cap, min p·n̂ = cos(θ + r), θ the angle from the centre to
 * n̂ = (a − j)/s; the slack (1e-8 absolute, 1e-9 relative) covers the rounding of the dots, so
 * the pixel-by-pixel path would compute exactly this light and share 1.
 */
static uint32_t interior(const vem_cells *c, const tile *t, const uint32_t *fl, uint32_t nf, int soft)
{
    if (!(t->r < 0.5 * TRACK_PI)) return UINT32_MAX;
    const double cx = t->c[0], cy = t->c[1], cz = t->c[2];
    uint32_t a = fl[0];
    double best = -INFINITY;
    for (uint32_t i = 0; i < nf; ++i) {
        const double d = cx * c->fx[i] + cy * c->fy[i] + cz * c->fz[i];
        if (d > best) { best = d; a = fl[i]; }
    }
    const double h = soft ? t->half_size : 0.0, cr = t->cos_r, sr = t->sin_r;
    for (uint32_t i = 0; i < nf; ++i) {
        const uint32_t j = fl[i];
        if (j == a) continue;
        const double nx = c->lx[a] - c->fx[i], ny = c->ly[a] - c->fy[i], nz = c->lz[a] - c->fz[i];
        const double sep = sqrt(nx * nx + ny * ny + nz * nz);
        if (!(sep > 0)) return UINT32_MAX;
        const double cn = (cx * nx + cy * ny + cz * nz) / sep;
        if (!(cn > 0)) return UINT32_MAX;
        const double low = cn * cr - sqrt(cn < 1.0 ? 1.0 - cn * cn : 0.0) * sr;
        if (!(sep * (low - h - 1e-9) >= 1e-8)) return UINT32_MAX;
    }
    return a;
}

/* The frame's per-tile sums of what PASS_FINAL adds per pixel (vec 3, rgb 3, Ω, luminance);
 * returns nonzero when some value is negative, NaN or Inf (then the sums are not used). */
static int tile_sums(vem_cells *c, const double *rgb)
{
    int bad = 0;
    for (uint32_t t = 0; t < c->n_fine; ++t) {
        const tile *ft = &c->fine[t];
        double v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        for (uint32_t k = ft->begin; k < ft->end; ++k) {
            const double *p = rgb + 3 * (size_t)c->idx[k];
            bad |= !(p[0] >= 0.0 && p[0] <= DBL_MAX) | !(p[1] >= 0.0 && p[1] <= DBL_MAX) |
                   !(p[2] >= 0.0 && p[2] <= DBL_MAX);
            const double lum = p[0] * LUM[0] + p[1] * LUM[1] + p[2] * LUM[2];
            v[0] += lum * c->px[k]; v[1] += lum * c->py[k]; v[2] += lum * c->pz[k];
            v[3] += p[0]; v[4] += p[1]; v[5] += p[2]; v[6] += c->omega[k]; v[7] += lum;
        }
        memcpy(c->tsum + 8 * (size_t)t, v, sizeof v);
    }
    return bad;
}

/* One assignment of every pixel to the m lights loaded in c->lx/ly/lz. */
static void run_pass(vem_cells *c, uint32_t m, int soft, pass_kind kind, const pass_io *io)
{
    if (kind != PASS_ASSIGN)
        memset(c->acc, 0, (size_t)m * (kind == PASS_RELAX ? 3 : 8) * sizeof(double));
    const int keep = kind == PASS_FINAL;    /* record the assignment for the next step */
    if (m == 1) {
        for (uint32_t k = 0; k < (uint32_t)c->n; ++k) {
            emit(c, kind, io, k, 0, 0, 1.0);
            if (keep) { c->cache_a[k] = 0; c->cache_b[k] = 0; c->cache_w[k] = 1.0; }
        }
        if (keep) for (uint32_t f = 0; f < c->n_fine; ++f) c->cache_tile[f] = UINT32_MAX;
        return;
    }
    const int rank = soft ? 2 : 1;
    for (uint32_t t = 0; t < c->n_coarse; ++t) {
        const tile *ct = &c->coarse[t];
        const uint32_t *cl = c->clist;
        const uint32_t nc = candidates(c->dots, ct, c->lx, c->ly, c->lz, m, rank, c->clist);
        for (uint32_t i = 0; i < nc; ++i) {
            c->cx[i] = c->lx[cl[i]]; c->cy[i] = c->ly[cl[i]]; c->cz[i] = c->lz[cl[i]];
        }
        for (uint32_t f = ct->begin; f < ct->end; ++f) {
            const tile *ft = &c->fine[f];
            uint32_t *fl = c->flist;
            const uint32_t nf = candidates(c->dots, ft, c->cx, c->cy, c->cz, nc, rank, fl);
            const double *fx = c->fx, *fy = c->fy, *fz = c->fz;
            for (uint32_t i = 0; i < nf; ++i) {
                const uint32_t q = fl[i];
                c->fx[i] = c->cx[q]; c->fy[i] = c->cy[q]; c->fz[i] = c->cz[q];
                fl[i] = cl[q];
            }
            if (kind != PASS_ASSIGN) {         /* a tile inside one cell: add its sums */
                const uint32_t a = interior(c, ft, fl, nf, soft);
                if (keep) c->cache_tile[f] = a;
                if (a != UINT32_MAX) {
                    const int nv = kind == PASS_RELAX ? 3 : 8;
                    const double *T = c->tsum + 8 * (size_t)f;
                    double *A = c->acc + (size_t)nv * a;
                    for (int e = 0; e < nv; ++e) A[e] += T[e];
                    continue;
                }
            }
            for (uint32_t k = ft->begin; k < ft->end; ++k) {
                const double x = c->px[k], y = c->py[k], z = c->pz[k];
                /* Ascending index with strict > keeps the lowest index on ties, like argmax. */
                double d1 = -INFINITY, d2 = -INFINITY;
                uint32_t a = 0, b = 0;
                for (uint32_t i = 0; i < nf; ++i) {
                    const double d = x * fx[i] + y * fy[i] + z * fz[i];
                    if (d > d2) {
                        if (d > d1) { d2 = d1; b = a; d1 = d; a = fl[i]; }
                        else { d2 = d; b = fl[i]; }
                    }
                }
                if (!soft) b = a;
                const double w = soft ? share(c, a, b, d1, d2, k) : 1.0;
                emit(c, kind, io, k, a, b, w);
                if (keep) { c->cache_a[k] = a; c->cache_b[k] = b; c->cache_w[k] = w; }
            }
        }
    }
}

/* A relaxation pass on the recorded assignment: the same additions in the same order as
 * run_pass(PASS_RELAX) on the lights it was recorded for, without the search. */
static void relax_cached(vem_cells *c, uint32_t m, const pass_io *io)
{
    memset(c->acc, 0, (size_t)m * 3 * sizeof(double));
    for (uint32_t f = 0; f < c->n_fine; ++f) {
        const tile *ft = &c->fine[f];
        const uint32_t a = c->cache_tile[f];
        if (a != UINT32_MAX) {
            const double *T = c->tsum + 8 * (size_t)f;
            double *A = c->acc + 3 * (size_t)a;
            for (int e = 0; e < 3; ++e) A[e] += T[e];
            continue;
        }
        for (uint32_t k = ft->begin; k < ft->end; ++k)
            emit(c, PASS_RELAX, io, k, c->cache_a[k], c->cache_b[k], c->cache_w[k]);
    }
}

vem_result vem_cells_assign(vem_cells *c, const double *dirs, uint32_t m, int soft,
                            int32_t *first, int32_t *second, double *weight, uint32_t *bad_light)
{
    vem_result r = check_lights(c, dirs, m, bad_light);
    if (r != VEM_OK) return r;
    if (!first || !second || !weight) return VEM_ERR_ARGUMENT;
    load_lights(c, dirs, m);
    const pass_io io = {NULL, first, second, weight};
    run_pass(c, m, soft, PASS_ASSIGN, &io);
    return VEM_OK;
}

/* First bad pixel of the map (row-major): the error, with *bad set. */
static vem_result first_bad(const vem_cells *c, const double *rgb, uint64_t *bad)
{
    for (size_t i = 0; i < 3 * (size_t)c->n; ++i) {
        if (isfinite(rgb[i]) && rgb[i] >= 0.0) continue;
        if (bad) *bad = i / 3;
        return isfinite(rgb[i]) ? VEM_ERR_NEGATIVE : VEM_ERR_NONFINITE;
    }
    return VEM_ERR_NONFINITE;   /* not reached: tile_sums saw one */
}

vem_result vem_cells_step(vem_cells *c, const double *rgb, const double *dirs_in, uint32_t m,
                          uint32_t iterations, int soft, double *dirs_out, double *rgb_out,
                          double *solid_out, double *spread_out, uint32_t *bad_light,
                          uint64_t *bad_pixel)
{
    if (bad_pixel) *bad_pixel = UINT64_MAX;
    vem_result r = check_lights(c, dirs_in, m, bad_light);
    if (r != VEM_OK) return r;
    if (!rgb || !dirs_out || !rgb_out || !solid_out || !spread_out ||
        iterations > VEM_CELLS_MAX_ITERATIONS)
        return VEM_ERR_ARGUMENT;
    if (tile_sums(c, rgb)) return first_bad(c, rgb, bad_pixel);
    double *d = c->work;
    memcpy(d, dirs_in, (size_t)m * 3 * sizeof(double));
    const pass_io io = {rgb, NULL, NULL, NULL};
    /* Tracking starts from the lights the last step ended with: its assignment is reused. */
    const int cached = c->cache_m == m && c->cache_soft == soft &&
                       memcmp(dirs_in, c->cache_dirs, (size_t)m * 3 * sizeof(double)) == 0;
    for (uint32_t it = 0; it < iterations; ++it) {
        load_lights(c, d, m);
        if (it == 0 && cached) relax_cached(c, m, &io);
        else run_pass(c, m, soft, PASS_RELAX, &io);
        for (uint32_t j = 0; j < m; ++j) {
            const double *v = c->acc + 3 * (size_t)j;
            const double nr = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if (nr > 0 && nr <= DBL_MAX) { d[3 * j] = v[0] / nr; d[3 * j + 1] = v[1] / nr; d[3 * j + 2] = v[2] / nr; }
        }
    }
    load_lights(c, d, m);
    run_pass(c, m, soft, PASS_FINAL, &io);
    for (uint32_t j = 0; j < m; ++j) {
        const double *v = c->acc + 8 * (size_t)j;
        const double nr = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        const double s = v[7] - nr;
        rgb_out[3 * j] = v[3]; rgb_out[3 * j + 1] = v[4]; rgb_out[3 * j + 2] = v[5];
        solid_out[j] = v[6];
        spread_out[j] = s > 0 ? s : 0.0;
    }
    memcpy(c->cache_dirs, d, (size_t)m * 3 * sizeof(double));
    c->cache_m = m;
    c->cache_soft = soft;
    memcpy(dirs_out, d, (size_t)m * 3 * sizeof(double));
    return VEM_OK;
}
