/*
 * Solid-angle weighted histogram of log2 luminance (vem_log_histogram): what the exposure
 * track (vem_lights/core/temporal/exposure.py) measures each frame, in absolute bins of
 * 1/64 stop so one pass needs no prior maximum; the caller cuts the window below the top.
 * Oracle: vem_lights/core/temporal/exposure_reference.py (log_histogram).
 *
 * Bin of a luminance L (float32, Rec.709 from the float channels): 0 when L < 2^-126 (zero and
 * subnormals), else 1 + 64·(e + 126) + floor(64·log2(1 + m/2^23)) for L = 2^e (1 + m/2^23).
 * The mantissa part is a table lookup on its top 8 bits, then one compare with the next bin's
 * first mantissa (a 2^15 slot holds at most one bin edge: the narrowest bin spans 91,346).
 */
#include "vem.h"
#include "vem_constants.h"

#include <float.h>
#include <string.h>


/* THR[k] = ceil(2^23 (2^(k/64) − 1)): the first mantissa of bin k (THR[64] = 2^23). */
static const uint32_t THR[65] = {
    0, 91346, 183687, 277033, 371396, 466786, 563215, 660694, 759234, 858848,
    959546, 1061341, 1164244, 1268268, 1373424, 1479726, 1587185, 1695814, 1805626, 1916634,
    2028851, 2142290, 2256964, 2372886, 2490071, 2608532, 2728283, 2849338, 2971711, 3095417,
    3220470, 3346885, 3474676, 3603858, 3734448, 3866459, 3999908, 4134810, 4271181, 4409037,
    4548395, 4689269, 4831678, 4975637, 5121165, 5268276, 5416990, 5567323, 5719293, 5872918,
    6028216, 6185205, 6343903, 6504330, 6666503, 6830443, 6996167, 7163697, 7333050, 7504248,
    7677310, 7852256, 8029107, 8207885, 8388608,
};
/* SLOT[j]: the bin of mantissa j·2^15 (largest k with THR[k] ≤ j·2^15). */
static const uint8_t SLOT[256] = {
    0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5, 5, 5, 6, 6, 6, 7, 7, 7, 8, 8, 8, 9, 9, 9, 10, 10,
    10, 11, 11, 11, 12, 12, 12, 13, 13, 13, 14, 14, 14, 14, 15, 15, 15, 16, 16, 16, 17, 17, 17, 17, 18, 18, 18, 19, 19, 19, 20, 20,
    20, 20, 21, 21, 21, 22, 22, 22, 22, 23, 23, 23, 24, 24, 24, 24, 25, 25, 25, 25, 26, 26, 26, 27, 27, 27, 27, 28, 28, 28, 28, 29,
    29, 29, 29, 30, 30, 30, 30, 31, 31, 31, 31, 32, 32, 32, 33, 33, 33, 33, 34, 34, 34, 34, 35, 35, 35, 35, 35, 36, 36, 36, 36, 37,
    37, 37, 37, 38, 38, 38, 38, 39, 39, 39, 39, 40, 40, 40, 40, 40, 41, 41, 41, 41, 42, 42, 42, 42, 43, 43, 43, 43, 43, 44, 44, 44,
    44, 45, 45, 45, 45, 45, 46, 46, 46, 46, 47, 47, 47, 47, 47, 48, 48, 48, 48, 48, 49, 49, 49, 49, 50, 50, 50, 50, 50, 51, 51, 51,
    51, 51, 52, 52, 52, 52, 52, 53, 53, 53, 53, 53, 54, 54, 54, 54, 54, 55, 55, 55, 55, 55, 56, 56, 56, 56, 56, 57, 57, 57, 57, 57,
    58, 58, 58, 58, 58, 58, 59, 59, 59, 59, 59, 60, 60, 60, 60, 60, 61, 61, 61, 61, 61, 61, 62, 62, 62, 62, 62, 63, 63, 63, 63, 63,
};

static inline uint32_t bin_of(float l)
{
    uint32_t u;
    memcpy(&u, &l, sizeof u);
    if (u < 0x00800000u || u >= 0x7F800000u) return 0;   /* zero, subnormal; Inf, NaN, negative (flagged bad) */
    const uint32_t m = u & 0x7FFFFFu, e = (u >> 23) - 1u;   /* e + 126 of the exponent e */
    const uint32_t k = SLOT[m >> 15];
    return 1u + 64u * e + k + (m >= THR[k + 1]);
}

/* Pixels x0 … x1 − 1 of one row (p: the row): adds om per pixel, raises *mx; nonzero when a
 * luminance is bad. Scalar on purpose: the adds into the histogram bound it, and an AVX2 build
 * (blended loads, the bins by two table gathers) measured slower on Zen 3. */
static int row_generic(const float *p, size_t x0, size_t x1, double om, double *hist, float *mx)
{
    const float wr = (float)VEM_LUM_R, wg = (float)VEM_LUM_G, wb = (float)VEM_LUM_B;
    float top = *mx;
    int bad = 0;
    for (size_t x = x0; x < x1; ++x) {
        const float *q = p + 3 * x;
        const float l = (q[0] * wr + q[1] * wg) + q[2] * wb;
        bad |= !(l >= 0.0f && l <= FLT_MAX);
        top = l > top ? l : top;
        hist[bin_of(l)] += om;
    }
    *mx = top;
    return bad;
}

vem_result vem_log_histogram(const float *rgb, size_t width, size_t rows, const double *row_weight,
                             double *hist, float *top)
{
    if (!rgb || !row_weight || !hist || !top || width < 1 || width > VEM_MAX_MAP_SIDE ||
        rows > VEM_MAX_MAP_SIDE)
        return VEM_ERR_ARGUMENT;
    float mx = *top > 0.0f ? *top : 0.0f;
    int bad = 0;
    for (size_t y = 0; y < rows; ++y) {
        const float *p = rgb + 3 * width * y;
        bad |= row_generic(p, 0, width, row_weight[y], hist, &mx);
    }
    if (bad) return VEM_ERR_NONFINITE;
    *top = mx;
    return VEM_OK;
}
