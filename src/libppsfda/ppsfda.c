/* libppsfda: the compiled assembly modes, row by row; the algorithm of
 * ppsfda_fast.engine.modes in C99 (public API and status codes: ppsfda.h).
 *
 * precondition (engine/precondition.py) -> the generated octic
 * (generated/cga_octic.h or generated/universal_octic.h) -> Aberth-Ehrlich roots ->
 * both branches of t1 and t3 at each root (the generated conics, complex
 * variants) -> Newton on the distance equations over C^3 -> Kantorovich's test
 * (engine/kantorovich.py) -> 8 distinct verified zeros, each real or not by its
 * ball; failing that, all PPSFDA_BRANCH_STARTS branch starts; failing that, the
 * row is undecided (PPSFDA_ROW_EXACT: in Python the exact path takes over).  Real
 * zeros are polished by Newton on the user's lines.
 *
 * Every constant, status, side order and argument order shared with the Python
 * runtime comes from generated/contracts.h.  Complex numbers are cplx.h's type and
 * functions (the same bits with C99 complex or without it, as on MSVC).  No global
 * mutable state: rows may be solved concurrently.  No Python.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "contracts.h"
#include "axes.h"  /* unit_design, design_lines, adjugate_r: shared with track.c */
#include "cplx.h"
#include "portable.h"
#include "ppsfda.h"
/* the public functions' names: with PPSFDA_ISA_SUFFIX (the wrappers isa_*.c, one per
 * instruction set) ppsfda_solve_row_avx2 and so on, which dispatch.c chooses from;
 * without it (this file compiled alone) the names of ppsfda.h */
#ifdef PPSFDA_ISA_SUFFIX
#define PPSFDA_PASTE(name, suffix) name##suffix
#define PPSFDA_SUFFIXED(name, suffix) PPSFDA_PASTE(name, suffix)
#define PPSFDA_ENTRY(name) PPSFDA_SUFFIXED(name, PPSFDA_ISA_SUFFIX)
#else
#define PPSFDA_ENTRY(name) name
#endif
/* the generated functions share one argument list per octic, so most leave some
 * arguments unused: -Wextra's unused-parameter is not ours to fix there */
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif
#include "universal_octic.h"
#include "cga_octic.h"
#include "distance_equations.h"
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#define EPS DBL_EPSILON
/* pi (M_PI is POSIX, not C99) */
#define PPSFDA_PI 3.14159265358979323846

/* the branch combinations of (t1, t3) at one root: 2 x 2 (k = 2 a + b below) */
typedef char ppsfda_check_branch_starts[PPSFDA_BRANCH_STARTS == 4 * PPSFDA_DEGREE ? 1 : -1];

/* The 8 roots of a row (and later its 8 zeros) side by side: lane l is slot l.  The loops
 * over lanes have no branches, only selects, so the compiler vectorizes them (one row per
 * 512-bit register with AVX-512, two 256-bit halves with AVX2); isa_*.c build this file
 * once per instruction set. */
#define W PPSFDA_DEGREE

/* p(z), p'(z) of the monic octic m[0..7] (m[8] = 1) at the W points (zr, zi), by complex
 * Horner, and the bound sum |m_k| |z|^k that scales the rounding error of p(z) */
static void horner_lanes(const double *m, const double *zr, const double *zi, double *pr, double *pi, double *dr,
                         double *di, double *bound)
{
    for (int l = 0; l < W; ++l) {
        double x = zr[l], y = zi[l], az = sqrt(x * x + y * y);
        double p_r = 1.0, p_i = 0.0, d_r = 0.0, d_i = 0.0, acc = 1.0;
        for (int k = PPSFDA_DEGREE - 1; k >= 0; --k) {
            double nd_r = d_r * x - d_i * y + p_r, nd_i = d_r * y + d_i * x + p_i;
            double np_r = p_r * x - p_i * y + m[k], np_i = p_r * y + p_i * x;
            d_r = nd_r; d_i = nd_i; p_r = np_r; p_i = np_i;
            acc = acc * az + fabs(m[k]);
        }
        pr[l] = p_r; pi[l] = p_i; dr[l] = d_r; di[l] = d_i; bound[l] = acc;
    }
}

/* Bini's starting points: for each edge of the upper convex hull of
 * (k, log |m_k|), as many points as the edge is long, on the circle whose radius
 * the edge's slope gives: the roots' moduli, to within a factor. */
static void starting_points(const double *m, ppsfda_complex *z)
{
    double lg[PPSFDA_DEGREE + 1];
    int hull[PPSFDA_DEGREE + 1], h = 0;
    for (int k = 0; k <= PPSFDA_DEGREE; ++k) lg[k] = k == PPSFDA_DEGREE ? 0.0 : (m[k] != 0 ? log(fabs(m[k])) : -INFINITY);
    for (int k = 0; k <= PPSFDA_DEGREE; ++k) {
        if (!isfinite(lg[k])) continue;
        while (h >= 2) {  /* drop the last point while it is not above the chord */
            int a = hull[h - 2], b = hull[h - 1];
            if ((lg[b] - lg[a]) * (k - a) <= (lg[k] - lg[a]) * (b - a)) --h;
            else break;
        }
        hull[h++] = k;
    }
    int next = 0;
    if (hull[0] > 0) {  /* zero low-order coefficients: roots at the origin */
        for (; next < hull[0]; ++next) z[next] = ppsfda_cmake(0.0, 0.0);
    }
    for (int e = 0; e + 1 < h; ++e) {
        int a = hull[e], b = hull[e + 1], n = b - a;
        double radius = exp((lg[a] - lg[b]) / n);
        for (int j = 0; j < n; ++j, ++next) {
            double angle = 2.0 * PPSFDA_PI * j / n + 2.0 * PPSFDA_PI * e / PPSFDA_DEGREE + 0.4;
            z[next] = ppsfda_cmake(radius * cos(angle), radius * sin(angle));
        }
    }
}

/* Aberth-Ehrlich iteration on the monic octic m (m[8] = 1), all roots updated together
 * from the pairwise 1/(z_l - z_j), in lanes: z_j = z_(l + s) for the rotations s = 1 .. 7
 * (each lane's coordinates are stored twice over, so lane l + s is slot (l + s) mod 8);
 * 0 when converged.  A root is settled when |p(z)| is at the level of its rounding error
 * (Bini's rule); it still takes that iteration's correction, then stays.  The roots are
 * only Newton starts: they play no part in the proof (kantorovich_bound).  z holds the
 * starting points on entry (starting_points, or a warm start). */
static int aberth(const double *m, ppsfda_complex *z)
{
    double zr[2 * W], zi[2 * W];
    int done[W];
    for (int l = 0; l < W; ++l) {
        zr[l] = zr[l + W] = ppsfda_creal(z[l]);
        zi[l] = zi[l + W] = ppsfda_cimag(z[l]);
        done[l] = 0;
    }
    for (int iter = 0; iter < PPSFDA_ABERTH_MAX_ITER; ++iter) {
        double sr[W], si[W], pr[W], pi[W], dr[W], di[W], bound[W];
        for (int l = 0; l < W; ++l) sr[l] = si[l] = 0.0;
        for (int s = 1; s < W; ++s)
            for (int l = 0; l < W; ++l) {
                double wr = zr[l] - zr[l + s], wi = zi[l] - zi[l + s], inv = 1.0 / (wr * wr + wi * wi);
                sr[l] += wr * inv; si[l] -= wi * inv;  /* 1 / (z_l - z_(l+s)) */
            }
        horner_lanes(m, zr, zi, pr, pi, dr, di, bound);
        double wr[W], wi[W];
        int settled[W], failed = 0, remaining = 0;
        for (int l = 0; l < W; ++l) {  /* w = p / (p' - p * sum), vectorized */
            double tol = 16 * DBL_EPSILON * bound[l];
            settled[l] = pr[l] * pr[l] + pi[l] * pi[l] <= tol * tol;
            double den_r = dr[l] - (pr[l] * sr[l] - pi[l] * si[l]);
            double den_i = di[l] - (pr[l] * si[l] + pi[l] * sr[l]);
            double inv = 1.0 / (den_r * den_r + den_i * den_i);
            wr[l] = (pr[l] * den_r + pi[l] * den_i) * inv;
            wi[l] = (pi[l] * den_r - pr[l] * den_i) * inv;
        }
        for (int l = 0; l < W; ++l) {
            int finite = isfinite(wr[l]) && isfinite(wi[l]), moves = !done[l] && finite;
            failed |= !done[l] && !finite && !settled[l];
            if (moves) { zr[l] -= wr[l]; zi[l] -= wi[l]; }
            done[l] |= settled[l];
            remaining += !done[l];
        }
        if (failed) return 1;
        for (int l = 0; l < W; ++l) { zr[l + W] = zr[l]; zi[l + W] = zi[l]; }
        if (!remaining) {
            for (int l = 0; l < W; ++l) z[l] = ppsfda_cmake(zr[l], zi[l]);
            return 0;
        }
    }
    return 1;
}

