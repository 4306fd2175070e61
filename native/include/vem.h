/*
 * vem.h — public C interface of the vem-lights native core.
 *
 * Turns one environment-map frame (float32 linear RGB) into directional lights.
 * Conventions (see DESIGN.md):
 *   - Maps are row-major, C-contiguous, 3 floats per pixel, width W columns × height H rows.
 *   - Rows are rings of polar angle θ measured from the zenith (+Z), uniformly spaced:
 *     VEM_MAP_LATLONG spans θ ∈ [0, π] (row 0 = zenith, the top row of a Blender
 *     equirectangular image); VEM_MAP_POLAR_HEMI spans θ ∈ [0, π/2] (row H−1 touches the
 *     horizon). Columns follow Blender's equirectangular u: column i covers
 *     u ∈ [i/W, (i+1)/W) and u = 0.5 − atan2(y, x) / 2π.
 *   - Radiance is in W/(m²·sr); luminance uses Rec.709 weights (0.2126, 0.7152, 0.0722).
 *
 * Memory: every output buffer is owned by the caller. Opaque handles come in
 * alloc/free pairs; freeing NULL is a no-op. The library has no global state.
 * Thread safety: functions without a handle are reentrant; a handle may be used by
 * one thread at a time, distinct handles concurrently.
 *
 * API conventions (the same for every routine):
 *   - Every count, size and index passed by value or returned is a size_t. Arrays keep the
 *     element type their documentation names (uint32_t labels, int64_t ids, …): that is the
 *     storage format the caller allocates, bounded by the VEM_*_MAX_* limits.
 *   - A routine that can reject one element of an input array takes `size_t *bad_index`
 *     (may be NULL) and always writes it: on an error about one element, that element's
 *     index in the array its documentation names for that error; otherwise (success, a NULL
 *     pointer, a wrong count, …) VEM_NO_INDEX.
 *   - Every context is created from an options struct whose first field, struct_size, the
 *     caller sets to sizeof that struct (as libdeflate's options do): the library checks it
 *     and rejects a struct it does not know with VEM_ERR_ARGUMENT, so a caller built against
 *     another layout fails cleanly instead of reading the wrong fields. vem_frame_params,
 *     passed per step, carries the same field.
 *   - VEM_API marks every exported routine: default visibility in a shared library built
 *     with -fvisibility=hidden (VEM_BUILD_SHARED), __declspec(dllexport/dllimport) on Windows,
 *     nothing for a static build (VEM_STATIC, as the CPython extension links it).
 */
#ifndef VEM_H
#define VEM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Library version: MAJOR changes break source or binary compatibility, MINOR adds. */
#define VEM_VERSION_MAJOR 0
#define VEM_VERSION_MINOR 4
#define VEM_VERSION_STRING "0.4.0"

#if defined(VEM_STATIC)
#  define VEM_API
#elif defined(_WIN32)
#  if defined(VEM_BUILD_SHARED)
#    define VEM_API __declspec(dllexport)
#  else
#    define VEM_API __declspec(dllimport)
#  endif
#elif defined(__GNUC__) || defined(__clang__)
#  define VEM_API __attribute__((visibility("default")))
#else
#  define VEM_API
#endif

/* *bad_index when an error is not about one element. */
#define VEM_NO_INDEX ((size_t)-1)

/* Result codes. Zero is success; every other value names one kind of failure. */
typedef enum vem_result {
    VEM_OK = 0,
    VEM_ERR_ARGUMENT = 1,   /* NULL pointer or a value out of its documented range */
    VEM_ERR_SHAPE = 2,      /* map dimensions unusable (zero, too large, wrong layout) */
    VEM_ERR_NONFINITE = 3,  /* a pixel holds NaN or ±Inf (and sanitizing was not asked for) */
    VEM_ERR_NEGATIVE = 4,   /* a pixel holds a negative value (and sanitizing was not asked for) */
    VEM_ERR_NOMEM = 5       /* an allocation failed */
} vem_result;

typedef enum vem_map_layout {
    VEM_MAP_LATLONG = 0,     /* full sphere, θ ∈ [0, π] */
    VEM_MAP_POLAR_HEMI = 1   /* upper hemisphere, θ ∈ [0, π/2] */
} vem_map_layout;

typedef enum vem_sanitize {
    VEM_SANITIZE_NONE = 0,   /* bad pixels are an error */
    VEM_SANITIZE_ZERO = 1    /* NaN, ±Inf and negative channels are set to 0 and counted */
} vem_sanitize;

/* SIMD build of a context's hot kernels, chosen at run time: a context starts with the best one
 * the CPU runs (cpuid), and vem_*_set_simd can ask for a lower one (the generic build is always
 * there; both give the same numbers to within rounding). */
typedef enum vem_simd {
    VEM_SIMD_GENERIC = 0,    /* portable C at the build's baseline ISA */
    VEM_SIMD_AVX2 = 1        /* x86-64 AVX2: the HDS warp sixteen lights a step, the CDF's block
                                sums, the map blocks' reduce, the cells' nearest-two search */
} vem_simd;

/* The best vem_simd this build and CPU run; VEM_SIMD=generic in the environment makes it
 * VEM_SIMD_GENERIC (the baseline of a whole pipeline, measured in the same build). */
VEM_API vem_simd vem_simd_best(void);

