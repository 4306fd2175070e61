/* Warping points to directions and back: HDS03 (concentric disk, interpolated CDFs) and the
 * standard inversion. Mirrors vem_lights/core/sampling/{concentric,hds_warp,standard_inversion}.py. */
#include "vem_sampler_internal.h"

#include <float.h>
#include <math.h>

#define QUARTER (0.25 * VEM_PI)
#define ONE_MINUS_EPS (1.0 - 1e-12)

static double clamp01(double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); }

/* Largest k in [0, n − 2] with a[k] <= v, or 0 (a non-decreasing, length n ≥ 2).
 * Branch-free halving: the compiler turns the select into a conditional move, so the
 * unpredictable comparisons of a search over CDFs cost no mispredictions. */
static uint32_t bisect(const double *a, uint32_t n, double v)
{
    const double *base = a;
    uint32_t len = n - 1;
    while (len > 1) {
        const uint32_t half = len / 2;
        base = base[half] <= v ? base + half : base;
        len -= half;
    }
    return (uint32_t)(base - a);
}

void vem_row_walk(const vem_sampler *s, uint32_t j0, uint32_t j1, double t, double target,
                  uint32_t block, uint32_t *lo, double *vlo, double *vhi)
{
    const uint32_t w = s->w, nb = s->nb;
    const double *b0 = s->bcum + (size_t)j0 * (nb + 1), *b1 = s->bcum + (size_t)j1 * (nb + 1);
    const float *w0 = s->wpx + (size_t)j0 * w, *w1 = s->wpx + (size_t)j1 * w;
    const double u = 1.0 - t;
    /* A walk of at most VEM_BLOCK − 1 pixels inside the block. */
    uint32_t i = block * VEM_BLOCK;
    double v = u * b0[block] + t * b1[block];
    double step = u * w0[i] + t * w1[i];
    const uint32_t end = (block + 1) * VEM_BLOCK < w ? (block + 1) * VEM_BLOCK : w;
    while (i + 1 < end && v + step <= target) {
        v += step;
        ++i;
        step = u * w0[i] + t * w1[i];
    }
    *lo = i;
    *vlo = v;
    *vhi = v + step;
}

void vem_row_search(const vem_sampler *s, uint32_t j0, uint32_t j1, double t, double target,
                    uint32_t *lo, double *vlo, double *vhi)
{
    const uint32_t nb = s->nb;
    const double *b0 = s->bcum + (size_t)j0 * (nb + 1), *b1 = s->bcum + (size_t)j1 * (nb + 1);
    const double u = 1.0 - t;
    /* The last block whose start lies at or below the target (branch-free halving). */
    uint32_t base = 0, len = nb;
    while (len > 1) {
        const uint32_t half = len / 2;
        base = u * b0[base + half] + t * b1[base + half] <= target ? base + half : base;
        len -= half;
    }
    vem_row_walk(s, j0, j1, t, target, base, lo, vlo, vhi);
}

/* Shirley–Chiu: square point → disk area coordinate r² and angle fraction φ_d / 2π. */
static void square_to_disk(double px, double py, double *area, double *angle)
{
    const double a = 2.0 * px - 1.0, b = 2.0 * py - 1.0;
    double r, phi;
    if (fabs(a) > fabs(b)) { r = a; phi = QUARTER * (b / a); }
    else if (b != 0.0) { r = b; phi = 2.0 * QUARTER - QUARTER * (a / b); }
    else { r = 0.0; phi = 0.0; }
    if (r < 0.0) phi += VEM_PI;
    double f = phi / (2.0 * VEM_PI);
    f -= floor(f);
    if (f >= 1.0) f = 0.0;
    *area = r * r;
    *angle = f;
}

