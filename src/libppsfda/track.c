/* libppsfda's certified step of tracking: ppsfda_track_start, ppsfda_track_step and
 * ppsfda_track_inputs (ppsfda.h).
 *
 * The twin of src/ppsfda_fast/engine/track_step.py (the proof is its docstring) and of
 * engine/balls.py (the rounding model), operation for operation and in the same order, so
 * both give the same bits: the same statuses, sub-steps, s, travels and radii.  Python's
 * max(x, y) is x unless y > x and min(x, y) is x unless y < x (NaN included): maxp and minp
 * below.  Every ball is (midpoint, radius) in round-to-nearest; up() covers the rounding of
 * a radius (BALL_UP, BALL_ETA); the predictions (tangents, Newton, the preconditioner C) are
 * plain doubles and play no part in the proof.
 *
 * Compiled once, with the baseline flags (no instruction-set variants: a step costs far
 * less than a solve); -ffp-contract stays off under -std=c99, so no fused products.  No
 * allocation, no static mutable state: every call is reentrant.
 */
#include <float.h>
#include <math.h>
#include <string.h>

#include "axes.h"
#include "ppsfda.h"

typedef struct {
    double m, r;
} Ball;

/* the unit roundoff of doubles (balls.U) */
#define U_ROUND 0x1p-53

static const int SIDE_I[3] = PPSFDA_SIDE_I, SIDE_J[3] = PPSFDA_SIDE_J;

/* Python's max(a, b) and min(a, b) */
static double maxp(double a, double b) { return b > a ? b : a; }
static double minp(double a, double b) { return b < a ? b : a; }
/* Python's max(v[0], v[1], v[2]) */
static double max3(const double v[3]) { return maxp(maxp(v[0], v[1]), v[2]); }

/* -- balls (engine/balls.py) ------------------------------------------------------------ */

static double up(double x) { return x * PPSFDA_BALL_UP + PPSFDA_BALL_ETA; }
static Ball exact(double x) { Ball b = {x, 0.0}; return b; }
static Ball add(Ball a, Ball b)
{
    double m = a.m + b.m;
    Ball out = {m, up((a.r + b.r) + U_ROUND * fabs(m))};
    return out;
}
static Ball sub(Ball a, Ball b)
{
    double m = a.m - b.m;
    Ball out = {m, up((a.r + b.r) + U_ROUND * fabs(m))};
    return out;
}
static Ball mul(Ball a, Ball b)
{
    double m = a.m * b.m;
    Ball out = {m, up(((fabs(a.m) * b.r + a.r * fabs(b.m)) + a.r * b.r) + U_ROUND * fabs(m))};
    return out;
}
static Ball twice(Ball a) { Ball out = {2.0 * a.m, 2.0 * a.r}; return out; }
static Ball neg(Ball a) { Ball out = {-a.m, a.r}; return out; }
static inline Ball dot3b(const Ball a[3], const Ball b[3]) { return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2])); }
static double mag(Ball a) { return up(fabs(a.m) + a.r); }
static int contains_zero(Ball a) { return fabs(a.m) <= a.r; }

/* -- the segment (track_step.segment) ---------------------------------------------------- */

typedef struct {
    Ball q0[3][3], dq[3][3];  /* Q_k(0) = P0_i - P0_j and dQ_k = Q_k(1) - Q_k(0), balls */
    double q1[3][3];          /* Q_k(1), rounded */
    double u[3][3], d[3];
    double uu[3][3];          /* |u_a . u_b|, upper bounds (the same in every _interval_terms of the step) */
} Segment;

static void make_segment(Segment *seg, const double P0[3][3], const double P1[3][3], const double u[3][3],
                         const double d[3])
{
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int c = 0; c < 3; ++c) {
            Ball a = sub(exact(P0[i][c]), exact(P0[j][c])), b = sub(exact(P1[i][c]), exact(P1[j][c]));
            seg->q0[k][c] = a;
            seg->dq[k][c] = sub(b, a);
            seg->q1[k][c] = b.m;
        }
    }
    memcpy(seg->u, u, sizeof seg->u);
    memcpy(seg->d, d, sizeof seg->d);
    Ball ub[3][3];
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) ub[r][c] = exact(u[r][c]);
    for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) seg->uu[p][q] = mag(dot3b(ub[p], ub[q]));
}