/* Largest accepted map side, so that W·H·3 never overflows and CDFs stay exact. */
#define VEM_MAX_MAP_SIDE 65536u

/* Human-readable text for a result code (static storage, never NULL). */
VEM_API const char *vem_result_string(vem_result r);

/* Library version, VEM_VERSION_STRING. */
VEM_API const char *vem_version(void);
/* VEM_VERSION_MAJOR · 65536 + VEM_VERSION_MINOR of the library actually loaded (a binding
 * checks it against the header it was written for). */
VEM_API size_t vem_version_number(void);

/* Exact solid angle (sr) of one pixel of row `row` in a map of `height` rows, `width` columns;
 * 0 for a row outside the map or an unusable size (0 or above VEM_MAX_MAP_SIDE). */
VEM_API double vem_pixel_solid_angle(vem_map_layout layout, size_t width, size_t height, size_t row);

/*
 * Per-pixel sampling weight: luminance (W/(m²·sr)) × exact pixel solid angle (sr), i.e. the
 * luminous irradiance contribution of each pixel in W/m² (Rec.709 luminance weights).
 *   rgb      W·H·3 floats (read-only unless mode == VEM_SANITIZE_ZERO, then bad channels are
 *            written as 0 in place — pass a copy to keep the original).
 *   pdf_out  W·H doubles (caller-owned), unnormalised.
 *   total    out: sum of pdf_out (W/m²), may be NULL.
 *   changed  out: number of channels changed by sanitizing (0 otherwise), may be NULL.
 *   bad_index on VEM_ERR_NONFINITE / VEM_ERR_NEGATIVE, the first bad pixel (row·W + column).
 */
VEM_API vem_result vem_pixel_pdf(float *rgb, size_t width, size_t height, vem_map_layout layout,
                                 vem_sanitize mode, double *pdf_out, double *total,
                                 size_t *changed, size_t *bad_index);

/* ==== temporal ==== */
/*
 * Filter bank: the same causal filter H(z) = Σ b_k z^-k / Σ a_k z^-k (FIR when na == 1),
 * run independently on `channels` doubles for each light id in [0, capacity) — id is the
 * light's index in the progressive point sequence. Direct form I, per id a ring of the last
 * max(nb, na) inputs and outputs; the state lives in the handle, a step allocates nothing.
 * An id not filtered in the previous step (new, back after an absence, after reset) is
 * primed: its whole history is set to its current input, so with a unit-DC-gain filter it
 * outputs its input until that changes (no dimmed or swinging start). restart[j] != 0 says
 * the light changed region at this step h: an IIR is primed afresh; an FIR of delay
 * D = (nb − 1) / 2 filters the two segments apart, each held constant beyond its end
 * (outputs with t − D < h read frames ≥ h as h − 1, later ones read frames < h as h), so
 * the switch lands D steps late like the rest of the stream and never blends two regions.
 * The caller normalises the coefficients to unit DC gain and accounts for the delay.
 * Thread safety: one thread at a time per handle.
 */
#define VEM_FILTER_MAX_COEFFS 64
#define VEM_FILTER_MAX_CHANNELS 16
#define VEM_FILTER_MAX_CAPACITY (1u << 20)

typedef struct vem_filter_bank vem_filter_bank;

/* b: nb coefficients, a: na (a[0] != 0, all divided by a[0]); 1 ≤ nb, na ≤ VEM_FILTER_MAX_COEFFS;
 * 1 ≤ capacity ≤ VEM_FILTER_MAX_CAPACITY ids; 1 ≤ channels ≤ VEM_FILTER_MAX_CHANNELS. */
typedef struct vem_filter_bank_options {
    size_t struct_size;          /* sizeof(vem_filter_bank_options) */
    const double *b;
    size_t nb;
    const double *a;
    size_t na;
    size_t capacity;
    size_t channels;
} vem_filter_bank_options;

VEM_API vem_result vem_filter_bank_alloc(const vem_filter_bank_options *options,
                                         vem_filter_bank **out);
VEM_API void vem_filter_bank_free(vem_filter_bank *bank);
/* Forget every id: the next step primes all of them. */
VEM_API void vem_filter_bank_reset(vem_filter_bank *bank);
/* Ring length max(nb, na) (0 for NULL). */
VEM_API size_t vem_filter_bank_length(const vem_filter_bank *bank);
/* Channels per id given at alloc (0 for NULL). */
VEM_API size_t vem_filter_bank_channels(const vem_filter_bank *bank);
/*
 * One frame: n distinct ids, in (n × channels, row-major), restart (n, may be NULL; nonzero
 * primes that id afresh) → out (n × channels, caller-owned, may not alias in).
 * VEM_ERR_ARGUMENT for an id out of range or repeated, VEM_ERR_NONFINITE for a NaN/Inf input;
 * then *bad_index is the offending j and the bank's state is unchanged.
 */
VEM_API vem_result vem_filter_bank_step(vem_filter_bank *bank, size_t n, const int64_t *ids,
                                        const double *in, const int32_t *restart, double *out,
                                        size_t *bad_index);