/* the side order: side k joins limbs SIDE_I[k] and SIDE_J[k] */
static const int SIDE_I[3] = PPSFDA_SIDE_I, SIDE_J[3] = PPSFDA_SIDE_J;

/* the larger of a and b, NaN when either is: a NaN never hides in a bound */
static inline double maxp(double a, double b) { double m = a > b ? a : b; return a != a ? a : m; }

/* The preconditioning's powers of two, exact and without libm (engine.precondition's
 * _exponent and nearest_power; tests/c/test_precondition_powers.py): x = m 2^e, 1 <= m < 2,
 * read from the IEEE bits of a positive, normal, finite x (the callers floor each size at
 * PPSFDA_TINY, a normal double, and keep a size that is not finite as it is); then
 * floor(log2 x) = e, and the integer nearest log2 x is e + (m > sqrt 2), where m > sqrt 2
 * exactly when m >= PPSFDA_SQRT2_ABOVE, the double nearest sqrt 2, which lies above it
 * (no double lies between them) */
static inline uint64_t bits_of(double x) { uint64_t b; memcpy(&b, &x, sizeof b); return b; }
static inline int exponent_of(double x) { return (int)(bits_of(x) >> 52) - 1023; }
static inline double mantissa_of(double x)
{
    uint64_t b = (bits_of(x) & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL;
    memcpy(&x, &b, sizeof x);
    return x;
}
/* 2^k, exact: from its bits where it is normal, else ldexp (subnormal, or infinite) */
static inline double power_of_two(int k)
{
    if (k < -1022 || k > 1023) return ldexp(1.0, k);
    uint64_t b = (uint64_t)(k + 1023) << 52;
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

/* |z| <= |Re z| + |Im z| and |z| >= max(|Re z|, |Im z|): bounds without hypot
 * (ppsfda_fast.engine.kantorovich.upper, lower) */
static inline double abs_hi(ppsfda_complex z) { return fabs(ppsfda_creal(z)) + fabs(ppsfda_cimag(z)); }
static inline double abs_lo(ppsfda_complex z) { return maxp(fabs(ppsfda_creal(z)), fabs(ppsfda_cimag(z))); }

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

typedef struct {
    double P[3][3], u[3][3], d[3];  /* the user's problem */
    double Q[3][3], dq[3];          /* preconditioned: near the origin, unit size */
    double shift[3], factor, qerr;  /* t = factor tau + shift; error bound of Q */
    double inv[PPSFDA_UNIVERSAL_COUNT];                 /* invariants of the preconditioned problem */
} Problem;

/* the 9 entries of a 3x3 array m, row by row: a generated function's 9 arguments */
#define PPSFDA_NINE(m) (m)[0][0], (m)[0][1], (m)[0][2], (m)[1][0], (m)[1][1], (m)[1][2], (m)[2][0], (m)[2][1], (m)[2][2]

/* the lines Q, u and sides d as the arguments of distance_equations.h: into v (PPSFDA_DISTANCE_COUNT),
 * by the named slots of DISTANCE_LINES (row by row, consecutive) */
static void lines_of(double *v, const double Q[3][3], const double u[3][3], const double *d)
{
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) {
            v[PPSFDA_DISTANCE_Q11 + 3 * i + c] = Q[i][c];
            v[PPSFDA_DISTANCE_U11 + 3 * i + c] = u[i][c];
        }
    for (int k = 0; k < 3; ++k) v[PPSFDA_DISTANCE_D1 + k] = d[k];
}

/* the named slots of the invariants (per side k) and of the CGA parameters (per limb k) */
static const int INV_C[3] = {PPSFDA_UNIVERSAL_C1, PPSFDA_UNIVERSAL_C2, PPSFDA_UNIVERSAL_C3};
static const int INV_P[3] = {PPSFDA_UNIVERSAL_P1, PPSFDA_UNIVERSAL_P2, PPSFDA_UNIVERSAL_P3};
static const int INV_Q[3] = {PPSFDA_UNIVERSAL_Q1, PPSFDA_UNIVERSAL_Q2, PPSFDA_UNIVERSAL_Q3};
static const int INV_E[3] = {PPSFDA_UNIVERSAL_E1, PPSFDA_UNIVERSAL_E2, PPSFDA_UNIVERSAL_E3};
static const int INV_N[3] = {PPSFDA_UNIVERSAL_N1, PPSFDA_UNIVERSAL_N2, PPSFDA_UNIVERSAL_N3};
static const int CGA_D[3] = {PPSFDA_CGA_D1, PPSFDA_CGA_D2, PPSFDA_CGA_D3};
static const int CGA_C[3] = {PPSFDA_CGA_C1, PPSFDA_CGA_C2, PPSFDA_CGA_C3};
static const int CGA_S[3] = {PPSFDA_CGA_S1, PPSFDA_CGA_S2, PPSFDA_CGA_S3};
static const int CGA_L[3] = {PPSFDA_CGA_L1, PPSFDA_CGA_L2, PPSFDA_CGA_L3};

static int parallel_axes(const Problem *pr)
{
    for (int i = 0; i < 3; ++i) {
        const double *a = pr->u[i], *b = pr->u[(i + 1) % 3];
        double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
        if (maxp(fabs(cx), maxp(fabs(cy), fabs(cz))) > PPSFDA_PARALLEL_TOL) return 0;
    }
    return 1;
}

/* engine.precondition.on_grid: x[0..2] rounded to a multiple of 2^-PPSFDA_GRID_BITS times max(|x|, floor) */
static void on_grid(double *x, double floor)
{
    double size = maxp(maxp(floor, maxp(fabs(x[0]), maxp(fabs(x[1]), fabs(x[2])))), PPSFDA_TINY);
    /* not finite: the step is size itself (inf or NaN, as exp2 of its log2 would be) */
    double step = size <= DBL_MAX ? power_of_two(exponent_of(size) - PPSFDA_GRID_BITS) : size;
    for (int c = 0; c < 3; ++c) x[c] = nearbyint(x[c] / step) * step;
}

/* engine.precondition.precondition: the regularised least-squares point v nearest the lines,
 * each line's origin moved to the foot of v, the problem translated by -v and
 * divided by a power of two near its size. */
static void precondition(Problem *pr)
{
    double lam = PPSFDA_CENTROID_WEIGHT * 6.0, M[3][3], rhs[3], v[3];
    for (int r = 0; r < 3; ++r) {
        rhs[r] = 0.0;
        for (int c = 0; c < 3; ++c) M[r][c] = r == c ? lam : 0.0;
    }
    for (int i = 0; i < 3; ++i) {
        const double *u = pr->u[i], *P = pr->P[i];
        double along = dot3(u, P);
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) M[r][c] += (r == c) - u[r] * u[c];
            rhs[r] += P[r] - u[r] * along + lam * P[r] / 3.0;
        }
    }
    double a[3][3];  /* adjugate (M symmetric) */
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
            a[c][r] = M[r1][c1] * M[r2][c2] - M[r1][c2] * M[r2][c1];
        }
    double det = M[0][0] * a[0][0] + M[0][1] * a[1][0] + M[0][2] * a[2][0];
    double top_d = maxp(fabs(pr->d[0]), maxp(fabs(pr->d[1]), fabs(pr->d[2])));
    for (int r = 0; r < 3; ++r) v[r] = (a[r][0] * rhs[0] + a[r][1] * rhs[1] + a[r][2] * rhs[2]) / det;
    on_grid(v, top_d);
    double size = 0.0, top_v = 0.0, top_s = 0.0;
    for (int i = 0; i < 3; ++i) {
        double diff[3] = {v[0] - pr->P[i][0], v[1] - pr->P[i][1], v[2] - pr->P[i][2]};
        pr->shift[i] = dot3(diff, pr->u[i]);
    }
    on_grid(pr->shift, top_d);
    for (int i = 0; i < 3; ++i) {
        top_s = maxp(top_s, fabs(pr->shift[i]));
        top_v = maxp(top_v, fabs(v[i]));
        size = maxp(size, fabs(pr->d[i]));
        for (int c = 0; c < 3; ++c) {
            pr->Q[i][c] = pr->P[i][c] + pr->shift[i] * pr->u[i][c] - v[c];
            size = maxp(size, fabs(pr->Q[i][c]));
        }
    }
    size = maxp(size, PPSFDA_TINY);
    pr->factor = size <= DBL_MAX ? power_of_two(exponent_of(size) + (mantissa_of(size) >= PPSFDA_SQRT2_ABOVE)) : size;
    double top_q = 0.0;
    for (int i = 0; i < 3; ++i) {
        pr->dq[i] = pr->d[i] / pr->factor;
        for (int c = 0; c < 3; ++c) {
            pr->Q[i][c] /= pr->factor;
            top_q = maxp(top_q, fabs(pr->Q[i][c]));
        }
    }
    pr->qerr = 8 * EPS * (top_v + top_s + top_q * pr->factor) / pr->factor;
    for (int k = 0; k < 3; ++k) {  /* engine.invariants.invariants */
        int i = SIDE_I[k], j = SIDE_J[k];
        double diff[3] = {pr->Q[i][0] - pr->Q[j][0], pr->Q[i][1] - pr->Q[j][1], pr->Q[i][2] - pr->Q[j][2]};
        pr->inv[INV_C[k]] = dot3(pr->u[i], pr->u[j]);
        pr->inv[INV_P[k]] = dot3(pr->u[i], diff);
        pr->inv[INV_Q[k]] = dot3(pr->u[j], diff);
        pr->inv[INV_E[k]] = dot3(diff, diff) - pr->dq[k] * pr->dq[k];
        pr->inv[INV_N[k]] = dot3(pr->u[k], pr->u[k]);
    }
}

