/* libppsfda's one portability layer for complex arithmetic: the type ppsfda_complex and
 * the few operations the solver and the generated headers (their _complex variants) use.
 * Nothing else in the library spells a complex operator or includes <complex.h>.
 *
 * Two implementations, chosen at compile time, give the same bits:
 *  (a) C99 `double complex` (the default with GCC and clang): the operators, whose
 *      product is the naive formula below (GCC's -fcx-limited-range, setup.py's flags;
 *      without it GCC, like clang, calls Annex G's __muldc3 only when both parts of the
 *      naive product are NaN);
 *  (b) a plain struct of two doubles (MSVC, which has no C99 complex arithmetic, or any
 *      compiler given -DPPSFDA_STRUCT_COMPLEX): the naive formulas spelled out, operand
 *      for operand in GCC's order (tree-complex.cc), so each part rounds as in (a).
 * The quotient is spelled out in both: no compiler's Annex G routine (__divdc3, which
 * scales, or MSVC's _Cdivcc) ever runs.
 *
 * The operands of the complex operations are genuinely complex: a value known to be
 * real is a double and takes the mixed operations (ppsfda_cscale, ppsfda_caddr ...),
 * which round as C99's mixed real and complex arithmetic does.  A complex built with a
 * constant zero part (ppsfda_cmake(x, 0.0), x not a constant 0) never enters the
 * operations that are operators in (a): GCC would drop its zero products there (its
 * lattice of real-only values) and keep them in (b), so a signed zero or a NaN could
 * differ.  Where such a value must take part as a complex, the operations spelled out in
 * both implementations take it (ppsfda_cdiv, ppsfda_cmul_full).
 *
 * No fused multiply-add: GCC's -std=c99 keeps -ffp-contract=off; clang's default (on,
 * within an expression) and MSVC's are turned off here, for every file that includes this.
 */
#ifndef PPSFDA_CPLX_H
#define PPSFDA_CPLX_H

#include <math.h>

#if defined(_MSC_VER) && !defined(__clang__) && !defined(PPSFDA_STRUCT_COMPLEX)
#define PPSFDA_STRUCT_COMPLEX 1
#endif

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

#ifdef PPSFDA_STRUCT_COMPLEX

typedef struct { double re, im; } ppsfda_complex;

static inline ppsfda_complex ppsfda_cmake(double re, double im)
{
    ppsfda_complex z;
    z.re = re;
    z.im = im;
    return z;
}
static inline double ppsfda_creal(ppsfda_complex z) { return z.re; }
static inline double ppsfda_cimag(ppsfda_complex z) { return z.im; }
static inline ppsfda_complex ppsfda_cadd(ppsfda_complex a, ppsfda_complex b) { return ppsfda_cmake(a.re + b.re, a.im + b.im); }
static inline ppsfda_complex ppsfda_csub(ppsfda_complex a, ppsfda_complex b) { return ppsfda_cmake(a.re - b.re, a.im - b.im); }
/* (ar br - ai bi, ar bi + ai br) */
static inline ppsfda_complex ppsfda_cmul(ppsfda_complex a, ppsfda_complex b)
{
    return ppsfda_cmake(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re);
}
static inline ppsfda_complex ppsfda_cneg(ppsfda_complex a) { return ppsfda_cmake(-a.re, -a.im); }
static inline ppsfda_complex ppsfda_cconj(ppsfda_complex a) { return ppsfda_cmake(a.re, -a.im); }
/* the real r times z */
static inline ppsfda_complex ppsfda_cscale(double r, ppsfda_complex z) { return ppsfda_cmake(r * z.re, r * z.im); }
/* z plus, minus, divided by the real r; r minus z */
static inline ppsfda_complex ppsfda_caddr(ppsfda_complex z, double r) { return ppsfda_cmake(z.re + r, z.im); }
static inline ppsfda_complex ppsfda_csubr(ppsfda_complex z, double r) { return ppsfda_cmake(z.re - r, z.im); }
static inline ppsfda_complex ppsfda_crsub(double r, ppsfda_complex z) { return ppsfda_cmake(r - z.re, -z.im); }
static inline ppsfda_complex ppsfda_cdivr(ppsfda_complex z, double r) { return ppsfda_cmake(z.re / r, z.im / r); }

