/* A real-time controller loop on libppsfda: one certified tracking step per tick.
 *
 * Paper Example 1 (Sec. 5.1, Table 2; src/ppsfda_fast/examples/example1.toml): an
 * arbitrary base, the l_i actuated.  At the first tick a verified solve (ppsfda_solve_row)
 * gives the real assembly modes and the loop takes the first (smallest t2); ppsfda_track_start
 * proves an enclosure of it.  Every later tick moves the inputs l_i along a smooth closed
 * trajectory from the example's l = (5, 5, 5) and ppsfda_track_step continues that one mode
 * to the tick's inputs, proved (Krawczyk's test over the segment of inputs: the mode
 * reported is the continuation, never another branch).  A status other than
 * PPSFDA_TRACK_CONTINUED (a fold, undecided, or inputs out of range) holds the last
 * pose: the state is left as it was.  It prints a line every 100 ticks, the last tick, and a summary; the exit code
 * is 0 when every tick was continued with a small residual.
 *
 * Build (from the repository root): see README.md, e.g.
 *   cc -std=c99 -O2 -Igenerated -Isrc/libppsfda examples/c/controller.c src/libppsfda/dispatch.c \
 *      src/libppsfda/isa_*.c src/libppsfda/track.c -lm
 * or against a built library, build/libppsfda.a (make clib).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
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
    {0.65310080024337247, -0.10468722541930819, -0.74999995303698064},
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
#define RESIDUAL_LIMIT 1e-9  /* a pose farther than this from |B_i B_j| = d_k is a fault */

/* the inputs at a tick: one period of a smooth closed path from Example 1's l = (5, 5, 5) */
static void inputs_at(int tick, double l[3])
{
    const double two_pi = 6.283185307179586, s = (double)tick / TICKS;
    l[0] = 5 + 1.5 * sin(two_pi * s);
    l[1] = 5 + 1.0 * sin(2 * two_pi * s);
    l[2] = 5 + 0.8 * (1 - cos(two_pi * s));
}


/* the first real mode (smallest t2) of the verified solve at the inputs l, into t; 0 if none */
static int first_mode(const ppsfda_design *design, const double l[3], double t[3])
{
    double P[3][3];
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) P[i][c] = design->A[i][c] + l[i] * design->w[i][c];
    ppsfda_row_result r;
    /* (the cast: C before C23 does not add const to a pointer to arrays itself) */
    if (ppsfda_solve_row((const double (*)[3])P, design->z, design->d, design->cga, &r) != PPSFDA_ROW_OK) return 0;
    for (int k = 0; k < PPSFDA_DEGREE; ++k)
        if (r.real[k]) {  /* the real modes come first, by t2 */
            for (int c = 0; c < 3; ++c) t[c] = r.travels[k][c];
            return 1;
        }
    return 0;
}

int main(void)
{
    ppsfda_design design;
    memcpy(design.A, A, sizeof A);
    memcpy(design.w, W, sizeof W);
    memcpy(design.z, Z, sizeof Z);
    memcpy(design.d, D, sizeof D);
    design.actuated_t = 0;  /* the l_i are the inputs */
    design.cga = 0;         /* the universal octic: Example 1's base is not the paper's */

    double l[3], t[3];
    ppsfda_track_state state;
    inputs_at(0, l);
    if (!first_mode(&design, l, t) || ppsfda_track_start(&design, l, t, &state) != PPSFDA_TRACK_CONTINUED) {
        printf("tick    0: no real assembly mode proved at the start\n");
        return 1;
    }
    printf("tick %4d l %.17g %.17g %.17g status %d substeps %d t %.17g %.17g %.17g radius %.3g\n", 0, l[0], l[1], l[2],
           PPSFDA_TRACK_CONTINUED, 0, state.passive[0], state.passive[1], state.passive[2], state.radius);
    int held = 0, faults = 0, substeps_max = 0;
    double worst_residual = 0, worst_radius = state.radius;
    clock_t start = clock();
    for (int tick = 1; tick < TICKS; ++tick) {
        ppsfda_track_result r;
        inputs_at(tick, l);
        int status = ppsfda_track_step(&design, &state, l, &r);
        if (status != PPSFDA_TRACK_CONTINUED) {
            /* PPSFDA_TRACK_FOLD: the mode ends inside the step (a singular pose); UNDECIDED or
             * NEEDS_EXACT: not proved; OUT_OF_RANGE: the tick's inputs are not finite or beyond
             * PPSFDA_MAX_MAGNITUDE (a sensor fault?), nothing solved.  The state is unchanged: hold the last pose. */
            ++held;
            printf("tick %4d status %d: not continued (s %.3g), holding the pose\n", tick, status, r.s);
            continue;
        }
        worst_residual = fmax(worst_residual, r.residual);
        worst_radius = fmax(worst_radius, r.radius);
        substeps_max = r.substeps > substeps_max ? r.substeps : substeps_max;
        if (r.residual > RESIDUAL_LIMIT) ++faults;
        if (tick % PRINT_EVERY == 0 || tick == TICKS - 1)
            printf("tick %4d l %.17g %.17g %.17g status %d substeps %d t %.17g %.17g %.17g radius %.3g\n", tick, l[0],
                   l[1], l[2], status, r.substeps, r.t[0], r.t[1], r.t[2], r.radius);
    }
    double seconds = (double)(clock() - start) / CLOCKS_PER_SEC;
    printf("summary ticks %d held %d faults %d max_substeps %d max_residual %.3g max_radius %.3g us_per_tick %.2f\n",
           TICKS, held, faults, substeps_max, worst_residual, worst_radius, 1e6 * seconds / (TICKS - 1));
    return held || faults ? 1 : 0;
}