/* the CGA parameters_from_lines (ppsfda_fast.engine) on the preconditioned lines */
static void paper_parameters(const Problem *pr, double *p)
{
    for (int k = 0; k < 3; ++k) {
        double x = pr->Q[k][(k + 1) % 3], y = pr->Q[k][(k + 2) % 3], len = hypot(x, y);
        p[CGA_D[k]] = pr->dq[k];
        p[CGA_C[k]] = len > 0 ? x / len : 1.0;
        p[CGA_S[k]] = len > 0 ? y / len : 0.0;
        p[CGA_L[k]] = len;
    }
}

/* f_k = |B_i - B_j|^2 - d_k^2, its Jacobian and the side vectors over C^3, on the lines v
 * (lines_of) (generated: distance_equations.h); always inlined, so that the lanes of
 * refine_lanes vectorize with either complex layer (portable.h) */
PPSFDA_ALWAYS_INLINE void distances_v(const double *v, const ppsfda_complex *t, ppsfda_complex *f,
                                      ppsfda_complex jac[3][3], ppsfda_complex diff[3][3])
{
    ppsfda_distance_equations_side_vectors_complex(t[0], t[1], t[2], PPSFDA_DISTANCE_LINES_ARGS(v), diff[0]);
    ppsfda_distance_equations_values_complex(PPSFDA_NINE(diff), PPSFDA_DISTANCE_LINES_ARGS(v), f);
    ppsfda_distance_equations_jacobian_complex(PPSFDA_NINE(diff), PPSFDA_DISTANCE_LINES_ARGS(v), jac[0]);
}

/* The Jacobian's cyclic sparsity: f_k (side k, joining limbs SIDE_I[k] = k and SIDE_J[k] =
 * k + 1 mod 3) depends on t_k and t_(k+1) only, so row k of J holds a_k = J[k][k] and
 * b_k = J[k][k + 1] and an exact 0 at J[k][k + 2] (the generated Jacobian writes it as a
 * constant; tests/c/test_core_speed_sparsity.py checks the pattern):
 *     J = [a0 b0 0; 0 a1 b1; b2 0 a2].
 * With it each cofactor of J is one product: adj(J)[i][i] = a_(i+1) a_(i+2),
 * adj(J)[i+1][i] = b_(i+1) b_(i+2), adj(J)[i+2][i] = -a_(i+1) b_(i+2) (indices mod 3), and
 * det J = a0 a1 a2 + b0 b1 b2 (its expansion along row 0, the third term 0 times a cofactor).
 * Where the six entries are finite, the dense adjugate's other products are exact zeros and
 * adding or subtracting one changes nothing, so these are its bits, a zero's sign aside
 * (0 - p is +0 where -p is -0 when p = +0).  Where one of them has an infinite or NaN part the
 * dense adjugate has NaNs (inf 0) where these may be finite, but det J is not finite in both
 * (the naive complex product with such an operand has a real part inf or NaN), so both refuse
 * J.  The proof never relies on Y being J's inverse: kantorovich_bound bounds ||I - Y J||
 * from the computed Y and J, whatever Y is. */

/* inverse of a complex J of the cyclic sparsity (above) by its adjugate, 9 products and det J;
 * 0 when det J is 0 or not finite (then out is not the inverse).  No branch: it runs in lanes
 * (refine_lanes). */
static inline int inverse_c(ppsfda_complex m[3][3], ppsfda_complex out[3][3])
{
    PPSFDA_UNROLL(3)
    for (int i = 0; i < 3; ++i) {
        int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
        out[i][i] = ppsfda_cmul(m[i1][i1], m[i2][i2]);
        out[i1][i] = ppsfda_cmul(m[i1][i2], m[i2][i]);
        out[i2][i] = ppsfda_cneg(ppsfda_cmul(m[i1][i1], m[i2][i]));
    }
    ppsfda_complex det = ppsfda_cadd(ppsfda_cmul(m[0][0], out[0][0]), ppsfda_cmul(m[0][1], out[1][0]));
    ppsfda_complex scale = ppsfda_crdiv(1.0, det);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out[r][c] = ppsfda_cmul(out[r][c], scale);
    return ppsfda_cnonzero(det) & isfinite(ppsfda_creal(det)) & isfinite(ppsfda_cimag(det)) & isfinite(abs_hi(scale));
}


/* a candidate zero: ok when Kantorovich's test passed (radii r_exist, r_unique about x), precise
 * when it passed with the Newton step at the level of rounding (not only at the last step);
 * newton, the Newton point from x, is what is reported of the zero (x is where it is proved:
 * classify, same and disjoint use x and the radii) */
typedef struct { ppsfda_complex x[3], start[3], newton[3]; double r_exist, r_unique; int ok, precise; } Zero;

/* 1 + PPSFDA_BOUND_ROUNDINGS EPS: a computed upper bound times UP (a lower bound times DOWN)
 * bounds its formula's exact value (engine/kantorovich.py, "Rounding", derives every term
 * and counts the roundings) */
#define UP (1 + PPSFDA_BOUND_ROUNDINGS * EPS)
#define DOWN (1 - PPSFDA_BOUND_ROUNDINGS * EPS)

/* engine.kantorovich.Bound: the bounds of one test */
typedef struct { double norm_y, delta, K, beta, h, noise; } Bound;

/* engine.kantorovich.bound: Kantorovich's test at x of a system with a PPSFDA_LIPSCHITZ-
 * Lipschitz Jacobian, from its computed f and J there, known to within ferr (max_k) and jerr
 * (infinity norm), and Y ~ J^-1.  Fills the verdict *ok, the radii and *b; every bound rounded
 * up.  No branch: it runs in lanes (refine_lanes; its loops unrolled for that, portable.h). */
static inline void kantorovich_bound(const ppsfda_complex *x, const ppsfda_complex *f, ppsfda_complex jac[3][3],
                                     ppsfda_complex Y[3][3], double ferr, double jerr, Bound *b, int *ok,
                                     double *r_exist, double *r_unique)
{
    double norm_y = 0.0, norm_j = 0.0, defect = 0.0, step = 0.0, fmaxv = 0.0, xmax = 0.0;
    PPSFDA_UNROLL(3)
    for (int k = 0; k < 3; ++k) {
        fmaxv = maxp(fmaxv, abs_hi(f[k]));
        xmax = maxp(xmax, abs_hi(x[k]));
    }
    PPSFDA_UNROLL(3)
    for (int r = 0; r < 3; ++r) {
        double ry = 0.0, rj = 0.0, re = 0.0;
        ppsfda_complex yf = ppsfda_cmake(0.0, 0.0);
        PPSFDA_UNROLL(3)
        for (int c = 0; c < 3; ++c) {
            ry += abs_hi(Y[r][c]);
            rj += abs_hi(jac[r][c]);
            ppsfda_complex yj = ppsfda_cadd(ppsfda_cadd(ppsfda_cmul(Y[r][0], jac[0][c]), ppsfda_cmul(Y[r][1], jac[1][c])),
                                            ppsfda_cmul(Y[r][2], jac[2][c]));
            re += abs_hi(ppsfda_crsub(r == c, yj));
            yf = ppsfda_cadd(yf, ppsfda_cmul(Y[r][c], f[c]));
        }
        norm_y = maxp(norm_y, ry);
        norm_j = maxp(norm_j, rj);
        defect = maxp(defect, re);
        step = maxp(step, abs_hi(yf));
    }
    norm_y *= UP;
    norm_j *= UP;
    /* ||I - Y J(x)|| <= ||I - Y J|| (its rounding 8 EPS ||Y|| ||J||) + ||Y|| ||J - J(x)|| */
    double delta = (defect + 8 * EPS * norm_y * norm_j + norm_y * jerr) * UP;
    double rest = (1 - delta) * DOWN, K = norm_y / rest * UP;
    double noise = (norm_y * (ferr + 4 * EPS * fmaxv) / rest + 4 * EPS * xmax) * UP;
    double beta = (step / rest + noise) * UP;
    double h = K * PPSFDA_LIPSCHITZ * beta * UP;
    b->norm_y = norm_y; b->delta = delta; b->K = K; b->beta = beta; b->h = h; b->noise = noise;
    /* no branch (it runs in lanes): the radii are kept only when the test passes */
    int passes = (delta < PPSFDA_INVERSE_DEFECT_MAX) & (h <= PPSFDA_H_MAX) & isfinite(h);
    double root = sqrt(maxp(1 - 2 * h, 0.0)) * DOWN;
    double exist = 2 * beta / (1 + root) * UP;  /* (1 - root) / (K L), without cancellation */
    double unique = (1 + root) / (K * PPSFDA_LIPSCHITZ) * DOWN;
    *ok = passes;
    *r_exist = passes ? exist : INFINITY;
    *r_unique = passes ? unique : 0.0;
}

