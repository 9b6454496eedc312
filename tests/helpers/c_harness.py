"""The start of the C harnesses that include the library's own source (``ppsfda.c``) to call
its internal functions: the source, and the ``Problem`` of lines ``Q``, ``u``, sides ``d``
and the error bound ``qerr`` of ``Q``."""

PRELUDE = r"""
#include "ppsfda.c"

/* the Problem of lines Q, u (3 x 3, rows), sides d and an error of at most qerr in Q */
static Problem problem_of(const double *Q, const double *u, const double *d, double qerr)
{
    Problem pr;
    memset(&pr, 0, sizeof pr);
    memcpy(pr.Q, Q, sizeof pr.Q);
    memcpy(pr.u, u, sizeof pr.u);
    memcpy(pr.dq, d, sizeof pr.dq);
    pr.qerr = qerr;
    return pr;
}
"""
