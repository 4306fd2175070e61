/*
 * Soft power-weighted cells of the 'tracked' estimator (vem_cells_*): exact nearest-two search
 * through tile caps, soft shares, cell sums, Lloyd steps and cell spread.
 * Oracle: vem_lights/core/sampling/estimator_tracked.py (soft_assign, cell_sums, _relax, _spread).
 *
 * Layout: pixels are stored tile by tile, each 4 × 4 fine tile in LANES = 16 slots (edge tiles
 * padded with copies of their first pixel, never summed), so that the nearest-two search runs
 * over a tile's 16 pixels at once in vector registers, and each frame's values are gathered
 * into that order once.
 */
#include "vem.h"
#include "vem_constants.h"
#include "vem_cpu.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Tiles: coarse ones pick candidates among all lights, fine ones among their coarse tile's. */
#define COARSE 16u
#define FINE 4u
#define LANES (FINE * FINE)
/* |computed dot − true cosine| for vectors unit to VEM_CELLS_UNIT_TOLERANCE, with room. */
#define DOT_SLACK (2.0 * VEM_CELLS_UNIT_TOLERANCE + 1e-12)
/* Angle (rad) added to every candidate bound: a light beyond it is ≥ 1 − cos(1e-3) ≈ 5e-7 in
 * dot below two others at every pixel, far above DOT_SLACK, so it can never be first or second. */
#define ANGLE_MARGIN 1e-3


/* The hot loops (centre_dots, nearest_two, shares) are written once and built twice, generic
 * and AVX2, the build picked per context at alloc (vem_simd_best, vem_cpu.h). Lane by lane
 * both do the same operations (no FMA is enabled, so none is contracted): the same bits. */
#if VEM_HAVE_AVX2
#define CELLS_DISPATCH(simd, name, ...) \
    ((simd) == VEM_SIMD_AVX2 ? name##_avx2(__VA_ARGS__) : name##_generic(__VA_ARGS__))
#define CELLS_BUILDS(name, params, ...) \
    static void name##_generic params { name##_body(__VA_ARGS__); } \
    VEM_TARGET_AVX2 static void name##_avx2 params { name##_body(__VA_ARGS__); }
#else
#define CELLS_DISPATCH(simd, name, ...) ((void)(simd), name##_generic(__VA_ARGS__))
#define CELLS_BUILDS(name, params, ...) \
    static void name##_generic params { name##_body(__VA_ARGS__); }
#endif

/* GCC 12's SLP vectoriser at -O3 drops the float rounding of a pair (float)(double · double)
 * widened again (the held share's float32 map); the functions that read pixels keep it off. */
#if defined(__GNUC__) && !defined(__clang__)
#define KEEP_ROUNDING __attribute__((optimize("no-tree-slp-vectorize")))
#else
#define KEEP_ROUNDING
#endif

static const double LUM[3] = {VEM_LUM_R, VEM_LUM_G, VEM_LUM_B};

typedef struct tile {
    double c[3];      /* unit centre */
    double r;         /* upper bound of the angle from c to any pixel centre of the tile */
    double cos_reach, sin_reach;   /* of R = min(π, 2r + ANGLE_MARGIN) */
    /* Sines of the least angle from c to a bisector that keeps every pixel of the tile on
     * one side of it (hard) or beyond its soft band too (soft): r, and r + asin(s/2) for the
     * tile's largest pixel size s, with margins; 2 when no bisector can (tile_owner). */
    double hard_sin, soft_sin;
    uint32_t begin;   /* coarse: first fine tile; fine: first slot (LANES · index) */
    uint32_t end;     /* coarse: past the last fine tile; fine: past the last real pixel */
} tile;

struct vem_cells {
    uint32_t w, h, cap;
    vem_simd simd;                  /* build of the hot loops (vem_cells_set_simd) */
    uint64_t n;                     /* pixels */
    /* Slots in tile order: LANES per fine tile, fine tiles of a coarse tile contiguous. */
    double *px, *py, *pz, *size, *omega;
    uint32_t *idx;                  /* row-major index of each slot's pixel */
    tile *coarse, *fine;
    uint32_t n_coarse, n_fine;
    /* The frame's values per slot (0 in padding): rgb·Ω (W/m²), its luminance and the first
     * moment (luminance × direction, or the caller's moment of the pixel's footprint). */
    double *vr, *vg, *vb, *vl, *vx, *vy, *vz;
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
     * case): per fine tile its whole-tile light or UINT32_MAX, per slot first, second, share;
     * valid for cache_m lights cache_dirs with flag cache_soft. */
    uint32_t *cache_tile, *cache_a, *cache_b;
    double *cache_w, *cache_dirs;
    uint32_t cache_m;
    int cache_soft;
    /* The frame being stepped when it is a float map (vem_cells_step_map / _shared): its pixels'
     * values are read from it where a tile is split between cells instead of being stored per
     * slot; valid during one call. map_sums: tsum holds the sums of the map the last call, a
     * vem_cells_step_shared, read (0 after any other call or one not declared the same frame). */
    const float *map_rgb;
    const uint8_t *map_mask;
    const double *map_held;
    int map_sums;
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
    t->cos_reach = R >= VEM_PI ? -1.0 : cos(R);
    t->sin_reach = R >= VEM_PI ? 0.0 : sin(R);
}

/*
 * A pixel p within r of the unit centre c lies at least β − r from a great circle that c lies
 * β from (on the same side), so with n = (a − j)/|a − j|, p·n ≥ sin(asin(c·n) − r) (|p| = 1
 * to 5e-10). p goes wholly to a (d = p·n ≥ s/2, share 1) when that is ≥ s/2: c·n ≥
 * sin(r + asin(s/2)). The relative 1e-4 on s/2 keeps the kernel's own test
 * (d² > 0.2500001 sep² s²) true under rounding; the 1e-6 rad keeps a hard argmax strict.
 */
