/* libppsfda's certified step of tracking: ppsfda_track_start, ppsfda_track_step and
 * ppsfda_track_inputs (ppsfda.h).
 *
 * The twin of src/ppsfda_fast/engine/track_step.py (the proof is its docstring) and of
 * engine/balls.py (the rounding model), operation for operation and in the same order, so
 * both give the same bits: the same statuses, sub-steps, s, travels and radii.  Python's
 * max(x, y) is x unless y > x and min(x, y) is x unless y < x (NaN included): maxp and minp
 * below.  Every quantity of the proof is a midpoint in round-to-nearest doubles with a radius
 * by an a-priori bound (G = TRACK_GAMMA >= Higham's gamma_8 times the absolute-value twin,
 * plus the operands' radii; track_step.py's "Rounding", R1-R6, with each function's count of
 * roundings); up() covers the rounding of a radius (BALL_UP, BALL_ETA).  The Segment's sides
 * and _offset's are balls (balls.py).  The predictions (tangents, Newton, the
 * preconditioner C) are plain doubles and play no part in the proof.  Beyond
 * 2^+-PPSFDA_TRACK_SCALE_FREE the step runs in units scaled by a power of two
 * (track_step.py's "Units": scale_exponent, rescale).
 *
 * Compiled once, with the baseline flags (no instruction-set variants: a step costs far
 * less than a solve); -ffp-contract stays off under -std=c99, so no fused products.  No
 * allocation, no static mutable state: every call is reentrant.
 */
#include <float.h>
#include <math.h>
#include <stdlib.h>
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
PPSFDA_ALWAYS_INLINE double maxp(double a, double b) { return b > a ? b : a; }
PPSFDA_ALWAYS_INLINE double minp(double a, double b) { return b < a ? b : a; }
/* Python's max(v[0], v[1], v[2]) */
PPSFDA_ALWAYS_INLINE double max3(const double v[3]) { return maxp(maxp(v[0], v[1]), v[2]); }

/* -- balls (engine/balls.py) ------------------------------------------------------------ */

PPSFDA_ALWAYS_INLINE double up(double x) { return x * PPSFDA_BALL_UP + PPSFDA_BALL_ETA; }
PPSFDA_ALWAYS_INLINE Ball exact(double x) { Ball b = {x, 0.0}; return b; }
PPSFDA_ALWAYS_INLINE Ball add(Ball a, Ball b)
{
    double m = a.m + b.m;
    Ball out = {m, up((a.r + b.r) + U_ROUND * fabs(m))};
    return out;
}
PPSFDA_ALWAYS_INLINE Ball sub(Ball a, Ball b)
{
    double m = a.m - b.m;
    Ball out = {m, up((a.r + b.r) + U_ROUND * fabs(m))};
    return out;
}
PPSFDA_ALWAYS_INLINE Ball mul(Ball a, Ball b)
{
    double m = a.m * b.m;
    Ball out = {m, up(((fabs(a.m) * b.r + a.r * fabs(b.m)) + a.r * b.r) + U_ROUND * fabs(m))};
    return out;
}
static inline Ball dot3b(const Ball a[3], const Ball b[3]) { return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2])); }
PPSFDA_ALWAYS_INLINE double mag(Ball a) { return up(fabs(a.m) + a.r); }
static int contains_zero(Ball a) { return fabs(a.m) <= a.r; }

/* -- the segment (track_step.segment) ---------------------------------------------------- */

/* Higham's gamma_8 or more (track_step.G; the docstring's "Rounding", R3) */
#define G_ROUND PPSFDA_TRACK_GAMMA

typedef struct {
    double q0m[3][3], q0r[3][3];  /* Q_k(0) = P0_i - P0_j, rounded, and its rounding (a ball) */
    double dqm[3][3], dqr[3][3];  /* dQ_k = Q_k(1) - Q_k(0), and its bound (a ball) */
    double q1[3][3];              /* Q_k(1), rounded: the predictions at s = 1 */
    double u[3][3], d[3];
    double uu[3][3];              /* |u_a . u_b|, upper bounds */
    int scale;                    /* e: the fields above are of the lines 2^-e P and sides 2^-e d */
} Segment;

/* an upper bound of |a . b|: |fl(a . b)| + G sum |fl(a_c b_c)| (track_step._dot_bound) */
PPSFDA_ALWAYS_INLINE double dot_bound(const double a[3], const double b[3])
{
    double p0 = a[0] * b[0], p1 = a[1] * b[1], p2 = a[2] * b[2];
    return up(fabs((p0 + p1) + p2) + G_ROUND * ((fabs(p0) + fabs(p1)) + fabs(p2)));
}

/* The e of track_step.py's "Units" for the lines P0, P1 and sides d: 0 while their largest
 * magnitude 2^e (frexp) has |e| <= PPSFDA_TRACK_SCALE_FREE, or is not finite and positive,
 * or when a value scaled by 2^-e would not be exact; else e (_scale_exponent; the order of
 * the values changes neither the max, NaN skipped, nor the test) */
/* a largest magnitude 2^(e-1) <= top < 2^e with |e| <= PPSFDA_TRACK_SCALE_FREE: scale_exponent's
 * common case, without frexp */
static int in_free_band(double top)
{
    return top >= ldexp(1.0, -PPSFDA_TRACK_SCALE_FREE - 1) && top < ldexp(1.0, PPSFDA_TRACK_SCALE_FREE);
}

static int scale_exponent(const double P0[3][3], const double P1[3][3], const double d[3])
{
    double lane[3] = {0.0, 0.0, 0.0};  /* three independent maxima (the latency of one chain) */
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) lane[c] = maxp(maxp(lane[c], fabs(P0[i][c])), fabs(P1[i][c]));
    double top = maxp(maxp(lane[0], fabs(d[0])), maxp(maxp(lane[1], fabs(d[1])), maxp(lane[2], fabs(d[2]))));
    if (in_free_band(top)) return 0;
    if (!(0.0 < top && top <= DBL_MAX)) return 0;
    int e;
    frexp(top, &e);
    if (abs(e) <= PPSFDA_TRACK_SCALE_FREE) return 0;
    for (int i = 0; i < 3; ++i) {
        for (int c = 0; c < 3; ++c)
            if (ldexp(ldexp(P0[i][c], -e), e) != P0[i][c] || ldexp(ldexp(P1[i][c], -e), e) != P1[i][c]) return 0;
        if (ldexp(ldexp(d[i], -e), e) != d[i]) return 0;
    }
    return e;
}

