/* libppsfda's AVX2 variant: ppsfda.c compiled for AVX2, whatever the command line's
 * -march, as ppsfda_solve_row_avx2 and so on (dispatch.c runs it only on a CPU that has
 * it).  Its results are the baseline's, bit for bit: -std=c99 keeps -ffp-contract=off,
 * and the target leaves FMA out on purpose, because GCC (12) fuses vectorized complex
 * products into vfmaddsub / vfmsubadd whenever FMA is enabled, -ffp-contract=off or not
 * (the SLP complex patterns: tests/c/test_isa_dispatch.py saw the roots move by an ulp).
 * Without contraction FMA would speed nothing up. */
#include "portable.h"

#if PPSFDA_ISA_VARIANTS
#define PPSFDA_ISA_SUFFIX _avx2
PPSFDA_TARGET_BEGIN("avx2")
#include "ppsfda.c"
PPSFDA_TARGET_END
#else
typedef int ppsfda_no_avx2_variant;  /* ISO C wants a declaration in every translation unit */
#endif