/* Inverse of square_to_disk. */
static void disk_to_square(double area, double angle, double *px, double *py)
{
    const double r = sqrt(clamp01(area));
    double phi = 2.0 * VEM_PI * (angle - floor(angle));
    if (phi >= 7.0 * QUARTER) phi -= 2.0 * VEM_PI;
    double sec = floor((phi + QUARTER) / (2.0 * QUARTER));
    if (sec < 0.0) sec = 0.0;
    if (sec > 3.0) sec = 3.0;
    const int sector = (int)sec;
    const double lin = r * (phi - sec * 2.0 * QUARTER) / QUARTER;
    double a, b;
    switch (sector) {
    case 0: a = r; b = lin; break;
    case 1: a = -lin; b = r; break;
    case 2: a = -r; b = -lin; break;
    default: a = lin; b = -r; break;
    }
    *px = 0.5 * (a + 1.0);
    *py = 0.5 * (b + 1.0);
}

/* cos and sin of the azimuth φ = 2π(0.5 − x): from the pixel centre's tabulated values and a
 * short series in the offset δ, |δ| ≤ π/w (error below 1e-13 for w ≥ 16; libm otherwise). */
static void azimuth_cos_sin(const vem_sampler *s, double x, double *c, double *sn)
{
    const uint32_t w = s->w;
    if (w < 16) {
        const double phi = 2.0 * VEM_PI * (0.5 - x);
        *c = cos(phi);
        *sn = sin(phi);
        return;
    }
    /* x ∈ [0, 1): truncation is floor, without libm's SSE2 floor. */
    const double xw = x * (double)w;
    uint32_t i = xw > 0.0 ? (uint32_t)xw : 0u;
    if (i > w - 1) i = w - 1;
    const double fi = (double)i;
    const double d = -2.0 * VEM_PI * (x - (fi + 0.5) * s->inv_w);
    const double d2 = d * d;
    /* Taylor series to δ¹⁰ / δ¹¹ in Horner form, with reciprocals so no division remains. */
    const double cd = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0) *
                      (1.0 - d2 * (1.0 / 56.0) * (1.0 - d2 * (1.0 / 90.0)))));
    const double sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0) *
                      (1.0 - d2 * (1.0 / 72.0) * (1.0 - d2 * (1.0 / 110.0))))));
    *c = s->col_cos[i] * cd - s->col_sin[i] * sd;
    *sn = s->col_sin[i] * cd + s->col_cos[i] * sd;
}

/* Direction for disk area coordinate a and map u = x. */
static void area_to_direction(const vem_sampler *s, double a, double x, double *d)
{
    const double om = a / s->area_scale;             /* 1 − cos θ */
    const double st2 = om * (2.0 - om);
    const double st = st2 > 0.0 ? sqrt(st2) : 0.0;
    double c, sn;
    azimuth_cos_sin(s, x, &c, &sn);
    d[0] = st * c;
    d[1] = st * sn;
    d[2] = 1.0 - om;
}

/* Ring j holding area a and the continuous ring coordinate y ∈ [j, j + 1]. */
static uint32_t ring_of(const vem_sampler *s, double a, double *y)
{
    const uint32_t j = bisect(s->ring_edges, s->h + 1, a);
    const double lo = s->ring_edges[j], hi = s->ring_edges[j + 1];
    *y = (double)j + clamp01((a - lo) / (hi - lo));
    return j;
}

/* The two rings blended at ring coordinate y and the weight t of the second. */
static void blend_of(const vem_sampler *s, double y, uint32_t *j0, uint32_t *j1, double *t)
{
    const uint32_t h = s->h;
    double sy = y - 0.5;
    if (sy < 0.0) sy = 0.0;
    if (sy > (double)h - 1.0) sy = (double)h - 1.0;
    uint32_t k = (uint32_t)floor(sy);
    const uint32_t kmax = h >= 2 ? h - 2 : 0;
    if (k > kmax) k = kmax;
    *j0 = k;
    *j1 = k + 1 < h ? k + 1 : h - 1;
    *t = sy - (double)k;
}