/* engine.kantorovich.equations_at: bounds on max_k |f_k - f_k(x)| and ||J - J(x)|| of the
 * computed f and J at x (side vectors diff) against the exact ones of the lines v
 * (lines_of), their coordinates known to qerr */
static inline void equation_errors_v(const double *v, double qerr, const ppsfda_complex *x, ppsfda_complex diff[3][3],
                                     double *ferr, double *jerr)
{
    double abs_s[3][3], fe[3], je[3];
    for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) abs_s[k][c] = abs_hi(diff[k][c]);
    /* the rounding of f and J and their perturbation by the error of Q (generated) */
    ppsfda_distance_equations_f_error(PPSFDA_NINE(abs_s), abs_hi(x[0]), abs_hi(x[1]), abs_hi(x[2]), qerr,
                                      PPSFDA_DISTANCE_LINES_ARGS(v), fe);
    ppsfda_distance_equations_jac_error(abs_hi(x[0]), abs_hi(x[1]), abs_hi(x[2]), qerr, PPSFDA_DISTANCE_LINES_ARGS(v),
                                        je);
    *ferr = maxp(fe[0], maxp(fe[1], fe[2]));
    *jerr = maxp(je[0], maxp(je[1], je[2]));
}

/* the row Y[0..2] times the column f[0..2]: (Y0 f0 + Y1 f1) + Y2 f2 */
static inline ppsfda_complex times3(const ppsfda_complex *Y, const ppsfda_complex *f)
{
    return ppsfda_cadd(ppsfda_cadd(ppsfda_cmul(Y[0], f[0]), ppsfda_cmul(Y[1], f[1])), ppsfda_cmul(Y[2], f[2]));
}

/* engine.kantorovich.refine on the W zeros z[0 .. W-1] at once, lane l for z[l]: Newton steps
 * from z[l].x until Kantorovich's test passes with the step at the level of rounding, at
 * most PPSFDA_NEWTON_STEPS, the test made at the final point; the first step is a plain
 * one (a root of the octic, or an extrapolated zero, is never final).  Every lane follows
 * this rule on its own: a finished lane keeps its point and its verdict (selects, no
 * branches, so the compiler vectorizes the loop over lanes).  Returns the number of tests
 * made (the last lane's).  Where the starts came from plays no part in the verdict:
 * kantorovich_bound proves each zero from its own f, J and bounds alone. */
static int refine_lanes(const Problem *pr, Zero *z)
{
    double v[PPSFDA_DISTANCE_COUNT], xr[3][W], xi[3][W], nr[3][W], ni[3][W], r_exist[W], r_unique[W];
    int active[W], ok[W], precise[W], moving[W];
    const double qerr = pr->qerr;
    lines_of(v, pr->Q, pr->u, pr->dq);
    for (int l = 0; l < W; ++l) {
        for (int c = 0; c < 3; ++c) { xr[c][l] = ppsfda_creal(z[l].x[c]); xi[c][l] = ppsfda_cimag(z[l].x[c]); }
        active[l] = 1; ok[l] = precise[l] = 0; r_exist[l] = INFINITY; r_unique[l] = 0.0;
    }
    for (int l = 0; l < W; ++l) {  /* the plain step: Newton's alone, no test (vectorized) */
        ppsfda_complex x[3], f[3], jac[3][3], diff[3][3], Y[3][3], dx[3];
        for (int c = 0; c < 3; ++c) x[c] = ppsfda_cmake(xr[c][l], xi[c][l]);
        distances_v(v, x, f, jac, diff);
        int inverted = inverse_c(jac, Y);
        double top = 0.0;
        for (int r = 0; r < 3; ++r) {
            dx[r] = times3(Y[r], f);
            top = maxp(top, abs_hi(dx[r]));
        }
        int moves = inverted & isfinite(top);  /* a step that is not finite is not taken */
        for (int c = 0; c < 3; ++c) {
            xr[c][l] -= moves ? ppsfda_creal(dx[c]) : 0.0;
            xi[c][l] -= moves ? ppsfda_cimag(dx[c]) : 0.0;
        }
        active[l] = inverted;
    }
    int step = 1;
    for (; step <= PPSFDA_NEWTON_STEPS; ++step) {
        const int last = step == PPSFDA_NEWTON_STEPS;
        double dxr[3][W], dxi[3][W], size[W], noise[W], exist[W], unique[W];
        int inverted[W], passes[W], any = 0;
        for (int l = 0; l < W; ++l) {  /* the arithmetic, vectorized */
            ppsfda_complex x[3], f[3], jac[3][3], diff[3][3], Y[3][3];
            for (int c = 0; c < 3; ++c) x[c] = ppsfda_cmake(xr[c][l], xi[c][l]);
            distances_v(v, x, f, jac, diff);
            inverted[l] = inverse_c(jac, Y);
            double top = 0.0, ferr, jerr;
            for (int r = 0; r < 3; ++r) {
                ppsfda_complex dx = times3(Y[r], f);
                dxr[r][l] = ppsfda_creal(dx);
                dxi[r][l] = ppsfda_cimag(dx);
                top = maxp(top, abs_hi(dx));
            }
            size[l] = top;
            Bound b;
            equation_errors_v(v, qerr, x, diff, &ferr, &jerr);
            kantorovich_bound(x, f, jac, Y, ferr, jerr, &b, &passes[l], &exist[l], &unique[l]);
            noise[l] = b.delta < PPSFDA_INVERSE_DEFECT_MAX ? b.noise : INFINITY;
        }
        for (int l = 0; l < W; ++l) {  /* refine's rule, lane by lane */
            int done = active[l] && inverted[l] && passes[l] && (size[l] <= noise[l] || last);
            int fails = active[l] && (!inverted[l] || (!done && (!isfinite(size[l]) || last)));
            int moves = active[l] && !done && !fails && isfinite(size[l]);
            if (done) {
                int finite = isfinite(size[l]);
                ok[l] = 1;
                precise[l] = size[l] <= noise[l];
                r_exist[l] = exist[l];
                r_unique[l] = unique[l];
                for (int c = 0; c < 3; ++c) {  /* the Newton point: its error is of the order of the step squared */
                    nr[c][l] = finite ? xr[c][l] - dxr[c][l] : xr[c][l];
                    ni[c][l] = finite ? xi[c][l] - dxi[c][l] : xi[c][l];
                }
            }
            active[l] = active[l] && !done && !fails;
            moving[l] = moves;
            any |= active[l];
        }
        for (int c = 0; c < 3; ++c)
            for (int l = 0; l < W; ++l) {
                xr[c][l] -= moving[l] ? dxr[c][l] : 0.0;
                xi[c][l] -= moving[l] ? dxi[c][l] : 0.0;
            }
        if (!any) break;
    }
    int tests = step <= PPSFDA_NEWTON_STEPS ? step : PPSFDA_NEWTON_STEPS;
    for (int l = 0; l < W; ++l) {
        for (int c = 0; c < 3; ++c) {
            z[l].x[c] = ppsfda_cmake(xr[c][l], xi[c][l]);
            z[l].newton[c] = ok[l] ? ppsfda_cmake(nr[c][l], ni[c][l]) : z[l].x[c];
        }
        z[l].ok = ok[l];
        z[l].precise = precise[l];
        z[l].r_exist = r_exist[l];
        z[l].r_unique = r_unique[l];
    }
    return tests;
}

/* bounds of max_c |a_c - b_c| */
static double gap_hi(const ppsfda_complex *a, const ppsfda_complex *b)
{
    return maxp(abs_hi(ppsfda_csub(a[0], b[0])), maxp(abs_hi(ppsfda_csub(a[1], b[1])), abs_hi(ppsfda_csub(a[2], b[2]))));
}

