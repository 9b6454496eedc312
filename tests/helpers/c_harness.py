"""The start of the C harnesses that include the library's own source (``ppsfda.c``) to call
its internal functions: the source, and the ``Problem`` of lines ``Q``, ``u``, sides ``d``
and the error bound ``qerr`` of ``Q``; and setup.py's compiler flags, with which a harness
computes what the extension computes, bit for bit."""

import ast
import ctypes
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _extension_flags() -> list[str]:
    """The ``extra_compile_args`` of setup.py's extension, but ``-std`` and ``-pthread``
    (each harness sets its standard; threads are the binding's)."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "extra_compile_args":
            flags = ast.literal_eval(node.value)
            return [f for f in flags if f != "-pthread" and not f.startswith("-std")]
    raise LookupError("setup.py has no extra_compile_args")


#: setup.py's flags: with them a harness reproduces the extension bit for bit
EXTENSION_FLAGS = _extension_flags()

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

/* the Problem of the user's lines P, u (3 x 3, rows) and sides d, as given */
static Problem user_problem(const double *P, const double *u, const double *d)
{
    Problem pr;
    memset(&pr, 0, sizeof pr);
    memcpy(pr.P, P, sizeof pr.P);
    memcpy(pr.u, u, sizeof pr.u);
    memcpy(pr.d, d, sizeof pr.d);
    return pr;
}

/* user_problem, preconditioned */
static Problem preconditioned(const double *P, const double *u, const double *d)
{
    Problem pr = user_problem(P, u, d);
    precondition(&pr);
    return pr;
}
"""


#: after PRELUDE: the library's inverses before they took the Jacobian's cyclic sparsity, operation
#: for operation (``inverse_c`` and ``polish``'s real one at 7746e0a), for any 3 x 3 matrix:
#: ``dense_inverse`` (the dense adjugate over det, the verdict ``inverse_c``'s) and
#: ``dense_adjugate_r`` (the cofactors as cross products of the rows; det returned)
DENSE_INVERSES = r"""
static int dense_inverse(ppsfda_complex m[3][3], ppsfda_complex out[3][3])
{
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
            out[c][r] = ppsfda_csub(ppsfda_cmul(m[r1][c1], m[r2][c2]), ppsfda_cmul(m[r1][c2], m[r2][c1]));
        }
    ppsfda_complex det = ppsfda_cadd(ppsfda_cadd(ppsfda_cmul(m[0][0], out[0][0]), ppsfda_cmul(m[0][1], out[1][0])),
                                     ppsfda_cmul(m[0][2], out[2][0]));
    ppsfda_complex scale = ppsfda_crdiv(1.0, det);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out[r][c] = ppsfda_cmul(out[r][c], scale);
    return ppsfda_cnonzero(det) & isfinite(ppsfda_creal(det)) & isfinite(ppsfda_cimag(det)) & isfinite(abs_hi(scale));
}

static double dense_adjugate_r(double m[3][3], double adj[3][3])
{
    for (int r = 0; r < 3; ++r) {  /* column r of adj(m): the cross product of the other two rows */
        const double *p = m[(r + 1) % 3], *q = m[(r + 2) % 3];
        adj[0][r] = p[1] * q[2] - p[2] * q[1];
        adj[1][r] = p[2] * q[0] - p[0] * q[2];
        adj[2][r] = p[0] * q[1] - p[1] * q[0];
    }
    return dot3(m[0], (double[3]){adj[0][0], adj[1][0], adj[2][0]});
}
"""


def build_harness(source: str, folder: Path) -> ctypes.CDLL:
    """``source`` (a harness, usually PRELUDE + its functions) compiled with setup.py's flags
    into a shared library in ``folder``, loaded (a ``ppsfda.c`` in ``folder`` is the one
    ``#include "ppsfda.c"`` takes: the folder of the harness comes first)."""
    gcc = shutil.which("gcc")
    if gcc is None:
        raise RuntimeError("gcc is not installed")
    (folder / "harness.c").write_text(source)
    include = ["-I", str(ROOT / "generated"), "-I", str(ROOT / "src" / "libppsfda")]
    cmd = [gcc, "-std=c99", *EXTENSION_FLAGS, "-shared", "-fPIC", *include, str(folder / "harness.c")]
    done = subprocess.run([*cmd, "-o", str(folder / "harness.so"), "-lm"], capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        raise RuntimeError(f"the harness does not build:\n{done.stderr}")
    return ctypes.CDLL(str(folder / "harness.so"))


class Design(ctypes.Structure):
    """``ppsfda_design`` of ``src/libppsfda/ppsfda.h``, for the tests that call the library
    through ctypes."""

    _fields_ = [
        ("A", ctypes.c_double * 9),
        ("w", ctypes.c_double * 9),
        ("z", ctypes.c_double * 9),
        ("d", ctypes.c_double * 3),
        ("actuated_t", ctypes.c_int),
        ("cga", ctypes.c_int),
    ]
