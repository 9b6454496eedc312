/* libppsfda's AVX-512 variant: ppsfda.c compiled for AVX-512 F, DQ and VL with 512-bit
 * vectors preferred, whatever the command line's -march, as ppsfda_solve_row_avx512 and
 * so on (dispatch.c runs it only on a CPU, and under an operating system, that has them).
 *
 * Its results are the baseline's, bit for bit: -std=c99 keeps -ffp-contract=off.  But
 * AVX-512F brings fused multiply-adds that no target option removes, and GCC (12) fuses
 * the complex products its basic-block vectorizer finds (the SLP complex patterns)
 * despite -ffp-contract=off; so that vectorizer is off here (the loops are still
 * vectorized), and tests/c/test_isa_dispatch.py checks that no variant holds a fused
 * multiply-add, where the CPU cannot run this one. */
#include "portable.h"

#if PPSFDA_ISA_VARIANTS
#define PPSFDA_ISA_SUFFIX _avx512
#if defined(__clang__)
PPSFDA_TARGET_BEGIN("avx512f,avx512dq,avx512vl")  /* clang has no prefer-vector-width here */
#else
PPSFDA_TARGET_BEGIN("avx512f,avx512dq,avx512vl,prefer-vector-width=512")
#pragma GCC optimize("no-tree-slp-vectorize")
#endif
#include "ppsfda.c"
PPSFDA_TARGET_END
#else
typedef int ppsfda_no_avx512_variant;  /* ISO C wants a declaration in every translation unit */
#endif