/* -- the predictions: plain doubles ------------------------------------------------------- */

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void lines_at(const Segment *seg, double s, double q[3][3])
{
    for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) q[k][c] = s == 1.0 ? seg->q1[k][c] : seg->q0[k][c].m + s * seg->dq[k][c].m;
}

static void sides(const Segment *seg, const double q[3][3], const double t[3], double v[3][3])
{
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int c = 0; c < 3; ++c) v[k][c] = q[k][c] + t[i] * seg->u[i][c] - t[j] * seg->u[j][c];
    }
}

static void jacobian(const Segment *seg, const double v[3][3], double jac[3][3])
{
    memset(jac, 0, 9 * sizeof(double));
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        jac[k][i] = 2.0 * dot(v[k], seg->u[i]);
        jac[k][j] = -2.0 * dot(v[k], seg->u[j]);
    }
}

/* m^-1 by the adjugate into inv; 0 when it is singular or not finite (track_step._inverse) */
static int inverse(const double m[3][3], double inv[3][3])
{
    double adj[3][3];
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            adj[r][c] = m[(c + 1) % 3][(r + 1) % 3] * m[(c + 2) % 3][(r + 2) % 3]
                        - m[(c + 1) % 3][(r + 2) % 3] * m[(c + 2) % 3][(r + 1) % 3];
    double det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
    if (!(det != 0.0 && isfinite(det))) return 0;
    int finite = 1;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            inv[r][c] = adj[r][c] / det;
            finite &= isfinite(inv[r][c]) != 0;
        }
    return finite;
}

static void times(const double m[3][3], const double x[3], double out[3])
{
    for (int r = 0; r < 3; ++r) out[r] = dot(m[r], x);
}

/* at most `steps` Newton steps at s from t, in place; 0 on a singular Jacobian (_newton) */
static int newton(const Segment *seg, double t[3], double s, int steps)
{
    double q[3][3];
    lines_at(seg, s, q);
    for (int n = 0; n < steps; ++n) {
        double v[3][3], jac[3][3], inv[3][3], f[3], dx[3];
        sides(seg, (const double (*)[3])q, t, v);
        jacobian(seg, (const double (*)[3])v, jac);
        if (!inverse((const double (*)[3])jac, inv)) return 0;
        for (int k = 0; k < 3; ++k) f[k] = dot(v[k], v[k]) - seg->d[k] * seg->d[k];
        times((const double (*)[3])inv, f, dx);
        for (int a = 0; a < 3; ++a) t[a] = t[a] - dx[a];
        double step[3] = {fabs(dx[0]), fabs(dx[1]), fabs(dx[2])}, size[3] = {fabs(t[0]), fabs(t[1]), fabs(t[2])};
        if (max3(step) <= PPSFDA_NEWTON_SETTLED * max3(size)) break;
    }
    return 1;
}

/* dt/ds = -J^-1 dF/ds at (t, s) into dt; 0 on a singular Jacobian (_tangent) */
static int tangent(const Segment *seg, const double t[3], double s, double dt[3])
{
    double q[3][3], v[3][3], jac[3][3], inv[3][3], fs[3], out[3];
    lines_at(seg, s, q);
    sides(seg, (const double (*)[3])q, t, v);
    jacobian(seg, (const double (*)[3])v, jac);
    if (!inverse((const double (*)[3])jac, inv)) return 0;
    for (int k = 0; k < 3; ++k) {
        double dq[3] = {seg->dq[k][0].m, seg->dq[k][1].m, seg->dq[k][2].m};
        fs[k] = 2.0 * dot(v[k], dq);
    }
    times((const double (*)[3])inv, fs, out);
    for (int a = 0; a < 3; ++a) dt[a] = -out[a];
    return 1;
}

