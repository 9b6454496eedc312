/* libppsfda's baseline variant: ppsfda.c compiled with the command line's flags alone
 * (x86-64: SSE2), as ppsfda_solve_row_baseline and so on; every CPU the build targets
 * runs it, and it is the only variant where portable.h has no others.  dispatch.c
 * chooses between the variants. */
#define PPSFDA_ISA_SUFFIX _baseline
#include "ppsfda.c"
