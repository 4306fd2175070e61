/* CPU feature check for the run-time choice of SIMD kernels (vem_cpu.h). */
#include "vem.h"
#include "vem_cpu.h"

#include <stdlib.h>
#include <string.h>

#if VEM_HAVE_AVX2
#if defined(_MSC_VER) && !defined(__clang__)
#include <intrin.h>
#else
#include <cpuid.h>
#endif

/* cpuid leaf (and subleaf) into r[0..3] = eax, ebx, ecx, edx. */
static void cpuid(unsigned leaf, unsigned sub, unsigned r[4])
{
#if defined(_MSC_VER) && !defined(__clang__)
    int v[4];
    __cpuidex(v, (int)leaf, (int)sub);
    for (int i = 0; i < 4; ++i) r[i] = (unsigned)v[i];
#else
    __cpuid_count(leaf, sub, r[0], r[1], r[2], r[3]);
#endif
}

/* XCR0: which register states the OS saves on a context switch. */
static unsigned long long xcr0(void)
{
#if defined(_MSC_VER) && !defined(__clang__)
    return _xgetbv(0);
#else
    unsigned lo, hi;
    __asm__ volatile(".byte 0x0f, 0x01, 0xd0" : "=a"(lo), "=d"(hi) : "c"(0));   /* xgetbv */
    return ((unsigned long long)hi << 32) | lo;
#endif
}
#endif

int vem_cpu_avx2(void)
{
#if VEM_HAVE_AVX2
    unsigned r[4];
    cpuid(0, 0, r);
    if (r[0] < 7) return 0;
    cpuid(1, 0, r);
    const unsigned osxsave = 1u << 27, avx = 1u << 28;
    if ((r[2] & (osxsave | avx)) != (osxsave | avx)) return 0;
    if ((xcr0() & 6u) != 6u) return 0;   /* XMM and YMM state */
    cpuid(7, 0, r);
    return (int)((r[1] >> 5) & 1u);      /* EBX bit 5: AVX2 */
#else
    return 0;
#endif
}

/* VEM_SIMD=generic in the environment starts every context on the generic kernels, so that the
 * baseline path of a whole pipeline is measured (or a suspected SIMD fault ruled out) in the
 * same build; any other value, or none, leaves the CPU's best. */
vem_simd vem_simd_best(void)
{
    const char *force = getenv("VEM_SIMD");
    if (force && strcmp(force, "generic") == 0) return VEM_SIMD_GENERIC;
    return vem_cpu_avx2() ? VEM_SIMD_AVX2 : VEM_SIMD_GENERIC;
}

vem_simd vem_simd_clamp(vem_simd asked)
{
    return asked == VEM_SIMD_AVX2 && vem_simd_best() == VEM_SIMD_AVX2 ? VEM_SIMD_AVX2 : VEM_SIMD_GENERIC;
}