/* Disk area a for the uniform disk area `area`, given the knot k holding its target. */
static double hds_radius(const vem_sampler *s, double area, uint32_t k)
{
    const double target = area * s->table_total;
    const double wa = s->knot_a[k + 1] - s->knot_a[k];
    const double z0 = s->knot_z[k], z1 = s->knot_z[k + 1];
    double delta = target - s->knots[k];
    if (delta < 0.0) delta = 0.0;
    /* wa · (z0 τ + (z1 − z0) τ² / 2) = delta, solved stably as z1 → z0. */
    const double q = wa > 0.0 ? delta / wa : delta;
    double disc = z0 * z0 + 2.0 * (z1 - z0) * q;
    disc = disc > 0.0 ? sqrt(disc) : 0.0;
    const double den = z0 + disc;
    const double tau = den > 0.0 ? 2.0 * q / den : 0.0;
    return s->knot_a[k] + wa * clamp01(tau);
}

/* The state of one HDS point between the searches (so a batch can interleave them). */
typedef struct {
    double area, angle;   /* uniform disk coordinates */
    double a;             /* disk area after the radial CDF */
    double t, target;     /* blend weight of ring j1; angular target in the blended row */
    uint32_t j, j0, j1;   /* ring, and the two rings blended */
    uint32_t block;       /* block of the angular search */
    int angular;          /* the blended row has weight: search it */
} hds_state;

/* After the radial search: ring, blend and the angular target. */
static void hds_after_radius(const vem_sampler *s, hds_state *st, uint32_t ring)
{
    const double lo = s->ring_edges[ring], hi = s->ring_edges[ring + 1];
    const double y = (double)ring + clamp01((st->a - lo) / (hi - lo));
    st->j = ring;
    blend_of(s, y, &st->j0, &st->j1, &st->t);
    st->angular = 0;
    if (!s->uniform) {
        const double tot = (1.0 - st->t) * vem_row_total(s, st->j0) + st->t * vem_row_total(s, st->j1);
        if (tot > 0.0) {
            st->angular = 1;
            st->target = st->angle * tot;
        }
    }
}

/* Last step: the walk inside the angular block, pixel, density and direction. */
static void hds_finish(const vem_sampler *s, const hds_state *st, double *dir, uint32_t *pixel,
                       double *pdf)
{
    const uint32_t w = s->w;
    double x = st->angle;
    const double t = st->t;
    if (st->angular) {
        uint32_t lo;
        double vlo, vhi;
        vem_row_walk(s, st->j0, st->j1, t, st->target, st->block, &lo, &vlo, &vhi);
        const double frac = vhi > vlo ? (st->target - vlo) / (vhi - vlo) : 0.5;
        x = ((double)lo + clamp01(frac)) / (double)w;
    }
    if (x >= 1.0) x = 1.0 - DBL_EPSILON / 2.0;
    if (x < 0.0) x = 0.0;
    uint32_t i = (uint32_t)(x * (double)w);
    if (i > w - 1) i = w - 1;
    if (pixel) *pixel = st->j * w + i;
    if (pdf) {
        if (s->uniform) *pdf = 1.0 / s->full;
        else {
            const double f = ((1.0 - t) * vem_px_weight(s, st->j0, i) + t * vem_px_weight(s, st->j1, i)) * (double)w;
            *pdf = f / (s->table_total * s->full);
        }
    }
    area_to_direction(s, st->a, x, dir);
}

/* HDS for up to HDS_BATCH points at once: the three searches (radial knots, ring, angular
 * block) run in lock-step over the batch, so their dependent loads overlap instead of
 * waiting on each other; each point's arithmetic is exactly that of a single warp. */