/*
 * The bank's whole state (rings, step count, per-id bookkeeping) as bytes, to checkpoint a run
 * and continue it bit-identically in a bank allocated with the same coefficients, capacity and
 * channels. state_size: the byte count (0 for NULL). save/load: VEM_ERR_ARGUMENT for NULLs, a
 * size other than state_size, or (load) a state of a bank of another shape; a failed load
 * leaves the bank unchanged.
 */
VEM_API size_t vem_filter_bank_state_size(const vem_filter_bank *bank);
VEM_API vem_result vem_filter_bank_state_save(const vem_filter_bank *bank, void *buf, size_t size);
VEM_API vem_result vem_filter_bank_state_load(vem_filter_bank *bank, const void *buf, size_t size);
/* ==== end temporal ==== */

/* ==== clustering ==== */
/*
 * Greedy light clustering in sequence order (Havran et al., Section 4.3). Lights come in
 * sequence order (ascending id). A light not yet in a cluster opens one while fewer than
 * max_clusters exist and takes every unassigned light j with d_i · d_j ≥ cos ε; after that,
 * each remaining light joins the cluster whose opening light is nearest. Cluster direction:
 * the luminance-weighted mean of its members' directions, normalised (falling back to the
 * plain mean, then to the opening light, when a sum has no length); rgb and solid angle:
 * sums. Neighbours are found through a spherical grid (bands uniform in z × azimuth sectors,
 * about ε wide) with conservative cap bounds, so the result equals the brute-force search.
 * Thread safety: one thread at a time per handle.
 */
#define VEM_CLUSTER_MAX_LIGHTS (1u << 24)

typedef struct vem_clusterer vem_clusterer;

/* Workspace for up to `capacity` lights per call (1 ≤ capacity ≤ VEM_CLUSTER_MAX_LIGHTS). */
typedef struct vem_clusterer_options {
    size_t struct_size;          /* sizeof(vem_clusterer_options) */
    size_t capacity;
} vem_clusterer_options;

VEM_API vem_result vem_clusterer_alloc(const vem_clusterer_options *options, vem_clusterer **out);
VEM_API void vem_clusterer_free(vem_clusterer *clusterer);
/*
 * dirs (n × 3 unit vectors), rgb (n × 3, W/m²), solid (n, sr; may be NULL: sums are 0),
 * ε in [0, π] radians, max_clusters ≥ 1. Outputs, caller-owned: labels (n: cluster of each
 * light), and per cluster, room for min(n, max_clusters): first (index of the opening light),
 * dir_out (× 3), rgb_out (× 3), solid_out; *n_clusters = the count. VEM_ERR_NONFINITE for a
 * NaN/Inf input (*bad_index: the light), VEM_ERR_ARGUMENT for NULLs, n > capacity or ε out of
 * range.
 */
VEM_API vem_result vem_cluster_lights(vem_clusterer *clusterer, size_t n, const double *dirs,
                                      const double *rgb, const double *solid, double eps,
                                      size_t max_clusters, uint32_t *labels, uint32_t *first,
                                      double *dir_out, double *rgb_out, double *solid_out,
                                      size_t *n_clusters, size_t *bad_index);
/* ==== end clustering ==== */

/* ==== sampler ==== */
/*
 * Sampler context (Havran et al., Section 3): per frame it builds the CDF tables of a map on
 * its own grid, warps points of [0, 1)² (the fixed progressive point set) to directions,
 * inverts directions back to points, and turns points into lights. Two warps:
 *   VEM_WARP_HDS       concentric square → disk, CDFs over disk rings (rows) and angle bins
 *                      (columns) with the luminance linearly interpolated between ring centres
 *                      (continuous, bijective where the density is positive), equal-area disk
 *                      → sphere: a = (1 − cos θ)/2 (lat-long) or 1 − cos θ (polar hemisphere).
 *   VEM_WARP_STANDARD  marginal over rows, conditional per row (PBRT/Cycles), the baseline.
 * An all-black map warps uniformly in solid angle. docs/sampling.md holds the formulas; the
 * numpy reference in vem_lights/core/sampling is the oracle of every routine here.
 * Directions: unit vectors towards the light, Blender world frame (Z up).
 * Memory: everything is allocated by vem_sampler_alloc for the largest map and light count;
 * build/warp/invert/lights allocate nothing. Thread safety: one thread at a time per context
 * (vem_sampler_warp and vem_sampler_invert only read it and may run concurrently with each
 * other); distinct contexts concurrently.
 */
typedef enum vem_warp {
    VEM_WARP_HDS = 0,
    VEM_WARP_STANDARD = 1
} vem_warp;

typedef enum vem_estimator {
    VEM_ESTIMATOR_PAPER = 0,   /* equal luminous power total/N, coloured by the pixel it lands in */
    VEM_ESTIMATOR_CELL = 1     /* exact RGB power and energy centroid of the light's cell */
} vem_estimator;

#define VEM_SAMPLER_MAX_LIGHTS (1u << 20)
#define VEM_SAMPLER_MAX_ITERATIONS 64u

typedef struct vem_sampler vem_sampler;

/* Context for maps up to max_width × max_height (≤ VEM_MAX_MAP_SIDE) and up to max_lights
 * (≤ VEM_SAMPLER_MAX_LIGHTS) lights. *out = NULL on failure. */
typedef struct vem_sampler_options {
    size_t struct_size;          /* sizeof(vem_sampler_options) */
    size_t max_width;
    size_t max_height;
    size_t max_lights;
} vem_sampler_options;