static double gap_lo(const ppsfda_complex *a, const ppsfda_complex *b)
{
    return maxp(abs_lo(ppsfda_csub(a[0], b[0])), maxp(abs_lo(ppsfda_csub(a[1], b[1])), abs_lo(ppsfda_csub(a[2], b[2]))));
}

static double imag_size(const ppsfda_complex *x)
{
    return maxp(fabs(ppsfda_cimag(x[0])), maxp(fabs(ppsfda_cimag(x[1])), fabs(ppsfda_cimag(x[2]))));
}

/* engine.kantorovich.classify: 1 real, 0 not real, -1 undecided */
static int classify(const Zero *z)
{
    double im = imag_size(z->x);
    if (2 * im + z->r_exist < z->r_unique) return 1;  /* one rounded sum: no margin (engine.kantorovich.classify) */
    return im > z->r_exist ? 0 : -1;
}

/* the principal square root of w in real arithmetic and without branches (it runs in
 * lanes): t = sqrt((|a| + |w|) / 2), then (t, b / 2t) or (|b| / 2t, +-t); w scaled by
 * s = max(|a|, |b|) and t = sqrt(s) sqrt((|a| + |w|) / 2s), so nothing overflows */
static inline ppsfda_complex sqrt_c(ppsfda_complex w)
{
    double a = ppsfda_creal(w), b = ppsfda_cimag(w), top = maxp(fabs(a), fabs(b)), scale = top > 0 ? top : 1.0;
    double as = a / scale, bs = b / scale, modulus = sqrt(as * as + bs * bs);  /* |w| / scale, in [1, sqrt 2] */
    double t = sqrt(scale) * sqrt((fabs(as) + modulus) / 2), half = t > 0 ? 0.5 / t : 0.0;
    return ppsfda_cmake(a >= 0 ? t : fabs(b) * half, a >= 0 ? b * half : copysign(t, b));
}

/* both roots of n x^2 + b x + c (the stable pair q / n, c / q), without branches.  n is
 * real (the conics' leading coefficients n1, n3) and takes part as the complex n + 0 i,
 * its zero products kept (ppsfda_cmul_full, ppsfda_cdiv): the roots of C99's arithmetic
 * on n stored as a complex, bit for bit, whichever layer cplx.h is. */
static inline void pair_c(const ppsfda_complex *nbc, ppsfda_complex *out)
{
    double n = ppsfda_creal(nbc[0]);
    ppsfda_complex b = nbc[1], c = nbc[2], r = sqrt_c(ppsfda_csub(ppsfda_cmul(b, b), ppsfda_cmul_full(4 * n, c)));
    r = ppsfda_creal(ppsfda_cmul(ppsfda_cconj(b), r)) < 0 ? ppsfda_cneg(r) : r;
    ppsfda_complex q = ppsfda_cdivr(ppsfda_cneg(ppsfda_cadd(b, r)), 2);
    out[0] = ppsfda_cdiv(q, ppsfda_cmake(n, 0.0));
    out[1] = ppsfda_cnonzero(q) ? ppsfda_cdiv(c, q) : q;
}

/* engine.modes.branch_starts at the W roots z of the octic, in lanes: for each, the four
 * (t1, t2, t3) (combination k = 2 a + b) into starts, and in best the k where the third
 * conic is smallest */
static void branch_starts(const Problem *pr, const ppsfda_complex *z, ppsfda_complex starts[W][4][3], int *best)
{
    double inv[PPSFDA_UNIVERSAL_COUNT], t1r[2][W], t1i[2][W], t3r[2][W], t3i[2][W];
    memcpy(inv, pr->inv, sizeof inv);
    for (int l = 0; l < W; ++l) {  /* vectorized */
        ppsfda_complex q1[3], q3[3], t1[2], t3[2], f3;
        ppsfda_universal_octic_conic1_in_t1_complex(z[l], PPSFDA_UNIVERSAL_INVARIANTS_ARGS(inv), q1);
        ppsfda_universal_octic_conic2_in_t3_complex(z[l], PPSFDA_UNIVERSAL_INVARIANTS_ARGS(inv), q3);
        pair_c(q1, t1);
        pair_c(q3, t3);
        double top = INFINITY;
        int pick = 0;
        for (int k = 0; k < 4; ++k) {
            ppsfda_universal_octic_conic3_complex(t3[k % 2], t1[k / 2], PPSFDA_UNIVERSAL_INVARIANTS_ARGS(inv), &f3);
            double size = isfinite(abs_hi(f3)) ? abs_hi(f3) : INFINITY;
            pick = size < top ? k : pick;
            top = size < top ? size : top;
        }
        best[l] = pick;
        for (int a = 0; a < 2; ++a) {
            t1r[a][l] = ppsfda_creal(t1[a]); t1i[a][l] = ppsfda_cimag(t1[a]);
            t3r[a][l] = ppsfda_creal(t3[a]); t3i[a][l] = ppsfda_cimag(t3[a]);
        }
    }
    for (int l = 0; l < W; ++l)
        for (int k = 0; k < 4; ++k) {
            starts[l][k][0] = ppsfda_cmake(t1r[k / 2][l], t1i[k / 2][l]);
            starts[l][k][1] = z[l];
            starts[l][k][2] = ppsfda_cmake(t3r[k % 2][l], t3i[k % 2][l]);
        }
}

/* engine.kantorovich.same: the zero in a's existence ball is b's (it lies in b's uniqueness ball) */
static int same(const Zero *a, const Zero *b) { return (gap_hi(a->x, b->x) + a->r_exist) * UP < b->r_unique; }

/* engine.kantorovich.disjoint: the existence balls of a and b are disjoint */
static int disjoint(const Zero *a, const Zero *b)
{
    return gap_lo(a->x, b->x) > a->r_exist + b->r_exist;  /* one rounding a side: no margin */
}

/* the n existence balls of z pairwise disjoint: lane l against lane l + s (mod n) for the
 * rotations s = 1 .. n / 2, which meet every pair (each lane's data stored twice over, as in
 * aberth); no branch, so the loop over lanes vectorizes */
static int distinct_all(const Zero *z, int n)
{
    double xr[3][2 * PPSFDA_BRANCH_STARTS], xi[3][2 * PPSFDA_BRANCH_STARTS], r[2 * PPSFDA_BRANCH_STARTS];
    for (int l = 0; l < n; ++l) {
        for (int c = 0; c < 3; ++c) {
            xr[c][l] = xr[c][l + n] = ppsfda_creal(z[l].x[c]);
            xi[c][l] = xi[c][l + n] = ppsfda_cimag(z[l].x[c]);
        }
        r[l] = r[l + n] = z[l].r_exist;
    }
    int apart = 1;
    for (int s = 1; s <= n / 2; ++s)
        for (int l = 0; l < n; ++l) {
            double gap = 0.0;  /* gap_lo: one rounding a side, no margin (disjoint) */
            for (int c = 0; c < 3; ++c)
                gap = maxp(gap, maxp(fabs(xr[c][l] - xr[c][l + s]), fabs(xi[c][l] - xi[c][l + s])));
            apart &= gap > r[l] + r[l + s];
        }
    return apart;
}

/* engine.modes._collect: 8 distinct verified zeros among the candidates, into out; 0 if not */
static int collect(Zero *cand, int n, Zero *out)
{
    int order[PPSFDA_BRANCH_STARTS], kept = 0;
    for (int k = 0; k < n; ++k) order[k] = k;
    for (int k = 1; k < n; ++k)  /* by r_exist, unverified last */
        for (int j = k; j > 0; --j) {
            double a = cand[order[j]].ok ? cand[order[j]].r_exist : INFINITY;
            double b = cand[order[j - 1]].ok ? cand[order[j - 1]].r_exist : INFINITY;
            if (!(a < b)) break;
            int tmp = order[j]; order[j] = order[j - 1]; order[j - 1] = tmp;
        }
    for (int o = 0; o < n; ++o) {
        Zero *z = &cand[order[o]];
        if (!z->ok) break;
        int is_same = 0, apart = 1;
        for (int j = 0; j < kept; ++j) {
            if (same(z, &out[j])) is_same = 1;
            if (!disjoint(z, &out[j])) apart = 0;
        }
        if (is_same) continue;  /* the zero of an earlier candidate */
        if (!apart || kept == PPSFDA_DEGREE) return 0;  /* neither the same zero nor proved distinct */
        out[kept++] = *z;
    }
    return kept == PPSFDA_DEGREE;
}