/* -- the proof: balls (track_step._interval_terms and after) ------------------------------ */

typedef struct {
    double a[3];       /* |C g0| + h |C g1| + h^2 |C g2| */
    double m0[3][3];   /* |I - C J0| + h |C Jw| */
    double c_abs[3][3];
    double uu[3][3];   /* |u_a . u_b|, upper bounds */
    Ball jac[3][3];    /* J0 widened by h |Jw| */
} Terms;

/* Krawczyk's terms on [s_m - h, s_m + h] for the path c + (s - s_m) v; 0 when mid J0 has no
 * inverse in doubles.  On the path the side vectors are exactly v_k0 + sigma w_k (sigma =
 * s - s_m), so F = g0 + sigma g1 + sigma^2 g2 and J = J0 + sigma Jw + Jy(y), all balls; with
 * C ~ mid(J0)^-1 (any matrix: no part of the proof), k = |C g0| + h |C g1| + h^2 |C g2| +
 * (|I - C J0| + h |C Jw| + |C| |Jy|(rho)) rho (k_bound) bounds Krawczyk's image for every
 * s at once (track_step.py's docstring). */
static int interval_terms(const Segment *seg, double s_m, double h, const double c[3], const double v[3], Terms *out)
{
    Ball vk0[3][3], wk[3][3], ub[3][3], j0[3][3], jw[3][3], g0[3], g1[3], g2[3];
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int col = 0; col < 3; ++col) {
            Ball qm = add(seg->q0[k][col], mul(exact(s_m), seg->dq[k][col]));
            vk0[k][col] = sub(add(qm, mul(exact(c[i]), exact(seg->u[i][col]))), mul(exact(c[j]), exact(seg->u[j][col])));
            wk[k][col] = sub(add(seg->dq[k][col], mul(exact(v[i]), exact(seg->u[i][col]))),
                             mul(exact(v[j]), exact(seg->u[j][col])));
        }
    }
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) {
            ub[r][col] = exact(seg->u[r][col]);
            j0[r][col] = jw[r][col] = exact(0.0);
        }
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        Ball dk = exact(seg->d[k]);
        g0[k] = sub(dot3b(vk0[k], vk0[k]), mul(dk, dk));
        g1[k] = twice(dot3b(vk0[k], wk[k]));
        g2[k] = dot3b(wk[k], wk[k]);
        j0[k][i] = twice(dot3b(vk0[k], ub[i]));
        j0[k][j] = neg(twice(dot3b(vk0[k], ub[j])));
        jw[k][i] = twice(dot3b(wk[k], ub[i]));
        jw[k][j] = neg(twice(dot3b(wk[k], ub[j])));
    }
    double mid[3][3], cm[3][3];
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) mid[r][col] = j0[r][col].m;
    if (!inverse((const double (*)[3])mid, cm)) return 0;
    Ball cb[3][3];
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) cb[r][col] = exact(cm[r][col]);
    for (int r = 0; r < 3; ++r) {
        double m_g0 = mag(dot3b(cb[r], g0)), m_g1 = mag(dot3b(cb[r], g1)), m_g2 = mag(dot3b(cb[r], g2));
        out->a[r] = up((m_g0 + h * m_g1) + (h * h) * m_g2);
    }
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) {
            Ball j0c[3] = {j0[0][col], j0[1][col], j0[2][col]}, jwc[3] = {jw[0][col], jw[1][col], jw[2][col]};
            Ball rc = sub(exact(r == col ? 1.0 : 0.0), dot3b(cb[r], j0c));
            Ball cw = dot3b(cb[r], jwc);
            out->m0[r][col] = up(mag(rc) + h * mag(cw));
        }
    memcpy(out->uu, seg->uu, sizeof out->uu);  /* _interval_terms computes them here: the same bits */
    for (int k = 0; k < 3; ++k)
        for (int col = 0; col < 3; ++col) {
            out->jac[k][col].m = j0[k][col].m;
            out->jac[k][col].r = up(j0[k][col].r + h * mag(jw[k][col]));
        }
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) out->c_abs[r][col] = fabs(cm[r][col]);
    return 1;
}