VEM_API vem_result vem_sampler_alloc(const vem_sampler_options *options, vem_sampler **out);
VEM_API void vem_sampler_free(vem_sampler *sampler);

/*
 * CDF tables of one frame. rgb (W·H·3 float32 radiance, W/(m²·sr)) is validated and weighed
 * like vem_pixel_pdf (same sanitize semantics: in place; same bad_index). total: the map's
 * luminous irradiance Σ luminance × pixel solid angle (W/m²), may be NULL; changed, bad_index
 * may be NULL. VEM_ERR_SHAPE when W or H exceeds the context's maximum (or is 0).
 * A failed build leaves the context without a frame (warp/invert then give VEM_ERR_ARGUMENT).
 */
VEM_API vem_result vem_sampler_build(vem_sampler *sampler, float *rgb, size_t width, size_t height,
                                     vem_map_layout layout, vem_warp warp, vem_sanitize mode,
                                     double *total, size_t *changed, size_t *bad_index);

/* points (n × 2, in [0, 1]; clamped) → dirs (n × 3); pixel (n, row·W + column of the pixel
 * each lands in; may be NULL). VEM_ERR_NONFINITE for a NaN point (*bad_index: the point). */
VEM_API vem_result vem_sampler_warp(const vem_sampler *sampler, const double *points, size_t n,
                                    double *dirs, uint32_t *pixel, size_t *bad_index);

/* dirs (n × 3, any non-zero length) → points (n × 2) that vem_sampler_warp maps onto them.
 * VEM_ERR_ARGUMENT for a zero-length direction, VEM_ERR_NONFINITE for NaN/Inf (*bad_index:
 * the direction). */
VEM_API vem_result vem_sampler_invert(const vem_sampler *sampler, const double *dirs, size_t n,
                                      double *points, size_t *bad_index);

/*
 * Lights for the first n ≤ max_lights points of the sequence, from the frame last built (rgb
 * must be the same array, unchanged). Outputs, caller-owned: dirs (n × 3), rgb_out (n × 3,
 * irradiance at normal incidence W/m²), solid (n, sr), *black = 1 for an all-black frame
 * (then every rgb_out is 0). iterations: for VEM_ESTIMATOR_CELL, the number of power-weighted
 * Lloyd steps on the sphere after the first assignment (0 … VEM_SAMPLER_MAX_ITERATIONS);
 * ignored by VEM_ESTIMATOR_PAPER. Cells: each pixel belongs to the light whose direction is
 * nearest (largest dot product, lowest index on ties); a light then moves to its cell's
 * luminous energy centroid (unchanged when the cell has no light) and carries its exact RGB
 * power Σ rgb·Ω and solid angle Σ Ω.
 */
VEM_API vem_result vem_sampler_lights(vem_sampler *sampler, const float *rgb, vem_estimator estimator,
                                      const double *points, size_t n, size_t iterations,
                                      double *dirs, double *rgb_out, double *solid, int *black);

/* The context's kernels use `simd`, or the best build below it that the CPU runs; returns the
 * build in effect (VEM_SIMD_GENERIC for a NULL context). */
VEM_API vem_simd vem_sampler_set_simd(vem_sampler *sampler, vem_simd simd);
/* ==== end sampler ==== */

/* ==== frame ==== */
/*
 * One frame of the paper's pipeline in one call (Havran et al., Sections 3–4.3): CDF tables of
 * the map → n lights (ids 0 … n−1, the first n points of the progressive set) → restart
 * detection against the previous frame's raw lights of the same id → the FIR/IIR bank over
 * power, direction, colour and solid angle plus a second bank over the frame's total power →
 * optional greedy clustering. It computes what vem_lights.core.temporal.TemporalSampler does
 * for the 'paper' and 'cell' estimators (that Python code is the oracle):
 *   restart     light i (seen last frame) restarts when its raw direction turned by more than
 *               the limit (VEM_RESTART_AUTO: the spacing √(4π/n) rad of n lights, in degrees as
 *               the Python does) or its luminous power changed by more than the ratio r
 *               (p_new > r·p_old or p_old > r·p_new); VEM_RESTART_OFF checks neither.
 *   filter      per light x = (power, dir xyz, colour rgb with unit luminance, solid angle)
 *               through vem_filter_bank_step; powers clamped at 0 and scaled so they sum to
 *               the filtered total (clamped at 0); directions normalised (the raw one kept
 *               when the filtered vector is shorter than 1e-9); colour clamped at 0 and
 *               brought to unit luminance (white when it has none); solid angle clamped at 0.
 *   cluster     ε = min(π, c_f · asin(min(1, √(A/Q)))), A = 2 for VEM_MAP_POLAR_HEMI, else 4.
 * The output of a step describes the input `delay_frames` steps earlier (given at alloc).
 * Memory: everything is allocated by vem_frame_alloc / vem_frame_reserve; a step allocates
 * nothing. Thread safety: one thread at a time per context; distinct contexts concurrently.
 */
typedef struct vem_frame vem_frame;

typedef enum vem_restart_mode {
    VEM_RESTART_OFF = 0,     /* never restart a light */
    VEM_RESTART_AUTO = 1,    /* angle limit: the spacing of n lights, √(4π/n) */
    VEM_RESTART_ANGLE = 2    /* angle limit: restart_deg */
} vem_restart_mode;

