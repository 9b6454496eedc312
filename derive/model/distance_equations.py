"""The three distance equations over C^3, their Jacobian, and the bounds of their rounding.

A limb's point runs on its line, ``B_i = Q_i + t_i u_i``; the platform's sides are
``|B_i - B_j| = d_k`` for ``k = (i, j)`` in the side order (paper Eqs. 23, 29, 30: the
spheres ``S_b2b3``, ``S_b2b1``, ``S_b3b1``), so

    f_k(t) = |B_i - B_j|^2 - d_k^2,   J_ki = 2 (B_i - B_j) . u_i,   J_kj = -2 (B_i - B_j) . u_j.

:func:`derive_distance_equations` derives ``f`` from the lines and ``J`` by
differentiation, and gives each as a *program*: a sequence of single roundings (one
addition, subtraction or product of two values, or an exact scaling by a power of two),
in the order the engines evaluate it.  The program is checked against the derivation
(composed, it is the expression), and it is what the rounding analysis of
``ppsfda_fast.engine.kantorovich`` ("Rounding") counts, so it is not left to ``cse``.

From a program :func:`roundings` counts Higham's ``k`` of each result (*Accuracy and
Stability of Numerical Algorithms*, ch. 3): ``|fl(r) - r| <= gamma_k |r|_abs``, ``|r|_abs``
the same program on absolute values.  A sum or difference adds one rounding to the larger
count of its operands, a product one to their sum (two for a complex product: its real part
is ``ac - bd``), a scaling by a power of two none.  The side vectors have ``k = 3``, ``J``
``k = 6``, ``f`` ``k = 11``: :func:`check_constants` checks that the contracts' rounding
constants cover these with half as much again to spare (for ``|u_i| = 1`` only to
rounding, and the bounds' own evaluation).

The error bounds are programs too: ``f_error_k >= |fl(f_k) - f_k(x)|`` and
``jac_error_k >= sum_c |fl(J_kc) - J_kc(x)|`` at a point ``x``, for lines known to
``q_error`` a coordinate.  Their rounding constants are the contracts'
``EQUATION_ROUNDING`` and ``JACOBIAN_ROUNDING``; their perturbation constants (how far
``f`` and ``J`` move with ``Q``) are derived here from the derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ppsfda_derive.emit.contracts import CONSTANTS as CONTRACTS
from ppsfda_derive.emit.contracts import SIDES

T = sp.symbols("t1:4")
Q = sp.Matrix(3, 3, lambda i, c: sp.Symbol(f"q{i + 1}{c + 1}", real=True))
U = sp.Matrix(3, 3, lambda i, c: sp.Symbol(f"u{i + 1}{c + 1}", real=True))
D = sp.symbols("d1:4", positive=True)
#: the side vectors ``s_kc = (B_i - B_j)_c`` (the unknowns of ``values`` and ``jacobian``)
S = sp.Matrix(3, 3, lambda k, c: sp.Symbol(f"s{k + 1}{c + 1}"))
#: upper bounds of ``|t_i|`` and of ``|s_kc|`` (the unknowns of the error bounds)
ABS_T = sp.symbols("abs_t1:4", nonnegative=True)
ABS_S = sp.Matrix(3, 3, lambda k, c: sp.Symbol(f"abs_s{k + 1}{c + 1}", nonnegative=True))
Q_ERROR = sp.Symbol("q_error", nonnegative=True)
#: the lines: every generated function of the module takes them last
LINES = (*Q, *U, *D)
#: printed by name: ``EPS`` is the machine epsilon, the others are contracts
EPS, EQUATION_ROUNDING, JACOBIAN_ROUNDING = sp.symbols("EPS EQUATION_ROUNDING JACOBIAN_ROUNDING", positive=True)
CONSTANTS = (EPS, EQUATION_ROUNDING, JACOBIAN_ROUNDING)


def square(v: sp.Symbol) -> sp.Expr:
    """``v * v`` as one product: printed so in NumPy too (a Python float's ``v**2`` is libm's
    ``pow``, not always ``v * v``)."""
    return sp.Mul(v, v, evaluate=False)


class Program:
    """Single roundings in order: each step is one operation on two atoms (or an exact
    scaling by a power of two); :meth:`compose` substitutes the steps back."""

    def __init__(self, prefix: str) -> None:
        self._names = sp.numbered_symbols(prefix)
        self.steps: list[tuple[sp.Symbol, sp.Expr]] = []

    @staticmethod
    def _check(expr: sp.Expr) -> sp.Expr:
        args = [a.args[1] if a.is_Mul and a.args[0] == -1 else a for a in expr.args]
        if not expr.is_Atom and not (len(args) <= 2 and all(a.is_Atom or a.func == sp.Abs for a in args)):
            raise ValueError(f"not one operation: {expr}")
        return expr

    def __call__(self, expr: sp.Expr) -> sp.Symbol:
        name = next(self._names)
        self.steps.append((name, self._check(expr)))
        return name

    def compose(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` (over the steps' names) in the arguments alone."""
        for name, value in reversed(self.steps):
            expr = expr.subs(name, value)
        return expr

    def output(self, expr: sp.Expr) -> sp.Expr:
        """A result: one last operation, not stored."""
        return self._check(expr)