/* t and r times 2^e into out and *radius: a zero within r of t is, times 2^e, within
 * *radius of out; exact, or the radius is the next double up (_rescale) */
static void rescale(const double t[3], double r, int e, double out[3], double *radius)
{
    if (e == 0) {
        memcpy(out, t, 3 * sizeof(double));
        *radius = r;
        return;
    }
    int exact_all = 1;
    for (int a = 0; a < 3; ++a) {
        out[a] = ldexp(t[a], e);
        exact_all &= ldexp(out[a], -e) == t[a];
    }
    *radius = ldexp(r, e);
    exact_all &= ldexp(*radius, -e) == r;
    if (!exact_all) *radius = nextafter(*radius, INFINITY);
}

static void make_segment(Segment *seg, const double P0_given[3][3], const double P1_given[3][3], const double u[3][3],
                         const double d_given[3])
{
    double P0_scaled[3][3], P1_scaled[3][3], d_scaled[3];
    const double (*P0)[3] = P0_given, (*P1)[3] = P1_given, *d = d_given;
    int e = scale_exponent(P0_given, P1_given, d_given);
    if (e != 0) {  /* exact (scale_exponent) */
        for (int i = 0; i < 3; ++i) {
            for (int c = 0; c < 3; ++c) {
                P0_scaled[i][c] = ldexp(P0_given[i][c], -e);
                P1_scaled[i][c] = ldexp(P1_given[i][c], -e);
            }
            d_scaled[i] = ldexp(d_given[i], -e);
        }
        P0 = (const double (*)[3])P0_scaled;
        P1 = (const double (*)[3])P1_scaled;
        d = d_scaled;
    }
    seg->scale = e;
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int c = 0; c < 3; ++c) {
            Ball a = sub(exact(P0[i][c]), exact(P0[j][c])), b = sub(exact(P1[i][c]), exact(P1[j][c]));
            Ball dq = sub(b, a);
            seg->q0m[k][c] = a.m;
            seg->q0r[k][c] = a.r;
            seg->dqm[k][c] = dq.m;
            seg->dqr[k][c] = dq.r;
            seg->q1[k][c] = b.m;
        }
    }
    memcpy(seg->u, u, sizeof seg->u);
    memcpy(seg->d, d, sizeof seg->d);
    for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) seg->uu[p][q] = dot_bound(u[p], u[q]);
}

/* -- the predictions: plain doubles ------------------------------------------------------- */

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

PPSFDA_ALWAYS_INLINE void lines_at(const Segment *seg, double s, double q[3][3])
{
    for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) q[k][c] = s == 1.0 ? seg->q1[k][c] : seg->q0m[k][c] + s * seg->dqm[k][c];
}

PPSFDA_ALWAYS_INLINE void sides(const Segment *seg, const double q[3][3], const double t[3], double v[3][3])
{
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int c = 0; c < 3; ++c) v[k][c] = q[k][c] + t[i] * seg->u[i][c] - t[j] * seg->u[j][c];
    }
}

PPSFDA_ALWAYS_INLINE void jacobian(const Segment *seg, const double v[3][3], double jac[3][3])
{
    memset(jac, 0, 9 * sizeof(double));
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        jac[k][i] = 2.0 * dot(v[k], seg->u[i]);
        jac[k][j] = -2.0 * dot(v[k], seg->u[j]);
    }
}

/* m^-1 into inv of a matrix of the Jacobian's cyclic sparsity (row k nonzero in the columns
 * k, k + 1 only: jacobian's and jacobian_rows' midpoints): each cofactor one product, det =
 * a0 a1 a2 + b0 b1 b2 (adjugate_r, axes.h), the adjugate times one reciprocal of
 * det; 0 when det is 0 or not finite, or an entry is not finite (track_step._inverse) */
PPSFDA_ALWAYS_INLINE int inverse(const double m[3][3], double inv[3][3])
{
    double adj[3][3], det = adjugate_r(m, adj);
    if (!(det != 0.0 && isfinite(det))) return 0;
    double scale = 1.0 / det;
    int finite = 1;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            inv[r][c] = adj[r][c] * scale;
            finite &= isfinite(inv[r][c]) != 0;
        }
    return finite;
}

PPSFDA_ALWAYS_INLINE void times(const double m[3][3], const double x[3], double out[3])
{
    for (int r = 0; r < 3; ++r) out[r] = dot(m[r], x);
}

/* at most `steps` (>= 1) Newton steps at s from t, in place, until a step, or the next one
 * predicted (PPSFDA_NEWTON_AHEAD), is settled, and the J^-1 of the last step into inv; 0 on a
 * singular Jacobian (_newton) */
static int newton(const Segment *seg, double t[3], double s, int steps, double inv[3][3])
{
    double q[3][3];
    lines_at(seg, s, q);
    for (int n = 0; n < steps; ++n) {
        double v[3][3], jac[3][3], f[3], dx[3];
        sides(seg, (const double (*)[3])q, t, v);
        jacobian(seg, (const double (*)[3])v, jac);
        if (!inverse((const double (*)[3])jac, inv)) return 0;
        for (int k = 0; k < 3; ++k) f[k] = dot(v[k], v[k]) - seg->d[k] * seg->d[k];
        times((const double (*)[3])inv, f, dx);
        for (int a = 0; a < 3; ++a) t[a] = t[a] - dx[a];
        double step[3] = {fabs(dx[0]), fabs(dx[1]), fabs(dx[2])}, size[3] = {fabs(t[0]), fabs(t[1]), fabs(t[2])};
        double rows[3], largest = max3(step), settled = PPSFDA_NEWTON_SETTLED * max3(size);
        for (int r = 0; r < 3; ++r) rows[r] = (fabs(inv[r][0]) + fabs(inv[r][1])) + fabs(inv[r][2]);
        if (largest <= settled || PPSFDA_NEWTON_AHEAD * max3(rows) * (largest * largest) <= settled) break;
    }
    return 1;
}

/* dt/ds = -J^-1 dF/ds at (t, s) into dt, dF_k/ds = 2 v_k . dQ_k, and that J^-1 into c; 0 on
 * a singular Jacobian (_tangent, _slope) */