/* |Jy|(rho) (_jy_bound) */
static void jy_bound(const Terms *terms, const double rho[3], double out[3][3])
{
    memset(out, 0, 9 * sizeof(double));
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k], cols[2] = {i, j};
        for (int n = 0; n < 2; ++n) {
            int col = cols[n];
            out[k][col] = 2.0 * up(rho[i] * terms->uu[i][col] + rho[j] * terms->uu[j][col]);
        }
    }
}

/* k_a, the half-widths of Krawczyk's image around the path (_k_bound) */
static void k_bound(const Terms *terms, const double rho[3], double k[3])
{
    double jy[3][3];
    jy_bound(terms, rho, jy);
    for (int r = 0; r < 3; ++r) {
        double total = terms->a[r];
        for (int col = 0; col < 3; ++col) {
            double cjy = up((terms->c_abs[r][0] * jy[0][col] + terms->c_abs[r][1] * jy[1][col])
                            + terms->c_abs[r][2] * jy[2][col]);
            total = up(total + up(terms->m0[r][col] + cjy) * rho[col]);
        }
        k[r] = total;
    }
}

/* Krawczyk's image in the box's interior: the strict test (0 on NaN) */
static int inside(const double k[3], const double rho[3]) { return k[0] < rho[0] && k[1] < rho[1] && k[2] < rho[2]; }

/* upper bounds of |c + h v - z|, componentwise (_offset) */
static void offset(const double c[3], double h, const double v[3], const double z[3], double out[3])
{
    for (int a = 0; a < 3; ++a) out[a] = mag(sub(add(exact(c[a]), mul(exact(h), exact(v[a]))), exact(z[a])));
}

/* half-widths k of a box z +- k holding the only zero at s within 2 max |C F(z)| of z (a
 * cube), by Krawczyk's test with h = 0; 0 when it fails (_point_enclosure) */
static int point_enclosure(const Segment *seg, double s, const double z[3], double k[3])
{
    Terms terms;
    const double still[3] = {0.0, 0.0, 0.0};
    if (!interval_terms(seg, s, 0.0, z, still, &terms)) return 0;
    double cube = 2.0 * max3(terms.a), rho[3] = {cube, cube, cube};
    k_bound(&terms, rho, k);
    return inside(k, rho);
}

/* whether the determinant's ball of the Jacobian's enclosure jac contains 0 */
static int determinant_holds_zero(const Ball jac[3][3])
{
    Ball minors[3];
    for (int c = 0; c < 3; ++c)
        minors[c] = sub(mul(jac[1][(c + 1) % 3], jac[2][(c + 2) % 3]), mul(jac[1][(c + 2) % 3], jac[2][(c + 1) % 3]));
    return contains_zero(dot3b(jac[0], minors));
}

/* One Krawczyk test on [s_a, s_b] (_sub_interval): 1 with the enclosure z_b +- r_b at s_b of
 * the zero enclosed by z +- r_a at s_a; else 0, with *singular set when the Jacobian's
 * enclosure of the box tried holds a singular matrix. */