static void bisector_sines(tile *t, double smax)
{
    const double half = 0.5 * smax * (1.0 + 1e-4);
    const double hard = t->r + 1e-6, soft = half >= 1.0 ? VEM_PI : t->r + asin(half) + 1e-6;
    t->hard_sin = hard >= 0.5 * VEM_PI ? 2.0 : sin(hard);
    t->soft_sin = soft >= 0.5 * VEM_PI ? 2.0 : sin(soft);
}

/* Bounding cap of the real pixels of fine tiles [f0, f1): normalised mean, then the largest
 * angle to it, taken from a dot lowered by DOT_SLACK so that it bounds the true angle. */
static void cap_of(const vem_cells *c, uint32_t f0, uint32_t f1, tile *t)
{
    double s[3] = {0, 0, 0};
    for (uint32_t f = f0; f < f1; ++f)
        for (uint32_t i = c->fine[f].begin; i < c->fine[f].end; ++i) {
            s[0] += c->px[i]; s[1] += c->py[i]; s[2] += c->pz[i];
        }
    double nr = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if (!(nr > 1e-6)) {         /* pixels spread all round: any unit centre with r = π */
        t->c[0] = 0; t->c[1] = 0; t->c[2] = 1; t->r = VEM_PI;
        reach(t);
        t->hard_sin = t->soft_sin = 2.0;
        return;
    }
    for (int k = 0; k < 3; ++k) t->c[k] = s[k] / nr;
    double lo = 1.0;
    for (uint32_t f = f0; f < f1; ++f)
        for (uint32_t i = c->fine[f].begin; i < c->fine[f].end; ++i) {
            double d = t->c[0] * c->px[i] + t->c[1] * c->py[i] + t->c[2] * c->pz[i];
            if (d < lo) lo = d;
        }
    lo -= DOT_SLACK;
    t->r = lo <= -1.0 ? VEM_PI : acos(lo);
    reach(t);
    double smax = 0.0;
    for (uint32_t f = f0; f < f1; ++f)
        for (uint32_t i = c->fine[f].begin; i < c->fine[f].end; ++i)
            smax = c->size[i] > smax ? c->size[i] : smax;
    bisector_sines(t, smax);
}

void vem_cells_free(vem_cells *c)
{
    if (!c) return;
    free(c->px); free(c->py); free(c->pz); free(c->size); free(c->omega); free(c->idx);
    free(c->coarse); free(c->fine); free(c->vr); free(c->vg); free(c->vb); free(c->vl);
    free(c->vx); free(c->vy); free(c->vz);
    free(c->lx); free(c->ly); free(c->lz); free(c->dots); free(c->clist); free(c->flist);
    free(c->cx); free(c->cy); free(c->cz); free(c->fx); free(c->fy); free(c->fz); free(c->acc); free(c->tsum); free(c->work);
    free(c->cache_tile); free(c->cache_a); free(c->cache_b); free(c->cache_w); free(c->cache_dirs);
    free(c);
}

vem_simd vem_cells_set_simd(vem_cells *c, vem_simd simd)
{
    if (!c) return VEM_SIMD_GENERIC;
    c->simd = vem_simd_clamp(simd);
    return c->simd;
}

size_t vem_cells_capacity(const vem_cells *c) { return c ? c->cap : 0; }
size_t vem_cells_pixels(const vem_cells *c) { return c ? (size_t)c->n : 0; }