static int tangent(const Segment *seg, const double t[3], double s, double dt[3], double c[3][3])
{
    double q[3][3], v[3][3], jac[3][3], fs[3], out[3];
    lines_at(seg, s, q);
    sides(seg, (const double (*)[3])q, t, v);
    jacobian(seg, (const double (*)[3])v, jac);
    if (!inverse((const double (*)[3])jac, c)) return 0;
    for (int k = 0; k < 3; ++k) fs[k] = 2.0 * dot(v[k], seg->dqm[k]);
    times((const double (*)[3])c, fs, out);
    for (int a = 0; a < 3; ++a) dt[a] = -out[a];
    return 1;
}

/* -- the proof: midpoints in doubles, radii by a-priori bounds (track_step's "Rounding") --- */

/* v_k0 = Q_k(0) + s_m dQ_k + c_i u_i - c_j u_j: midpoints ((q + a) + b) - e and radii
 * (q0r + s_m dqr) + G (((|q| + |a|) + |b|) + |e|) (_side_vectors: k + j <= 5) */
PPSFDA_ALWAYS_INLINE void side_vectors(const Segment *seg, double s_m, const double c[3], double vm[3][3], double vr[3][3])
{
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int col = 0; col < 3; ++col) {
            double a = s_m * seg->dqm[k][col], b = c[i] * seg->u[i][col], e = c[j] * seg->u[j][col];
            double q = seg->q0m[k][col];
            vm[k][col] = ((q + a) + b) - e;
            vr[k][col] = up((seg->q0r[k][col] + s_m * seg->dqr[k][col])
                            + G_ROUND * (((fabs(q) + fabs(a)) + fabs(b)) + fabs(e)));
        }
    }
}

/* w_k = dQ_k + v_i u_i - v_j u_j: midpoints (q + b) - e and radii dqr + G ((|q| + |b|) + |e|)
 * (_side_slopes: k + j <= 4) */
PPSFDA_ALWAYS_INLINE void side_slopes(const Segment *seg, const double v[3], double wm[3][3], double wr[3][3])
{
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int col = 0; col < 3; ++col) {
            double b = v[i] * seg->u[i][col], e = v[j] * seg->u[j][col];
            double q = seg->dqm[k][col];
            wm[k][col] = (q + b) - e;
            wr[k][col] = up(seg->dqr[k][col] + G_ROUND * ((fabs(q) + fabs(b)) + fabs(e)));
        }
    }
}

/* |x|^2 - d^2 over x in m +- r: midpoint sq - dd and radius spread + G (sq + dd), the spread
 * sum (2 |m_c| + r_c) r_c (_square: k + j <= 7) */
PPSFDA_ALWAYS_INLINE void square(const double m[3], const double r[3], double d, double *mid, double *rad)
{
    double dd = d * d;
    double sq = (m[0] * m[0] + m[1] * m[1]) + m[2] * m[2];
    double spread = ((2.0 * fabs(m[0]) + r[0]) * r[0] + (2.0 * fabs(m[1]) + r[1]) * r[1])
                    + (2.0 * fabs(m[2]) + r[2]) * r[2];
    *mid = sq - dd;
    *rad = up(spread + G_ROUND * (sq + dd));
}

/* J_ki = 2 x_k . u_i, J_kj = -2 x_k . u_j over x_k in m_k +- r_k, exact zeros elsewhere:
 * midpoints and radii 2 sum_c |u_c| (r_c + G |m_c|) (_jacobian_rows: k <= 3) */
PPSFDA_ALWAYS_INLINE void jacobian_rows(const Segment *seg, const double m[3][3], const double r[3][3], double jm[3][3],
                          double jr[3][3])
{
    memset(jm, 0, 9 * sizeof(double));
    memset(jr, 0, 9 * sizeof(double));
    for (int k = 0; k < 3; ++k) {
        int cols[2] = {SIDE_I[k], SIDE_J[k]};
        const double sign[2] = {2.0, -2.0};
        double t[3];
        for (int c = 0; c < 3; ++c) t[c] = r[k][c] + G_ROUND * fabs(m[k][c]);
        for (int n = 0; n < 2; ++n) {
            const double *u = seg->u[cols[n]];
            jm[k][cols[n]] = sign[n] * dot(m[k], u);
            jr[k][cols[n]] = 2.0 * up((fabs(u[0]) * t[0] + fabs(u[1]) * t[1]) + fabs(u[2]) * t[2]);
        }
    }
}

/* 2 x . y over x in m +- r, y in n +- q: midpoint and radius (_product: k + j <= 4) */
PPSFDA_ALWAYS_INLINE void product(const double m[3], const double r[3], const double n[3], const double q[3], double *mid,
                    double *rad)
{
    double p[3] = {m[0] * n[0], m[1] * n[1], m[2] * n[2]}, spread[3];
    for (int c = 0; c < 3; ++c) spread[c] = fabs(m[c]) * q[c] + r[c] * (fabs(n[c]) + q[c]);
    double rounding = G_ROUND * ((fabs(p[0]) + fabs(p[1])) + fabs(p[2]));
    *mid = 2.0 * ((p[0] + p[1]) + p[2]);
    *rad = 2.0 * up(((spread[0] + spread[1]) + spread[2]) + rounding);
}

/* an upper bound of |diagonal - c . x| over x in m +- r, diagonal 0 or 1:
 * |mid| + G diagonal + sum |c_a| (r_a + G |m_a|) (_row_magnitude: k <= 4) */
PPSFDA_ALWAYS_INLINE double row_magnitude(const double c[3], const double m[3], const double r[3], double diagonal)
{
    double mid = diagonal - ((c[0] * m[0] + c[1] * m[1]) + c[2] * m[2]);
    double spread = (fabs(c[0]) * (r[0] + G_ROUND * fabs(m[0])) + fabs(c[1]) * (r[1] + G_ROUND * fabs(m[1])))
                    + fabs(c[2]) * (r[2] + G_ROUND * fabs(m[2]));
    return up((fabs(mid) + G_ROUND * diagonal) + spread);
}

/* row_magnitude of column col of a Jacobian m +- r of the distance equations: its entries of
 * the sides col (as i) and col - 1 (as j); the third, an exact zero, left out
 * (_column_magnitude: k <= 3) */
PPSFDA_ALWAYS_INLINE double column_magnitude(const double c[3], const double m[3][3], const double r[3][3], int col,
                               double diagonal)
{
    int k = col, n = (col + 2) % 3;
    double mid = diagonal - (c[k] * m[k][col] + c[n] * m[n][col]);
    double spread = fabs(c[k]) * (r[k][col] + G_ROUND * fabs(m[k][col]))
                    + fabs(c[n]) * (r[n][col] + G_ROUND * fabs(m[n][col]));
    return up((fabs(mid) + G_ROUND * diagonal) + spread);
}