def _is_scaling(expr: sp.Expr) -> bool:
    """A product by ``+-2^n``: exact (no underflow, no overflow)."""
    if not expr.is_Mul or len(expr.args) != 2 or not expr.args[0].is_Integer:
        return False
    n = abs(int(expr.args[0]))
    return n & (n - 1) == 0


def roundings(
    steps: tuple[tuple[sp.Symbol, sp.Expr], ...], results: tuple[sp.Expr, ...], complex_args: tuple[sp.Symbol, ...]
) -> tuple[int, ...]:
    """Higham's ``k`` of each result of a program (see the module's docstring): the arguments
    are exact, ``complex_args`` complex, the others real."""
    count: dict[sp.Expr, int] = {}
    is_complex = set(complex_args)

    def k_of(expr: sp.Expr) -> int:
        if expr in count:
            return count[expr]
        if expr.is_Atom or expr.func == sp.Abs:
            return 0
        if expr.is_Mul and expr.args[0] == -1 and len(expr.args) == 2:
            return k_of(expr.args[1])
        if _is_scaling(expr):
            return k_of(expr.args[1])
        ks = [k_of(a) for a in expr.args]
        if expr.is_Add:
            return max(ks) + 1
        if expr.is_Mul:
            both = sum(a in is_complex for a in expr.args) == 2
            return sum(ks) + (2 if both else 1)
        raise ValueError(f"no rounding count for {expr}")

    for name, value in steps:
        count[name] = k_of(value)
        if any(a in is_complex for a in value.free_symbols):
            is_complex.add(name)
    return tuple(k_of(r) for r in results)


def _gamma(k: int) -> sp.Rational:
    """``gamma_k / EPS = (k / 2) / (1 - k EPS / 2)`` (``u = EPS / 2``), exactly."""
    eps = sp.Rational(1, 2**52)
    return sp.Rational(k, 2) / (1 - k * eps / 2)


def check_constants(k_jacobian: int, k_values: int) -> None:
    """The contracts' rounding constants cover the counted roundings, half as much again:
    ``JACOBIAN_ROUNDING >= 3/2 * 4 gamma_kJ / EPS`` (two entries a row, each within
    ``2 gamma_kJ span``) and ``EQUATION_ROUNDING >= 3/2 * gamma_kf / EPS`` (``|f|_abs <=
    span^2 + d^2``)."""
    value = {c.name: c.value for c in CONTRACTS}
    spare = sp.Rational(3, 2)
    if not spare * 4 * _gamma(k_jacobian) <= sp.nsimplify(value["JACOBIAN_ROUNDING"]):
        raise AssertionError(f"JACOBIAN_ROUNDING does not cover gamma_{k_jacobian}")
    if not spare * _gamma(k_values) <= sp.nsimplify(value["EQUATION_ROUNDING"]):
        raise AssertionError(f"EQUATION_ROUNDING does not cover gamma_{k_values}")


@dataclass(frozen=True)
class Evaluation:
    """One generated function: its arguments, its program and its results."""

    name: str
    args: tuple[sp.Symbol, ...]
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    results: tuple[sp.Expr, ...]
    doc: str
    complex_args: tuple[sp.Symbol, ...] = ()


