/* Run-time choice of the SIMD build of a kernel (private to the core, not part of the API).
 * Kernels with an AVX2 build compile it only for x86-64 under GCC, clang or MSVC, as functions
 * with a target attribute (so the rest of the library stays at the baseline ISA), and a context
 * picks it at alloc when vem_cpu_avx2() says the CPU and the OS run it. */
#ifndef VEM_CPU_H
#define VEM_CPU_H

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__) || defined(_MSC_VER)) && \
    !defined(VEM_NO_AVX2)
#define VEM_HAVE_AVX2 1
#if defined(__GNUC__) || defined(__clang__)
#define VEM_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define VEM_TARGET_AVX2   /* MSVC compiles AVX2 intrinsics without a flag */
#endif
#else
#define VEM_HAVE_AVX2 0
#endif

/* 1 when this build has AVX2 kernels and the CPU and OS run AVX2 (cpuid, and XGETBV for the
 * saved YMM state); 0 otherwise. Reentrant, no state. */
int vem_cpu_avx2(void);

#endif
