/* Private layout of the sampler context, shared by vem_sampler*.c (not part of the API). */
#ifndef VEM_SAMPLER_INTERNAL_H
#define VEM_SAMPLER_INTERNAL_H

#include "vem.h"

#define VEM_SPI 3.14159265358979323846

struct vem_sampler {
    uint32_t max_w, max_h, max_n;
    int built;                  /* a frame's tables are valid */
    uint32_t w, h;
    vem_map_layout layout;
    vem_warp warp;
    double lum_total;           /* Σ luminance × Ω, W/m² (the map's luminous irradiance) */
    double table_total;         /* HDS: last marginal knot; standard: last marginal entry */
    int uniform;                /* all-black frame: the warp is uniform in solid angle */
    double area_scale;          /* a = scale · (1 − cos θ) */
    double full;                /* solid angle of the domain, 4π or 2π */
    double *cum;                /* h × (w + 1) per-row cumulative sums */
    double *marg;               /* h + 1, standard marginal */
    double *ring_edges;         /* h + 1, disk area coordinate of ring boundaries */
    double *knots, *knot_a, *knot_z;   /* 2h + 1, HDS marginal at ring edges and centres */
    double *row_cos, *row_sin, *row_omega;   /* h: pixel-centre cos θ, sin θ; pixel Ω (sr) */
    double *col_cos, *col_sin;  /* w: pixel-centre cos φ, sin φ */
    uint32_t *labels;           /* w × h, cell of each pixel */
    double *acc;                /* max_n × 8 cell accumulators */
    uint32_t *cand;             /* max_n candidate lights of one tile */
    uint32_t *lpix;             /* max_n pixel of each warped light */
    double *lpdf;               /* max_n density (per sr) at each warped light */
};

/* One point → direction, pixel index and the warp's density per sr there (vem_sampler_warp.c). */
void vem_sampler_warp_one(const vem_sampler *s, double px, double py, double *dir,
                          uint32_t *pixel, double *pdf);

#endif
