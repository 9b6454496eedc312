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