static int sub_interval(const Segment *seg, double s_a, double s_m, double s_b, double h, const double z[3],
                        const double r_a[3], double z_b[3], double r_b[3], int *singular)
{
    double slope[3], guess[3], v[3];
    *singular = 1;
    if (!tangent(seg, z, s_a, slope)) return 0;
    for (int a = 0; a < 3; ++a) guess[a] = z[a] + h * slope[a];
    if (!newton(seg, guess, s_m, 1) || !tangent(seg, guess, s_m, v)) return 0;
    Terms terms;
    if (!interval_terms(seg, s_m, h, guess, v, &terms)) return 0;
    /* X(s) = guess + (s - s_m) v +- rho holds E_a at s_a: rho >= |guess - h v - z| + r_a; a
     * cube (one tight component would fail by the others' coupling) */
    double back[3], need[3], k[3];
    offset(guess, -h, v, z, back);
    for (int a = 0; a < 3; ++a) need[a] = up(back[a] + r_a[a]);
    double cube = 2.0 * maxp(max3(terms.a), max3(need)), rho[3] = {cube, cube, cube};
    /* Krawczyk's image of X(s) lies in x~(s) +- k for every s of [s_a, s_b] at once: k < rho
     * proves one zero in each X(s), J regular there, so one continuous path through them */
    k_bound(&terms, rho, k);
    if (!inside(k, rho)) {  /* failed: does the Jacobian's enclosure of the box hold a singular matrix? */
        double jy[3][3];
        Ball box[3][3];
        jy_bound(&terms, rho, jy);
        for (int r = 0; r < 3; ++r)
            for (int col = 0; col < 3; ++col) {
                box[r][col].m = terms.jac[r][col].m;
                box[r][col].r = up(terms.jac[r][col].r + jy[r][col]);
            }
        *singular = determinant_holds_zero((const Ball (*)[3])box);
        return 0;
    }
    *singular = 0;
    for (int a = 0; a < 3; ++a) z_b[a] = guess[a] + h * v[a];
    if (!newton(seg, z_b, s_b, PPSFDA_TRACK_NEWTON_STEPS) || !point_enclosure(seg, s_b, z_b, r_b)) return 0;
    double ahead[3];
    offset(guess, h, v, z_b, ahead);
    for (int a = 0; a < 3; ++a)
        if (!(up(ahead[a] + r_b[a]) <= rho[a])) return 0;  /* E_b inside X(s_b): the same zero */
    return 1;
}

typedef struct {
    int continued, substeps, singular;
    double t[3], radius, s;
} Outcome;

/* Continue the zero within r0 of t0 at s = 0 to s = 1 (track_step.step): sub-intervals with
 * dyadic ends, doubled on success, halved on failure, down to 2^-TRACK_MIN_LEVEL. */
static void step(const Segment *seg, const double t0[3], double r0, Outcome *out)
{
    double s_a = 0.0, z[3] = {t0[0], t0[1], t0[2]}, r_a[3] = {r0, r0, r0}, span = 1.0;
    const double min_step = ldexp(1.0, -PPSFDA_TRACK_MIN_LEVEL);
    int substeps = 0, singular = 0;
    while (s_a < 1.0) {
        span = minp(span, 1.0 - s_a);
        if (span < min_step) break;
        double h = 0.5 * span, s_m = s_a + h, s_b = s_a + span, z_b[3], r_b[3];
        int hit;
        if (!sub_interval(seg, s_a, s_m, s_b, h, z, r_a, z_b, r_b, &hit)) {
            singular = singular || hit;
            span *= 0.5;
            continue;
        }
        memcpy(z, z_b, sizeof z);
        memcpy(r_a, r_b, sizeof r_a);
        s_a = s_b;
        substeps += 1;
        singular = 0;
        span *= 2.0;
    }
    out->continued = !(s_a < 1.0);
    memcpy(out->t, z, sizeof z);
    out->radius = max3(r_a);
    out->s = out->continued ? 1.0 : s_a;
    out->substeps = substeps;
    out->singular = out->continued ? 0 : singular;
}

/* -- the public calls ------------------------------------------------------------------------ */

/* the lines of the design at inputs x: P_i = A_i + x_i moving_i along fixed_i (as
 * Mechanism.lines and ppsfda_solve_inputs: the same operations) */
static void design_lines(const ppsfda_design *design, const double x[3], double P[3][3], const double (**fixed)[3])
{
    const double (*moving)[3] = design->actuated_t ? design->z : design->w;
    *fixed = design->actuated_t ? design->w : design->z;
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) P[i][c] = design->A[i][c] + x[i] * moving[i][c];
}

