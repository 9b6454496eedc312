"""The generated C headers compiled by gcc: the octics and the distance equations against
their NumPy twins (the distance equations bit for bit, in real and complex arithmetic), and
contracts.h against contracts.py; and the argument names of every generated function.

These need gcc and generated/ only (not the derivation).
"""

from __future__ import annotations

import ctypes
import inspect
import shutil
import subprocess

import numpy as np
import pytest

from ppsfda_fast.generated import cga_octic, contracts, distance_equations, universal_octic
from tests.helpers.c_harness import PRELUDE, build_harness
from tests.helpers.tolerances import C_HEADER_TOL

GENERATED_MODULES = {
    "cga_octic": cga_octic,
    "universal_octic": universal_octic,
    "distance_equations": distance_equations,
}
#: the named group of design arguments each module's functions end with
GROUPS = {
    "cga_octic": contracts.CGA_PARAMETERS,
    "universal_octic": contracts.UNIVERSAL_INVARIANTS,
    "distance_equations": contracts.DISTANCE_LINES,
}
#: how many leading arguments of a distance_equations function its `_complex` variant takes complex
COMPLEX_UNKNOWNS = {"side_vectors": 3, "values": 9, "jacobian": 9}


def _c_wrapper(module_name: str, module) -> tuple[str, dict[str, tuple[int, int]]]:
    """A C file exporting every header function as ``f(const double *in, double *out)``."""
    lines = [f'#include "{module_name}.h"']
    shapes = {}
    for name, func in inspect.getmembers(module, inspect.isfunction):
        nargs = len(inspect.signature(func).parameters)
        args = ", ".join(f"in[{k}]" for k in range(nargs))
        lines.append(f"void w_{name}(const double *in, double *out) {{ ppsfda_{module_name}_{name}({args}, out); }}")
        shapes[name] = nargs
    return "\n".join(lines) + "\n", shapes