#define HDS_BATCH 8
static void hds_batch(const vem_sampler *s, const double *points, size_t m, double *dirs,
                      uint32_t *pixel, double *pdf)
{
    hds_state st[HDS_BATCH];
    const uint32_t h = s->h, nb = s->nb;
    for (size_t k = 0; k < m; ++k) {
        square_to_disk(clamp01(points[2 * k]), clamp01(points[2 * k + 1]), &st[k].area, &st[k].angle);
        st[k].a = st[k].area;
    }
    if (!s->uniform) {
        const double *kb[HDS_BATCH];
        double tg[HDS_BATCH];
        for (size_t k = 0; k < m; ++k) { kb[k] = s->knots; tg[k] = st[k].area * s->table_total; }
        for (uint32_t len = 2 * h; len > 1;) {
            const uint32_t half = len / 2;
            for (size_t k = 0; k < m; ++k) kb[k] = kb[k][half] <= tg[k] ? kb[k] + half : kb[k];
            len -= half;
        }
        for (size_t k = 0; k < m; ++k) st[k].a = hds_radius(s, st[k].area, (uint32_t)(kb[k] - s->knots));
    }
    const double *rb[HDS_BATCH];
    for (size_t k = 0; k < m; ++k) rb[k] = s->ring_edges;
    for (uint32_t len = h; len > 1;) {
        const uint32_t half = len / 2;
        for (size_t k = 0; k < m; ++k) rb[k] = rb[k][half] <= st[k].a ? rb[k] + half : rb[k];
        len -= half;
    }
    for (size_t k = 0; k < m; ++k) hds_after_radius(s, &st[k], (uint32_t)(rb[k] - s->ring_edges));
    const double *b0[HDS_BATCH], *b1[HDS_BATCH];
    for (size_t k = 0; k < m; ++k) {
        st[k].block = 0;
        b0[k] = s->bcum + (size_t)st[k].j0 * (nb + 1);
        b1[k] = s->bcum + (size_t)st[k].j1 * (nb + 1);
    }
    for (uint32_t len = nb; len > 1;) {
        const uint32_t half = len / 2;
        for (size_t k = 0; k < m; ++k) {
            const uint32_t c = st[k].block + half;
            st[k].block = (1.0 - st[k].t) * b0[k][c] + st[k].t * b1[k][c] <= st[k].target ? c : st[k].block;
        }
        len -= half;
    }
    for (size_t k = 0; k < m; ++k)
        hds_finish(s, &st[k], dirs + 3 * k, pixel ? pixel + k : NULL, pdf ? pdf + k : NULL);
}

/* Standard inversion of one point: row from py, column from px, uniform in Ω in the pixel. */
static void standard_forward(const vem_sampler *s, double px, double py, double *d,
                             uint32_t *row, uint32_t *col, double *pdf)
{
    const uint32_t w = s->w, h = s->h;
    if (px > ONE_MINUS_EPS) px = ONE_MINUS_EPS;
    if (py > ONE_MINUS_EPS) py = ONE_MINUS_EPS;
    const double ty = py * s->table_total;
    const uint32_t j = bisect(s->marg, h + 1, ty);
    const double mspan = s->marg[j + 1] - s->marg[j];
    double fy = mspan > 0.0 ? (ty - s->marg[j]) / mspan : 0.5;
    fy = fy < 0.0 ? 0.0 : (fy > ONE_MINUS_EPS ? ONE_MINUS_EPS : fy);
    const double row_tot = vem_row_total(s, j);
    uint32_t i;
    double fx;
    if (row_tot > 0.0) {
        const double tx = px * row_tot;
        double clo, chi;
        vem_row_search(s, j, j, 0.0, tx, &i, &clo, &chi);
        const double cs = chi - clo;
        fx = cs > 0.0 ? (tx - clo) / cs : 0.5;
    } else {   /* a weightless row (or map): uniform over its columns */
        const double ux = px * (double)w;
        i = (uint32_t)ux;
        if (i > w - 1) i = w - 1;
        fx = ux - (double)i;
    }
    fx = fx < 0.0 ? 0.0 : (fx > ONE_MINUS_EPS ? ONE_MINUS_EPS : fx);
    const double z0 = s->edge_z[j], z1 = s->edge_z[j + 1];
    const double z = z0 + (z1 - z0) * fy;
    const double u = ((double)i + fx) / (double)w;
    const double s2 = 1.0 - z * z;
    const double st = s2 > 0.0 ? sqrt(s2) : 0.0;
    double c, sn;
    azimuth_cos_sin(s, u, &c, &sn);
    d[0] = st * c;
    d[1] = st * sn;
    d[2] = z;
    *row = j; *col = i;
    if (pdf) {
        /* Pixel probability / pixel solid angle. */
        const double pp = (mspan / s->table_total) * (row_tot > 0.0 ? vem_px_weight(s, j, i) / row_tot : 1.0 / w);
        *pdf = pp / s->row_omega[j];
    }
}