static int unit_design(const ppsfda_design *design) { return unit_axes(design->w, 3) && unit_axes(design->z, 3); }

int ppsfda_track_start(const ppsfda_design *design, const double inputs[3], const double passive[3],
                       ppsfda_track_state *state)
{
    if (design == NULL || inputs == NULL || passive == NULL || state == NULL) return PPSFDA_CALL_NULL;
    if (!unit_design(design)) return PPSFDA_CALL_NOT_UNIT;
    double P[3][3], k[3];
    const double (*fixed)[3];
    Segment seg;
    design_lines(design, inputs, P, &fixed);
    make_segment(&seg, (const double (*)[3])P, (const double (*)[3])P, fixed, design->d);
    if (!point_enclosure(&seg, 0.0, passive, k)) return PPSFDA_TRACK_UNDECIDED;
    memcpy(state->inputs, inputs, sizeof state->inputs);
    memcpy(state->passive, passive, sizeof state->passive);
    state->radius = max3(k);
    return PPSFDA_TRACK_CONTINUED;
}

/* the verified solve of the design at x (ppsfda_solve_row): its status, and into *count its
 * number of real modes when the status is PPSFDA_ROW_OK */
static int real_modes(const ppsfda_design *design, const double x[3], int *count)
{
    double P[3][3];
    const double (*fixed)[3];
    ppsfda_row_result row;
    design_lines(design, x, P, &fixed);
    int status = ppsfda_solve_row((const double (*)[3])P, fixed, design->d, design->cga, &row);
    *count = 0;
    for (int k = 0; status == PPSFDA_ROW_OK && k < PPSFDA_DEGREE; ++k) *count += row.real[k];
    return status;
}

/* The event of a step that stalled with a singular Jacobian's enclosure: FOLD when both ends
 * are decided in floating point and real modes are lost, NEEDS_EXACT when an end is not
 * decided, else UNDECIDED (or the library's refusal, negative) */
static int stall_event(const ppsfda_design *design, const double x0[3], const double x1[3])
{
    int before, after, s0 = real_modes(design, x0, &before), s1;
    if (s0 < 0) return s0;
    s1 = real_modes(design, x1, &after);
    if (s1 < 0) return s1;
    if (s0 != PPSFDA_ROW_OK || s1 != PPSFDA_ROW_OK) return PPSFDA_TRACK_NEEDS_EXACT;
    return after < before ? PPSFDA_TRACK_FOLD : PPSFDA_TRACK_UNDECIDED;
}