def _compile(root, tmp_path, source: str) -> ctypes.CDLL:
    """``source`` compiled by gcc (C99, the generated headers on the include path) and loaded."""
    (tmp_path / "wrap.c").write_text(source)
    lib_path = tmp_path / "wrap.so"
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            "-Wall",
            "-Werror",
            "-shared",
            "-fPIC",
            "-I",
            str(root / "generated"),
            "-I",
            str(root / "src" / "libppsfda"),  # cplx.h, the complex layer of the _complex variants
            str(tmp_path / "wrap.c"),
            "-o",
            str(lib_path),
            "-lm",
        ],
        check=True,
    )
    return ctypes.CDLL(str(lib_path))


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.c_void_p)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
@pytest.mark.parametrize("module_name", sorted(GENERATED_MODULES))
def test_c_header_agrees_with_numpy(root, tmp_path, module_name):
    module = GENERATED_MODULES[module_name]
    source, nargs = _c_wrapper(module_name, module)
    lib = _compile(root, tmp_path, source)
    rng = np.random.default_rng(7)
    for name, n in nargs.items():
        fn = getattr(lib, f"w_{name}")
        for _ in range(200):
            x = rng.uniform(-2.0, 2.0, n) * rng.choice([1.0, 10.0])
            expected = np.atleast_1d(getattr(module, name)(*x))
            out = np.zeros(expected.size)
            fn(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
            scale = np.max(np.abs(expected))
            assert np.max(np.abs(out - expected)) <= C_HEADER_TOL * scale, (name, x)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
def test_c_distance_equations_equal_numpy_bit_for_bit(root, tmp_path):
    """Both engines evaluate f, J, the side vectors and the error bounds by these functions, in
    one order of operations: the C header (real and `_complex`) gives NumPy's bits exactly, far
    from the origin and at mixed scales too (a header printed in another order differs)."""
    lines = ["#include <complex.h>", '#include "distance_equations.h"']
    funcs = dict(inspect.getmembers(distance_equations, inspect.isfunction))
    for name, func in funcs.items():
        n = len(inspect.signature(func).parameters)
        args = ", ".join(f"in[{k}]" for k in range(n))
        lines.append(
            f"void w_{name}(const double *in, double *out) {{ ppsfda_distance_equations_{name}({args}, out); }}"
        )
        if name in COMPLEX_UNKNOWNS:
            m = COMPLEX_UNKNOWNS[name]
            zargs = ", ".join(f"z[{k}]" if k < m else f"creal(z[{k}])" for k in range(n))
            lines.append(
                f"void wz_{name}(const double complex *z, double complex *out) "
                f"{{ ppsfda_distance_equations_{name}_complex({zargs}, out); }}"
            )
    lib = _compile(root, tmp_path, "\n".join(lines) + "\n")
    rng = np.random.default_rng(5)
    for name, func in funcs.items():
        n = len(inspect.signature(func).parameters)
        for trial in range(100):
            scale = 10.0 ** rng.integers(-6, 6, size=n) if trial % 2 else np.full(n, 10.0 ** rng.integers(-3, 6))
            x = rng.normal(size=n) * scale
            expected = np.atleast_1d(func(*x))
            out = np.zeros(expected.size)
            getattr(lib, f"w_{name}")(_ptr(x), _ptr(out))
            assert np.array_equal(out, expected), (name, x)
            if name in COMPLEX_UNKNOWNS:
                z = x.astype(complex)
                z[: COMPLEX_UNKNOWNS[name]] += 1j * rng.normal(size=COMPLEX_UNKNOWNS[name]) * scale[0]
                expected_z = np.atleast_1d(func(*z[: COMPLEX_UNKNOWNS[name]], *x[COMPLEX_UNKNOWNS[name] :]))
                out_z = np.zeros(expected_z.size, complex)
                getattr(lib, f"wz_{name}")(_ptr(z), _ptr(out_z))
                assert np.array_equal(out_z, expected_z), (name, z)


ENGINE_HARNESS = (
    PRELUDE
    + r"""

/* the C engine's f, J and error bounds at x of lines Q, u, d (qerr), as Kantorovich's test takes them */
void engine_equations(const double *Q, const double *u, const double *d, double qerr, const double complex *x,
                      double complex *f, double complex *jac, double *errors)
{
    Problem pr = problem_of(Q, u, d, qerr);
    double complex diff[3][3];
    double v[PPSFDA_DISTANCE_COUNT];
    lines_of(v, pr.Q, pr.u, pr.dq);
    distances_v(v, x, f, (double complex (*)[3])jac, diff);
    equation_errors_v(v, pr.qerr, x, diff, &errors[0], &errors[1]);
}
"""
)


@pytest.fixture(scope="module")
def engine_library(tmp_path_factory) -> ctypes.CDLL:
    """``ENGINE_HARNESS`` built with setup.py's flags (the extension's arithmetic)."""
    lib = build_harness(ENGINE_HARNESS, tmp_path_factory.mktemp("engine"))
    lib.engine_equations.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_double] + [ctypes.c_void_p] * 4
    return lib


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
@pytest.mark.parametrize("kind", ["random", "far", "mixed", "long"])
def test_c_engine_takes_the_generated_equations_as_numpy_does(engine_library, kind):
    """``ppsfda.c`` (``distances_v``, ``equation_errors_v``, built with the extension's flags)
    gives the NumPy engine's ``kantorovich.equations_at`` bit for bit: the same generated
    functions, called with the same arguments (a C call that passed 0 for ``|x|`` differs).
    One exception: NumPy's complex product of two arrays is fused (FMA) where the CPU has
    it, so ``f`` at a complex ``x`` (its ``s_kc^2``) may differ in its last bits (one
    rounding fewer, inside the same bound); ``J`` (a complex times a real) does not."""
    from ppsfda_fast.engine import kantorovich
    from tests.runtime.test_generated_equations import cases

    Q, u, d, x = cases(kind)
    q_error = np.full(len(Q), 1e-14)
    f, jac, f_error, jac_error = kantorovich.equations_at(Q, u, d, x, q_error)
    for n in range(len(Q)):
        bufs = [np.ascontiguousarray(a, dtype=float) for a in (Q[n], u[n], d[n])]
        xb = np.ascontiguousarray(x[n], dtype=complex)
        fc, jc, errors = np.zeros(3, complex), np.zeros((3, 3), complex), np.zeros(2)
        engine_library.engine_equations(*map(_ptr, bufs), q_error[n], _ptr(xb), _ptr(fc), _ptr(jc), _ptr(errors))
        assert np.array_equal(jc, jac[n]) and errors.tolist() == [f_error[n], jac_error[n]], n
        if np.all(x[n].imag == 0):
            assert np.array_equal(fc, f[n]), n
        else:
            assert np.all(np.abs(fc - f[n]) <= f_error[n]), n  # each within f_error of the exact f


