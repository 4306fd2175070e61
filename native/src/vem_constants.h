/* Constants every C file of the core shares: one π, one set of luminance weights. */
#ifndef VEM_CONSTANTS_H
#define VEM_CONSTANTS_H

#define VEM_PI 3.14159265358979323846

/* Rec.709 / sRGB linear luminance weights (vem.h: luminance convention). */
#define VEM_LUM_R 0.2126
#define VEM_LUM_G 0.7152
#define VEM_LUM_B 0.0722

#endif