/* side error max_k | |B_i - B_j| - d_k | of real travels t on the lines v (lines_of) with sides d */
static inline double side_error(const double *v, const double *d, const double *t)
{
    double diff[3][3], f[3], worst = 0.0;
    ppsfda_distance_equations_side_vectors(t[0], t[1], t[2], PPSFDA_DISTANCE_LINES_ARGS(v), diff[0]);
    ppsfda_distance_equations_values(PPSFDA_NINE(diff), PPSFDA_DISTANCE_LINES_ARGS(v), f);
    for (int k = 0; k < 3; ++k) worst = maxp(worst, fabs(f[k]) / (sqrt(maxp(f[k] + d[k] * d[k], 0.0)) + d[k]));
    return worst;
}

/* f_k and the Jacobian rows at real travels t on the lines v (generated) */
static inline void distances(const double *v, const double *t, double *f, double jac[3][3])
{
    double diff[3][3];
    ppsfda_distance_equations_side_vectors(t[0], t[1], t[2], PPSFDA_DISTANCE_LINES_ARGS(v), diff[0]);
    ppsfda_distance_equations_values(PPSFDA_NINE(diff), PPSFDA_DISTANCE_LINES_ARGS(v), f);
    ppsfda_distance_equations_jacobian(PPSFDA_NINE(diff), PPSFDA_DISTANCE_LINES_ARGS(v), jac[0]);
}

static inline double max_abs3(const double *f) { return maxp(fabs(f[0]), maxp(fabs(f[1]), fabs(f[2]))); }

/* engine.equations.polish_travels on the W lanes of t (the user's travels) where real[l]:
 * Newton on the user's lines while a step helps, at most PPSFDA_POLISH_STEPS, each lane on
 * its own (selects: the loops over lanes vectorize); residual[l] the side error after it
 * (side_error; not used where the lane is not real) */
static void polish(const Problem *pr, double t[3][W], const int *real, double *residual)
{
    double v[PPSFDA_DISTANCE_COUNT], d[3], f[3][W], jac[9][W], size[W];
    int active[W];
    lines_of(v, pr->P, pr->u, pr->d);
    memcpy(d, pr->d, sizeof d);
    for (int l = 0; l < W; ++l) {
        double tl[3] = {t[0][l], t[1][l], t[2][l]}, fl[3], jl[3][3];
        distances(v, tl, fl, jl);
        for (int k = 0; k < 3; ++k) f[k][l] = fl[k];
        for (int k = 0; k < 9; ++k) jac[k][l] = jl[k / 3][k % 3];
        size[l] = max_abs3(fl);
        active[l] = real[l];
    }
    for (int step = 0; step < PPSFDA_POLISH_STEPS; ++step) {
        int any = 0;
        for (int l = 0; l < W; ++l) {  /* vectorized */
            double jl[3][3], adj[3][3], trial[3], ft[3], jt[3][3];
            for (int k = 0; k < 9; ++k) jl[k / 3][k % 3] = jac[k][l];
            double det = adjugate_r((const double (*)[3])jl, adj);  /* the cyclic sparsity (axes.h) */
            for (int c = 0; c < 3; ++c)
                trial[c] = t[c][l] - (f[0][l] * adj[c][0] + f[1][l] * adj[c][1] + f[2][l] * adj[c][2]) / det;
            distances(v, trial, ft, jt);
            double size_trial = max_abs3(ft);
            int better = active[l] & (det != 0.0) & isfinite(det) & (size_trial < size[l]);
            for (int c = 0; c < 3; ++c) t[c][l] = better ? trial[c] : t[c][l];
            for (int k = 0; k < 3; ++k) f[k][l] = better ? ft[k] : f[k][l];
            for (int k = 0; k < 9; ++k) jac[k][l] = better ? jt[k / 3][k % 3] : jac[k][l];
            size[l] = better ? size_trial : size[l];
            active[l] = better;
        }
        for (int l = 0; l < W; ++l) any |= active[l];
        if (!any) break;
    }
    for (int l = 0; l < W; ++l) {
        double tl[3] = {t[0][l], t[1][l], t[2][l]};
        residual[l] = side_error(v, d, tl);
    }
}

typedef struct {
    ppsfda_complex roots[PPSFDA_DEGREE];
    int real[PPSFDA_DEGREE];
    double travels[PPSFDA_DEGREE][3], residual[PPSFDA_DEGREE], residual_raw[PPSFDA_DEGREE];
    ppsfda_complex zeros[W][3];  /* the verified zeros in the user's travels, in the solve's lane order */
    int path, tests;             /* tests: refine_lanes' count on the extrapolated candidates (0 untried) */
} RowResult;

/* out from the 8 verified zeros of a row: roots, real flags, and for each real mode its travels
 * polished on the user's lines and the side errors before and after */
static int finish_row(const Problem *pr, const Zero *zeros, RowResult *out)
{
    double q[PPSFDA_DISTANCE_COUNT], dq[3], t[3][W], start[3][W], raw[W], residual[W];
    lines_of(q, pr->Q, pr->u, pr->dq);
    memcpy(dq, pr->dq, sizeof dq);
    for (int k = 0; k < PPSFDA_DEGREE; ++k) {
        const Zero *zk = &zeros[k];
        for (int c = 0; c < 3; ++c) out->zeros[k][c] = ppsfda_caddr(ppsfda_cscale(pr->factor, zk->newton[c]), pr->shift[c]);
        out->real[k] = classify(zk) == 1;
        out->roots[k] = ppsfda_cmake(ppsfda_creal(zk->newton[1]) * pr->factor + pr->shift[1],
                                     ppsfda_cimag(zk->newton[1]) * pr->factor);
        for (int c = 0; c < 3; ++c) {
            t[c][k] = ppsfda_creal(zk->newton[c]) * pr->factor + pr->shift[c];
            start[c][k] = ppsfda_creal(zk->start[c]);
        }
    }
    for (int l = 0; l < W; ++l) {  /* at the Newton start, on the preconditioned lines (vectorized) */
        double at[3] = {start[0][l], start[1][l], start[2][l]};
        raw[l] = side_error(q, dq, at) * pr->factor;
    }
    polish(pr, t, out->real, residual);
    memcpy(out->residual_raw, raw, sizeof raw);
    for (int k = 0; k < PPSFDA_DEGREE; ++k) {
        if (!out->real[k]) continue;
        for (int c = 0; c < 3; ++c) out->travels[k][c] = t[c][k];
        out->residual[k] = residual[k];
        out->roots[k] = ppsfda_cmake(t[1][k], 0.0);  /* a real mode's root is its polished t2 */
    }
    return PPSFDA_ROW_OK;
}


/* The sweep's direct path: the candidates guess (the user's travels, one zero a lane), tested
 * as they are and refined (refine_lanes); 1 when all 8 are verified zeros, each real or not,
 * with pairwise disjoint existence balls: then by Bezout they are all the zeros, whatever
 * the guess was (the guess plays no part in the proof).  *tests: refine_lanes' count. */
static int extrapolated(const Problem *pr, const ppsfda_complex guess[W][3], Zero *zeros, int *tests)
{
    for (int l = 0; l < W; ++l)
        for (int c = 0; c < 3; ++c)
            zeros[l].x[c] = zeros[l].start[c] = ppsfda_cdivr(ppsfda_csubr(guess[l][c], pr->shift[c]), pr->factor);
    *tests = refine_lanes(pr, zeros);
    for (int l = 0; l < W; ++l)  /* a zero passed only at the last step is proved, not yet accurate: the octic */
        if (!zeros[l].ok || !zeros[l].precise || classify(&zeros[l]) < 0) return 0;
    return distinct_all(zeros, W);
}

/* One row: PPSFDA_ROW_OK with out filled, or another status.  With guess (W zeros, or NULL)
 * the sweep's direct path is tried first (extrapolated), then the octic, whose roots Aberth's
 * iteration starts from warm (the t2 of W zeros in the user's travels, or NULL: cold). */
