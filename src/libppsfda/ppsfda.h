/* libppsfda: forward displacement analysis of 3-PPS parallel mechanisms in C99.
 *
 * The floating-point solver of ppsfda_fast.engine.modes, row by row: one row is
 * one mechanism at one input, given as three lines B_i = P_i + t_i u_i (the
 * spherical joints B_i run on them when the actuated joints are fixed) and the
 * platform's sides d1 = |B1 B2|, d2 = |B2 B3|, d3 = |B3 B1| (the side order of
 * PPSFDA_SIDE_I / PPSFDA_SIDE_J in contracts.h).  The solver finds all 8 roots of
 * the octic in t2 (Eq. 37 of Huang, Ma and Su 2019), verifies 8 distinct zeros
 * of the distance equations over C^3 by Kantorovich's test, decides which are
 * real, and polishes the real ones by Newton on the user's lines.
 *
 * Build: compile dispatch.c and the variants isa_baseline.c, isa_avx2.c and
 * isa_avx512.c (each includes ppsfda.c, the solver, for one instruction set: see
 * portable.h), with this header, ppsfda.c, portable.h, cplx.h and the generated headers
 * (generated/contracts.h, universal_octic.h, cga_octic.h) on the include path; C99
 * and libm only, no Python (MSVC too: cplx.h's complex numbers are a struct there).  ppsfda.c compiled alone is the baseline solver under
 * the names below, without the dispatch.  The CPython extension
 * ppsfda_fast.engine._fastmodes is a thin binding of ppsfda_solve_rows.  Its results are reproduced bit for bit when
 * this library is compiled with the extension's flags (setup.py:
 * -std=c99 -O3 -fcx-limited-range -fno-math-errno), and by clang or with the struct
 * layer of cplx.h (tests/c/test_portable_builds.py); no fused multiply-add may be
 * contracted (GCC's -std=c99 keeps -ffp-contract=off; cplx.h turns clang's off).
 *
 * Threads: the library has no global or static mutable state and every row is
 * independent.  Every function is reentrant: calls on distinct rows (e.g.
 * ppsfda_solve_rows on disjoint row ranges, with every pointer offset by the
 * range's first row) may run concurrently.
 *
 * Pointers: every pointer argument must not be NULL unless its comment says so.
 * A NULL one is not dereferenced: the call returns PPSFDA_CALL_NULL (negative, so
 * never a row status) and reads and writes nothing.
 */
#ifndef PPSFDA_H
#define PPSFDA_H

#include <stddef.h>

#include "contracts.h"  /* PPSFDA_DEGREE, the PPSFDA_ROW_* statuses, the PPSFDA_PATH_* and PPSFDA_CALL_* codes */

