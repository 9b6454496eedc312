/* float_repr.c: Python's repr of doubles, the text the JSON of `ppsfda track` is made of
 * (api/track.py), without CPython's dtoa where the same text is decided by integers.
 *
 * repr(x) is the shortest decimal that reads back to x, and of those the nearest to x
 * (dtoa's mode 0; at an exact tie, the even one: dtoa rounds its last digit half to even),
 * laid out positionally for a decimal point position decpt in (-4, 16] (x = 0.d1 d2 ...
 * 10^decpt) and with an exponent otherwise.  CPython's dtoa takes about 400 ns a double
 * here, mostly in its bignums; `float_repr_fast` decides the same digits exactly in 128-bit
 * integers for |x| in [1e-4, 2^53), where every number below fits:
 *
 * - x = m 2^-S with 2^52 <= m < 2^53 and 0 <= S <= 66.
 * - Rounded to t decimals, x is D 10^-t with D = m 10^t / 2^S rounded half to even:
 *   exact (m 10^t < 2^53 10^21 < 2^123).
 * - D 10^-t reads back to x when |D 10^-t - x| < 2^-S / 2, i.e.
 *   |D 2^(S+1) - 2 m 10^t| < 10^t (D <= 10^17: both terms below 2^125).  Never equal:
 *   the interval's ends (2m +- 1) 2^-(S+1) need S + 1 decimals, and x rounds to one at
 *   t >= S + 1 decimals only if 2^-(S+1) <= 10^-t / 2, i.e. 2^-S <= 10^-(S+1): never.
 *   At a tie both neighbours are as far from x, so both read back or neither.
 * - The shortest is the fewest decimals t that read back: if t - 1 read back, so do t
 *   (the interval about x is symmetric, and D is the nearest t-decimal number, so no
 *   farther than the one of t - 1 padded with a zero), and 17 significant digits always
 *   read back.  The nearest of the shortest is that D.  t runs from T, the decimals of 17
 *   digits, down to T - 17, where D is 0 (which never reads back: x >= 1e-4) or 1 (x
 *   next to 10^(E+1)), and to 0 at the least: for an integer x, D = x at t = 0 holds its
 *   trailing zeros, which the positional layout (decpt >= digits: "1200.0") prints as it
 *   would print the shorter digits.  So D has no trailing zero after the point.
 *
 * Left to CPython (PyOS_double_to_string, repr's own call): a value outside that range,
 * 0, an infinity or NaN, and a power of 2 (the interval below it is half the one above,
 * so the nearest D need not be the one that reads back).  Without unsigned __int128
 * (MSVC) every value is. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "float_repr.h"

#if defined(__SIZEOF_INT128__)
typedef unsigned __int128 u128;

#define TEN19 ((u128)UINT64_C(10000000000000000000))
/* 10^0 .. 10^21 */
static const u128 POW10[22] = {
    1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000, 1000000000, UINT64_C(10000000000),
    UINT64_C(100000000000), UINT64_C(1000000000000), UINT64_C(10000000000000), UINT64_C(100000000000000),
    UINT64_C(1000000000000000), UINT64_C(10000000000000000), UINT64_C(100000000000000000),
    UINT64_C(1000000000000000000), TEN19, TEN19 * 10, TEN19 * 100,
};

/* m 10^t / 2^S rounded half to even */
static u128 rounded(uint64_t m, int t, int S)
{
    u128 n = (u128)m * POW10[t];
    if (S == 0) return n;
    u128 q = n >> S, rem = n - (q << S), half = (u128)1 << (S - 1);
    return q + (rem > half || (rem == half && (q & 1)));
}

/* whether D 10^-t reads back to m 2^-S */
static int reads_back(u128 d, uint64_t m, int t, int S)
{
    u128 a = d << (S + 1), b = ((u128)m << 1) * POW10[t];
    return (a > b ? a - b : b - a) < POW10[t];
}

/* the digits of x's repr into out (its length), or 0: left to CPython (above) */
int float_repr_fast(double x, char *out)
{
    double a = fabs(x);
    if (!(a >= 1e-4 && a < 9007199254740992.0)) return 0; /* [1e-4, 2^53); NaN fails too */
    uint64_t bits;
    memcpy(&bits, &a, sizeof bits);
    uint64_t fraction = bits & ((UINT64_C(1) << 52) - 1), m = fraction | (UINT64_C(1) << 52);
    if (fraction == 0) return 0; /* a power of 2 */
    int S = 1075 - (int)(bits >> 52);
    /* E = floor(log10 a), or one less: floor(floor(log2 a) log10(2)) */
    int E = (int)floor((double)((int)(bits >> 52) - 1023) * 0.30102999566398120), T = 16 - E;
    u128 d = rounded(m, T, S);
    if (d >= POW10[17]) { /* E one too small: 17 digits are m 10^T / 2^S in [10^16, 10^17) */
        T -= 1;
        d = rounded(m, T, S);
    }
    /* the fewest decimals t that read back: most doubles need 16 or 17 digits, so 15 are
     * tried first, then 16, or the rest by bisection */
    int lo = T - 17 > 0 ? T - 17 : 0, hi = T; /* t = hi reads back, with d */
    for (int t = T - 2; t >= lo && t < T; ++t) {
        u128 at = rounded(m, t, S);
        if (reads_back(at, m, t, S)) {
            hi = t;
            d = at;
            break;
        }
        lo = t + 1;
    }
    while (lo < hi) {
        int t = (lo + hi) / 2;
        u128 at = rounded(m, t, S);
        if (reads_back(at, m, t, S)) {
            hi = t;
            d = at;
        } else {
            lo = t + 1;
        }
    }
    T = hi;
    char digits[24], reversed[24];
    int n = 0, at = 0;
    for (uint64_t v = (uint64_t)d; v > 0; v /= 10) reversed[n++] = (char)('0' + v % 10);
    int decpt = n - T; /* x = 0.d1 .. dn 10^decpt, in (-4, 16] */
    for (int k = 0; k < n; ++k) digits[k] = reversed[n - 1 - k];
    if (x < 0) out[at++] = '-';
    if (decpt <= 0) { /* 0.000ddd */
        out[at++] = '0';
        out[at++] = '.';
        for (int k = 0; k < -decpt; ++k) out[at++] = '0';
        for (int k = 0; k < n; ++k) out[at++] = digits[k];
    } else if (decpt >= n) { /* ddd000.0 */
        for (int k = 0; k < decpt; ++k) out[at++] = k < n ? digits[k] : '0';
        out[at++] = '.';
        out[at++] = '0';
    } else { /* ddd.ddd */
        for (int k = 0; k < n; ++k) {
            if (k == decpt) out[at++] = '.';
            out[at++] = digits[k];
        }
    }
    return at;
}
#else
int float_repr_fast(double x, char *out)
{
    (void)x;
    (void)out;
    return 0;
}
#endif

int float_repr(double x, char *out)
{
    int n = float_repr_fast(x, out);
    if (n > 0) return n;
    char *text = PyOS_double_to_string(x, 'r', 0, Py_DTSF_ADD_DOT_0, NULL);
    if (text == NULL) return -1;
    size_t len = strlen(text);
    if (len >= FLOAT_REPR_CHARS) len = FLOAT_REPR_CHARS - 1; /* never: repr is at most 24 characters */
    memcpy(out, text, len);
    PyMem_Free(text);
    return (int)len;
}
