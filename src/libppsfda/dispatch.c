/* libppsfda's public entry points (ppsfda.h): each call runs one variant of the solver,
 * ppsfda.c compiled once per instruction set by the wrappers isa_baseline.c,
 * isa_avx2.c and isa_avx512.c.  The variant is chosen per call: the one the environment
 * variable PPSFDA_ISA forces, or with "auto" (or unset, or empty) the best this build
 * has and this CPU runs.  A forced variant that is unknown, not built or not run by this
 * CPU is never run and never replaced by another: the call returns PPSFDA_CALL_ISA and
 * reads and writes nothing.
 *
 * The variants give the same bits (-std=c99 keeps -ffp-contract=off), so the choice
 * changes the speed only.  No state: the environment is read at every call (a row
 * costs microseconds), so concurrent calls need no lock.
 */
#include <stdlib.h>
#include <string.h>

#include "portable.h"
#include "ppsfda.h"

/* the three entry points of one variant, ppsfda_solve_row##suffix and so on */
#define PPSFDA_VARIANT_DECLARATIONS(suffix)                                                                   \
    int ppsfda_solve_row##suffix(const double P[3][3], const double u[3][3], const double d[3], int cga,     \
                                 ppsfda_row_result *out);                                                    \
    int ppsfda_solve_rows##suffix(size_t n, const double *P, const double *u, const double *d, int cga,      \
                                  double *roots, signed char *real, double *travels, double *residual,      \
                                  double *residual_raw, int *status, signed char *path);                     \
    int ppsfda_solve_inputs##suffix(const ppsfda_design *design, const double *inputs, size_t first,          \
                                    size_t count, const ppsfda_batch *out, const volatile int *stop,          \
                                    size_t *done);
#define PPSFDA_VARIANT(suffix) {ppsfda_solve_row##suffix, ppsfda_solve_rows##suffix, ppsfda_solve_inputs##suffix}

typedef struct {
    int (*row)(const double P[3][3], const double u[3][3], const double d[3], int cga, ppsfda_row_result *out);
    int (*rows)(size_t n, const double *P, const double *u, const double *d, int cga, double *roots,
                signed char *real, double *travels, double *residual, double *residual_raw, int *status,
                signed char *path);
    int (*inputs)(const ppsfda_design *design, const double *inputs, size_t first, size_t count,
                  const ppsfda_batch *out, const volatile int *stop, size_t *done);
} Variant;

static const char *const NAMES[] = PPSFDA_ISA_NAMES;
enum { ISA_COUNT = sizeof NAMES / sizeof NAMES[0] };

PPSFDA_VARIANT_DECLARATIONS(_baseline)
#if PPSFDA_ISA_VARIANTS
PPSFDA_VARIANT_DECLARATIONS(_avx2)
PPSFDA_VARIANT_DECLARATIONS(_avx512)
static const Variant VARIANTS[ISA_COUNT] = {PPSFDA_VARIANT(_baseline), PPSFDA_VARIANT(_avx2),
                                            PPSFDA_VARIANT(_avx512)};
#else
static const Variant VARIANTS[ISA_COUNT] = {PPSFDA_VARIANT(_baseline)};  /* the others are not built */
#endif
typedef char ppsfda_check_isa_order[PPSFDA_ISA_BASELINE == 0 && PPSFDA_ISA_AVX2 == 1 && PPSFDA_ISA_AVX512 == 2
                                            && ISA_COUNT == 3 ? 1 : -1];

int ppsfda_isa_runs(int isa)
{
    return isa >= 0 && isa < ISA_COUNT && VARIANTS[isa].row != NULL && ppsfda_cpu_runs(isa);
}

const char *ppsfda_isa_name(int isa) { return isa >= 0 && isa < ISA_COUNT ? NAMES[isa] : NULL; }

int ppsfda_isa(void)
{
    const char *want = getenv(PPSFDA_ISA_ENV);
    if (want == NULL || want[0] == '\0' || strcmp(want, PPSFDA_ISA_AUTO) == 0) {
        int best = PPSFDA_ISA_BASELINE;
        for (int isa = 0; isa < ISA_COUNT; ++isa)
            if (ppsfda_isa_runs(isa)) best = isa;
        return best;
    }
    for (int isa = 0; isa < ISA_COUNT; ++isa)
        if (strcmp(want, NAMES[isa]) == 0) return ppsfda_isa_runs(isa) ? isa : PPSFDA_CALL_ISA;
    return PPSFDA_CALL_ISA;
}

int ppsfda_solve_row(const double P[3][3], const double u[3][3], const double d[3], int cga,
                     ppsfda_row_result *out)
{
    int isa = ppsfda_isa();
    return isa < 0 ? isa : VARIANTS[isa].row(P, u, d, cga, out);
}

int ppsfda_solve_rows(size_t n, const double *P, const double *u, const double *d, int cga,
                      double *roots, signed char *real, double *travels, double *residual,
                      double *residual_raw, int *status, signed char *path)
{
    int isa = ppsfda_isa();
    return isa < 0 ? isa : VARIANTS[isa].rows(n, P, u, d, cga, roots, real, travels, residual, residual_raw, status, path);
}

int ppsfda_solve_inputs(const ppsfda_design *design, const double *inputs, size_t first, size_t count,
                        const ppsfda_batch *out, const volatile int *stop, size_t *done)
{
    int isa = ppsfda_isa();
    if (isa >= 0) return VARIANTS[isa].inputs(design, inputs, first, count, out, stop, done);
    if (done != NULL) *done = 0;  /* as for every refused call: no row solved */
    return isa;
}