void vem_sampler_warp_one(const vem_sampler *s, double px, double py, double *dir,
                          uint32_t *pixel, double *pdf)
{
    px = clamp01(px);
    py = clamp01(py);
    if (s->warp == VEM_WARP_HDS) {
        const double pt[2] = {px, py};
        hds_batch(s, pt, 1, dir, pixel, pdf);
        return;
    }
    uint32_t row, col;
    standard_forward(s, px, py, dir, &row, &col, pdf);
    if (pixel) *pixel = row * s->w + col;
}

void vem_sampler_warp_many(const vem_sampler *s, const double *points, size_t n, double *dirs,
                           uint32_t *pixel, double *pdf)
{
    if (s->warp != VEM_WARP_HDS) {
        for (size_t k = 0; k < n; ++k)
            vem_sampler_warp_one(s, points[2 * k], points[2 * k + 1], dirs + 3 * k,
                                 pixel ? pixel + k : NULL, pdf ? pdf + k : NULL);
        return;
    }
    size_t k0 = 0;
#if VEM_HAVE_AVX2
    /* A black map (uniform) and narrow maps (libm azimuth) stay on the generic warp. */
    if (s->simd == VEM_SIMD_AVX2 && !s->uniform && s->w >= 16)
        k0 = vem_hds_warp_avx2(s, points, n, dirs, pixel, pdf);
#endif
    for (; k0 < n; k0 += HDS_BATCH) {
        const size_t m = n - k0 < HDS_BATCH ? n - k0 : HDS_BATCH;
        hds_batch(s, points + 2 * k0, m, dirs + 3 * k0, pixel ? pixel + k0 : NULL, pdf ? pdf + k0 : NULL);
    }
}

vem_result vem_sampler_warp(const vem_sampler *s, const double *points, size_t n, double *dirs,
                            uint32_t *pixel, size_t *bad_index)
{
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (!s || !s->built || (n && (!points || !dirs))) return VEM_ERR_ARGUMENT;
    for (size_t k = 0; k < n; ++k)
        if (isnan(points[2 * k]) || isnan(points[2 * k + 1])) {
            if (bad_index) *bad_index = k;
            return VEM_ERR_NONFINITE;
        }
    vem_sampler_warp_many(s, points, n, dirs, pixel, NULL);
    return VEM_OK;
}

/* Map u of a unit direction, in [0, 1). */
static double direction_u(const double *d)
{
    double u = 0.5 - atan2(d[1], d[0]) / (2.0 * VEM_PI);
    u -= floor(u);
    return u >= 1.0 ? 0.0 : u;
}