typedef struct vem_frame_params {
    size_t struct_size;           /* sizeof(vem_frame_params) */
    vem_map_layout layout;
    vem_warp warp;
    vem_estimator estimator;
    vem_sanitize sanitize;        /* as vem_sampler_build: bad channels zeroed in place */
    size_t iterations;            /* Lloyd steps of VEM_ESTIMATOR_CELL (≤ VEM_SAMPLER_MAX_ITERATIONS) */
    vem_restart_mode restart;
    double restart_deg;           /* VEM_RESTART_ANGLE: limit in degrees (finite) */
    double restart_power_ratio;   /* r above (not NaN; +Inf: power never restarts) */
    size_t cluster_q;             /* 0: no clustering, else at most Q clusters */
    double cluster_c_f;           /* c_f > 0 (finite) when cluster_q > 0 */
} vem_frame_params;

/* Caller-owned outputs of one step. Arrays have room for the n lights asked for; raw_* and
 * labels may be NULL. Scalars are written by a successful step. */
typedef struct vem_frame_out {
    int64_t *ids;          /* count: light ids (clusters: the id of the opening light) */
    double *dirs;          /* count × 3 unit vectors towards the light */
    double *rgb;           /* count × 3 irradiance at normal incidence, W/m² */
    double *solid;         /* count, sr */
    uint32_t *labels;      /* n: cluster of each filtered light (written when clustering) */
    double *raw_dirs, *raw_rgb, *raw_solid;   /* n raw lights of this input (ids 0 … n−1) */
    size_t count;          /* lights written: n, or the cluster count */
    size_t restarted;      /* lights restarted at this step */
    double delay_frames;   /* delay of the output behind the input, frames (0 unfiltered) */
    double total;          /* the map's luminous irradiance, W/m² */
    double filtered_total; /* filtered total power, W/m² (total when unfiltered) */
    double eps;            /* clustering radius used, rad (0 when not clustering) */
    size_t sanitized;      /* channels zeroed by sanitizing */
    int raw_black;         /* the input frame is all black */
    int black;             /* the output carries no light */
} vem_frame_out;

/* Context for maps up to max_width × max_height, up to max_lights lights (≤ capacity) and
 * light ids below capacity (≤ VEM_FILTER_MAX_CAPACITY). b, a: the filter (as
 * vem_filter_bank_alloc, unit DC gain), or nb = 0 for no filtering (b, a ignored);
 * delay_frames ≥ 0 its delay. *out = NULL on failure. */
typedef struct vem_frame_options {
    size_t struct_size;          /* sizeof(vem_frame_options) */
    size_t max_width;
    size_t max_height;
    size_t max_lights;
    size_t capacity;
    const double *b;
    size_t nb;
    const double *a;
    size_t na;
    double delay_frames;
} vem_frame_options;

VEM_API vem_result vem_frame_alloc(const vem_frame_options *options, vem_frame **out);
VEM_API void vem_frame_free(vem_frame *frame);
/* Grow the map and light maxima (never shrinks), keeping the filter state and the previous
 * frame. On failure the context is unchanged. */
VEM_API vem_result vem_frame_reserve(vem_frame *frame, size_t max_width, size_t max_height,
                                     size_t max_lights);
/* Forget every light and the previous frame: the next step primes all (a new shot). */
VEM_API void vem_frame_reset(vem_frame *frame);
/* As vem_sampler_set_simd, for the context's sampler (kept when vem_frame_reserve grows it). */
VEM_API vem_simd vem_frame_set_simd(vem_frame *frame, vem_simd simd);
/*
 * The context's temporal state (the previous frame's raw lights and both filter banks) as
 * bytes, as vem_filter_bank_state_*: load into a context of the same capacity and filter
 * whose max_lights holds the saved previous frame (reserve it first).
 */
VEM_API size_t vem_frame_state_size(const vem_frame *frame);
VEM_API vem_result vem_frame_state_save(const vem_frame *frame, void *buf, size_t size);
VEM_API vem_result vem_frame_state_load(vem_frame *frame, const void *buf, size_t size);
/*
 * One frame: rgb (W·H·3 float32 radiance, written only when sanitizing), points (n × 2 in
 * [0, 1]², the first n of the progressive set; light i has id i), 1 ≤ n ≤ max_lights.
 * VEM_ERR_SHAPE for a map larger than the context or empty; VEM_ERR_NONFINITE /
 * VEM_ERR_NEGATIVE for a bad pixel (then *bad_index = row·W + column), and VEM_ERR_NONFINITE
 * with *bad_index = VEM_NO_INDEX for a NaN point; VEM_ERR_ARGUMENT for NULLs or params out of
 * range. A failed step leaves the filter state and the previous frame unchanged.
 */
VEM_API vem_result vem_frame_step(vem_frame *frame, float *rgb, size_t width, size_t height,
                                  const vem_frame_params *params, const double *points, size_t n,
                                  vem_frame_out *out, size_t *bad_index);
/* ==== end frame ==== */