typedef struct {
    double a[3];       /* |C g0| + h |C g1| + h^2 |C g2| */
    double m0[3][3];   /* |I - C J0| + h |C Jw| */
    double c_abs[3][3];
    double j0m[3][3], j0r[3][3];  /* J0's midpoint and radius */
    double jwm[3][3], jwr[3][3];  /* Jw's (zeros for a point test) */
    double h;
} Terms;

/* Krawczyk's terms on [s_m - h, s_m + h] for the path c + (s - s_m) v (v NULL: the point test
 * at s_m, h 0), with the preconditioner cm (NULL: mid J0^-1); 0 when that has no inverse in
 * doubles.  On the path the side vectors are exactly v_k0 + sigma w_k (sigma = s - s_m), so
 * F = g0 + sigma g1 + sigma^2 g2 and J = J0 + sigma Jw + Jy(y), each a midpoint and a radius;
 * with C any matrix (no part of the proof), k = |C g0| + h |C g1| + h^2 |C g2| + (|I - C J0| +
 * h |C Jw| + |C| |Jy|(rho)) rho (k_bound) bounds Krawczyk's image for every s at once
 * (track_step.py's docstring; _interval_terms). */
static int interval_terms(const Segment *seg, double s_m, double h, const double c[3], const double v[3],
                          const double cm_given[3][3], Terms *out)
{
    double vm[3][3], vr[3][3], own[3][3], g0m[3], g0r[3];
    const double (*cm)[3] = cm_given;
    side_vectors(seg, s_m, c, vm, vr);
    jacobian_rows(seg, (const double (*)[3])vm, (const double (*)[3])vr, out->j0m, out->j0r);
    if (cm == NULL) {
        if (!inverse((const double (*)[3])out->j0m, own)) return 0;
        cm = (const double (*)[3])own;
    }
    for (int k = 0; k < 3; ++k) square(vm[k], vr[k], seg->d[k], &g0m[k], &g0r[k]);
    out->h = h;
    if (v == NULL) {
        memset(out->jwm, 0, sizeof out->jwm);
        memset(out->jwr, 0, sizeof out->jwr);
        for (int r = 0; r < 3; ++r) out->a[r] = row_magnitude(cm[r], g0m, g0r, 0.0);
        for (int r = 0; r < 3; ++r)
            for (int col = 0; col < 3; ++col)
                out->m0[r][col] = column_magnitude(cm[r], (const double (*)[3])out->j0m,
                                                   (const double (*)[3])out->j0r, col, r == col ? 1.0 : 0.0);
    } else {
        double wm[3][3], wr[3][3], g1m[3], g1r[3], g2m[3], g2r[3];
        side_slopes(seg, v, wm, wr);
        jacobian_rows(seg, (const double (*)[3])wm, (const double (*)[3])wr, out->jwm, out->jwr);
        for (int k = 0; k < 3; ++k) {
            product(vm[k], vr[k], wm[k], wr[k], &g1m[k], &g1r[k]);
            square(wm[k], wr[k], 0.0, &g2m[k], &g2r[k]);
        }
        for (int r = 0; r < 3; ++r) {
            double m_g0 = row_magnitude(cm[r], g0m, g0r, 0.0), m_g1 = row_magnitude(cm[r], g1m, g1r, 0.0);
            double m_g2 = row_magnitude(cm[r], g2m, g2r, 0.0);
            out->a[r] = up((m_g0 + h * m_g1) + (h * h) * m_g2);
        }
        for (int r = 0; r < 3; ++r)
            for (int col = 0; col < 3; ++col)
                out->m0[r][col] = up(column_magnitude(cm[r], (const double (*)[3])out->j0m,
                                                      (const double (*)[3])out->j0r, col, r == col ? 1.0 : 0.0)
                                     + h * column_magnitude(cm[r], (const double (*)[3])out->jwm,
                                                            (const double (*)[3])out->jwr, col, 0.0));
    }
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) out->c_abs[r][col] = fabs(cm[r][col]);
    return 1;
}

/* |Jy|(rho) (_jy_bound) */
PPSFDA_ALWAYS_INLINE void jy_bound(const Segment *seg, const double rho[3], double out[3][3])
{
    memset(out, 0, 9 * sizeof(double));
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k], cols[2] = {i, j};
        for (int n = 0; n < 2; ++n) {
            int col = cols[n];
            out[k][col] = 2.0 * up(rho[i] * seg->uu[i][col] + rho[j] * seg->uu[j][col]);
        }
    }
}