def test_contract_arguments_are_the_generated_signatures():
    """``ARGUMENTS`` names every generated function's parameters, in order, and each
    function's design arguments are one of the named groups."""
    seen = set()
    for key, names in contracts.ARGUMENTS.items():
        module_name, function = key.split(".")
        params = tuple(inspect.signature(getattr(GENERATED_MODULES[module_name], function)).parameters)
        assert params == names, key
        group = GROUPS[module_name]
        assert names[len(names) - len(group) :] == group, key
        seen.add(key)
    assert seen == {
        f"{name}.{f}" for name, m in GENERATED_MODULES.items() for f, _ in inspect.getmembers(m, inspect.isfunction)
    }


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
def test_c_contracts_equal_the_python_contracts(root, tmp_path):
    """Every constant, code, the side order and the argument indices that contracts.h
    defines have the values of contracts.py (compiled and printed by gcc)."""
    constants = [
        name
        for name in (
            "DEGREE",
            "BRANCH_STARTS",
            "ABERTH_MAX_ITER",
            "CENTROID_WEIGHT",
            "GRID_BITS",
            "PARALLEL_TOL",
            "NEWTON_STEPS",
            "LIPSCHITZ",
            "H_MAX",
        )
    ]
    codes = [
        name
        for name in dir(contracts)
        if name.split("_")[0] in ("ROW", "PATH", "DEGENERATE") and isinstance(getattr(contracts, name), int)
    ]
    lines = [
        "#include <stdio.h>",
        '#include "contracts.h"',
        "int main(void) {",
        "int si[] = PPSFDA_SIDE_I, sj[] = PPSFDA_SIDE_J, rd[] = PPSFDA_ROW_DEGENERATE;",
    ]
    lines += [f'printf("{n} %.17g\\n", (double)PPSFDA_{n});' for n in constants + codes]
    lines += [
        'for (int k = 0; k < 3; ++k) printf("SIDE %d %d\\n", si[k], sj[k]);',
        'for (int k = 0; k < 4; ++k) printf("ROW_DEGENERATE %d\\n", rd[k]);',
    ]
    for prefix, group in (("CGA", contracts.CGA_PARAMETERS), ("UNIVERSAL", contracts.UNIVERSAL_INVARIANTS)):
        lines += [f'printf("{prefix} {a} %d\\n", PPSFDA_{prefix}_{a.upper()});' for a in group]
    lines.append("return 0; }")
    (tmp_path / "c.c").write_text("\n".join(lines) + "\n")
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-Wall",
            "-Werror",
            "-I",
            str(root / "generated"),
            str(tmp_path / "c.c"),
            "-o",
            str(tmp_path / "c"),
        ],
        check=True,
    )
    printed = subprocess.run([str(tmp_path / "c")], check=True, capture_output=True, text=True).stdout.splitlines()
    expected = [f"{n} {float(getattr(contracts, n)):.17g}" for n in constants + codes]
    expected += [f"SIDE {i} {j}" for i, j in contracts.SIDES]
    expected += [f"ROW_DEGENERATE {code}" for code in contracts.ROW_DEGENERATE]
    for prefix, group in (("CGA", contracts.CGA_PARAMETERS), ("UNIVERSAL", contracts.UNIVERSAL_INVARIANTS)):
        expected += [f"{prefix} {a} {k}" for k, a in enumerate(group)]
    assert [" ".join(line.split()) for line in printed] == [" ".join(e.split()) for e in expected]