/* ==== tracked cells ==== */
/*
 * Soft power-weighted cells on a fixed pixel field (the 'tracked' estimator's kernel; numpy
 * reference: vem_lights/core/sampling/estimator_tracked.py, soft_assign / cell_sums / _relax /
 * _spread). Each pixel p goes to its two nearest lights a, b (largest dot product, lowest index
 * on ties) with the share w = clip(½ + d/s, ½, 1) for a and 1 − w for b, d = (p·a − p·b)/|a − b|
 * (sine of its angle from the bisector), s its angular size (√Ω); a single light, coincident
 * a and b, or a hard assignment (soft = 0) give w = 1 to a. The nearest-two search is exact (it
 * equals the brute-force search, ties included): the pixel grid is cut into tiles with bounding
 * caps, and a light is tested on a tile's pixels only when the triangle inequality (with margins
 * above the rounding of unit vectors) cannot rule it out.
 * The field — pixel centre directions, angular sizes and solid angles, any layout — is given
 * once by the caller, so results match the numpy reference to rounding.
 * Memory: vem_cells_alloc sizes everything for the field and up to max_lights lights; assign
 * and step allocate nothing. Thread safety: one thread at a time per context.
 */
#define VEM_CELLS_MAX_LIGHTS (1u << 20)
#define VEM_CELLS_MAX_ITERATIONS 4096u
/* Largest accepted deviation of |v|² from 1 for pixel and light directions. */
#define VEM_CELLS_UNIT_TOLERANCE 1e-9

typedef struct vem_cells vem_cells;

/*
 * Context for a width × height field (pixels row-major, P = width·height; both ≥ 1 and
 * ≤ VEM_MAX_MAP_SIDE, P < 2³²): pix (P × 3 unit vectors towards the pixel centres), size (P,
 * angular size, rad, finite > 0), omega (P, solid angle, sr, finite ≥ 0); copied, so the caller
 * may free them. 1 ≤ max_lights ≤ VEM_CELLS_MAX_LIGHTS. VEM_ERR_SHAPE for bad dimensions,
 * VEM_ERR_NONFINITE / VEM_ERR_ARGUMENT for a NaN, non-unit or non-positive entry (then
 * *bad_index is its pixel). *out = NULL on failure.
 */
typedef struct vem_cells_options {
    size_t struct_size;          /* sizeof(vem_cells_options) */
    size_t width;
    size_t height;
    const double *pix;
    const double *size;
    const double *omega;
    size_t max_lights;
} vem_cells_options;

VEM_API vem_result vem_cells_alloc(const vem_cells_options *options, vem_cells **out,
                                   size_t *bad_index);
VEM_API void vem_cells_free(vem_cells *cells);
/* As vem_sampler_set_simd, for the cells' nearest-two search and shares. */
VEM_API vem_simd vem_cells_set_simd(vem_cells *cells, vem_simd simd);
/* max_lights given at alloc (0 for NULL). */
VEM_API size_t vem_cells_capacity(const vem_cells *cells);
/* Pixel count P of the field (0 for NULL). */
VEM_API size_t vem_cells_pixels(const vem_cells *cells);

/*
 * Assignment of every pixel to m lights dirs (m × 3 unit vectors): first, second (P each; the
 * second equals the first when m = 1 or soft = 0) and weight (P, share of the first).
 * VEM_ERR_ARGUMENT when m = 0, m > capacity or a direction is not unit (within
 * VEM_CELLS_UNIT_TOLERANCE), VEM_ERR_NONFINITE for NaN/Inf; then *bad_light is the offending
 * light (VEM_NO_INDEX when the count is wrong).
 */
VEM_API vem_result vem_cells_assign(vem_cells *cells, const double *dirs, size_t m, int soft,
                                    int32_t *first, int32_t *second, double *weight,
                                    size_t *bad_light);

/*
 * One frame: `iterations` power-weighted Lloyd steps from dirs_in (m × 3 unit vectors; each
 * light moves to the luminous energy centroid of its soft cell, normalised; a light whose cell
 * has a zero (or overflowing) centroid vector stays), then the final assignment of the relaxed lights. rgb_w:
 * P × 3 doubles, each pixel's rgb radiance × Ω (W/m²; what compact sources took out already
 * removed), finite ≥ 0; luminance uses Rec.709 weights. Outputs, caller-owned: dirs_out
 * (m × 3, may alias dirs_in), rgb_out (m × 3, W/m² per cell), solid_out (m, sr), spread_out
 * (m, W/m²: cell luminous energy E × (1 − |energy-weighted mean direction|), ≥ 0).
 * Errors as vem_cells_assign for the lights, iterations > VEM_CELLS_MAX_ITERATIONS is
 * VEM_ERR_ARGUMENT, and VEM_ERR_NONFINITE / VEM_ERR_NEGATIVE for a bad pixel (*bad_pixel its
 * index; then *bad_light is VEM_NO_INDEX, and for a bad light *bad_pixel is). Both follow the
 * bad-index convention above. On an error no output is written.
 * Tracking: a step that starts from exactly the lights the previous successful step on this
 * context returned (same m and soft) reuses that step's final assignment for its first Lloyd
 * step instead of searching again; the result is bit-identical, at about half the work.
 */
VEM_API vem_result vem_cells_step(vem_cells *cells, const double *rgb_w, const double *dirs_in,
                                  size_t m, size_t iterations, int soft, double *dirs_out,
                                  double *rgb_out, double *solid_out, double *spread_out,
                                  size_t *bad_light, size_t *bad_pixel);