static int solve_row(Problem *pr, int cga, const ppsfda_complex (*guess)[3], const ppsfda_complex *warm,
                     RowResult *out)
{
    if (parallel_axes(pr)) return PPSFDA_ROW_PARALLEL;
    precondition(pr);
    Zero zeros[PPSFDA_DEGREE], cand[PPSFDA_BRANCH_STARTS];
    out->tests = 0;
    if (guess != NULL && extrapolated(pr, guess, zeros, &out->tests)) {
        out->path = PPSFDA_PATH_EXTRAPOLATED;
        return finish_row(pr, zeros, out);
    }
    double a[PPSFDA_DEGREE + 1], m[PPSFDA_DEGREE];
    ppsfda_complex z[PPSFDA_DEGREE];
    if (cga) {
        double p[PPSFDA_CGA_COUNT];
        paper_parameters(pr, p);
        ppsfda_cga_octic_coefficients(PPSFDA_CGA_PARAMETERS_ARGS(p), a);
    } else {
        ppsfda_universal_octic_coefficients(PPSFDA_UNIVERSAL_INVARIANTS_ARGS(pr->inv), a);
    }
    for (int k = 0; k <= PPSFDA_DEGREE; ++k)
        if (!isfinite(a[k])) return PPSFDA_ROW_NOT_FINITE;
    if (a[PPSFDA_DEGREE] == 0.0) return PPSFDA_ROW_EXACT;
    for (int k = 0; k < PPSFDA_DEGREE; ++k) m[k] = a[k] / a[PPSFDA_DEGREE];
    int cold = warm == NULL;
    if (!cold)  /* the block's previous roots, in this row's variable, moved apart (WARM_OFFSET) */
        for (int l = 0; l < W; ++l) {
            ppsfda_complex t = ppsfda_caddr(ppsfda_cdivr(ppsfda_csubr(warm[l], pr->shift[1]), pr->factor),
                                            cga ? pr->Q[1][1] : 0.0);
            double offset = PPSFDA_WARM_OFFSET * (1 + abs_hi(t)) * (l + 1);  /* along 1 + i */
            z[l] = ppsfda_cadd(t, ppsfda_cmake(offset, offset));
        }
    if (!cold && aberth(m, z)) cold = 1;  /* then from the cold start */
    if (cold) {
        starting_points(m, z);
        if (aberth(m, z)) return PPSFDA_ROW_EXACT;
    }
    if (cga)  /* the CGA octic's t2 is B2's second coordinate */
        for (int k = 0; k < PPSFDA_DEGREE; ++k) z[k] = ppsfda_csubr(z[k], pr->Q[1][1]);
    ppsfda_complex starts[PPSFDA_DEGREE][4][3];
    int decided = 1, best[W];
    branch_starts(pr, z, starts, best);
    for (int k = 0; k < PPSFDA_DEGREE; ++k) {
        memcpy(zeros[k].start, starts[k][best[k]], sizeof zeros[k].start);
        memcpy(zeros[k].x, starts[k][best[k]], sizeof zeros[k].x);
    }
    refine_lanes(pr, zeros);
    for (int k = 0; k < PPSFDA_DEGREE; ++k) decided &= zeros[k].ok && classify(&zeros[k]) >= 0;
    decided = decided && distinct_all(zeros, PPSFDA_DEGREE);
    out->path = PPSFDA_PATH_DIRECT;
    if (!decided) {
        for (int k = 0; k < PPSFDA_DEGREE; ++k)
            for (int b = 0; b < 4; ++b) {
                Zero *c = &cand[4 * k + b];
                memcpy(c->start, starts[k][b], sizeof c->start);
                memcpy(c->x, starts[k][b], sizeof c->x);
            }
        for (int g = 0; g < PPSFDA_BRANCH_STARTS; g += W) refine_lanes(pr, cand + g);
        if (!collect(cand, PPSFDA_BRANCH_STARTS, zeros)) return PPSFDA_ROW_EXACT;
        for (int k = 0; k < PPSFDA_DEGREE; ++k)
            if (classify(&zeros[k]) < 0) return PPSFDA_ROW_EXACT;
        out->path = PPSFDA_PATH_BRANCHES;
    }
    return finish_row(pr, zeros, out);
}

/* Order: real modes first by t2 (then t1, t3), then complex roots by (re, im). */
static int before(const RowResult *r, int a, int b)
{
    if (r->real[a] != r->real[b]) return r->real[a] > r->real[b];
    double ra = ppsfda_creal(r->roots[a]), rb = ppsfda_creal(r->roots[b]);
    double ia = ppsfda_cimag(r->roots[a]), ib = ppsfda_cimag(r->roots[b]);
    if (ra != rb) return ra < rb;
    if (ia != ib || !r->real[a]) return ia < ib;
    /* real modes that share t2 (symmetric machines): by t1, then t3 (engine.modes.Table.modes) */
    if (r->travels[a][0] != r->travels[b][0]) return r->travels[a][0] < r->travels[b][0];
    return r->travels[a][2] < r->travels[b][2];
}

/* One row into *out, sorted (before), with its unsorted result in *r; guess, warm as in solve_row */
static int solve_sorted(const double P[3][3], const double u[3][3], const double d[3], int cga,
                        const ppsfda_complex (*guess)[3], const ppsfda_complex *warm, ppsfda_row_result *out,
                        RowResult *r)
{
    Problem pr;
    memcpy(pr.P, P, sizeof pr.P);
    memcpy(pr.u, u, sizeof pr.u);
    memcpy(pr.d, d, sizeof pr.d);
    int status = solve_row(&pr, cga, guess, warm, r), done = status == PPSFDA_ROW_OK;
    int order[PPSFDA_DEGREE];
    for (int k = 0; k < PPSFDA_DEGREE; ++k) order[k] = k;
    if (done)
        for (int k = 1; k < PPSFDA_DEGREE; ++k)  /* insertion sort of 8 slots */
            for (int j = k; j > 0 && before(r, order[j], order[j - 1]); --j) {
                int tmp = order[j]; order[j] = order[j - 1]; order[j - 1] = tmp;
            }
    out->status = status;
    out->path = done ? r->path : 0;
    for (int k = 0; k < PPSFDA_DEGREE; ++k) {
        int s = order[k], is_real = done && r->real[s];
        out->roots[k][0] = done ? ppsfda_creal(r->roots[s]) : NAN;
        out->roots[k][1] = done ? ppsfda_cimag(r->roots[s]) : NAN;
        out->real[k] = (signed char)is_real;
        for (int c = 0; c < 3; ++c) out->travels[k][c] = is_real ? r->travels[s][c] : NAN;
        out->residual[k] = is_real ? r->residual[s] : NAN;
        out->residual_raw[k] = is_real ? r->residual_raw[s] : NAN;
    }
    return status;
}

int PPSFDA_ENTRY(ppsfda_solve_row)(const double P[3][3], const double u[3][3], const double d[3], int cga,
                                   ppsfda_row_result *out)
{
    if (P == NULL || u == NULL || d == NULL || out == NULL) return PPSFDA_CALL_NULL;
    if (!unit_axes(u, 3)) return PPSFDA_CALL_NOT_UNIT;
    RowResult r;
    return solve_sorted(P, u, d, cga, NULL, NULL, out, &r);
}

int PPSFDA_ENTRY(ppsfda_solve_rows)(size_t n, const double *P, const double *u, const double *d, int cga,
                      double *roots, signed char *real, double *travels, double *residual,
                      double *residual_raw, int *status, signed char *path)
{
    if (n > 0 && (P == NULL || u == NULL || d == NULL || roots == NULL || real == NULL || travels == NULL
                  || residual == NULL || residual_raw == NULL || status == NULL || path == NULL))
        return PPSFDA_CALL_NULL;
    if (n > 0 && !unit_axes((const double (*)[3])u, 3 * n)) return PPSFDA_CALL_NOT_UNIT;
    for (size_t row = 0; row < n; ++row) {
        ppsfda_row_result r;
        RowResult unsorted;
        status[row] = solve_sorted((const double (*)[3])(P + 9 * row), (const double (*)[3])(u + 9 * row), d + 3 * row,
                                   cga, NULL, NULL, &r, &unsorted);
        path[row] = (signed char)r.path;
        memcpy(roots + 2 * PPSFDA_DEGREE * row, r.roots, sizeof r.roots);
        memcpy(real + PPSFDA_DEGREE * row, r.real, sizeof r.real);
        memcpy(travels + 3 * PPSFDA_DEGREE * row, r.travels, sizeof r.travels);
        memcpy(residual + PPSFDA_DEGREE * row, r.residual, sizeof r.residual);
        memcpy(residual_raw + PPSFDA_DEGREE * row, r.residual_raw, sizeof r.residual_raw);
    }
    return PPSFDA_CALL_DONE;
}

/* v / |v|, v first divided by its largest entry: no square underflows or overflows at any
 * length scale (the same operations as kinematics._unit, so the same bits) */
static void unit3(double v[3])
{
    double top = maxp(fabs(v[0]), maxp(fabs(v[1]), fabs(v[2])));
    for (int c = 0; c < 3; ++c) v[c] /= top;
    double norm = sqrt(dot3(v, v));
    for (int c = 0; c < 3; ++c) v[c] /= norm;
}