static void hds_inverse(const vem_sampler *s, const double *d, double *pt)
{
    const uint32_t w = s->w, h = s->h;
    /* 1 − cos θ as |d − zenith|² / 2, exact near the zenith. */
    double a = s->area_scale * 0.5 * (d[0] * d[0] + d[1] * d[1] + (1.0 - d[2]) * (1.0 - d[2]));
    if (s->layout == VEM_MAP_POLAR_HEMI && a > 1.0) a = 1.0;
    const double x = direction_u(d);
    double area = a, angle = x;
    if (!s->uniform) {
        const uint32_t k = bisect(s->knot_a, 2 * h + 1, a);
        const double wa = s->knot_a[k + 1] - s->knot_a[k];
        const double z0 = s->knot_z[k], z1 = s->knot_z[k + 1];
        const double tau = clamp01(wa > 0.0 ? (a - s->knot_a[k]) / wa : 0.0);
        area = (s->knots[k] + wa * (z0 * tau + 0.5 * (z1 - z0) * tau * tau)) / s->table_total;
        double y;
        (void)ring_of(s, a, &y);
        uint32_t j0, j1;
        double t;
        blend_of(s, y, &j0, &j1, &t);
        const double tot = (1.0 - t) * vem_row_total(s, j0) + t * vem_row_total(s, j1);
        uint32_t i = (uint32_t)(x * (double)w);
        if (i > w - 1) i = w - 1;
        const double f = x * (double)w - (double)i;
        const double v0 = (1.0 - t) * vem_row_cum(s, j0, i) + t * vem_row_cum(s, j1, i);
        const double v1 = v0 + (1.0 - t) * vem_px_weight(s, j0, i) + t * vem_px_weight(s, j1, i);
        if (tot > 0.0) angle = (v0 + f * (v1 - v0)) / tot;
    }
    disk_to_square(area, angle, pt, pt + 1);
}

static void standard_inverse(const vem_sampler *s, const double *d, double *pt)
{
    const uint32_t w = s->w, h = s->h;
    const double span = s->layout == VEM_MAP_POLAR_HEMI ? 0.5 * VEM_PI : VEM_PI;
    const double cz = d[2] < -1.0 ? -1.0 : (d[2] > 1.0 ? 1.0 : d[2]);
    const double theta = acos(cz);
    uint32_t j = (uint32_t)(theta / span * (double)h);
    if (j > h - 1) j = h - 1;
    const double z0 = cos(span * (double)j / (double)h);
    const double z1 = cos(span * (double)(j + 1) / (double)h);
    const double fy = clamp01((d[2] - z0) / (z1 - z0));
    const double u = direction_u(d);
    uint32_t i = (uint32_t)(u * (double)w);
    if (i > w - 1) i = w - 1;
    const double fx = u * (double)w - (double)i;
    const double tot = s->table_total;
    const double row_tot = vem_row_total(s, j);
    pt[1] = (s->marg[j] + fy * (s->marg[j + 1] - s->marg[j])) / tot;
    if (row_tot > 0.0) pt[0] = (vem_row_cum(s, j, i) + fx * vem_px_weight(s, j, i)) / row_tot;
    else pt[0] = ((double)i + fx) / (double)w;
}

vem_result vem_sampler_invert(const vem_sampler *s, const double *dirs, size_t n, double *points,
                              size_t *bad_index)
{
    if (bad_index) *bad_index = VEM_NO_INDEX;
    if (!s || !s->built || (n && (!dirs || !points))) return VEM_ERR_ARGUMENT;
    for (size_t k = 0; k < n; ++k) {
        const double *d = dirs + 3 * k;
        const int bad = !isfinite(d[0]) || !isfinite(d[1]) || !isfinite(d[2]);
        if (bad || (d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0)) {
            if (bad_index) *bad_index = k;
            return bad ? VEM_ERR_NONFINITE : VEM_ERR_ARGUMENT;
        }
    }
    for (size_t k = 0; k < n; ++k) {
        const double *d = dirs + 3 * k;
        const double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        const double u[3] = {d[0] / len, d[1] / len, d[2] / len};
        if (s->warp == VEM_WARP_HDS) hds_inverse(s, u, points + 2 * k);
        else standard_inverse(s, u, points + 2 * k);
    }
    return VEM_OK;
}
