/* libppsfda's one check of the axes, the lines of a design, and the adjugate of the
 * distance equations' Jacobian on them, shared by the solver (ppsfda.c) and the certified
 * step (track.c): the bounds of both proofs (LIPSCHITZ, the generated rounding bounds, the
 * a-priori bounds of track.c) assume unit directions. */
#ifndef PPSFDA_AXES_H
#define PPSFDA_AXES_H

#include <math.h>
#include <stddef.h>

#include "contracts.h"  /* PPSFDA_UNIT_TOL */
#include "portable.h"   /* PPSFDA_UNROLL */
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

/* adj(J) (adj[c][r] the cofactor of J[r][c]) and det J, returned, of a real J of the
 * Jacobian's cyclic sparsity (row k zero in column k + 2; ppsfda.c's comment above inverse_c):
 * each cofactor one product, det = a0 a1 a2 + b0 b1 b2 (ppsfda.c's polish; track.c's inverse,
 * the same bits as track_step._inverse) */
static inline double adjugate_r(const double m[3][3], double adj[3][3])
{
    PPSFDA_UNROLL(3)
    for (int i = 0; i < 3; ++i) {
        int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
        adj[i][i] = m[i1][i1] * m[i2][i2];
        adj[i1][i] = m[i1][i2] * m[i2][i];
        adj[i2][i] = -(m[i1][i1] * m[i2][i]);
    }
    return m[0][0] * adj[0][0] + m[0][1] * adj[1][0];
}

#endif /* PPSFDA_AXES_H */