/*
 * vem_cells_step on the map itself: rgb (P × 3 floats, row-major, radiance W/(m²·sr), finite
 * ≥ 0) times each pixel's solid angle is what vem_cells_step takes as rgb_w, computed as
 * (double)rgb · Ω; pixels where mask (P bytes, may be NULL) is nonzero count as black and are
 * not read (compact sources taken out). Errors, tracking and outputs as vem_cells_step.
 */
VEM_API vem_result vem_cells_step_map(vem_cells *cells, const float *rgb, const uint8_t *mask,
                                      const double *dirs_in, size_t m, size_t iterations, int soft,
                                      double *dirs_out, double *rgb_out, double *solid_out,
                                      double *spread_out, size_t *bad_light, size_t *bad_pixel);
/*
 * One frame of cells on a field whose pixels stand for footprints (a block level of the map):
 * as vem_cells_step with rgb_w, but each pixel's first moment — what a cell's centroid and
 * spread sum — is given (moment: P × 3, Σ L·Ω·d over the footprint, W/m², finite) instead of
 * its luminance × its field direction; moment = NULL is vem_cells_step exactly. Errors as
 * vem_cells_step (a bad moment entry is VEM_ERR_NONFINITE at its pixel); *bad_light and
 * *bad_pixel are VEM_NO_INDEX when not the cause.
 */
typedef struct vem_cells_frame {
    size_t struct_size;       /* sizeof(vem_cells_frame) */
    const double *rgb_w;      /* P × 3: rgb·Ω per pixel (W/m²), finite ≥ 0 */
    const double *moment;     /* P × 3 first moments (W/m²), or NULL */
    size_t stride;            /* doubles from one pixel's rgb_w (and moment) to the next: 0 or 3
                                 packed; 6 reads vem_blocks sums with moment = rgb_w + 3 */
    size_t iterations;        /* Lloyd steps, ≤ VEM_CELLS_MAX_ITERATIONS */
    int soft;                 /* soft cell boundaries (else hard Voronoi cells) */
    int same_frame;           /* rgb_w and moment are exactly those of the previous successful
                                 call on this context (the damping's second step): its read is
                                 reused, not made again */
} vem_cells_frame;

VEM_API vem_result vem_cells_step_frame(vem_cells *cells, const vem_cells_frame *frame,
                                const double *dirs_in, size_t m, double *dirs_out, double *rgb_out,
                                double *solid_out, double *spread_out, size_t *bad_light,
                                size_t *bad_pixel);
/*
 * vem_cells_step_map for a map the cells share with compact sources: each pixel holds a share
 * held[i] (P doubles in [0, 1], or NULL for none) for the sources, and the cells see
 * float(rgb · (1 − held)) · Ω — the float32 map numpy's rgb * (1 − held) gives, bit for bit.
 * same_frame nonzero says rgb, mask and held are exactly those of the previous call on this
 * context, also through this function (the damping's second step on the same frame): the
 * per-tile sums of that call's read are reused, not read again; where it made none (it was
 * refused before reading, or a vem_cells_step / _map / _frame call came between) the map is
 * read now; a refused same_frame call keeps the read. Errors as vem_cells_step_map; a
 * held share outside [0, 1] is VEM_ERR_ARGUMENT (NaN: VEM_ERR_NONFINITE) at its pixel.
 */
typedef struct vem_cells_map {
    size_t struct_size;       /* sizeof(vem_cells_map) */
    const float *rgb;         /* P × 3 radiance W/(m²·sr), row-major, finite ≥ 0 */
    const uint8_t *mask;      /* P bytes, nonzero: the pixel counts as black (or NULL) */
    const double *held;       /* P shares the sources hold (or NULL) */
    size_t iterations;        /* Lloyd steps, ≤ VEM_CELLS_MAX_ITERATIONS */
    int soft;                 /* soft cell boundaries (else hard Voronoi cells) */
    int same_frame;           /* the previous call's map again: its read is reused */
} vem_cells_map;

VEM_API vem_result vem_cells_step_shared(vem_cells *cells, const vem_cells_map *map,
                                         const double *dirs_in, size_t m, double *dirs_out,
                                         double *rgb_out, double *solid_out, double *spread_out,
                                         size_t *bad_light, size_t *bad_pixel);
/* ==== end tracked cells ==== */

/* ==== map blocks ==== */
/*
 * One read of a frame for the tracked estimator (numpy reference:
 * vem_lights/core/sampling/map_blocks_reference.py): the map's luminous total, an
 * energy-preserving level of block × block pixel blocks (edge blocks cut at the map's edge), and the bright pixels of
 * compact sources, found by revisiting only the blocks whose largest luminance reaches the
 * threshold. Per block k (row-major over bw × bh blocks), sums[6k … 6k + 5] are Σ r·Ω, Σ g·Ω,
 * Σ b·Ω (W/m²) and the first moment Σ L·Ω·d (W/m², d the pixel-centre direction, L the Rec.709
 * luminance), Ω the pixel solid angle (sr), all in double from the float32 map.
 * Memory: vem_blocks_alloc sizes everything for its map; reduce, bright and exclude allocate
 * nothing. Thread safety: one thread at a time per context.
 */
typedef struct vem_blocks vem_blocks;