/* k_a, the half-widths of Krawczyk's image around the path (_k_bound) */
PPSFDA_ALWAYS_INLINE void k_bound(const Segment *seg, const Terms *terms, const double rho[3], double k[3])
{
    double jy[3][3];
    jy_bound(seg, rho, jy);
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

/* upper bounds of |c + h v - z| for every h of the ball h (exact(h) for a double), componentwise (_offset) */
PPSFDA_ALWAYS_INLINE void offset(const double c[3], Ball h, const double v[3], const double z[3], double out[3])
{
    for (int a = 0; a < 3; ++a) out[a] = mag(sub(add(exact(c[a]), mul(h, exact(v[a]))), exact(z[a])));
}

/* half-widths k of a box z +- k holding the only zero at s within 2 max |C F(z)| of z (a
 * cube), by Krawczyk's test with h = 0 and the preconditioner cm (NULL: mid J0^-1); 0 when
 * it fails (_point_enclosure) */
static int point_enclosure(const Segment *seg, double s, const double z[3], const double cm[3][3], double k[3])
{
    Terms terms;
    if (!interval_terms(seg, s, 0.0, z, NULL, cm, &terms)) return 0;
    double cube = 2.0 * max3(terms.a), rho[3] = {cube, cube, cube};
    k_bound(seg, &terms, rho, k);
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

/* whether the Jacobian's enclosure over the boxes X(s), j0m +- (j0r + h (|jwm| + jwr) +
 * |Jy|(rho)), holds a singular matrix (_enclosure_singular) */
static int enclosure_singular(const Segment *seg, const Terms *terms, const double rho[3])
{
    double jy[3][3];
    Ball box[3][3];
    jy_bound(seg, rho, jy);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            box[r][c].m = terms->j0m[r][c];
            box[r][c].r = up(up(terms->j0r[r][c] + terms->h * up(fabs(terms->jwm[r][c]) + terms->jwr[r][c]))
                             + jy[r][c]);
        }
    return determinant_holds_zero((const Ball (*)[3])box);
}

/* One Krawczyk test on [s_m - h, s_b] (_sub_interval), from the enclosure z +- r_a at
 * s_a = s_m - h where the path's tangent is slope and cm the inverse of J (tangent); retry: a
 * try from s_a has failed already.  1 with the enclosure z_b +- r_b at s_b; else 0, with
 * *singular set when the Jacobian's enclosure of the box tried holds a singular matrix. */
static int sub_interval(const Segment *seg, double s_m, double s_b, double h, const double z[3], const double r_a[3],
                        const double slope[3], const double cm_a[3][3], int retry, double z_b[3], double r_b[3],
                        int *singular)
{
    /* The predicted path guess + (s - s_m) v and the preconditioner C: predictions only;
     * Krawczyk's bound holds for any C and any path (track_step.py's docstring).  The first
     * try from s_a: the tangent line from s_a (guess = z + h slope, v = slope) and C = cm_a, J^-1
     * at s_a.  The tries after a failure: guess one Newton step at s_m from there, v and C the
     * tangent and J^-1 at (guess, s_m). */
    double guess[3], own_v[3], own_cm[3][3];
    const double *v = slope;
    const double (*cm)[3] = cm_a;
    *singular = 1;
    for (int a = 0; a < 3; ++a) guess[a] = z[a] + h * slope[a];
    if (retry) {
        if (!newton(seg, guess, s_m, 1, own_cm) || !tangent(seg, guess, s_m, own_v, own_cm)) return 0;
        v = own_v;
        cm = (const double (*)[3])own_cm;
    }
    Terms terms;
    (void)interval_terms(seg, s_m, h, guess, v, cm, &terms);  /* cm given: nothing to invert, never 0 */
    /* X(s) = guess + (s - s_m) v +- rho holds E_a at s_a: rho >= |guess - h v - z| + r_a; a
     * cube (one tight component would fail by the others' coupling) */
    double back[3], need[3], k[3];
    offset(guess, exact(-h), v, z, back);
    for (int a = 0; a < 3; ++a) need[a] = up(back[a] + r_a[a]);
    double cube = 2.0 * maxp(max3(terms.a), max3(need)), rho[3] = {cube, cube, cube};
    /* Krawczyk's image of X(s) lies in x~(s) +- k for every s of [s_a, s_b] at once: k < rho
     * proves one zero in each X(s), J regular there, so one continuous path through them */
    k_bound(seg, &terms, rho, k);
    if (!inside(k, rho)) {  /* failed: does the Jacobian's enclosure of the box hold a singular matrix? */
        *singular = enclosure_singular(seg, &terms, rho);
        return 0;
    }
    *singular = 0;
    for (int a = 0; a < 3; ++a) z_b[a] = guess[a] + h * v[a];
    /* the point test at s_b preconditioned by the J^-1 of Newton's last step there (a prediction) */
    double cm_b[3][3];
    if (!newton(seg, z_b, s_b, PPSFDA_TRACK_NEWTON_STEPS, cm_b)
        || !point_enclosure(seg, s_b, z_b, (const double (*)[3])cm_b, r_b))
        return 0;
    double ahead[3];
    offset(guess, exact(h), v, z_b, ahead);
    for (int a = 0; a < 3; ++a)
        if (!(up(ahead[a] + r_b[a]) <= rho[a])) return 0;  /* E_b inside X(s_b): the same zero */
    return 1;
}

typedef struct {
    int continued, substeps, singular;
    double t[3], radius, s;
} Outcome;

/* Continue the zero within r0 of t0 at s = 0 to s = 1 (track_step.step): sub-intervals with
 * dyadic ends, doubled on success, halved on failure, down to 2^-TRACK_MIN_LEVEL and for at most
 * TRACK_MAX_SUBSTEPS sub-intervals; the tangent at (z, s_a) and that J^-1 are computed once for
 * the tries from there (retry: one has failed).  Runs in the segment's units, t0, r0 and
 * out->t, out->radius in the units given (rescale). */
static void step(const Segment *seg, const double t0[3], double r0, Outcome *out)
{
    double s_a = 0.0, z[3], r, span = 1.0, slope[3], cm[3][3];
    rescale(t0, r0, -seg->scale, z, &r);
    double r_a[3] = {r, r, r};
    const double min_step = ldexp(1.0, -PPSFDA_TRACK_MIN_LEVEL);
    int substeps = 0, singular = 0, have_slope = 0, retry = 0;
    while (s_a < 1.0) {
        span = minp(span, 1.0 - s_a);
        if (span < min_step || substeps >= PPSFDA_TRACK_MAX_SUBSTEPS) break; /* the floor, or the bound on a step's work */
        if (!have_slope) {
            if (!tangent(seg, z, s_a, slope, cm)) {
                singular = 1;
                span *= 0.5;
                continue;
            }
            have_slope = 1;
        }
        double h = 0.5 * span, s_m = s_a + h, s_b = s_a + span, z_b[3], r_b[3];
        int hit;
        if (!sub_interval(seg, s_m, s_b, h, z, r_a, slope, (const double (*)[3])cm, retry, z_b, r_b, &hit)) {
            singular = singular || hit;
            retry = 1;
            span *= 0.5;
            continue;
        }
        memcpy(z, z_b, sizeof z);
        memcpy(r_a, r_b, sizeof r_a);
        have_slope = 0;
        s_a = s_b;
        substeps += 1;
        singular = 0;
        retry = 0;
        span *= 2.0;
    }
    out->continued = !(s_a < 1.0);
    if (substeps > 0) {
        rescale(z, max3(r_a), seg->scale, out->t, &out->radius);
    } else {  /* nothing proved: the enclosure given */
        memcpy(out->t, t0, sizeof out->t);
        out->radius = r0;
    }
    out->s = out->continued ? 1.0 : s_a;
    out->substeps = substeps;
    out->singular = out->continued ? 0 : singular;
}

/* -- the public calls ------------------------------------------------------------------------ */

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
    /* the point test in the segment's units, there and back (track_step.enclose) */
    double z[3], back[3], unused, radius;
    rescale(passive, 0.0, -seg.scale, z, &unused);
    if (!point_enclosure(&seg, 0.0, z, NULL, k)) return PPSFDA_TRACK_UNDECIDED;
    rescale(z, max3(k), seg.scale, back, &radius);
    for (int a = 0; a < 3; ++a)
        if (back[a] != passive[a]) return PPSFDA_TRACK_UNDECIDED;  /* not back exactly */
    memcpy(state->inputs, inputs, sizeof state->inputs);
    memcpy(state->passive, passive, sizeof state->passive);
    state->radius = radius;
    memset(&state->tube, 0, sizeof state->tube);  /* no tube yet */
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
 * are decided in floating point and real modes are lost; UNDECIDED when an end's modes are
 * not computable in doubles (PPSFDA_ROW_NOT_FINITE, PPSFDA_ROW_PARALLEL: the exact path
 * cannot count them either) or no real mode is lost; else NEEDS_EXACT (an end is
 * PPSFDA_ROW_EXACT); or the library's refusal (negative) */
static int stall_event(const ppsfda_design *design, const double x0[3], const double x1[3])
{
    int before, after, s0 = real_modes(design, x0, &before), s1;
    if (s0 < 0) return s0;
    s1 = real_modes(design, x1, &after);
    if (s1 < 0) return s1;
    if (s0 == PPSFDA_ROW_NOT_FINITE || s0 == PPSFDA_ROW_PARALLEL || s1 == PPSFDA_ROW_NOT_FINITE
        || s1 == PPSFDA_ROW_PARALLEL)
        return PPSFDA_TRACK_UNDECIDED;
    if (s0 != PPSFDA_ROW_OK || s1 != PPSFDA_ROW_OK) return PPSFDA_TRACK_NEEDS_EXACT;
    return after < before ? PPSFDA_TRACK_FOLD : PPSFDA_TRACK_UNDECIDED;
}

/* inputs finite and at most PPSFDA_MAX_MAGNITUDE (as api's as_inputs), and their lines P1 finite */
static int inputs_in_range(const double inputs[3], const double P1[3][3])
{
    /* 0 P is 0 for a finite P and NaN otherwise, so the sum is 0 exactly when every P is finite */
    double zero[3];
    for (int c = 0; c < 3; ++c) zero[c] = (0.0 * P1[0][c] + 0.0 * P1[1][c]) + 0.0 * P1[2][c];
    return (fabs(inputs[0]) <= PPSFDA_MAX_MAGNITUDE) & (fabs(inputs[1]) <= PPSFDA_MAX_MAGNITUDE)
           & (fabs(inputs[2]) <= PPSFDA_MAX_MAGNITUDE) & ((zero[0] + zero[1]) + zero[2] == 0.0);
}

/* the proof's premise: a zero within state->radius of state->passive.  A NaN or negative
 * radius would be dropped by the max of the first box (maxp, as Python's max): refused */
static int premise(const ppsfda_track_state *state)
{
    int holds = state->radius >= 0.0 && state->radius <= DBL_MAX;
    for (int a = 0; a < 3; ++a) holds &= isfinite(state->passive[a]) != 0;
    return holds;
}

/* *out from a step's outcome at the inputs of lines P1 (along fixed) and its status; on
 * PPSFDA_TRACK_CONTINUED *state moves there */
static void write_result(const ppsfda_design *design, ppsfda_track_state *state, const double inputs[3],
                         const double P1[3][3], const double (*fixed)[3], int status, const Outcome *got,
                         ppsfda_track_result *out)
{
    out->status = status;
    out->substeps = got->substeps;
    out->s = got->s;
    memcpy(out->passive, got->t, sizeof out->passive);
    out->radius = got->radius;
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) {
        double *in = design->actuated_t ? out->t : out->l, *pa = design->actuated_t ? out->l : out->t;
        int ok = status == PPSFDA_TRACK_CONTINUED;
        in[i] = ok ? inputs[i] : NAN;
        pa[i] = ok ? got->t[i] : NAN;
        for (int c = 0; c < 3; ++c) out->B[i][c] = ok ? P1[i][c] + got->t[i] * fixed[i][c] : NAN;
    }
    for (int k = 0; k < 3; ++k) {
        const double *bi = out->B[SIDE_I[k]], *bj = out->B[SIDE_J[k]];
        double e[3] = {bi[0] - bj[0], bi[1] - bj[1], bi[2] - bj[2]};
        worst = maxp(worst, fabs(sqrt(dot(e, e)) - design->d[k]));
    }
    out->residual = status == PPSFDA_TRACK_CONTINUED ? worst : NAN;
    if (status == PPSFDA_TRACK_CONTINUED) {
        memcpy(state->inputs, inputs, sizeof state->inputs);
        memcpy(state->passive, got->t, sizeof state->passive);
        state->radius = got->radius;
    }
}