@dataclass(frozen=True)
class DistanceEquations:
    """The derivation (``f``, ``J`` in ``t``) and the evaluations of the module."""

    f: tuple[sp.Expr, ...]
    jacobian: sp.Matrix
    f_perturbation: sp.Expr
    jac_perturbation: sp.Expr
    #: Higham's k of the side vectors, of J's entries and of f (the largest over the results)
    k_sides: int
    k_jacobian: int
    k_values: int
    evaluations: tuple[Evaluation, ...]


def _side_vectors() -> tuple[Program, list[sp.Expr]]:
    p = Program("x")
    B = [[p(Q[i, c] + p(T[i] * U[i, c])) for c in range(3)] for i in range(3)]
    return p, [p.output(B[i][c] - B[j][c]) for i, j in SIDES for c in range(3)]


def _values() -> tuple[Program, list[sp.Expr]]:
    p = Program("x")
    out = []
    for k in range(3):
        squares = [p(square(S[k, c])) for c in range(3)]
        total = p(p(squares[0] + squares[1]) + squares[2])
        out.append(p.output(total - p(square(D[k]))))
    return p, out


def _jacobian() -> tuple[Program, list[sp.Expr]]:
    p = Program("x")
    rows = [[sp.Integer(0)] * 3 for _ in range(3)]
    for k, (i, j) in enumerate(SIDES):
        for limb, scale in ((i, 2), (j, -2)):
            m = [p(S[k, c] * U[limb, c]) for c in range(3)]
            rows[k][limb] = p.output(scale * p(p(m[0] + m[1]) + m[2]))
    return p, [e for row in rows for e in row]


def _spans(p: Program) -> list[sp.Symbol]:
    """``span_k = |Q_i|_1 + |Q_j|_1 + |t_i| + |t_j|`` of the sides."""
    reach = [p(p(p(sp.Abs(Q[i, 0]) + sp.Abs(Q[i, 1])) + sp.Abs(Q[i, 2])) + ABS_T[i]) for i in range(3)]
    return [p(reach[i] + reach[j]) for i, j in SIDES]


def _f_error(perturbation: int) -> tuple[Program, list[sp.Expr]]:
    p = Program("x")
    spans = _spans(p)
    rounding = p(EQUATION_ROUNDING * EPS)
    out = []
    for k in range(3):
        size = p(p(square(spans[k])) + p(square(D[k])))
        l1 = p(p(ABS_S[k, 0] + ABS_S[k, 1]) + ABS_S[k, 2])
        out.append(p.output(p(rounding * size) + p(p(perturbation * l1) * Q_ERROR)))
    return p, out


def _jac_error(perturbation: int) -> tuple[Program, list[sp.Expr]]:
    p = Program("x")
    spans = _spans(p)
    rounding = p(JACOBIAN_ROUNDING * EPS)
    moved = p(perturbation * Q_ERROR)
    return p, [p.output(p(rounding * spans[k]) + moved) for k in range(3)]


def _perturbations(f: list[sp.Expr], jac: sp.Matrix, diff: list[list[sp.Expr]]) -> tuple[int, int]:
    """The coefficients of ``q_error`` in the bounds: ``sum |d f_k / d Q|`` is
    ``4 |s_k|_1`` (each coordinate of ``Q_i`` and ``Q_j`` moves ``f_k`` by ``+-2 s_kc``), and
    a row of ``J`` moves by at most ``2 * 4 |u|_1 <= 8 sqrt(3)``, rounded up to 16."""
    f_coeff = set()
    for k, (i, j) in enumerate(SIDES):
        for c in range(3):
            for limb in (i, j):
                ratio = sp.simplify(sp.diff(f[k], Q[limb, c]) / diff[k][c])
                f_coeff.add(abs(ratio))
    if f_coeff != {2}:
        raise AssertionError(f"d f_k / d Q is not +-2 s_kc: {f_coeff}")
    for k, (i, j) in enumerate(SIDES):
        for col in (i, j):
            for c in range(3):
                for limb in (i, j):
                    slope = sp.diff(jac[k, col], Q[limb, c])
                    if sp.simplify(slope**2 - 4 * U[col, c] ** 2) != 0:
                        raise AssertionError(f"d J_{k}{col} / d Q is not +-2 u: {slope}")
    # per entry sum_c (|2 u_c| + |2 u_c|) = 4 |u|_1 <= 4 sqrt(3) for a unit u; two entries a row
    if not 2 * 4 * sp.sqrt(3) <= 16:
        raise AssertionError("the row bound of dJ/dQ")
    return 2 * 2, 16


