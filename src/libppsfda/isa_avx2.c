/* libppsfda's AVX2 variant: ppsfda.c compiled for AVX2 and FMA, whatever the command
 * line's -march, as ppsfda_solve_row_avx2 and so on (dispatch.c runs it only on a CPU
 * that has both).  -std=c99 keeps -ffp-contract=off, so FMA instructions never fuse
 * the solver's products: its results are the baseline's, bit for bit. */
#include "portable.h"

#if PPSFDA_ISA_VARIANTS
#define PPSFDA_ISA_SUFFIX _avx2
PPSFDA_TARGET_BEGIN("avx2,fma")
#include "ppsfda.c"
PPSFDA_TARGET_END
#else
typedef int ppsfda_no_avx2_variant;  /* ISO C wants a declaration in every translation unit */
#endif