/* -- tubes: ticks continued by one proof ahead (track_step.py's "Tubes") ------------------ */

/* the tube of the lines P_a to P_b (of the inputs x_a and x_a + dx) proved around the zero
 * within r of z at P_a into *tb (its proof's fields; nothing written when it fails): the
 * sides widened by TRACK_TUBE_WIDTH of their largest change, one Krawczyk test over s in
 * [0, 1] on the tangent line from z (C its J^-1), and the enclosure at s = 0 inside X(0);
 * 0 when it fails, or out of the units given (track_step.tube) */
static int tube(const double P_a[3][3], const double P_b[3][3], const double u[3][3], const double d[3],
                const double x_a[3], const double dx[3], const double z[3], double r, ppsfda_track_tube *tb)
{
    Segment seg, wide;
    make_segment(&seg, P_a, P_b, u, d);
    double dx2 = dot(dx, dx);
    if (seg.scale != 0 || !(0.0 < dx2 && dx2 <= DBL_MAX) || !(0.0 <= r && r < INFINITY)) return 0;
    double top = fabs(seg.dqm[0][0]);
    for (int k = 0; k < 3; ++k)
        for (int c = k == 0 ? 1 : 0; c < 3; ++c) top = maxp(top, fabs(seg.dqm[k][c]));
    double eps = PPSFDA_TRACK_TUBE_WIDTH * top;
    if (!(eps <= DBL_MAX)) return 0;
    wide = seg;
    for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) wide.q0r[k][c] = up(seg.q0r[k][c] + eps);
    double slope[3], cm[3][3], guess[3], back[3], k[3];
    if (!tangent(&wide, z, 0.0, slope, cm)) return 0;
    for (int a = 0; a < 3; ++a) guess[a] = z[a] + 0.5 * slope[a];
    Terms terms;
    (void)interval_terms(&wide, 0.5, 0.5, guess, slope, (const double (*)[3])cm, &terms);  /* cm given: never 0 */
    offset(guess, exact(-0.5), slope, z, back);
    double need = maxp(maxp(up(back[0] + r), up(back[1] + r)), up(back[2] + r));
    double rho = 2.0 * maxp(max3(terms.a), need), rhos[3] = {rho, rho, rho};
    k_bound(&wide, &terms, rhos, k);
    if (!inside(k, rhos)) return 0;
    memcpy(tb->q0m, seg.q0m, sizeof tb->q0m);
    memcpy(tb->q0r, seg.q0r, sizeof tb->q0r);
    memcpy(tb->dqm, seg.dqm, sizeof tb->dqm);
    memcpy(tb->dqr, seg.dqr, sizeof tb->dqr);
    memcpy(tb->u, seg.u, sizeof tb->u);
    memcpy(tb->d, seg.d, sizeof tb->d);
    memcpy(tb->uu, seg.uu, sizeof tb->uu);
    tb->eps = eps;
    tb->dx2 = dx2;
    tb->rho = rho;
    memcpy(tb->x_a, x_a, sizeof tb->x_a);
    memcpy(tb->dx, dx, sizeof tb->dx);
    memcpy(tb->guess, guess, sizeof tb->guess);
    memcpy(tb->v, slope, sizeof tb->v);
    return 1;
}

