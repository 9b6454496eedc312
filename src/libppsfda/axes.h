/* libppsfda's one check of the axes, and the lines of a design, shared by the solver
 * (ppsfda.c) and the certified step (track.c): the bounds of both proofs (LIPSCHITZ, the
 * generated rounding bounds, the a-priori bounds of track.c) assume unit directions. */
#ifndef PPSFDA_AXES_H
#define PPSFDA_AXES_H

#include <math.h>
#include <stddef.h>

#include "contracts.h"  /* PPSFDA_UNIT_TOL */
#include "ppsfda.h"     /* ppsfda_design */

/* the n axes v[k] all unit vectors to PPSFDA_UNIT_TOL */
static inline int unit_axes(const double (*v)[3], size_t n)
{
    int unit = 1;
    for (size_t k = 0; k < n; ++k)
        unit &= fabs(v[k][0] * v[k][0] + v[k][1] * v[k][1] + v[k][2] * v[k][2] - 1) <= PPSFDA_UNIT_TOL;
    return unit;
}

/* both axes of the design unit vectors (unit_axes) */
static inline int unit_design(const ppsfda_design *design)
{
    return unit_axes(design->w, 3) && unit_axes(design->z, 3);
}

/* the lines of the design at inputs x: P_i = A_i + x_i moving_i, along *fixed (the
 * operations of Mechanism.lines) */
static inline void design_lines(const ppsfda_design *design, const double x[3], double P[3][3],
                                const double (**fixed)[3])
{
    const double (*moving)[3] = design->actuated_t ? design->z : design->w;
    *fixed = design->actuated_t ? design->w : design->z;
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) P[i][c] = design->A[i][c] + x[i] * moving[i][c];
}

#endif /* PPSFDA_AXES_H */