def derive_distance_equations() -> DistanceEquations:
    """``f``, ``J`` from the lines, and the five evaluations checked against them."""
    B = [Q.row(i) + T[i] * U.row(i) for i in range(3)]
    diff = [list(B[i] - B[j]) for i, j in SIDES]
    f = [sp.expand(sum(c * c for c in diff[k]) - D[k] ** 2) for k in range(3)]
    jac = sp.Matrix(f).jacobian(T)
    f_perturbation, jac_perturbation = _perturbations(f, jac, diff)

    side_p, sides = _side_vectors()
    values_p, values = _values()
    jac_p, jac_entries = _jacobian()
    at_x = dict(zip(S, [e for row in diff for e in row], strict=True))
    for k in range(3):
        if sp.expand(side_p.compose(sides[3 * k]) - diff[k][0]) != 0:
            raise AssertionError("side_vectors")
        if sp.expand(values_p.compose(values[k]).subs(at_x) - f[k]) != 0:
            raise AssertionError("values")
        for c in range(3):
            if sp.expand(jac_p.compose(jac_entries[3 * k + c]).subs(at_x) - jac[k, c]) != 0:
                raise AssertionError("jacobian")
    k_sides = max(roundings(tuple(side_p.steps), tuple(sides), T))
    # J and f from side vectors of k_sides roundings: their count adds to each use of s
    k_jacobian = max(roundings(tuple(jac_p.steps), tuple(jac_entries), tuple(S))) + k_sides
    k_values = max(roundings(tuple(values_p.steps), tuple(values), tuple(S))) + 2 * k_sides
    check_constants(k_jacobian, k_values)
    fe_p, f_errors = _f_error(f_perturbation)
    je_p, jac_errors = _jac_error(jac_perturbation)
    s_args, t_args, abs_s = tuple(S), tuple(T), tuple(ABS_S)
    evaluations = (
        Evaluation(
            "side_vectors",
            (*t_args, *LINES),
            tuple(side_p.steps),
            tuple(sides),
            "s_kc = (B_i - B_j)_c of the sides k = (i, j), B_i = Q_i + t_i u_i (9: row by row); "
            f"Higham's k = {k_sides} (|fl - exact| <= gamma_k |.|_abs).",
            t_args,
        ),
        Evaluation(
            "values",
            (*s_args, *LINES),
            tuple(values_p.steps),
            tuple(values),
            "f_k = |s_k|^2 - d_k^2 (Eqs. 23, 29, 30) from the side vectors; "
            f"Higham's k = {k_values} from the lines (through side_vectors).",
            s_args,
        ),
        Evaluation(
            "jacobian",
            (*s_args, *LINES),
            tuple(jac_p.steps),
            tuple(jac_entries),
            "J = df/dt (9: row by row): J_ki = 2 s_k . u_i, J_kj = -2 s_k . u_j, 0 elsewhere; "
            f"Higham's k = {k_jacobian} from the lines (through side_vectors).",
            s_args,
        ),
        Evaluation(
            "f_error",
            (*abs_s, *ABS_T, Q_ERROR, *LINES),
            tuple(fe_p.steps),
            tuple(f_errors),
            "bounds of |fl(f_k) - f_k(x)| (3), abs_s >= |s|, abs_t >= |t|, Q known to q_error a coordinate: "
            "EQUATION_ROUNDING EPS (span_k^2 + d_k^2) + 4 |s_k|_1 q_error.",
        ),
        Evaluation(
            "jac_error",
            (*ABS_T, Q_ERROR, *LINES),
            tuple(je_p.steps),
            tuple(jac_errors),
            "bounds of sum_c |fl(J_kc) - J_kc(x)| (3), abs_t >= |t|, Q known to q_error a coordinate: "
            "JACOBIAN_ROUNDING EPS span_k + 16 q_error.",
        ),
    )
    return DistanceEquations(
        tuple(f),
        jac,
        sp.Integer(f_perturbation),
        sp.Integer(jac_perturbation),
        k_sides,
        k_jacobian,
        k_values,
        evaluations,
    )