/* make_segment(seg, P, P, u, d) of a row's lines P, where it runs in the units given, for
 * Newton and the point test at s = 0: the same values there, uu given (the design's), the
 * sides' balls once; 0 (seg not written) where it would run scaled (track_step.in_tube's
 * segment of the row) */
static int point_segment(Segment *seg, const double P[3][3], const double u[3][3], const double d[3],
                         const double uu[3][3])
{
    /* scale_exponent(P, P, d) == 0: its largest magnitude (maxp(maxp(m, x), x) is maxp(m, x))
     * in the band 2^+-PPSFDA_TRACK_SCALE_FREE, its common case, or the whole test */
    double lane[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 3; ++c) lane[c] = maxp(lane[c], fabs(P[i][c]));
    double top = maxp(maxp(lane[0], fabs(d[0])), maxp(maxp(lane[1], fabs(d[1])), maxp(lane[2], fabs(d[2]))));
    if (!in_free_band(top) && scale_exponent(P, P, d) != 0) return 0;
    seg->scale = 0;
    for (int k = 0; k < 3; ++k) {
        int i = SIDE_I[k], j = SIDE_J[k];
        for (int c = 0; c < 3; ++c) {
            Ball a = sub(exact(P[i][c]), exact(P[j][c]));
            seg->q0m[k][c] = seg->q1[k][c] = a.m;
            seg->q0r[k][c] = a.r;
            /* make_segment's dQ_k is sub(a, a): midpoint +0 (a.m finite: the row is in range);
             * its radius enters only as 0 dqr at s = 0, 0 for any finite one */
            seg->dqm[k][c] = seg->dqr[k][c] = 0.0;
        }
    }
    memcpy(seg->u, u, sizeof seg->u);
    memcpy(seg->d, d, sizeof seg->d);
    memcpy(seg->uu, uu, sizeof seg->uu);
    return 1;
}

/* The row of inputs x (lines P) continued in the tube *tb from the row before it (at s_prev,
 * its zero near z; slope a prediction of dz/ds there, tube_slope): its Newton point into t,
 * the radius of its point test into *radius and its s into *s_row; 0 when the row is not in
 * the tube or its enclosure not inside X(s) (track_step.in_tube) */
static int in_tube(const ppsfda_track_tube *tb, const double x[3], const double P[3][3], const double u[3][3],
                   const double d[3], const double z[3], double s_prev, const double slope[3], double t[3],
                   double *radius, double *s_row)
{
    double w[3] = {x[0] - tb->x_a[0], x[1] - tb->x_a[1], x[2] - tb->x_a[2]};
    double s = minp(maxp(dot(w, tb->dx) / tb->dx2, 0.0), 1.0);
    Segment row;
    if (!point_segment(&row, P, u, d, (const double (*)[3])tb->uu)) return 0;
    for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) {
            double m1 = s * tb->dqm[k][c], qm = row.q0m[k][c], m3 = qm - (tb->q0m[k][c] + m1);
            double offset_bound = up((fabs(m3) + ((row.q0r[k][c] + tb->q0r[k][c]) + s * tb->dqr[k][c]))
                                     + G_ROUND * ((fabs(qm) + fabs(tb->q0m[k][c])) + fabs(m1)));
            if (!(offset_bound <= tb->eps)) return 0;  /* the row's side within eps of Q_k(s) (_side_offset) */
        }
    double inv[3][3], k[3], ahead[3];
    for (int a = 0; a < 3; ++a) t[a] = z[a] + (s - s_prev) * slope[a];
    if (!newton(&row, t, 0.0, PPSFDA_TRACK_NEWTON_STEPS, inv) || !point_enclosure(&row, 0.0, t, (const double (*)[3])inv, k))
        return 0;
    offset(tb->guess, sub(exact(s), exact(0.5)), tb->v, t, ahead);  /* s - 1/2 is exact only for s >= 1/4 */
    for (int a = 0; a < 3; ++a)
        if (!(up(ahead[a] + k[a]) <= tb->rho)) return 0;
    *radius = max3(k);
    *s_row = s;
    return 1;
}

/* a prediction of dz/ds at the tube's last row (at s_prev, zero near z): the secant from the
 * row before it in the tube, or the tube's tangent v at its start when there is none or the
 * two rows share s (track_step.tube_slope) */
static void tube_slope(const ppsfda_track_tube *tb, const double z[3], double slope[3])
{
    int secant = tb->before && tb->s_before != tb->s_prev;
    for (int a = 0; a < 3; ++a) slope[a] = secant ? (z[a] - tb->z_before[a]) / (tb->s_prev - tb->s_before) : tb->v[a];
}

/* whether the state's tube holds: proved, left with the state as it is, for the fixed axes u
 * and sides d given (track_step.tick's holds) */
