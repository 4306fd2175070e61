/* Run-time choice of the SIMD build of a kernel (private to the core, not part of the API).
 * Kernels with an AVX2 build compile it only for x86-64 under GCC, clang (zig) or MSVC, as
 * functions with a target attribute, so every source file takes the same flags on every
 * toolchain and the rest of the library stays at the baseline ISA; a context picks its build at
 * alloc from vem_simd_best() (cpuid + XGETBV, or the VEM_SIMD environment override).
 *
 * The target is AVX2 without FMA: with no fused multiply-add instruction enabled no compiler can
 * contract a · b + c (clang does by default where FMA is on), so a kernel written once as
 * portable C gives the same bits in both builds. VEM_NO_AVX2 (or VEM_NO_CLONES, its older name)
 * builds the generic kernels alone. */
#ifndef VEM_CPU_H
#define VEM_CPU_H

#include "vem.h"

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__) || defined(_MSC_VER)) && \
    !defined(VEM_NO_AVX2) && !defined(VEM_NO_CLONES)
#define VEM_HAVE_AVX2 1
#if defined(__GNUC__) || defined(__clang__)
#define VEM_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define VEM_TARGET_AVX2   /* MSVC compiles AVX2 intrinsics without a flag */
#endif
#else
#define VEM_HAVE_AVX2 0
#endif

/* A kernel body written once and instantiated per build (its callers carry the target). */
#if defined(__GNUC__) || defined(__clang__)
#define VEM_KERNEL_BODY static inline __attribute__((always_inline))
#else
#define VEM_KERNEL_BODY static __forceinline
#endif

/* 1 when this build has AVX2 kernels and the CPU and OS run AVX2 (cpuid, and XGETBV for the
 * saved YMM state); 0 otherwise. Reentrant, no state. */
int vem_cpu_avx2(void);

/* The build a context asking for `asked` gets: it, where this build and CPU run it (and the
 * VEM_SIMD override allows), else generic. */
vem_simd vem_simd_clamp(vem_simd asked);

#endif
