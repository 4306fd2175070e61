/* Private layout of the sampler context, shared by vem_sampler*.c (not part of the API). */
#ifndef VEM_SAMPLER_INTERNAL_H
#define VEM_SAMPLER_INTERNAL_H

#include "vem.h"
#include "vem_constants.h"
#include "vem_cpu.h"


struct vem_sampler {
    uint32_t max_w, max_h, max_n;
    int built;                  /* a frame's tables are valid */
    vem_simd simd;              /* build of the hot kernels (vem_sampler_set_simd) */
    uint32_t w, h;
    vem_map_layout layout;
    vem_warp warp;
    double lum_total;           /* Σ luminance × Ω, W/m² (the map's luminous irradiance) */
    double table_total;         /* HDS: last marginal knot; standard: last marginal entry */
    int uniform;                /* all-black frame: the warp is uniform in solid angle */
    double area_scale;          /* a = scale · (1 − cos θ) */
    double full;                /* solid angle of the domain, 4π or 2π */
    float *wpx;                 /* h × w pixel weights (HDS: per unit disk area; standard: W/m²);
                                   float halves the bandwidth, sums are taken in double */
    double *bcum;               /* h × (nb + 1) per-row cumulative sums at block boundaries */
    double inv_w;               /* 1 / w */
    uint32_t nb;                /* blocks of VEM_BLOCK pixels per row, ⌈w / VEM_BLOCK⌉ */
    uint32_t geo_w, geo_h;      /* shape and layout the geometry tables were built for */
    vem_map_layout geo_layout;
    int geo_valid;
    double *marg;               /* h + 1, standard marginal */
    double *ring_edges;         /* h + 1, disk area coordinate of ring boundaries */
    double *knots, *knot_a, *knot_z;   /* 2h + 1, HDS marginal at ring edges and centres */
    uint32_t *knot_guide;       /* guide_m + 1: for b, the last knot at or below total · b / guide_m */
    uint32_t guide_m;           /* buckets of the guide, a power of two ≥ 2h */
    double *row_cos, *row_sin, *row_omega;   /* h: pixel-centre cos θ, sin θ; pixel Ω (sr) */
    double *col_cos, *col_sin;  /* w: pixel-centre cos φ, sin φ */
    double *edge_z;             /* h + 1: cos θ at the row boundaries */
    uint32_t *labels;           /* w × h, cell of each pixel */
    double *acc;                /* max_n × 8 cell accumulators */
    uint32_t *cand;             /* max_n candidate lights of one tile */
    uint32_t *lpix;             /* max_n pixel of each warped light */
    double *lpdf;               /* max_n density (per sr) at each warped light */
};

/* Row cumulative sums are kept at block boundaries only: building them is then a vectorisable
 * pass plus a short chain per row, and a lookup adds at most VEM_BLOCK − 1 weights. */
#define VEM_BLOCK 8u

/* Cumulative weight of row j up to (not including) pixel i, 0 ≤ i ≤ w. */
static inline double vem_row_cum(const vem_sampler *s, uint32_t j, uint32_t i)
{
    const uint32_t b = i / VEM_BLOCK;
    double v = s->bcum[(size_t)j * (s->nb + 1) + b];
    const float *wp = s->wpx + (size_t)j * s->w;
    for (uint32_t k = b * VEM_BLOCK; k < i; ++k) v += (double)wp[k];
    return v;
}

/* Total weight of row j. */
static inline double vem_row_total(const vem_sampler *s, uint32_t j)
{
    return s->bcum[(size_t)j * (s->nb + 1) + s->nb];
}

/* Weight of pixel (j, i). */
static inline double vem_px_weight(const vem_sampler *s, uint32_t j, uint32_t i)
{
    return (double)s->wpx[(size_t)j * s->w + i];
}

/* In the blend (1 − t)·row j0 + t·row j1 of cumulative sums C, the largest column lo ≤ w − 1
 * with C(lo) ≤ target, with C(lo) and C(lo + 1). */
void vem_row_search(const vem_sampler *s, uint32_t j0, uint32_t j1, double t, double target,
                    uint32_t *lo, double *vlo, double *vhi);

/* The walk part of vem_row_search, from a known block. */
void vem_row_walk(const vem_sampler *s, uint32_t j0, uint32_t j1, double t, double target,
                  uint32_t block, uint32_t *lo, double *vlo, double *vhi);

/* Many points → directions, pixels and densities (pixel, pdf may be NULL); batched for HDS. */
void vem_sampler_warp_many(const vem_sampler *s, const double *points, size_t n, double *dirs,
                           uint32_t *pixel, double *pdf);

#if VEM_HAVE_AVX2
/* The HDS warp of the first ⌊n / 16⌋ · 16 points in AVX2 lanes, the same numbers as the generic
 * warp (s built, not uniform, w ≥ 16); returns how many points it did (vem_sampler_warp_avx2.c). */
size_t vem_hds_warp_avx2(const vem_sampler *s, const double *points, size_t n, double *dirs,
                         uint32_t *pixel, double *pdf);
/* Block sums of the first ⌊full / 4⌋ · 4 of `full` whole blocks of a row's weights wp into
 * bc[1 …] as fill_rows forms them, *run the running total; returns how many it did. */
unsigned vem_block_sums_avx2(const float *wp, unsigned full, double *bc, double *run);
#endif

/* One point → direction, pixel index and the warp's density per sr there (vem_sampler_warp.c). */
void vem_sampler_warp_one(const vem_sampler *s, double px, double py, double *dir,
                          uint32_t *pixel, double *pdf);

#endif