static vem_result cells_alloc(uint32_t width, uint32_t height, const double *pix, const double *size,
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
    const uint32_t ncr = (height + COARSE - 1) / COARSE, ncc = (width + COARSE - 1) / COARSE;
    const uint32_t nfr = (height + FINE - 1) / FINE, nfc = (width + FINE - 1) / FINE;
    const uint64_t nslot = (uint64_t)nfr * nfc * LANES;   /* coarse edges cut no more tiles */
    if (n >= UINT32_MAX || nslot >= UINT32_MAX) return VEM_ERR_SHAPE;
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
    if (c) c->simd = vem_simd_best();
    if (!c) return VEM_ERR_NOMEM;
    c->w = width; c->h = height; c->n = n; c->cap = max_lights;
    c->n_coarse = ncr * ncc;
    const size_t ns = (size_t)nslot, nl = max_lights, nft = (size_t)nfr * nfc;
    c->px = malloc(ns * sizeof(double)); c->py = malloc(ns * sizeof(double));
    c->pz = malloc(ns * sizeof(double)); c->size = malloc(ns * sizeof(double));
    c->omega = malloc(ns * sizeof(double)); c->idx = malloc(ns * sizeof(uint32_t));
    c->vr = calloc(ns, sizeof(double)); c->vg = calloc(ns, sizeof(double));
    c->vb = calloc(ns, sizeof(double)); c->vl = calloc(ns, sizeof(double));
    c->vx = calloc(ns, sizeof(double)); c->vy = calloc(ns, sizeof(double));
    c->vz = calloc(ns, sizeof(double));
    c->coarse = malloc((size_t)c->n_coarse * sizeof(tile));
    c->fine = malloc(nft * sizeof(tile));
    c->tsum = malloc(nft * 8 * sizeof(double));
    c->lx = malloc(nl * sizeof(double)); c->ly = malloc(nl * sizeof(double));
    c->lz = malloc(nl * sizeof(double)); c->dots = malloc(nl * sizeof(double));
    c->clist = malloc(nl * sizeof(uint32_t)); c->flist = malloc(nl * sizeof(uint32_t));
    c->cx = malloc(nl * sizeof(double)); c->cy = malloc(nl * sizeof(double));
    c->cz = malloc(nl * sizeof(double)); c->fx = malloc(nl * sizeof(double)); c->fy = malloc(nl * sizeof(double));
    c->fz = malloc(nl * sizeof(double)); c->acc = malloc(nl * 8 * sizeof(double));
    c->work = malloc(nl * 3 * sizeof(double));
    c->cache_tile = malloc(nft * sizeof(uint32_t));
    c->cache_a = malloc(ns * sizeof(uint32_t)); c->cache_b = malloc(ns * sizeof(uint32_t));
    c->cache_w = malloc(ns * sizeof(double)); c->cache_dirs = malloc(nl * 3 * sizeof(double));
    if (!c->px || !c->py || !c->pz || !c->size || !c->omega || !c->idx || !c->coarse || !c->fine ||
        !c->vr || !c->vg || !c->vb || !c->vl || !c->vx || !c->vy || !c->vz ||
        !c->lx || !c->ly || !c->lz || !c->dots || !c->clist || !c->flist || !c->cx || !c->cy || !c->cz || !c->fx || !c->fy ||
        !c->fz || !c->acc || !c->tsum || !c->work ||
        !c->cache_tile || !c->cache_a || !c->cache_b || !c->cache_w || !c->cache_dirs) {
        vem_cells_free(c);
        return VEM_ERR_NOMEM;
    }
    /* Lay the pixels out tile by tile; COARSE is a multiple of FINE so fine tiles nest. */
    uint32_t nf = 0;
    for (uint32_t tr = 0; tr < ncr; ++tr)
        for (uint32_t tc = 0; tc < ncc; ++tc) {
            tile *ct = &c->coarse[tr * ncc + tc];
            ct->begin = nf;
            const uint32_t r0 = tr * COARSE, c0 = tc * COARSE;
            const uint32_t r1 = r0 + COARSE < height ? r0 + COARSE : height;
            const uint32_t c1 = c0 + COARSE < width ? c0 + COARSE : width;
            for (uint32_t fr = r0; fr < r1; fr += FINE)
                for (uint32_t fc = c0; fc < c1; fc += FINE) {
                    tile *ft = &c->fine[nf];
                    uint32_t k = ft->begin = nf * LANES;
                    ++nf;
                    const uint32_t rr = fr + FINE < r1 ? fr + FINE : r1;
                    const uint32_t cc = fc + FINE < c1 ? fc + FINE : c1;
                    for (uint32_t y = fr; y < rr; ++y)
                        for (uint32_t x = fc; x < cc; ++x) {
                            const uint64_t i = (uint64_t)y * width + x;
                            c->px[k] = pix[3 * i]; c->py[k] = pix[3 * i + 1]; c->pz[k] = pix[3 * i + 2];
                            c->size[k] = size[i]; c->omega[k] = omega[i]; c->idx[k] = (uint32_t)i;
                            ++k;
                        }
                    ft->end = k;
                    for (; k < ft->begin + LANES; ++k) {     /* padding: the first pixel again */
                        const uint32_t q = ft->begin;
                        c->px[k] = c->px[q]; c->py[k] = c->py[q]; c->pz[k] = c->pz[q];
                        c->size[k] = c->size[q]; c->omega[k] = 0; c->idx[k] = c->idx[q];
                    }
                    cap_of(c, nf - 1, nf, ft);
                }
            ct->end = nf;
            cap_of(c, ct->begin, nf, ct);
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

static inline void top2_add(double d, double *b1, double *b2)
{
    const double lo = d < *b1 ? d : *b1;
    *b2 = lo > *b2 ? lo : *b2;
    *b1 = d > *b1 ? d : *b1;
}

/* dots[i] = centre · light i, for the n lights X, Y, Z (SoA). */
VEM_KERNEL_BODY void centre_dots_body(const double *c, const double *X, const double *Y,
                                      const double *Z, uint32_t n, double *dots)
{
    const double cx = c[0], cy = c[1], cz = c[2];
    for (uint32_t i = 0; i < n; ++i) dots[i] = cx * X[i] + cy * Y[i] + cz * Z[i];
}
CELLS_BUILDS(centre_dots, (const double *c, const double *X, const double *Y, const double *Z,
                           uint32_t n, double *dots), c, X, Y, Z, n, dots)

/*
 * Positions (ascending, into out) of the n lights X, Y, Z (SoA) that may be among the `rank`
 * (1 or 2) nearest at some pixel of tile t; returns the count. With a_k the angle from the
 * centre to the rank-th nearest of them, every pixel has `rank` lights within a_k + r, and a
 * light farther than a_k + 2r from the centre is farther than that from every pixel.
 */
static uint32_t candidates(vem_simd simd, double *dots, const tile *t, const double *X,
                           const double *Y, const double *Z, uint32_t n, int rank, uint32_t *out)
{
    CELLS_DISPATCH(simd, centre_dots, t->c, X, Y, Z, n, dots);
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

/*
 * Whether every real pixel of tile t goes wholly (share 1) to one light, from the tile's cap
 * alone: the candidate a nearest the centre is nearer than every other candidate j at every
 * pixel, beyond the soft band when soft: c·(a − j) ≥ |a − j| · bound (bisector_sines), the
 * dots lowered by DOT_SLACK. cand[0 … k) are positions into the list X, Y, Z whose centre
 * dots candidates() left in dots; every light that is first or second at some pixel of the
 * tile is among them, so the per-pixel search would give a at every pixel with share 1.
 * *owner is a's position.
 */
static int tile_owner(const tile *t, const double *dots, const double *X, const double *Y,
                      const double *Z, const uint32_t *cand, uint32_t k, int soft, uint32_t *owner)
{
    const double bound = soft ? t->soft_sin : t->hard_sin;
    if (bound > 1.0 || k < 1) return 0;
    uint32_t a = cand[0];
    for (uint32_t i = 1; i < k; ++i) a = dots[cand[i]] > dots[a] ? cand[i] : a;
    const double da = dots[a] - 2.0 * DOT_SLACK;
    for (uint32_t i = 0; i < k; ++i) {
        const uint32_t j = cand[i];
        if (j == a) continue;
        const double ex = X[a] - X[j], ey = Y[a] - Y[j], ez = Z[a] - Z[j];
        const double sep = sqrt(ex * ex + ey * ey + ez * ez);
        if (!(sep > 1e-6) || !(da - dots[j] >= sep * bound * (1.0 + 1e-9) + 1e-12)) return 0;
    }
    *owner = a;
    return 1;
}

/*
 * The two nearest of the nf candidates fx, fy, fz (ascending light index) at each of a fine
 * tile's LANES slots x, y, z: dots d1 ≥ d2 and candidate positions p1, p2 (as doubles, so that
 * every lane operation is one width). Ascending positions with strict > keep the lowest index
 * on ties, like argmax; the dot is summed in the order of the brute-force search. GNU vector
 * types with bitwise selects keep it branch-free on every clone (a compiler's if-conversion
 * of the scalar loop left masked stores behind branches that mispredict).
 */
typedef double vd8 __attribute__((vector_size(64)));
typedef int64_t vi8 __attribute__((vector_size(64)));

/* m ? a : b per lane (a macro: a function taking vector arguments would change the ABI). */
#define VSEL(m, a, b) ((vd8)(((m) & (vi8)(a)) | (~(m) & (vi8)(b))))

VEM_KERNEL_BODY void nearest_two_body(const double *x, const double *y, const double *z,
                                      const double *fx, const double *fy, const double *fz,
                                      uint32_t nf, double *d1o, double *d2o, double *p1o, double *p2o)
{
    vd8 X[2], Y[2], Z[2], d1[2], d2[2], p1[2], p2[2];
    for (int h = 0; h < 2; ++h) {
        memcpy(&X[h], x + 8 * h, sizeof(vd8)); memcpy(&Y[h], y + 8 * h, sizeof(vd8));
        memcpy(&Z[h], z + 8 * h, sizeof(vd8));
        d1[h] = d2[h] = (vd8){0} - INFINITY;
        p1[h] = p2[h] = (vd8){0};
    }
    for (uint32_t i = 0; i < nf; ++i) {
        const vd8 ax = (vd8){0} + fx[i], ay = (vd8){0} + fy[i], az = (vd8){0} + fz[i];
        const vd8 pi = (vd8){0} + (double)i;
        for (int h = 0; h < 2; ++h) {
            const vd8 d = X[h] * ax + Y[h] * ay + Z[h] * az;
            const vi8 g1 = d > d1[h], g2 = d > d2[h];
            const vd8 n2 = VSEL(g2, d, d2[h]), m2 = VSEL(g2, pi, p2[h]);
            d2[h] = VSEL(g1, d1[h], n2); p2[h] = VSEL(g1, p1[h], m2);
            d1[h] = VSEL(g1, d, d1[h]); p1[h] = VSEL(g1, pi, p1[h]);
        }
    }
    memcpy(d1o, d1, sizeof d1); memcpy(d2o, d2, sizeof d2);
    memcpy(p1o, p1, sizeof p1); memcpy(p2o, p2, sizeof p2);
}
CELLS_BUILDS(nearest_two, (const double *x, const double *y, const double *z, const double *fx,
                           const double *fy, const double *fz, uint32_t nf, double *d1o,
                           double *d2o, double *p1o, double *p2o),
             x, y, z, fx, fy, fz, nf, d1o, d2o, p1o, p2o)

/*
 * Shares of the first light at a fine tile's LANES slots (from slot s0): clip(½ + d/size, ½, 1),
 * d = (d1 − d2)/|a − b| the sine of the angle to the bisector; 1 for coincident lights. Most
 * pixels lie beyond the band: (d1 − d2)² > ¼ |a − b|² size² (a relative margin far above
 * rounding) gives them 1, and a tile with none inside skips the square roots and divisions.
 * Lane by lane the same operations as a scalar evaluation, so the same bits.
 */
VEM_KERNEL_BODY void shares_body(const vem_cells *c, uint32_t s0, const uint32_t *a,
                                 const uint32_t *b, const double *d1, const double *d2, double *w)
{
    double sep2[LANES];
    for (uint32_t s = 0; s < LANES; ++s) {
        const double ex = c->lx[a[s]] - c->lx[b[s]], ey = c->ly[a[s]] - c->ly[b[s]];
        const double ez = c->lz[a[s]] - c->lz[b[s]];
        sep2[s] = ex * ex + ey * ey + ez * ez;
    }
    const double *size = c->size + s0;
    int any = 0;
    for (uint32_t s = 0; s < LANES; ++s) {
        const double t = d1[s] - d2[s];
        any |= !(t * t > 0.2500001 * sep2[s] * (size[s] * size[s]));
    }
    if (!any) {
        for (uint32_t s = 0; s < LANES; ++s) w[s] = 1.0;
        return;
    }
    for (uint32_t s = 0; s < LANES; ++s) {
        const double t = d1[s] - d2[s], sep = sqrt(sep2[s]);
        const int out = t * t > 0.2500001 * sep2[s] * (size[s] * size[s]) || !(sep > 0);
        double v = 0.5 + (t / (sep > 0 ? sep : 1.0)) / size[s];
        v = v < 0.5 ? 0.5 : (v > 1.0 ? 1.0 : v);
        w[s] = out ? 1.0 : v;
    }
}
CELLS_BUILDS(shares, (const vem_cells *c, uint32_t s0, const uint32_t *a, const uint32_t *b,
                      const double *d1, const double *d2, double *w), c, s0, a, b, d1, d2, w)

/* What one pass does with each pixel's assignment. */
typedef enum pass_kind { PASS_RELAX, PASS_FINAL, PASS_ASSIGN } pass_kind;

typedef struct pass_io {
    int32_t *first, *second;
    double *weight;
} pass_io;

/*
 * Slot k's frame values into v: r, g, b (rgb·Ω, W/m²), luminance, first moment (3). From
 * rgb (P × 3 floats, radiance) × Ω when rgb is given — 0 where mask is nonzero, and the map
 * scaled by 1 − held (the share the sources do not hold) rounded to float first, as numpy's
 * float32(rgb · (1 − held)) — else from rgb_w (stride doubles per pixel). moment, when given,
 * replaces luminance × direction. *bad gets nonzero for a negative, NaN or Inf value read
 * (or a held share outside [0, 1]).
 */
KEEP_ROUNDING
static inline void pixel_values(const vem_cells *c, uint32_t k, const double *rgb_w, const float *rgb,
                                const uint8_t *mask, const double *held, const double *moment,
                                size_t stride, double *v, int *bad)
{
    const size_t i = c->idx[k];
    double r, g, bl;
    if (rgb) {
        const float *p = rgb + 3 * i;
        const int keep = !mask || !mask[i];
        *bad |= keep & (!(p[0] >= 0.0f && p[0] <= FLT_MAX) | !(p[1] >= 0.0f && p[1] <= FLT_MAX) |
                        !(p[2] >= 0.0f && p[2] <= FLT_MAX));
        const double om = keep ? c->omega[k] : 0.0;
        if (held) {
            const double h = held[i], f = 1.0 - h;
            *bad |= keep & !(h >= 0.0 && h <= 1.0);
            const float q0 = (float)((double)p[0] * f), q1 = (float)((double)p[1] * f);
            const float q2 = (float)((double)p[2] * f);
            r = keep ? (double)q0 * om : 0.0; g = keep ? (double)q1 * om : 0.0;
            bl = keep ? (double)q2 * om : 0.0;
        } else {
            /* As numpy's float64(rgb) · Ω, then 0 where masked. */
            r = keep ? (double)p[0] * om : 0.0; g = keep ? (double)p[1] * om : 0.0;
            bl = keep ? (double)p[2] * om : 0.0;
        }
    } else {
        const double *p = rgb_w + stride * i;
        *bad |= !(p[0] >= 0.0 && p[0] <= DBL_MAX) | !(p[1] >= 0.0 && p[1] <= DBL_MAX) |
                !(p[2] >= 0.0 && p[2] <= DBL_MAX);
        r = p[0]; g = p[1]; bl = p[2];
    }
    const double lum = r * LUM[0] + g * LUM[1] + bl * LUM[2];
    double mx = lum * c->px[k], my = lum * c->py[k], mz = lum * c->pz[k];
    if (moment) {
        const double *q = moment + stride * i;
        *bad |= (int)!isfinite(q[0]) | (int)!isfinite(q[1]) | (int)!isfinite(q[2]);
        mx = q[0]; my = q[1]; mz = q[2];
    }
    v[0] = r; v[1] = g; v[2] = bl; v[3] = lum; v[4] = mx; v[5] = my; v[6] = mz;
}

/* Add the real pixels of fine tile f to their cells: slot s (from f's first slot) to a[s]
 * (share w[s]) and b[s] (1 − w[s]); nv = 3 (centroid vector) or 8 (+ rgb, Ω, luminance). */
KEEP_ROUNDING
static void tile_emit(vem_cells *c, uint32_t f, const uint32_t *a, const uint32_t *b,
                      const double *w, int nv)
{
    const tile *ft = &c->fine[f];
    const uint32_t s0 = ft->begin, cnt = ft->end - ft->begin;
    const double *om = c->omega + s0;
    const double *vr = c->vr + s0, *vg = c->vg + s0, *vb = c->vb + s0, *vl = c->vl + s0;
    const double *vx = c->vx + s0, *vy = c->vy + s0, *vz = c->vz + s0;
    double lz[7][LANES];
    if (c->map_rgb) {       /* a float map: this split tile's values read from it again */
        int bad = 0;
        for (uint32_t s = 0; s < cnt; ++s) {
            double q[7];
            pixel_values(c, s0 + s, NULL, c->map_rgb, c->map_mask, c->map_held, NULL, 3, q, &bad);
            for (int e = 0; e < 7; ++e) lz[e][s] = q[e];
        }
        vr = lz[0]; vg = lz[1]; vb = lz[2]; vl = lz[3]; vx = lz[4]; vy = lz[5]; vz = lz[6];
    }
    for (uint32_t s = 0; s < cnt; ++s) {
        const double lum = vl[s], ws = w[s], u = 1.0 - ws;
        /* b's share is added even when it is 0 (adds nothing; a branch would mispredict). */
        if (nv == 3) {
            const double v0 = vx[s], v1 = vy[s], v2 = vz[s];
            double *A = c->acc + 3 * (size_t)a[s];
            A[0] += v0 * ws; A[1] += v1 * ws; A[2] += v2 * ws;
            double *B = c->acc + 3 * (size_t)b[s];
            B[0] += v0 * u; B[1] += v1 * u; B[2] += v2 * u;
            continue;
        }
        const double v[8] = {vx[s], vy[s], vz[s], vr[s], vg[s], vb[s], om[s], lum};
        double *A = c->acc + 8 * (size_t)a[s];
        for (int e = 0; e < 8; ++e) A[e] += v[e] * ws;
        double *B = c->acc + 8 * (size_t)b[s];
        for (int e = 0; e < 8; ++e) B[e] += v[e] * u;
    }
}

/* Add fine tile f's frame sums wholly to light a. */
static inline void tile_whole(vem_cells *c, uint32_t f, uint32_t a, int nv)
{
    const double *T = c->tsum + 8 * (size_t)f;
    double *A = c->acc + (size_t)nv * a;
    for (int e = 0; e < nv; ++e) A[e] += T[e];
}

/* One assignment of every pixel to the m lights loaded in c->lx/ly/lz. A fine tile whose real
 * pixels all go wholly (share 1) to one light adds its frame sums at once. */
static void run_pass(vem_cells *c, uint32_t m, int soft, pass_kind kind, const pass_io *io)
{
    const int nv = kind == PASS_RELAX ? 3 : 8;
    if (kind != PASS_ASSIGN) memset(c->acc, 0, (size_t)m * nv * sizeof(double));
    const int keep = kind == PASS_FINAL;    /* record the assignment for the next step */
    const int rank = soft ? 2 : 1;
    double d1[LANES], d2[LANES], p1[LANES], p2[LANES], w[LANES];
    uint32_t a[LANES], b[LANES];
    for (uint32_t t = 0; t < c->n_coarse; ++t) {
        const tile *ct = &c->coarse[t];
        const uint32_t *cl = c->clist;
        const uint32_t nc = candidates(c->simd, c->dots, ct, c->lx, c->ly, c->lz, m, rank, c->clist);
        uint32_t own;
        /* A coarse tile inside one cell: its fine tiles' sums, in the order the search adds them. */
        if (kind != PASS_ASSIGN && tile_owner(ct, c->dots, c->lx, c->ly, c->lz, cl, nc, soft, &own)) {
            for (uint32_t f = ct->begin; f < ct->end; ++f) {
                if (keep) c->cache_tile[f] = own;
                tile_whole(c, f, own, nv);
            }
            continue;
        }
        for (uint32_t i = 0; i < nc; ++i) {
            c->cx[i] = c->lx[cl[i]]; c->cy[i] = c->ly[cl[i]]; c->cz[i] = c->lz[cl[i]];
        }
        for (uint32_t f = ct->begin; f < ct->end; ++f) {
            const tile *ft = &c->fine[f];
            const uint32_t s0 = ft->begin, cnt = ft->end - ft->begin;
            uint32_t *fl = c->flist;
            const uint32_t nf = candidates(c->simd, c->dots, ft, c->cx, c->cy, c->cz, nc, rank, fl);
            if (kind != PASS_ASSIGN && nf > 1 && tile_owner(ft, c->dots, c->cx, c->cy, c->cz, fl, nf, soft, &own)) {
                own = cl[own];
                if (keep) c->cache_tile[f] = own;
                tile_whole(c, f, own, nv);
                continue;
            }
            for (uint32_t i = 0; i < nf; ++i) {
                const uint32_t q = fl[i];
                c->fx[i] = c->cx[q]; c->fy[i] = c->cy[q]; c->fz[i] = c->cz[q];
                fl[i] = cl[q];
            }
            int whole = 1;
            if (nf == 1) {                     /* one light: m = 1, or hard cells */
                for (uint32_t s = 0; s < cnt; ++s) { a[s] = b[s] = fl[0]; w[s] = 1.0; }
            } else {
                CELLS_DISPATCH(c->simd, nearest_two, c->px + s0, c->py + s0, c->pz + s0, c->fx, c->fy, c->fz, nf, d1, d2, p1, p2);
                for (uint32_t s = 0; s < LANES; ++s) {
                    a[s] = fl[(uint32_t)p1[s]];
                    b[s] = soft ? fl[(uint32_t)p2[s]] : a[s];
                }
                if (soft) CELLS_DISPATCH(c->simd, shares, c, s0, a, b, d1, d2, w);
                else for (uint32_t s = 0; s < LANES; ++s) w[s] = 1.0;
                for (uint32_t s = 0; s < cnt; ++s) whole &= (a[s] == a[0]) & (w[s] == 1.0);
            }
            if (kind == PASS_ASSIGN) {
                for (uint32_t s = 0; s < cnt; ++s) {
                    const uint32_t i = c->idx[s0 + s];
                    io->first[i] = (int32_t)a[s]; io->second[i] = (int32_t)b[s]; io->weight[i] = w[s];
                }
                continue;
            }
            if (keep) {
                c->cache_tile[f] = whole ? a[0] : UINT32_MAX;
                memcpy(c->cache_a + s0, a, cnt * sizeof(uint32_t));
                memcpy(c->cache_b + s0, b, cnt * sizeof(uint32_t));
                memcpy(c->cache_w + s0, w, cnt * sizeof(double));
            }
            if (whole) tile_whole(c, f, a[0], nv);
            else tile_emit(c, f, a, b, w, nv);
        }
    }
}

/* A relaxation pass on the recorded assignment: the same additions in the same order as
 * run_pass(PASS_RELAX) on the lights it was recorded for, without the search. */
static void relax_cached(vem_cells *c, uint32_t m)
{
    memset(c->acc, 0, (size_t)m * 3 * sizeof(double));
    for (uint32_t f = 0; f < c->n_fine; ++f) {
        const uint32_t a = c->cache_tile[f], s0 = c->fine[f].begin;
        if (a != UINT32_MAX) tile_whole(c, f, a, 3);
        else tile_emit(c, f, c->cache_a + s0, c->cache_b + s0, c->cache_w + s0, 3);
    }
}

static vem_result cells_assign(vem_cells *c, const double *dirs, uint32_t m, int soft,
                               int32_t *first, int32_t *second, double *weight, uint32_t *bad_light)
{
    vem_result r = check_lights(c, dirs, m, bad_light);
    if (r != VEM_OK) return r;
    if (!first || !second || !weight) return VEM_ERR_ARGUMENT;
    load_lights(c, dirs, m);
    const pass_io io = {first, second, weight};
    run_pass(c, m, soft, PASS_ASSIGN, &io);
    return VEM_OK;
}

/* The frame's sums over each fine tile of what PASS_FINAL adds per pixel (vec 3, rgb 3, Ω,
 * luminance), and, for rgb_w (rgb NULL), the values per slot (pixel_values). A float map's
 * values are not stored: tile_emit reads them again where a tile is split.
 * Returns nonzero when some value read is bad (then nothing is used). */
KEEP_ROUNDING
static int load_frame(vem_cells *c, const double *rgb_w, const float *rgb, const uint8_t *mask,
                      const double *held, const double *moment, size_t stride)
{
    int bad = 0;
    for (uint32_t t = 0; t < c->n_fine; ++t) {
        const tile *ft = &c->fine[t];
        double v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        for (uint32_t k = ft->begin; k < ft->end; ++k) {
            double q[7];
            pixel_values(c, k, rgb_w, rgb, mask, held, moment, stride, q, &bad);
            if (!rgb) {
                c->vr[k] = q[0]; c->vg[k] = q[1]; c->vb[k] = q[2]; c->vl[k] = q[3];
                c->vx[k] = q[4]; c->vy[k] = q[5]; c->vz[k] = q[6];
            }
            v[0] += q[4]; v[1] += q[5]; v[2] += q[6];
            v[3] += q[0]; v[4] += q[1]; v[5] += q[2]; v[6] += c->omega[k]; v[7] += q[3];
        }
        memcpy(c->tsum + 8 * (size_t)t, v, sizeof v);
    }
    return bad;
}

/* First bad pixel of the map (row-major): the error, with *bad set. */
static vem_result first_bad(const vem_cells *c, const double *rgb_w, const float *rgb,
                            const uint8_t *mask, const double *held, const double *moment, size_t stride,
                            uint64_t *bad)
{
    for (size_t i = 0; i < 3 * (size_t)c->n; ++i) {
        const size_t at = stride * (i / 3) + i % 3;
        const double v = rgb ? (double)rgb[i] : rgb_w[at];
        const int mbad = moment && !isfinite(moment[at]);
        const int masked = rgb && mask && mask[i / 3];
        const int hbad = rgb && held && !masked && !(held[i / 3] >= 0.0 && held[i / 3] <= 1.0);
        if (!mbad && !hbad && (masked || (isfinite(v) && v >= 0.0))) continue;
        if (bad) *bad = i / 3;
        if (hbad) return isfinite(held[i / 3]) ? VEM_ERR_ARGUMENT : VEM_ERR_NONFINITE;
        return isfinite(v) && !mbad ? VEM_ERR_NEGATIVE : VEM_ERR_NONFINITE;
    }
    return VEM_ERR_NONFINITE;   /* not reached: load_frame saw one */
}

static vem_result step(vem_cells *c, const double *rgb_w, const float *rgb, const uint8_t *mask,
                       const double *held, int same_frame, const double *moment, size_t stride,
                       const double *dirs_in, uint32_t m, uint32_t iterations, int soft,
                       double *dirs_out, double *rgb_out, double *solid_out, double *spread_out,
                       uint32_t *bad_light, uint64_t *bad_pixel)
{
    if (bad_pixel) *bad_pixel = UINT64_MAX;
    vem_result r = check_lights(c, dirs_in, m, bad_light);
    if (r != VEM_OK) return r;
    if ((!rgb_w && !rgb) || !dirs_out || !rgb_out || !solid_out || !spread_out ||
        iterations > VEM_CELLS_MAX_ITERATIONS)
        return VEM_ERR_ARGUMENT;
    /* The same float map again (the caller's word): its tile sums stand. */
    if (!(same_frame && rgb && c->map_sums)) {
        c->map_sums = 0;
        if (load_frame(c, rgb_w, rgb, mask, held, moment, stride))
            return first_bad(c, rgb_w, rgb, mask, held, moment, stride, bad_pixel);
        c->map_sums = rgb != NULL;
    }
    c->map_rgb = rgb; c->map_mask = mask; c->map_held = held;
    double *d = c->work;
    memcpy(d, dirs_in, (size_t)m * 3 * sizeof(double));
    const pass_io io = {NULL, NULL, NULL};
    /* Tracking starts from the lights the last step ended with: its assignment is reused. */
    const int cached = c->cache_m == m && c->cache_soft == soft &&
                       memcmp(dirs_in, c->cache_dirs, (size_t)m * 3 * sizeof(double)) == 0;
    for (uint32_t it = 0; it < iterations; ++it) {
        load_lights(c, d, m);
        if (it == 0 && cached) relax_cached(c, m);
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
    c->map_rgb = NULL; c->map_mask = NULL; c->map_held = NULL;
    return VEM_OK;
}

/* The public entry points take size_t counts and indices (vem.h); the kernels above count in
 * 32 bits. Every limit is below 2^32, so clamping a larger count keeps it rejected. */
static uint32_t count32(size_t v) { return v > UINT32_MAX ? UINT32_MAX : (uint32_t)v; }
static size_t index_of32(uint32_t v) { return v == UINT32_MAX ? VEM_NO_INDEX : (size_t)v; }
static size_t index_of64(uint64_t v) { return v == UINT64_MAX ? VEM_NO_INDEX : (size_t)v; }

vem_result vem_cells_alloc(const vem_cells_options *o, vem_cells **out, size_t *bad_index)
{
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (out) *out = NULL;
    if (!o || o->struct_size != sizeof *o) return VEM_ERR_ARGUMENT;
    uint64_t bad = UINT64_MAX;
    const vem_result r = cells_alloc(count32(o->width), count32(o->height), o->pix, o->size,
                                     o->omega, count32(o->max_lights), out, &bad);
    if (bad_index) *bad_index = index_of64(bad);
    return r;
}

vem_result vem_cells_assign(vem_cells *c, const double *dirs, size_t m, int soft, int32_t *first,
                            int32_t *second, double *weight, size_t *bad_light)
{
    uint32_t bad = UINT32_MAX;
    const vem_result r = cells_assign(c, dirs, count32(m), soft, first, second, weight, &bad);
    if (bad_light) *bad_light = index_of32(bad);
    return r;
}

vem_result vem_cells_step(vem_cells *c, const double *rgb_w, const double *dirs_in, size_t m,
                          size_t iterations, int soft, double *dirs_out, double *rgb_out,
                          double *solid_out, double *spread_out, size_t *bad_light,
                          size_t *bad_pixel)
{
    uint32_t bl = UINT32_MAX;
    uint64_t bp = UINT64_MAX;
    const vem_result r = step(c, rgb_w, NULL, NULL, NULL, 0, NULL, 3, dirs_in, count32(m), count32(iterations), soft,
                              dirs_out, rgb_out, solid_out, spread_out, &bl, &bp);
    if (bad_light) *bad_light = index_of32(bl);
    if (bad_pixel) *bad_pixel = index_of64(bp);
    if (c) c->map_sums = 0;   /* only a vem_cells_step_shared read is reused */
    return r;
}

vem_result vem_cells_step_map(vem_cells *c, const float *rgb, const uint8_t *mask,
                              const double *dirs_in, size_t m, size_t iterations, int soft,
                              double *dirs_out, double *rgb_out, double *solid_out,
                              double *spread_out, size_t *bad_light, size_t *bad_pixel)
{
    uint32_t bl = UINT32_MAX;
    uint64_t bp = UINT64_MAX;
    const vem_result r = step(c, NULL, rgb, mask, NULL, 0, NULL, 3, dirs_in, count32(m), count32(iterations), soft,
                              dirs_out, rgb_out, solid_out, spread_out, &bl, &bp);
    if (bad_light) *bad_light = index_of32(bl);
    if (bad_pixel) *bad_pixel = index_of64(bp);
    if (c) c->map_sums = 0;   /* only a vem_cells_step_shared read is reused */
    return r;
}

vem_result vem_cells_step_frame(vem_cells *c, const vem_cells_frame *frame, const double *dirs_in,
                                size_t m, double *dirs_out, double *rgb_out, double *solid_out,
                                double *spread_out, size_t *bad_light, size_t *bad_pixel)
{
    if (bad_light) *bad_light = VEM_NO_INDEX;
    if (bad_pixel) *bad_pixel = VEM_NO_INDEX;
    if (c) c->map_sums = 0;
    if (!frame || frame->struct_size != sizeof(vem_cells_frame) || !frame->rgb_w) return VEM_ERR_ARGUMENT;
    const size_t stride = frame->stride ? frame->stride : 3;
    if (m > VEM_CELLS_MAX_LIGHTS || frame->iterations > VEM_CELLS_MAX_ITERATIONS || stride < 3)
        return VEM_ERR_ARGUMENT;
    uint32_t bl = UINT32_MAX;
    uint64_t bp = UINT64_MAX;
    const vem_result r = step(c, frame->rgb_w, NULL, NULL, NULL, 0, frame->moment, stride, dirs_in, count32(m),
                              count32(frame->iterations), frame->soft, dirs_out, rgb_out, solid_out,
                              spread_out, &bl, &bp);
    if (bad_light) *bad_light = index_of32(bl);
    if (bad_pixel) *bad_pixel = index_of64(bp);
    if (c) c->map_sums = 0;   /* only a vem_cells_step_shared read is reused */
    return r;
}

vem_result vem_cells_step_shared(vem_cells *c, const vem_cells_map *map, const double *dirs_in,
                                 size_t m, double *dirs_out, double *rgb_out, double *solid_out,
                                 double *spread_out, size_t *bad_light, size_t *bad_pixel)
{
    if (bad_light) *bad_light = VEM_NO_INDEX;
    if (bad_pixel) *bad_pixel = VEM_NO_INDEX;
    /* A call not declared the same frame ends the reuse, refused or not: a later same_frame then
     * names this call's map, which may not have been read. */
    const int same = map && map->struct_size == sizeof(vem_cells_map) && map->same_frame;
    if (c && !same) c->map_sums = 0;
    if (!map || map->struct_size != sizeof(vem_cells_map) || !map->rgb) return VEM_ERR_ARGUMENT;
    if (m > VEM_CELLS_MAX_LIGHTS || map->iterations > VEM_CELLS_MAX_ITERATIONS) return VEM_ERR_ARGUMENT;
    uint32_t bl = UINT32_MAX;
    uint64_t bp = UINT64_MAX;
    const vem_result r = step(c, NULL, map->rgb, map->mask, map->held, map->same_frame, NULL, 3, dirs_in,
                              count32(m), count32(map->iterations), map->soft, dirs_out, rgb_out,
                              solid_out, spread_out, &bl, &bp);
    if (bad_light) *bad_light = index_of32(bl);
    if (bad_pixel) *bad_pixel = index_of64(bp);
    return r;
}
