/* libppsfda's one portability layer for instruction sets: which variants this compiler
 * can build (PPSFDA_ISA_VARIANTS), the pragmas that compile a translation unit for one
 * (PPSFDA_TARGET_BEGIN / PPSFDA_TARGET_END, used by isa_avx2.c and isa_avx512.c), and
 * whether this CPU and its operating system run one (ppsfda_cpu_runs).
 *
 * Variants beyond the baseline exist on x86 (32 or 64 bit) with GCC or clang: the
 * target pragmas compile every function that follows, the static inline functions of
 * the included generated headers too, for the instruction set named, whatever the
 * command line's -march.  Elsewhere (another architecture, MSVC, another compiler) only
 * the baseline exists, compiled with the command line's flags.  MSVC stays baseline-only
 * on purpose: it has no target pragmas (a variant would be a file of its own built with
 * /arch:AVX2, and its CPU test __cpuid and _xgetbv from <intrin.h>), so no CPU test is
 * compiled there.
 *
 * The CPU test is __builtin_cpu_supports (libgcc or compiler-rt), which reads cpuid and
 * also asks the operating system, by XGETBV, whether it saves the AVX (YMM) and
 * AVX-512 (ZMM, opmask) state: a feature the OS does not enable is not reported.
 */
#ifndef PPSFDA_PORTABLE_H
#define PPSFDA_PORTABLE_H

#include "contracts.h"  /* the PPSFDA_ISA_* codes */

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define PPSFDA_ISA_VARIANTS 1
#else
#define PPSFDA_ISA_VARIANTS 0
#endif

#if defined(__GNUC__) || defined(__clang__)
#define PPSFDA_PRAGMA(text) _Pragma(#text)
#endif

#if PPSFDA_ISA_VARIANTS

/* compile what follows, up to PPSFDA_TARGET_END, for the target `features` (a string
 * literal, GCC's spelling: "avx2") */
#if defined(__clang__)
#define PPSFDA_TARGET_BEGIN(features) \
    PPSFDA_PRAGMA(clang attribute push(__attribute__((target(features))), apply_to = function))
#define PPSFDA_TARGET_END PPSFDA_PRAGMA(clang attribute pop)
#else
#define PPSFDA_TARGET_BEGIN(features) PPSFDA_PRAGMA(GCC push_options) PPSFDA_PRAGMA(GCC target(features))
#define PPSFDA_TARGET_END PPSFDA_PRAGMA(GCC pop_options)
#endif

/* 1 when this CPU, under this operating system, runs the variant `isa` (a PPSFDA_ISA_*
 * code), else 0 */
static inline int ppsfda_cpu_runs(int isa)
{
    __builtin_cpu_init();  /* idempotent; needed only before the constructors have run */
    switch (isa) {
    case PPSFDA_ISA_BASELINE: return 1;
    case PPSFDA_ISA_AVX2: return __builtin_cpu_supports("avx2");
    case PPSFDA_ISA_AVX512:
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq")
               && __builtin_cpu_supports("avx512vl");
    default: return 0;
    }
}

#else

/* only the baseline exists, and every CPU the build targets runs it */
static inline int ppsfda_cpu_runs(int isa) { return isa == PPSFDA_ISA_BASELINE; }

#endif

/* The lane loops of ppsfda.c vectorize only when the small loops inside them (over the 3
 * coordinates) are unrolled and the functions they call inlined.  GCC's size estimates
 * refuse both for the struct layer of cplx.h (each complex operation is then several
 * statements), so they are forced here; elsewhere they are hints, or nothing. */
#if defined(__GNUC__) || defined(__clang__)
#define PPSFDA_UNROLL(n) PPSFDA_PRAGMA(GCC unroll n)
#define PPSFDA_ALWAYS_INLINE static inline __attribute__((always_inline))
#elif defined(_MSC_VER)
#define PPSFDA_UNROLL(n)
#define PPSFDA_ALWAYS_INLINE static __forceinline
#else
#define PPSFDA_UNROLL(n)
#define PPSFDA_ALWAYS_INLINE static inline
#endif

#endif /* PPSFDA_PORTABLE_H */
