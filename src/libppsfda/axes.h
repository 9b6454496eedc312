/* libppsfda's one check of the axes, shared by the solver (ppsfda.c) and the certified
 * step (track.c): the bounds of both proofs (LIPSCHITZ, the generated rounding bounds, the
 * balls of track.c) assume unit directions. */
#ifndef PPSFDA_AXES_H
#define PPSFDA_AXES_H

#include <math.h>
#include <stddef.h>

#include "contracts.h"  /* PPSFDA_UNIT_TOL */

/* the n axes v[k] all unit vectors to PPSFDA_UNIT_TOL */
static inline int unit_axes(const double (*v)[3], size_t n)
{
    int unit = 1;
    for (size_t k = 0; k < n; ++k)
        unit &= fabs(v[k][0] * v[k][0] + v[k][1] * v[k][1] + v[k][2] * v[k][2] - 1) <= PPSFDA_UNIT_TOL;
    return unit;
}

#endif /* PPSFDA_AXES_H */