#ifdef __cplusplus
extern "C" {
#endif

/* Status of a row, returned by ppsfda_solve_row and written by
 * ppsfda_solve_rows (enum ppsfda_row of contracts.h):
 *
 *   PPSFDA_ROW_OK         decided in floating point: the 8 roots, the real flags,
 *                         and for every real mode its travels and residuals are
 *                         written.
 *   PPSFDA_ROW_EXACT      UNDECIDED.  Floating point could not decide this row
 *                         (roots not found, a zero not verified, two zeros not
 *                         separated, or realness not decided): near a singular
 *                         configuration or a double root.  Nothing is written
 *                         (NaN).  In Python the exact path (python-flint) takes
 *                         over; a C user must treat the row as undecided, not as
 *                         "no real modes" (a controller would hold its last pose).
 *   PPSFDA_ROW_NOT_FINITE the octic's coefficients are not finite (overflow, NaN
 *                         or infinite inputs): degenerate, nothing is written.
 *   PPSFDA_ROW_PARALLEL   UNDECIDED too.  All three axes u_i are parallel to
 *                         rounding (PPSFDA_PARALLEL_TOL): the modes are not
 *                         computable in doubles (the platform may also slide
 *                         freely).  Nothing is written: not "no real modes".
 */

/* One solved row.  The modes are ordered: real modes first by t2, then the
 * complex roots by (real part, imaginary part). */
typedef struct {
    double roots[PPSFDA_DEGREE][2];         /* roots of the octic in t2: {re, im}; a real mode's is its polished t2 */
    signed char real[PPSFDA_DEGREE];        /* 1 when the root is a real assembly mode, else 0 */
    double travels[PPSFDA_DEGREE][3];       /* (t1, t2, t3) of a real mode: B_i = P_i + t_i u_i; NaN otherwise */
    double residual[PPSFDA_DEGREE];         /* max_k | |B_i - B_j| - d_k | after polishing; NaN when not real */
    double residual_raw[PPSFDA_DEGREE];     /* the same before polishing (at the octic's root); NaN when not real */
    int path;                               /* a PPSFDA_PATH_* when status is OK (DIRECT or BRANCHES here), else 0 */
    int status;                             /* a PPSFDA_ROW_* status, as returned */
} ppsfda_row_result;

/* Solve one row: the lines' points P[i] and unit directions u[i] (rows, i = limb)
 * and the sides d.  cga != 0 uses the CGA octic (generated/cga_octic.h, valid on
 * the paper base only: all A_i = 0, z_i = e_i, cyclic frames, l actuated);
 * cga == 0 the universal octic (any 3-PPS).  Fills *out (entries that are not
 * defined are NaN, real flags 0) and returns its status, a PPSFDA_ROW_*.
 * P, u, d and out must not be NULL (else PPSFDA_CALL_NULL, *out not written). */
int ppsfda_solve_row(const double P[3][3], const double u[3][3], const double d[3], int cga,
                     ppsfda_row_result *out);

/* Solve n rows; every array is C-contiguous, row-major:
 *   inputs   P (n, 3, 3), u (n, 3, 3), d (n, 3)
 *   outputs  roots (n, 8) complex, as 16 doubles per row (re, im, re, im, ...),
 *            real (n, 8), travels (n, 8, 3), residual (n, 8), residual_raw (n, 8),
 *            status (n) (PPSFDA_ROW_*), path (n) (PPSFDA_PATH_* when OK, else 0).
 * Row r of the outputs is ppsfda_solve_row on row r of the inputs.  The rows are
 * independent: to split them across threads, call it on disjoint ranges.  When
 * n > 0 no pointer may be NULL (else PPSFDA_CALL_NULL and nothing is written);
 * returns PPSFDA_CALL_DONE. */
int ppsfda_solve_rows(size_t n, const double *P, const double *u, const double *d, int cga,
                      double *roots, signed char *real, double *travels, double *residual,
                      double *residual_raw, int *status, signed char *path);

/* One mechanism's design, for solving many inputs (ppsfda_solve_inputs): the base
 * points A[i], the axes w[i] = cos gamma_i x_i + sin gamma_i y_i and z[i] of limb i's
 * two prismatic joints, the sides d, which joint is actuated, and the octic. */
typedef struct {
    double A[3][3], w[3][3], z[3][3], d[3];
    int actuated_t;  /* 0: the l_i are the inputs (B_i runs along z_i); 1: the t_i are (along w_i) */
    int cga;         /* as in ppsfda_solve_row */
} ppsfda_design;

/* Where ppsfda_solve_inputs writes; every array has a leading row axis n and is
 * C-contiguous.  A NULL field is a field that is not wanted: it is not written
 * (the struct itself must not be NULL). */
typedef struct {
    double *roots;         /* (n, 8) complex, as 16 doubles per row */
    signed char *real;     /* (n, 8) */
    int *n_real;           /* (n) the number of real modes */
    double *t, *l;         /* (n, 8, 3) both joints of every limb; NaN where a slot is not real
                              (the input joint is written in every slot) */
    double *B;             /* (n, 8, 3, 3) the platform's vertices B_i = P_i + passive_i u_i */
    double *rotation;      /* (n, 8, 3, 3) the platform frame's axes as columns: x along B2 - B1, z along
                              (B2 - B1) x (B3 - B1), y = z x x; NaN where a slot is not real */
    double *position;      /* (n, 8, 3) the platform frame's origin, B1 */
    double *residual;      /* (n, 8) */
    double *residual_raw;  /* (n, 8) */
    int *status;           /* (n) PPSFDA_ROW_* (never NULL in practice: a row not OK needs attention) */
    signed char *path;     /* (n) */
} ppsfda_batch;

/* Rows first .. first + count - 1 of the n rows of inputs (n, 3) (the actuated l_i or
 * t_i of each row): the lines B_i = A_i + input_i moving_i + passive_i fixed_i, each
 * solved as ppsfda_solve_row solves it, written at the same rows of *out.
 *
 * Sweep order.  The rows fall in fixed blocks of PPSFDA_BLOCK_ROWS (row / BLOCK_ROWS,
 * counted from row 0 of inputs).  Inside a block a row first tries the zeros of the
 * block's previous rows, extrapolated to its inputs (Lagrange in the inputs' step),
 * as Newton starts: when all 8 pass Kantorovich's test with pairwise disjoint balls
 * they are all the solutions (Bezout) and the row is solved without the octic (path
 * PPSFDA_PATH_EXTRAPOLATED; residual_raw is then at the extrapolated start); else the
 * octic, Aberth's iteration starting from the previous row's roots.  The candidates
 * never enter the proof.  A range that starts inside a block first solves the block's
 * earlier rows (rows first - first % BLOCK_ROWS .. first - 1, which inputs must hold;
 * they are not written), so the result of a row depends on its block only: disjoint
 * ranges may run concurrently (that is how the binding uses threads, splitting at
 * block starts) and give the same bytes however the rows are split.
 *
 * design and out must not be NULL, nor inputs when count > 0 (else PPSFDA_CALL_NULL).
 * stop may be NULL (never stop): otherwise it is read before every block of
 * PPSFDA_STOP_ROWS rows, and once it is non-zero (set by another thread or a signal
 * handler) the call returns PPSFDA_CALL_STOPPED without solving the rest.  done may be
 * NULL: otherwise *done is the number of rows solved from first on (count unless
 * stopped).  Returns PPSFDA_CALL_DONE when every row was solved. */
int ppsfda_solve_inputs(const ppsfda_design *design, const double *inputs, size_t first, size_t count,
                        const ppsfda_batch *out, const volatile int *stop, size_t *done);

/* Certified tracking (src/libppsfda/track.c, the twin of ppsfda_fast.engine.track_step,
 * whose docstring is the proof; the same bits).  A controller starts once from a pose of a
 * verified solve (ppsfda_track_start), then per tick continues that one assembly mode to
 * the tick's inputs (ppsfda_track_step): along the segment of inputs from the state's to
 * the new ones, Krawczyk's test over sub-intervals of it proves that a single zero moves
 * continuously from the one given to the one reported, with no other branch in reach.  A
 * tick first tries the state's tube: one such test, made once over a segment of inputs
 * ahead of the mode (TRACK_TUBE_ROWS of the tick's steps long) with its lines' sides
 * widened (TRACK_TUBE_WIDTH), proves every later tick whose lines stay in it, each with its
 * own point test (1 sub-step).  The mode reported is never another branch: where the proof
 * stops, the status says so and the state keeps the last pose.  Compiled once (no instruction-set variants); no
 * allocation and no static state: reentrant.  NULL pointers: PPSFDA_CALL_NULL, nothing
 * read or written; a design's w_i or z_i not unit: PPSFDA_CALL_NOT_UNIT, nothing written. */

/* The tube a state keeps from tick to tick (track.c's "tubes"; read and written by the track
 * calls alone): a proof ahead of the mode, along the straight segment of the inputs from
 * x_a to x_a + dx with the sides of its lines widened by eps, valid for the state it was
 * left with and a design of the same fixed axes and sides (held_*, u, d: a state changed by
 * hand, or ticked with a design of other fixed axes or sides, drops it; the lines are checked
 * row by row).  ppsfda_track_start clears it; a
 * state filled by hand must be zeroed first (memset). */
typedef struct {
    double q0m[3][3], q0r[3][3], dqm[3][3], dqr[3][3];  /* the sides' balls of its lines */
    double u[3][3], d[3], uu[3][3];                      /* its fixed axes and sides; |u_a . u_b| bounds */
    double eps, x_a[3], dx[3], dx2, guess[3], v[3], rho; /* the proof: boxes guess + (s - 1/2) v +- rho */
    double s_prev, z_before[3], s_before;                /* the last row's s; the row before it */
    double rows;                                         /* the next tube's length, in steps */
    double held_inputs[3], held_passive[3], held_radius; /* the state it holds for */
    int have, before;
} ppsfda_track_tube;

/* The followed assembly mode: at the actuated inputs `inputs`, the zero of the distance
 * equations is within `radius` (infinity norm, proved) of the passive travels `passive`;
 * `tube`: the proof ahead, the library's. */
typedef struct {
    double inputs[3];
    double passive[3];
    double radius;
    ppsfda_track_tube tube;
} ppsfda_track_state;

/* One certified step.  status is a PPSFDA_TRACK_* code:
 *   CONTINUED    the mode at the new inputs, proved to be the continuation: s = 1, passive
 *                and radius are the new state; t, l (both joints), B (the vertices
 *                B_i = P_i + passive_i u_i, rows) and residual (max_k | |B_i B_j| - d_k |)
 *                are the pose.
 *   FOLD         the proof stalled where the Jacobian's enclosure holds a singular matrix,
 *                and the verified solves of both ends (ppsfda_solve_row) lose real modes.
 *   NEEDS_EXACT  as FOLD, but an end's solve is PPSFDA_ROW_EXACT (the exact path decides).
 *   UNDECIDED    the sub-interval fell below 2^-PPSFDA_TRACK_MIN_LEVEL, no fold proved (an
 *                end's solve PPSFDA_ROW_NOT_FINITE or PPSFDA_ROW_PARALLEL proves none).
 *   OUT_OF_RANGE the inputs are not finite or beyond PPSFDA_MAX_MAGNITUDE, or the lines
 *                P_i they give are not finite: nothing solved, s = 0 with the state's
 *                enclosure.
 * Other than CONTINUED, s (< 1), passive and radius are the last enclosure proved, at the
 * inputs state.inputs + s (inputs - state.inputs), and t, l, B and residual are NaN.
 * substeps: the sub-intervals of s proved. */
typedef struct {
    int status;
    int substeps;
    double s;
    double passive[3];
    double radius;
    double t[3], l[3];
    double B[3][3];
    double residual;
} ppsfda_track_result;

/* The state at `inputs` from the passive travels `passive` of a mode there (e.g. a real
 * mode of ppsfda_solve_row on the design's lines): Krawczyk's point test around them.
 * Returns PPSFDA_TRACK_CONTINUED with *state written, or PPSFDA_TRACK_UNDECIDED (no simple
 * zero proved near `passive`; *state not written). */
int ppsfda_track_start(const ppsfda_design *design, const double inputs[3], const double passive[3],
                       ppsfda_track_state *state);

/* One tick: the mode of *state continued to `inputs` into *out; returns out->status.  On
 * PPSFDA_TRACK_CONTINUED *state moves to the new inputs, otherwise it is left as it was
 * (hold the last pose).  A state whose radius is NaN, negative or infinite, or whose
 * passive travels are not finite, proves nothing: PPSFDA_TRACK_UNDECIDED at s = 0.  Inputs
 * not finite or beyond PPSFDA_MAX_MAGNITUDE (or whose lines are not finite):
 * PPSFDA_TRACK_OUT_OF_RANGE at s = 0, before any solve.  A negative return (PPSFDA_CALL_*) writes nothing. */
int ppsfda_track_step(const ppsfda_design *design, ppsfda_track_state *state, const double inputs[3],
                      ppsfda_track_result *out);

/* Where ppsfda_track_inputs writes: every array has a leading row axis `count`, C-contiguous;
 * a NULL field is not written (the struct itself must not be NULL). */
typedef struct {
    int *status;        /* (count) PPSFDA_TRACK_*, PPSFDA_TRACK_NOT_RUN after the first row not continued */
    int *substeps;      /* (count) */
    double *s;          /* (count) */
    double *passive;    /* (count, 3) */
    double *radius;     /* (count) */
    double *t, *l;      /* (count, 3) */
    double *B;          /* (count, 3, 3) */
    double *residual;   /* (count) */
} ppsfda_track_batch;

/* A trajectory: row r (of inputs, (count, 3)) is the step from the state's inputs (r = 0)
 * or row r - 1 to row r, as ppsfda_track_step, so *state is the pose before row 0 (from
 * ppsfda_track_start at the trajectory's first inputs, or the last row of a previous call).
 * At the first row not continued its status and result are written and the call stops
 * stepping: the later rows are PPSFDA_TRACK_NOT_RUN, NaN (substeps 0), and *state is the
 * last row continued.  stop may be NULL; otherwise it is read before every PPSFDA_STOP_ROWS
 * rows and, once non-zero, the rest are NOT_RUN and the call returns PPSFDA_CALL_STOPPED.
 * done may be NULL; otherwise *done is the number of rows stepped.  Returns
 * PPSFDA_CALL_DONE otherwise (whatever the statuses). */
int ppsfda_track_inputs(const ppsfda_design *design, ppsfda_track_state *state, const double *inputs, size_t count,
                        const ppsfda_track_batch *out, const volatile int *stop, size_t *done);

/* Instruction sets.  Each call of the solve functions above runs the solver compiled for one
 * instruction set (a PPSFDA_ISA_* code of contracts.h, from the least to the most):
 * the one the environment variable PPSFDA_ISA (PPSFDA_ISA_ENV) names, one of
 * PPSFDA_ISA_NAMES ("baseline", "avx2", "avx512"), or, when it is "auto", empty or
 * unset, the best that ppsfda_isa_runs.  The environment is read at every call.  Every
 * variant gives the same results, bit for bit.  When PPSFDA_ISA names no variant, or
 * one that ppsfda_isa_runs not, nothing is run in its place: every call returns
 * PPSFDA_CALL_ISA (negative, so never a row status) and reads and writes nothing
 * (*done, when given, is 0). */

/* The PPSFDA_ISA_* code the next call would run, or PPSFDA_CALL_ISA. */
int ppsfda_isa(void);

/* 1 when this build has the variant `isa` and this CPU, under this operating system,
 * runs it; else 0 (also for a value that is not a PPSFDA_ISA_* code).  The baseline
 * always runs; x86 builds by GCC or clang have the others. */
int ppsfda_isa_runs(int isa);

/* The name of the PPSFDA_ISA_* code `isa` ("avx2"), or NULL when it is none. */
const char *ppsfda_isa_name(int isa);

#ifdef __cplusplus
}
#endif

#endif /* PPSFDA_H */