/* the platform frame on B (rows B1, B2, B3): axes as the columns of R, origin B1 */
static void platform_frame(const double B[3][3], double R[3][3], double origin[3])
{
    double x[3], e[3], z[3], y[3];
    for (int c = 0; c < 3; ++c) { x[c] = B[1][c] - B[0][c]; e[c] = B[2][c] - B[0][c]; origin[c] = B[0][c]; }
    unit3(x);
    unit3(e);
    z[0] = x[1] * e[2] - x[2] * e[1]; z[1] = x[2] * e[0] - x[0] * e[2]; z[2] = x[0] * e[1] - x[1] * e[0];
    unit3(z);
    y[0] = z[1] * x[2] - z[2] * x[1]; y[1] = z[2] * x[0] - z[0] * x[2]; y[2] = z[0] * x[1] - z[1] * x[0];
    for (int r = 0; r < 3; ++r) { R[r][0] = x[r]; R[r][1] = y[r]; R[r][2] = z[r]; }
}

/* Sweep order: the zeros of a block's last rows, newest first, all in the lane order of the
 * newest cold solve, and their inputs; from them the next row's candidates (sweep_guess).
 * It is reset at every block start (row % PPSFDA_BLOCK_ROWS == 0): a row's candidates depend
 * on its block only, never on how the blocks are split over threads or calls. */
#define SWEEP_ROWS 3
typedef struct {
    ppsfda_complex zeros[SWEEP_ROWS][W][3];
    double inputs[SWEEP_ROWS][3];
    int rows;              /* how many rows the history holds (0 .. SWEEP_ROWS) */
    int used;              /* how many of them the last guess used */
    size_t wait, backoff;  /* rows to skip before the next try after a miss, and the next such wait */
} Sweep;

static void sweep_reset(Sweep *sw)
{
    sw->rows = sw->used = 0;
    sw->wait = 0;
    sw->backoff = 1;
}

/* The candidates for the row of inputs x, 0 when there is none to try: the history's zeros
 * extrapolated to x by Lagrange's polynomial in the parameter sigma of the inputs along the
 * last step (sigma = 0 at x, -1 at the newest row; quadratic when the inputs step evenly,
 * linear or constant with fewer rows, or where the older rows do not precede in sigma). */
static int sweep_guess(Sweep *sw, const double *x, ppsfda_complex guess[W][3])
{
    if (sw->rows == 0 || sw->wait > 0) return 0;
    double step[3], norm = 0.0, sigma[SWEEP_ROWS], weight[SWEEP_ROWS];
    for (int c = 0; c < 3; ++c) {
        step[c] = x[c] - sw->inputs[0][c];
        norm += step[c] * step[c];
    }
    int n = 1;
    sigma[0] = -1.0;
    for (; norm > 0 && n < sw->rows; ++n) {
        double back[3] = {sw->inputs[n][0] - x[0], sw->inputs[n][1] - x[1], sw->inputs[n][2] - x[2]};
        sigma[n] = dot3(back, step) / norm;
        if (!(sigma[n] < sigma[n - 1])) break;
    }
    sw->used = n;
    for (int j = 0; j < n; ++j) {
        weight[j] = 1.0;
        for (int i = 0; i < n; ++i)
            if (i != j) weight[j] *= sigma[i] / (sigma[i] - sigma[j]);
    }
    for (int l = 0; l < W; ++l)
        for (int c = 0; c < 3; ++c) {
            guess[l][c] = ppsfda_cmake(0.0, 0.0);
            for (int j = 0; j < n; ++j) guess[l][c] = ppsfda_cadd(guess[l][c], ppsfda_cscale(weight[j], sw->zeros[j][l][c]));
        }
    return 1;
}

/* The history after a row of inputs x (status, result r; tried: whether it had candidates) */
static void sweep_record(Sweep *sw, const double *x, int status, const RowResult *r, int tried)
{
    if (sw->wait > 0) --sw->wait;
    if (status != PPSFDA_ROW_OK) {
        sw->rows = 0;
        return;
    }
    int continued = r->path == PPSFDA_PATH_EXTRAPOLATED;
    /* a miss: no zeros from the candidates, or not in two tests (three from a single earlier
     * row, a constant guess): random rows, where the candidates cost more than the octic.
     * Then wait longer before the next try. */
    if (tried && (!continued || r->tests > (sw->used > 1 ? 2 : 3))) {
        sw->wait = sw->backoff;
        sw->backoff = sw->backoff < PPSFDA_BLOCK_ROWS ? 2 * sw->backoff : sw->backoff;
    } else if (tried) {
        sw->backoff = 1;
    }
    /* a cold solve starts a new lane order: the older rows no longer match it */
    int keep = continued ? (sw->rows < SWEEP_ROWS ? sw->rows : SWEEP_ROWS - 1) : 0;
    memmove(sw->zeros[1], sw->zeros[0], (size_t)keep * sizeof sw->zeros[0]);
    memmove(sw->inputs[1], sw->inputs[0], (size_t)keep * sizeof sw->inputs[0]);
    memcpy(sw->zeros[0], r->zeros, sizeof sw->zeros[0]);
    memcpy(sw->inputs[0], x, sizeof sw->inputs[0]);
    sw->rows = keep + 1;
}

int PPSFDA_ENTRY(ppsfda_solve_inputs)(const ppsfda_design *design, const double *inputs, size_t first, size_t count,
                        const ppsfda_batch *out, const volatile int *stop, size_t *done)
{
    if (done != NULL) *done = 0;
    if (design == NULL || out == NULL || (count > 0 && inputs == NULL)) return PPSFDA_CALL_NULL;
    if (count > 0 && !unit_design(design)) return PPSFDA_CALL_NOT_UNIT;
    const double (*fixed)[3];
    Sweep sweep;
    /* a range that starts inside a block first replays the block's earlier rows (not written):
     * the same history, so the same results, however the rows are split (no rows: nothing) */
    for (size_t row = count > 0 ? first - first % PPSFDA_BLOCK_ROWS : first; row < first + count; ++row) {
        if (stop != NULL && row >= first && (row - first) % PPSFDA_STOP_ROWS == 0 && *stop) {  /* between blocks of rows */
            if (done != NULL) *done = row - first;
            return PPSFDA_CALL_STOPPED;
        }
        if (row % PPSFDA_BLOCK_ROWS == 0) sweep_reset(&sweep);
        const double *x = inputs + 3 * row;
        double P[3][3];
        design_lines(design, x, P, &fixed);
        ppsfda_row_result r;
        RowResult unsorted;
        ppsfda_complex guess[W][3], warm[W];
        int tried = sweep_guess(&sweep, x, guess);
        for (int l = 0; l < W && sweep.rows > 0; ++l) warm[l] = sweep.zeros[0][l][1];  /* the previous row's t2 */
        int status = solve_sorted((const double (*)[3])P, fixed, design->d, design->cga,
                                  tried ? (const ppsfda_complex (*)[3])guess : NULL, sweep.rows > 0 ? warm : NULL, &r,
                                  &unsorted);
        sweep_record(&sweep, x, status, &unsorted, tried);
        if (row < first) continue;
        if (out->status) out->status[row] = status;
        if (out->path) out->path[row] = (signed char)r.path;
        if (out->roots) memcpy(out->roots + 2 * PPSFDA_DEGREE * row, r.roots, sizeof r.roots);
        if (out->real) memcpy(out->real + PPSFDA_DEGREE * row, r.real, sizeof r.real);
        if (out->residual) memcpy(out->residual + PPSFDA_DEGREE * row, r.residual, sizeof r.residual);
        if (out->residual_raw) memcpy(out->residual_raw + PPSFDA_DEGREE * row, r.residual_raw, sizeof r.residual_raw);
        if (out->n_real) {
            int k = 0;
            for (int s = 0; s < PPSFDA_DEGREE; ++s) k += r.real[s];
            out->n_real[row] = (signed char)k;
        }
        for (int s = 0; s < PPSFDA_DEGREE; ++s) {
            const double *passive = r.travels[s];
            double *t = out->t ? out->t + 3 * (PPSFDA_DEGREE * row + s) : NULL;
            double *l = out->l ? out->l + 3 * (PPSFDA_DEGREE * row + s) : NULL;
            double *B = out->B ? out->B + 9 * (PPSFDA_DEGREE * row + s) : NULL;
            double vertices[3][3];
            for (int i = 0; i < 3; ++i) {
                double *in = design->actuated_t ? t : l, *pa = design->actuated_t ? l : t;
                if (in) in[i] = x[i];
                if (pa) pa[i] = passive[i];
                for (int c = 0; c < 3; ++c) vertices[i][c] = P[i][c] + passive[i] * fixed[i][c];
            }
            if (B) memcpy(B, vertices, sizeof vertices);
            if (out->rotation || out->position) {
                double R[3][3], origin[3];
                platform_frame((const double (*)[3])vertices, R, origin);
                if (out->rotation) memcpy(out->rotation + 9 * (PPSFDA_DEGREE * row + s), R, sizeof R);
                if (out->position) memcpy(out->position + 3 * (PPSFDA_DEGREE * row + s), origin, sizeof origin);
            }
        }
    }
    if (done != NULL) *done = count;
    return PPSFDA_CALL_DONE;
}