int ppsfda_track_step(const ppsfda_design *design, ppsfda_track_state *state, const double inputs[3],
                      ppsfda_track_result *out)
{
    if (design == NULL || state == NULL || inputs == NULL || out == NULL) return PPSFDA_CALL_NULL;
    if (!unit_design(design)) return PPSFDA_CALL_NOT_UNIT;
    double P0[3][3], P1[3][3];
    const double (*fixed)[3];
    Segment seg;
    Outcome got;
    design_lines(design, state->inputs, P0, &fixed);
    design_lines(design, inputs, P1, &fixed);
    make_segment(&seg, (const double (*)[3])P0, (const double (*)[3])P1, fixed, design->d);
    /* the proof's premise: a zero within state->radius of state->passive.  A NaN or negative
     * radius would be dropped by the max of the first box (maxp, as Python's max): refused */
    int premise = state->radius >= 0.0 && state->radius <= DBL_MAX;
    for (int a = 0; a < 3; ++a) premise &= isfinite(state->passive[a]) != 0;
    if (premise) {
        step(&seg, state->passive, state->radius, &got);
    } else {
        memcpy(got.t, state->passive, sizeof got.t);
        got.radius = state->radius;
        got.continued = got.substeps = got.singular = 0;
        got.s = 0.0;
    }
    int status = PPSFDA_TRACK_CONTINUED;
    if (!got.continued) status = got.singular ? stall_event(design, state->inputs, inputs) : PPSFDA_TRACK_UNDECIDED;
    if (status < 0) return status;
    out->status = status;
    out->substeps = got.substeps;
    out->s = got.s;
    memcpy(out->passive, got.t, sizeof out->passive);
    out->radius = got.radius;
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) {
        double *in = design->actuated_t ? out->t : out->l, *pa = design->actuated_t ? out->l : out->t;
        int ok = status == PPSFDA_TRACK_CONTINUED;
        in[i] = ok ? inputs[i] : NAN;
        pa[i] = ok ? got.t[i] : NAN;
        for (int c = 0; c < 3; ++c) out->B[i][c] = ok ? P1[i][c] + got.t[i] * fixed[i][c] : NAN;
    }
    for (int k = 0; k < 3; ++k) {
        const double *bi = out->B[SIDE_I[k]], *bj = out->B[SIDE_J[k]];
        double e[3] = {bi[0] - bj[0], bi[1] - bj[1], bi[2] - bj[2]};
        worst = maxp(worst, fabs(sqrt(dot(e, e)) - design->d[k]));
    }
    out->residual = status == PPSFDA_TRACK_CONTINUED ? worst : NAN;
    if (status == PPSFDA_TRACK_CONTINUED) {
        memcpy(state->inputs, inputs, sizeof state->inputs);
        memcpy(state->passive, got.t, sizeof state->passive);
        state->radius = got.radius;
    }
    return status;
}

/* row r of the batch's outputs from one step's result */
static void write_row(const ppsfda_track_batch *out, size_t r, const ppsfda_track_result *res)
{
    if (out->substeps) out->substeps[r] = res->substeps;
    if (out->s) out->s[r] = res->s;
    if (out->passive) memcpy(out->passive + 3 * r, res->passive, sizeof res->passive);
    if (out->radius) out->radius[r] = res->radius;
    if (out->t) memcpy(out->t + 3 * r, res->t, sizeof res->t);
    if (out->l) memcpy(out->l + 3 * r, res->l, sizeof res->l);
    if (out->B) memcpy(out->B + 9 * r, res->B, sizeof res->B);
    if (out->residual) out->residual[r] = res->residual;
}

int ppsfda_track_inputs(const ppsfda_design *design, ppsfda_track_state *state, const double *inputs, size_t count,
                        const ppsfda_track_batch *out, const volatile int *stop, size_t *done)
{
    if (done != NULL) *done = 0;
    if (design == NULL || state == NULL || out == NULL || (count > 0 && inputs == NULL)) return PPSFDA_CALL_NULL;
    if (count > 0 && !unit_design(design)) return PPSFDA_CALL_NOT_UNIT;
    ppsfda_track_result skipped;
    skipped.status = PPSFDA_TRACK_NOT_RUN;
    skipped.substeps = 0;
    skipped.s = skipped.radius = skipped.residual = NAN;
    for (int i = 0; i < 3; ++i) {
        skipped.passive[i] = skipped.t[i] = skipped.l[i] = NAN;
        for (int c = 0; c < 3; ++c) skipped.B[i][c] = NAN;
    }
    int result = PPSFDA_CALL_DONE, running = 1;
    for (size_t r = 0; r < count; ++r) {
        if (running && stop != NULL && r % PPSFDA_STOP_ROWS == 0 && *stop) {
            result = PPSFDA_CALL_STOPPED;
            running = 0;
        }
        ppsfda_track_result res;
        int status = running ? ppsfda_track_step(design, state, inputs + 3 * r, &res) : PPSFDA_TRACK_NOT_RUN;
        if (status < 0) return status;  /* the library's refusal (PPSFDA_CALL_ISA): the rows before are written */
        if (out->status) out->status[r] = status;
        write_row(out, r, running ? &res : &skipped);
        if (running && done != NULL) *done = r + 1;
        running = running && status == PPSFDA_TRACK_CONTINUED;
    }
    return result;
}