#else

#include <complex.h>

typedef double complex ppsfda_complex;

#if defined(__GNUC__) || defined(__clang__)
/* exact: `re + I * im` would add re + 0 (a signed zero) and compute 0 * im (NaN at an infinity) under clang */
static inline ppsfda_complex ppsfda_cmake(double re, double im) { return __builtin_complex(re, im); }
#else
/* C99 6.2.5: a complex has the representation of an array of its two parts */
static inline ppsfda_complex ppsfda_cmake(double re, double im)
{
    union { ppsfda_complex z; double part[2]; } u;
    u.part[0] = re;
    u.part[1] = im;
    return u.z;
}
#endif
static inline double ppsfda_creal(ppsfda_complex z) { return creal(z); }
static inline double ppsfda_cimag(ppsfda_complex z) { return cimag(z); }
static inline ppsfda_complex ppsfda_cadd(ppsfda_complex a, ppsfda_complex b) { return a + b; }
static inline ppsfda_complex ppsfda_csub(ppsfda_complex a, ppsfda_complex b) { return a - b; }
static inline ppsfda_complex ppsfda_cmul(ppsfda_complex a, ppsfda_complex b) { return a * b; }
static inline ppsfda_complex ppsfda_cneg(ppsfda_complex a) { return -a; }
static inline ppsfda_complex ppsfda_cconj(ppsfda_complex a) { return conj(a); }
static inline ppsfda_complex ppsfda_cscale(double r, ppsfda_complex z) { return r * z; }
static inline ppsfda_complex ppsfda_caddr(ppsfda_complex z, double r) { return z + r; }
static inline ppsfda_complex ppsfda_csubr(ppsfda_complex z, double r) { return z - r; }
static inline ppsfda_complex ppsfda_crsub(double r, ppsfda_complex z) { return r - z; }
static inline ppsfda_complex ppsfda_cdivr(ppsfda_complex z, double r) { return z / r; }

#endif

/* a / b by the naive formula, in both implementations: ((ar br + ai bi) / s, (ai br - ar bi) / s)
 * with s = br br + bi bi (GCC's -fcx-limited-range quotient, operation for operation) */
static inline ppsfda_complex ppsfda_cdiv(ppsfda_complex a, ppsfda_complex b)
{
    double ar = ppsfda_creal(a), ai = ppsfda_cimag(a), br = ppsfda_creal(b), bi = ppsfda_cimag(b);
    double s = br * br + bi * bi;
    return ppsfda_cmake((ar * br + ai * bi) / s, (ai * br - ar * bi) / s);
}

/* the real r divided by z: r / z with r as (r, 0), the naive quotient (C99's and GCC's) */
static inline ppsfda_complex ppsfda_crdiv(double r, ppsfda_complex z) { return ppsfda_cdiv(ppsfda_cmake(r, 0.0), z); }

/* (r + 0 i) z, spelled out in both implementations: the full product, its zero products
 * kept ((r zr - 0 zi, r zi + 0 zr): a NaN where z has an infinity, a signed zero as C99
 * gives it when r is stored as a complex), where ppsfda_cscale(r, z) would drop them */
static inline ppsfda_complex ppsfda_cmul_full(double r, ppsfda_complex z)
{
    double zr = ppsfda_creal(z), zi = ppsfda_cimag(z);
    return ppsfda_cmake(r * zr - 0.0 * zi, r * zi + 0.0 * zr);
}

/* z != 0: 1 when either part is not zero (or is NaN), else 0; no branch (|re| + |im| is
 * 0 only when both are: a sum of two non-negative doubles does not round to 0) */
static inline int ppsfda_cnonzero(ppsfda_complex z) { return fabs(ppsfda_creal(z)) + fabs(ppsfda_cimag(z)) != 0; }

#endif /* PPSFDA_CPLX_H */