static int tube_holds(const ppsfda_track_state *state, const double (*u)[3], const double d[3])
{
    const ppsfda_track_tube *tb = &state->tube;
    int holds = tb->have && tb->held_radius == state->radius;
    for (int a = 0; a < 3; ++a) {
        holds &= tb->held_inputs[a] == state->inputs[a] && tb->held_passive[a] == state->passive[a] && tb->d[a] == d[a];
        for (int c = 0; c < 3; ++c) holds &= tb->u[a][c] == u[a][c];
    }
    return holds;
}

/* the length of the tube a tick builds, in its steps: tb->rows, TRACK_TUBE_ROWS for a zeroed
 * tube (track_step.Ticks.rows) */
static double tube_rows(const ppsfda_track_tube *tb) { return tb->rows > 0.0 ? tb->rows : PPSFDA_TRACK_TUBE_ROWS; }

/* the next tube's length after one of rows steps was proved or failed: doubled up to
 * TRACK_TUBE_ROWS, halved down to 1 (track_step._next_rows) */
static double next_rows(double rows, int proved)
{
    return proved ? minp(2.0 * rows, PPSFDA_TRACK_TUBE_ROWS) : maxp(0.5 * rows, 1.0);
}

/* The tick to x (lines P1 along fixed, in range; the state's premise holds) in a tube (track_step.tick):
 * the state's, or one proved from the state along the tick's step, tube_rows of its steps long.
 * 1: the mode continued into *got and the tube moved to it (not yet the state: write_result);
 * 0: nothing written, and *proved says whether a tube was proved (the row was not in it). */
static int tube_tick(const ppsfda_design *design, ppsfda_track_state *state, const double x[3], const double P1[3][3],
                     const double (*fixed)[3], Outcome *got, int *proved)
{
    ppsfda_track_tube *tb = &state->tube, fresh;
    double slope[3], s_row = 0.0, rows = tube_rows(tb);
    *proved = 0;
    if (tube_holds(state, fixed, design->d)) {
        tube_slope(tb, state->passive, slope);
        if (in_tube(tb, x, P1, fixed, design->d, state->passive, tb->s_prev, slope, got->t, &got->radius, &s_row)) {
            memcpy(tb->z_before, state->passive, sizeof tb->z_before);
            tb->s_before = tb->s_prev;
            tb->before = 1;
            tb->s_prev = s_row;
            return 1;
        }
    }
    double P0[3][3], Pb[3][3], dx[3], xb[3];
    const double *x0 = state->inputs;
    for (int a = 0; a < 3; ++a) {
        dx[a] = (x[a] - x0[a]) * rows;
        xb[a] = x0[a] + dx[a];
    }
    design_lines(design, x0, P0, &fixed);
    design_lines(design, xb, Pb, &fixed);
    *proved = tube((const double (*)[3])P0, (const double (*)[3])Pb, fixed, design->d, x0, dx, state->passive,
                   state->radius, &fresh);
    if (!*proved || !in_tube(&fresh, x, P1, fixed, design->d, state->passive, 0.0, fresh.v, got->t, &got->radius, &s_row))
        return 0;
    fresh.rows = next_rows(rows, 1);
    fresh.have = 1;
    fresh.before = 1;
    memcpy(fresh.z_before, state->passive, sizeof fresh.z_before);
    fresh.s_before = 0.0;
    fresh.s_prev = s_row;
    *tb = fresh;
    return 1;
}

/* ppsfda_track_step on arguments checked (not NULL, unit axes) */
static int tick(const ppsfda_design *design, ppsfda_track_state *state, const double inputs[3],
                ppsfda_track_result *out)
{
    double P0[3][3], P1[3][3];
    const double (*fixed)[3];
    Segment seg;
    Outcome got;
    design_lines(design, inputs, P1, &fixed);
    /* inputs not finite or beyond PPSFDA_MAX_MAGNITUDE (as api's as_inputs), or lines not
     * finite: refused before any solve (PPSFDA_TRACK_OUT_OF_RANGE) */
    int in_range = inputs_in_range(inputs, (const double (*)[3])P1), holds = in_range && premise(state), proved = 0;
    ppsfda_track_tube *tb = &state->tube;
    if (holds && tube_tick(design, state, inputs, (const double (*)[3])P1, fixed, &got, &proved)) {
        got.continued = 1;  /* one sub-interval: the tube's */
        got.substeps = 1;
        got.singular = 0;
        got.s = 1.0;
    } else if (holds) {
        design_lines(design, state->inputs, P0, &fixed);
        make_segment(&seg, (const double (*)[3])P0, (const double (*)[3])P1, fixed, design->d);
        step(&seg, state->passive, state->radius, &got);
        if (got.continued) {  /* the next tick builds a tube from here */
            tb->rows = next_rows(tube_rows(tb), proved);
            tb->have = 0;
        }
    } else {
        memcpy(got.t, state->passive, sizeof got.t);
        got.radius = state->radius;
        got.continued = got.substeps = got.singular = 0;
        got.s = 0.0;
    }
    int status = PPSFDA_TRACK_CONTINUED;
    if (!in_range) status = PPSFDA_TRACK_OUT_OF_RANGE;
    else if (!got.continued) status = got.singular ? stall_event(design, state->inputs, inputs) : PPSFDA_TRACK_UNDECIDED;
    if (status < 0) return status;
    write_result(design, state, inputs, (const double (*)[3])P1, fixed, status, &got, out);
    if (status == PPSFDA_TRACK_CONTINUED) {  /* the tube holds for the state it leaves */
        memcpy(tb->held_inputs, state->inputs, sizeof tb->held_inputs);
        memcpy(tb->held_passive, state->passive, sizeof tb->held_passive);
        tb->held_radius = state->radius;
    }
    return status;
}

int ppsfda_track_step(const ppsfda_design *design, ppsfda_track_state *state, const double inputs[3],
                      ppsfda_track_result *out)
{
    if (design == NULL || state == NULL || inputs == NULL || out == NULL) return PPSFDA_CALL_NULL;
    if (!unit_design(design)) return PPSFDA_CALL_NOT_UNIT;
    return tick(design, state, inputs, out);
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
        int status = running ? tick(design, state, inputs + 3 * r, &res) : PPSFDA_TRACK_NOT_RUN;  /* checked above */
        if (status < 0) return status;  /* the library's refusal (PPSFDA_CALL_ISA): the rows before are written */
        if (out->status) out->status[r] = status;
        write_row(out, r, running ? &res : &skipped);
        if (running && done != NULL) *done = r + 1;
        running = running && status == PPSFDA_TRACK_CONTINUED;
    }
    return result;
}
