/* A real-time controller loop on libppsfda: one forward-kinematics solve per tick.
 *
 * Paper Example 1 (Sec. 5.1, Table 2; src/ppsfda_fast/examples/example1.toml): an
 * arbitrary base, the l_i actuated.  Each tick moves the inputs l_i along a smooth
 * closed trajectory from the example's l = (5, 5, 5), solves the row with ppsfda_solve_row,
 * and keeps the real assembly mode nearest the previous pose (the machine cannot
 * jump between modes).  It prints a line every 100 ticks, the last tick, and a
 * summary; the exit code is 0 when every tick was decided with a real mode and
 * small residuals.
 *
 * Build (from the repository root):
 *   cc -std=c99 -O2 -Igenerated -Isrc/libppsfda examples/c/controller.c src/libppsfda/ppsfda.c -lm
 * or against a built library, e.g. build/libppsfda.a instead of ppsfda.c.
 */
#include <math.h>
#include <stdio.h>
#include <time.h>

#include "ppsfda.h"

/* The lines of Example 1: with the l_i actuated, B_i runs on the line through
 * P_i = A_i + l_i w_i along u_i = z_i (ppsfda_fast.model.mechanism.Mechanism.lines).
 * A_i and d are the TOML's; w_i = cos(gamma_i) x_i + sin(gamma_i) y_i and z_i
 * (the normalised Z rows) were computed once in Python, printed with %.17g:
 *   from ppsfda_fast import load_mechanism
 *   m = load_mechanism("example1"); w, z = m.axes()   # m.A, m.d: the TOML's A, d */
static const double A[3][3] = {{2, 2, 1}, {11, 7, 1}, {2, 12, 2}};
static const double W[3][3] = {
    {0.65310080024337258, -0.10468722541930819, -0.74999995303698075},
    {0.3123242681566375, -0.41841218618752524, -0.85286856781698595},
    {0.56759428169726833, -0.33961270915101871, 0.74999995944511089},
};
static const double Z[3][3] = {
    {0.66341412462368177, 0.55667010457160226, 0.50000009392602651},
    {0.92541669518213476, 0.33682388905545002, 0.17364794280306861},
    {0.15038002439457437, -0.8528691383520165, -0.50000008110976979},
};
static const double D[3] = {10, 10, 10};

#define TICKS 1000
#define PRINT_EVERY 100
#define RESIDUAL_LIMIT 1e-9  /* a real mode farther than this from |B_i B_j| = d_k is a fault */

/* the inputs at a tick: one period of a smooth closed path from Example 1's l = (5, 5, 5) */
static void inputs_at(int tick, double l[3])
{
    const double two_pi = 6.283185307179586, s = (double)tick / TICKS;
    l[0] = 5 + 1.5 * sin(two_pi * s);
    l[1] = 5 + 1.0 * sin(2 * two_pi * s);
    l[2] = 5 + 0.8 * (1 - cos(two_pi * s));
}

static double distance(const double *a, const double *b)
{
    double worst = 0;
    for (int c = 0; c < 3; ++c) worst = fmax(worst, fabs(a[c] - b[c]));
    return worst;
}

int main(void)
{
    double pose[3] = {0, 0, 0}, worst_residual = 0, largest_step = 0;
    int tracking = 0, undecided = 0, faults = 0, roots_min = PPSFDA_DEGREE, roots_max = 0;
    int real_min = PPSFDA_DEGREE, real_max = 0;
    clock_t start = clock();
    for (int tick = 0; tick < TICKS; ++tick) {
        double l[3], P[3][3];
        inputs_at(tick, l);
        for (int i = 0; i < 3; ++i)
            for (int c = 0; c < 3; ++c) P[i][c] = A[i][c] + l[i] * W[i][c];
        ppsfda_row_result r;
        /* (the cast: C before C23 does not add const to a pointer to arrays itself) */
        int status = ppsfda_solve_row((const double (*)[3])P, Z, D, 0, &r);
        if (status != PPSFDA_ROW_OK) {
            /* PPSFDA_ROW_EXACT: floating point could not decide this row (near a
             * singularity): hold the last pose.  Anything else: a degenerate input. */
            if (status == PPSFDA_ROW_EXACT) ++undecided;
            else ++faults;
            printf("tick %4d status %d: %s, holding the pose\n", tick, status,
                   status == PPSFDA_ROW_EXACT ? "undecided" : "degenerate");
            continue;
        }
        int roots = 0, real = 0, best = -1;
        for (int k = 0; k < PPSFDA_DEGREE; ++k) {
            roots += isfinite(r.roots[k][0]) && isfinite(r.roots[k][1]);
            if (!r.real[k]) continue;
            ++real;
            worst_residual = fmax(worst_residual, r.residual[k]);
            if (r.residual[k] > RESIDUAL_LIMIT) ++faults;
            /* the first tick starts on the first real mode (smallest t2) */
            if (best < 0 || (tracking && distance(r.travels[k], pose) < distance(r.travels[best], pose))) best = k;
        }
        roots_min = roots < roots_min ? roots : roots_min;
        roots_max = roots > roots_max ? roots : roots_max;
        real_min = real < real_min ? real : real_min;
        real_max = real > real_max ? real : real_max;
        if (best < 0) {
            ++faults;
            printf("tick %4d: no real assembly mode\n", tick);
            continue;
        }
        if (tracking) largest_step = fmax(largest_step, distance(r.travels[best], pose));
        for (int c = 0; c < 3; ++c) pose[c] = r.travels[best][c];
        tracking = 1;
        if (tick % PRINT_EVERY == 0 || tick == TICKS - 1)
            printf("tick %4d l %.17g %.17g %.17g roots %d real %d path %d t %.17g %.17g %.17g residual %.3g\n", tick,
                   l[0], l[1], l[2], roots, real, r.path, pose[0], pose[1], pose[2], r.residual[best]);
    }
    double seconds = (double)(clock() - start) / CLOCKS_PER_SEC;
    printf("summary ticks %d undecided %d faults %d roots %d..%d real %d..%d max_residual %.3g max_step %.3g "
           "us_per_tick %.1f\n", TICKS, undecided, faults, roots_min, roots_max, real_min, real_max, worst_residual,
           largest_step, 1e6 * seconds / TICKS);
    return undecided || faults ? 1 : 0;
}
