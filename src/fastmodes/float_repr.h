/* float_repr.c: repr(float) of doubles into a buffer of FLOAT_REPR_CHARS */
#ifndef FLOAT_REPR_H
#define FLOAT_REPR_H

/* repr's longest text: "-2.2250738585072014e-308", 24 characters */
#define FLOAT_REPR_CHARS 32

/* repr(x)'s text into out (not terminated): its length, or -1 with a Python exception
 * set (CPython's dtoa out of memory) */
int float_repr(double x, char *out);

/* the same when decided by integers (float_repr.c), or 0: left to CPython */
int float_repr_fast(double x, char *out);

#endif
