/* libppsfda's AVX-512 variant: ppsfda.c compiled for AVX-512 F, DQ and VL (and FMA,
 * AVX2 below them) with 512-bit vectors preferred, whatever the command line's -march,
 * as ppsfda_solve_row_avx512 and so on (dispatch.c runs it only on a CPU, and under an
 * operating system, that has them).  -std=c99 keeps -ffp-contract=off: its results are
 * the baseline's, bit for bit. */
#include "portable.h"

#if PPSFDA_ISA_VARIANTS
#define PPSFDA_ISA_SUFFIX _avx512
#if defined(__clang__)
PPSFDA_TARGET_BEGIN("avx2,fma,avx512f,avx512dq,avx512vl")  /* clang has no prefer-vector-width here */
#else
PPSFDA_TARGET_BEGIN("avx2,fma,avx512f,avx512dq,avx512vl,prefer-vector-width=512")
#endif
#include "ppsfda.c"
PPSFDA_TARGET_END
#else
typedef int ppsfda_no_avx512_variant;  /* ISO C wants a declaration in every translation unit */
#endif