typedef struct vem_blocks_params {
    size_t struct_size;       /* sizeof(vem_blocks_params) */
    vem_map_layout layout;    /* rows as the map layout says (VEM_MAP_LATLONG, VEM_MAP_POLAR_HEMI) */
    size_t width, height;     /* map in pixels, 1 … VEM_MAX_MAP_SIDE each, width·height < 2³¹ */
    size_t block;             /* block side in pixels, ≥ 1 */
} vem_blocks_params;

/* Context for one map shape. VEM_ERR_SHAPE for bad dimensions or layout, VEM_ERR_ARGUMENT for
 * a bad params struct. *out = NULL on failure. */
VEM_API vem_result vem_blocks_alloc(const vem_blocks_params *params, vem_blocks **out);
VEM_API void vem_blocks_free(vem_blocks *blocks);
/* As vem_sampler_set_simd, for the reduce. */
VEM_API vem_simd vem_blocks_set_simd(vem_blocks *blocks, vem_simd simd);
/* Blocks bw · bh of the level (*bw, *bh may be NULL; 0 for NULL). */
VEM_API size_t vem_blocks_count(const vem_blocks *blocks, size_t *bw, size_t *bh);
/*
 * The one read: rgb (W·H·3 float32 radiance, W/(m²·sr)) → sums (bw·bh × 6, caller-owned),
 * *total (may be NULL) = Σ L·Ω over the map (W/m²). A negative, NaN or Inf channel gives
 * VEM_ERR_NEGATIVE / VEM_ERR_NONFINITE with *bad_pixel (may be NULL) = row·W + column of the
 * first (row-major); the context then holds no frame (bright and exclude refuse).
 */
VEM_API vem_result vem_blocks_reduce(vem_blocks *blocks, const float *rgb, double *sums, double *total,
                             size_t *bad_pixel);
/*
 * The frame's one read: vem_blocks_reduce and, in the same pass (each block row's pixels while
 * they are in cache), when hist is not NULL vem_log_histogram of the whole map into hist
 * (VEM_LOG_HIST_BINS doubles, caller-owned, added to) with row_weight (H doubles: each row's
 * weight, its pixel solid angle as the caller computes it), *top = the largest luminance; when
 * copy is not NULL, an exact copy of rgb into copy (W·H·3 floats, not rgb itself). Errors as
 * vem_blocks_reduce (a luminance overflowing float32 is VEM_ERR_NONFINITE with *bad_pixel
 * VEM_NO_INDEX; hist and copy are then partly written); VEM_ERR_ARGUMENT for hist without
 * row_weight or top, or copy = rgb.
 */
VEM_API vem_result vem_blocks_read(vem_blocks *blocks, const float *rgb, double *sums, double *total,
                                   const double *row_weight, double *hist, float *top, float *copy,
                                   size_t *bad_pixel);
/*
 * Pixels of the last reduced map rgb (the same array) with luminance L ≥ threshold, row-major,
 * into pixels (flat index row·W + column), and their 8-connected component (joined across the
 * seam: column 0 touches column W−1 in rows r−1 … r+1) into component, numbered 0 … k−1 in the
 * order of each component's first pixel; *count, *components set. VEM_ERR_ARGUMENT when more
 * than capacity pixels are bright (then *count = 0), for NULLs, a NaN threshold or no frame.
 */
VEM_API vem_result vem_blocks_bright(vem_blocks *blocks, const float *rgb, double threshold,
                             uint32_t *pixels, uint32_t *component, size_t capacity, size_t *count,
                             size_t *components);
/*
 * Take pixels out of sums (as reduce wrote them for the same rgb): every block holding one of
 * pixels[0 … count) is summed again from rgb without them. Reads only those blocks.
 * VEM_ERR_ARGUMENT for an index past the map, NULLs or no frame.
 */
VEM_API vem_result vem_blocks_exclude(vem_blocks *blocks, const float *rgb, const uint32_t *pixels,
                              size_t count, double *sums);
/* ==== end map blocks ==== */

/* ==== log-luminance histogram ==== */
/*
 * What the exposure track measures per frame (numpy reference: exposure.log_quantiles): rows
 * 0 … rows−1 of a width-pixel float32 rgb map, each pixel's Rec.709 luminance L (float32) adding
 * row_weight[row] (its solid angle, sr) to hist[bin], bin 0 for L < 2^-126 (zero, subnormal),
 * else 1 + 64·(log2 L's exponent + 126) + floor(64·log2 of its mantissa): VEM_LOG_HIST_BINS
 * absolute bins of 1/64 stop (caller-owned, added to, not cleared). *top is raised to the
 * largest L (pass 0 to start). VEM_ERR_NONFINITE when some L is NaN, negative or Inf (then
 * *top is unchanged and hist partly added to); VEM_ERR_ARGUMENT for NULLs or bad sizes.
 */
#define VEM_LOG_HIST_PER_STOP 64
#define VEM_LOG_HIST_MIN_EXP (-126)
#define VEM_LOG_HIST_BINS (1 + 254 * VEM_LOG_HIST_PER_STOP)
VEM_API vem_result vem_log_histogram(const float *rgb, size_t width, size_t rows, const double *row_weight,
                                     double *hist, float *top);
/* ==== end log-luminance histogram ==== */

#ifdef __cplusplus
}
#endif
#endif /* VEM_H */
