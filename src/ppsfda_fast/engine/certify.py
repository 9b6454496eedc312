"""The exact path: every real assembly mode of one problem, proved with python-flint.

The mechanism's floats are exact binary rationals, and so are the preconditioned lines
(:mod:`ppsfda_fast.engine.precondition`, redone here in exact arithmetic).  From them:

1. the universal octic (``ppsfda_fast.generated.universal_octic``; integer constants only, so
   it runs on ``flint.fmpq``) is formed exactly.  Its degree ``D`` is exact: ``8 - D``
   roots are at infinity.  An octic that vanishes identically is a machine with
   infinitely many solutions (or none): degenerate, never "no mode".
2. It is factored over the integers.  A factor of degree 1 is an exact rational root
   ``t2``: its real solutions are found and proved exactly (:func:`_exact_fibre`: the
   branches as surds, the distance equations and the Jacobian's determinant decided in
   ``Q(sqrt(D1), sqrt(D3))``), each simple or singular as its Jacobian says.
3. The roots of the other factors are isolated by FLINT/Arb (:func:`_isolate`, with
   bounded work): every root is a ball, real roots exactly real, each with its
   multiplicity ``m``.  The octic is ``prod f3(t3, t1)`` over the two branches of ``t1``
   (``f1 = 0``) and of ``t3`` (``f2 = 0``), since ``f1`` and ``f2`` are monic (Eq. 37 as
   resultants), so every solution with a real ``t2`` lies over a real root and on one of
   its four branch combinations.  Over a real root, a combination whose branch is
   provably not real (a negative discriminant) or whose ``f3`` ball excludes 0 holds no
   real solution.
4. Every other combination is proved to hold exactly one real solution by Krawczyk's
   operator on a box that contains the combination's enclosure.  When one
   combination is left over a root whose branches are all real, it is the solution
   itself (some combination vanishes at an exact root): of multiplicity ``m``, a
   singular configuration when ``m >= 2``.
5. Where a root is not resolved, the precision doubles (64 to 4096 bits); past the
   last, or past ``MAX_BITS``-bit coefficients, the row is undecided (a note says so).

``certified`` is true when every real root is resolved: the reported modes are then
all the real solutions, each proved to exist.  A row that floating point already
decided (8 verified zeros) is proved faster by :func:`certify_zeros`: Krawczyk's
operator over ``C^3`` on each of the 8 zeros.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import flint
import numpy as np

from ppsfda_fast.engine.equations import side_error
from ppsfda_fast.engine.invariants import conic1, conic2, conic3, invariants, octic
from ppsfda_fast.engine.precondition import precondition
from ppsfda_fast.engine.surds import Surd, quadratic_roots
from ppsfda_fast.generated.contracts import (
    BALL_WIDENING,
    INFLATIONS,
    MAX_BITS,
    PRECISIONS,
    SEPARATION_BITS,
    SIDES,
    TIGHTEN_PRECISION,
    TINY,
)


@dataclass(frozen=True)
class Resolved:
    """One problem after the exact path: the real modes sorted by ``t2``."""

    roots: np.ndarray  # (8,) real modes' t2 first, then the other roots; inf at infinity
    passive: np.ndarray  # (k, 3)
    residual_raw: np.ndarray  # (k,)
    residual: np.ndarray  # (k,)
    certified: bool  # every real root resolved: these are all the real modes, each proved
    singular: bool  # a real mode is a multiple solution (proved)
    at_infinity: int  # 8 - degree of the exact octic
    infinite: bool = False  # the octic vanishes identically: infinitely many solutions, or none
    notes: list[str] = field(default_factory=list)


def _residuals(P: np.ndarray, u: np.ndarray, d: np.ndarray, travels: np.ndarray) -> np.ndarray:
    """Side residuals of proved modes on the user's lines.  No Newton step: the modes are
    the zeros rounded to floats, and on an ill-conditioned row a step that lowers the
    rounding noise of ``f`` can move a mode along its ill-conditioned direction."""
    k = len(travels)
    return side_error(np.broadcast_to(P, (k, 3, 3)), np.broadcast_to(u, (k, 3, 3)), np.broadcast_to(d, (k, 3)), travels)


def _fmpq(a: np.ndarray) -> np.ndarray:
    return np.vectorize(lambda x: flint.fmpq(*float(x).as_integer_ratio()), otypes=[object])(a)


def exact_problem(
    P: np.ndarray, u: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any]:
    """The preconditioned problem ``(Q, u, d)`` in exact rationals (object arrays), the
    shift ``s`` (3,) and the factor: ``t_i = factor tau_i + s_i`` exactly."""
    pre = precondition(P[None], u[None], d[None])
    v = pre.origin[0]
    s, factor = _fmpq(pre.shift[0]), _fmpq(pre.factor[0:1])[0]
    Px, ux, dx, vx = _fmpq(P), _fmpq(u), _fmpq(d), _fmpq(v)
    Q = (Px + s[:, None] * ux - vx[None, :]) / factor
    return Q, ux, dx / factor, s, factor


def _distances(Q, u, d, t, ball=flint.arb, matrix=flint.arb_mat):
    """``f`` (3 balls) and the Jacobian (a ball matrix) of the distance equations at ``t``
    (3 balls: ``arb``, or ``acb`` with ``ball=acb, matrix=acb_mat``)."""
    B = [[Q[i][c] + t[i] * u[i][c] for c in range(3)] for i in range(3)]
    f, jac = [], [[ball(0)] * 3 for _ in range(3)]
    for k, (i, j) in enumerate(SIDES):
        diff = [B[i][c] - B[j][c] for c in range(3)]
        f.append(sum(x * x for x in diff) - d[k] * d[k])
        jac[k][i] = 2 * sum(diff[c] * u[i][c] for c in range(3))
        jac[k][j] = -2 * sum(diff[c] * u[j][c] for c in range(3))
    return f, matrix(jac)


def _balls(Q, u, d, ball=flint.arb) -> tuple[Any, Any, Any]:
    """The exact problem ``(Q, u, d)`` as balls at the current precision."""
    return [[ball(x) for x in row] for row in Q], [[ball(x) for x in row] for row in u], [ball(x) for x in d]


def _newton_data(Q, u, d, center: list, ball=flint.arb, matrix=flint.arb_mat) -> tuple[Any, Any] | None:
    """``(Y, Y f(center))``, ``Y`` the midpoint inverse of ``J(center)``; None when it is singular."""
    f, jac = _distances(Q, u, d, center, ball, matrix)
    try:
        Y = matrix(jac.mid()).inv().mid()
    except (ZeroDivisionError, ValueError):
        return None
    return Y, Y * matrix([[v] for v in f])


def _krawczyk_image(Q, u, d, center: list, X: list, Y, fc, ball=flint.arb, matrix=flint.arb_mat) -> list:
    """Krawczyk's operator ``c - Y f(c) + (I - Y J(X)) (X - c)`` on the box ``X`` (3 balls)."""
    _, JX = _distances(Q, u, d, X, ball, matrix)
    eye = matrix([[1 if i == j else 0 for j in range(3)] for i in range(3)])
    K = (eye - Y * JX) * matrix([[X[c] - center[c]] for c in range(3)])
    return [center[c] - fc[c, 0] + K[c, 0] for c in range(3)]


def _krawczyk_complex(Q, u, d, x: np.ndarray, real: bool) -> list | None:
    """The Krawczyk enclosure (3 acb) of the one zero of the distance equations in a box
    around the complex point ``x`` (3,), or None.  ``real``: the box is symmetric about
    the real space, so its one zero, whose mirror image is a zero in the same box, is
    real; otherwise the box must miss the real space, so its zero is not real."""
    center = [flint.acb(float(v.real), 0.0 if real else float(v.imag)) for v in x]
    for _ in range(2):  # Newton on the centre, in ball arithmetic
        data = _newton_data(Q, u, d, center, flint.acb, flint.acb_mat)
        if data is None:
            return None
        step = data[1]
        center = [
            flint.acb(
                flint.arb((center[c] - step[c, 0]).real.mid()),
                0 if real else flint.arb((center[c] - step[c, 0]).imag.mid()),
            )
            for c in range(3)
        ]
    data = _newton_data(Q, u, d, center, flint.acb, flint.acb_mat)
    if data is None:
        return None
    Y, fc = data
    base = [
        max(float(abs(fc[c, 0]).upper()), 2.0 ** (8 - flint.ctx.prec) * (1 + abs(complex(x[c]))), 1e-290)
        for c in range(3)
    ]
    for inflate in INFLATIONS:
        radius = [inflate * b for b in base]
        if not real and all(radius[c] >= abs(float(center[c].imag.mid())) for c in range(3)):
            return None  # a box that misses the real space cannot be made this wide
        X = [center[c] + flint.acb(flint.arb(0, radius[c]), flint.arb(0, radius[c])) for c in range(3)]
        image = _krawczyk_image(Q, u, d, center, X, Y, fc, flint.acb, flint.acb_mat)
        if not all(X[c].contains_interior(image[c]) for c in range(3)):
            continue
        if not real and not any(not image[c].imag.contains(0) for c in range(3)):
            continue
        return image
    return None


def certify_zeros(P: np.ndarray, u: np.ndarray, d: np.ndarray, t: np.ndarray, real: np.ndarray) -> Resolved | None:
    """Prove the 8 zeros that floating point verified (``t`` (8, 3), complex, in the user's
    parametrisation; ``real`` (8,) their classes) with Krawczyk's operator over ``C^3``
    (python-flint's ``acb``): 8 pairwise disjoint boxes, each holding exactly one zero,
    are every solution (Bezout), and each is real (a box symmetric about the real space)
    or not (a box that misses it).  None when a box fails: the exact octic decides."""
    Q, ux, dx, s, factor = exact_problem(P, u, d)
    tau = (t - np.array([float(v) for v in s])) / float(factor)
    saved = flint.ctx.prec
    try:
        for prec in PRECISIONS[1:3]:
            flint.ctx.prec = prec
            Qa, ua, da = _balls(Q, ux, dx, flint.acb)
            boxes = []
            for k in range(len(t)):
                image = _krawczyk_complex(Qa, ua, da, tau[k], bool(real[k]))
                if image is None:
                    break
                boxes.append(image)
            if len(boxes) == 8 and all(
                any(not boxes[a][c].overlaps(boxes[b][c]) for c in range(3)) for a in range(8) for b in range(a)
            ):
                break
        else:
            return None
        flint.ctx.prec = max(flint.ctx.prec, TIGHTEN_PRECISION)
        boxes = [_tighten(*_balls(Q, ux, dx, flint.acb), box, flint.acb, flint.acb_mat) for box in boxes]
        sa, fa = [flint.arb(v) for v in s], flint.arb(factor)
        zeros = [
            [complex(float((box[c].real * fa + sa[c]).mid()), float((box[c].imag * fa).mid())) for c in range(3)]
            for box in boxes
        ]
    finally:
        flint.ctx.prec = saved
    points = np.array([[z.real for z in zero] for zero, r in zip(zeros, real) if r]).reshape(-1, 3)
    order = np.argsort(points[:, 1], kind="stable")
    travels = points[order]
    before = after = _residuals(P, u, d, travels)
    others = sorted((zero[1] for zero, r in zip(zeros, real) if not r), key=lambda z: (z.real, z.imag))
    roots = np.concatenate([travels[:, 1].astype(complex), np.array(others, dtype=complex)])
    return Resolved(
        roots=roots, passive=travels, residual_raw=before, residual=after, certified=True, singular=False, at_infinity=0
    )


def _tighten(Q, u, d, image: list, ball=flint.arb, matrix=flint.arb_mat) -> list:
    """Krawczyk's operator iterated on an enclosure of one zero: every zero in a box lies
    in the operator's image of it, so each image inside the last is a tighter enclosure
    (the reported point is then the zero to the working precision, not a box's middle)."""
    for _ in range(8):
        center = [ball(x.mid()) for x in image]
        data = _newton_data(Q, u, d, center, ball, matrix)
        if data is None:
            break
        Y, fc = data
        nxt = _krawczyk_image(Q, u, d, center, image, Y, fc, ball, matrix)
        if not all(image[c].contains(nxt[c]) for c in range(3)) or nxt == image:
            break
        shrunk = max(float(abs(nxt[c] - nxt[c].mid()).upper()) for c in range(3))
        before = max(float(abs(image[c] - image[c].mid()).upper()) for c in range(3))
        image = nxt
        if not shrunk < 0.5 * before:
            break
    return image


def _wide(point: list) -> bool:
    """Whether an enclosure (3 arb) is wider than 2^-80 of its size (or of 1)."""
    return any(float(abs(x - x.mid()).upper()) > 2.0**-80 * max(1.0, abs(float(x.mid()))) for x in point)


def _krawczyk(Q, u, d, center: list, enclosure: list) -> list | None:
    """A box (3 arb) around ``center`` that contains ``enclosure`` and holds exactly one
    real zero of the distance equations, with that zero's Krawczyk enclosure; None."""
    for _ in range(2):  # Newton on the midpoint
        data = _newton_data(Q, u, d, center)
        if data is None:
            return None
        step = data[1]
        center = [flint.arb((center[c] - step[c, 0]).mid()) for c in range(3)]
    data = _newton_data(Q, u, d, center)
    if data is None:
        return None
    Y, fc = data
    base = [
        max(
            abs(float(fc[c, 0].mid())),
            float(fc[c, 0].rad()),
            2.0 ** (8 - flint.ctx.prec) * (1 + abs(float(center[c].mid()))),
            1e-290,
        )
        for c in range(3)
    ]
    need = [float(abs(enclosure[c] - center[c]).upper()) for c in range(3)]
    for inflate in INFLATIONS:
        radius = [max(inflate * base[c], 2 * need[c]) for c in range(3)]
        X = [center[c] + flint.arb(0, radius[c]) for c in range(3)]
        image = _krawczyk_image(Q, u, d, center, X, Y, fc)
        if all(X[c].contains_interior(image[c]) for c in range(3)):
            return [X, image]
    return None


def _arb(x) -> flint.arb:
    """An arb from a generated function's output (a 0-d object array or a scalar)."""
    return flint.arb(np.asarray(x, dtype=object).item())


def _in_t2(function, inv) -> list:
    """The outputs of a generated function of ``t2`` (each of degree at most 2 in ``t2``)
    as exact polynomials, interpolated from the values at ``t2 = 0, 1, 2``."""
    values = [[flint.fmpq(np.asarray(v, dtype=object).item()) for v in function(flint.fmpq(x), inv)] for x in range(3)]
    x = flint.fmpq_poly([0, 1])
    basis = [(x - 1) * (x - 2) / 2, -x * (x - 2), x * (x - 1) / 2]
    return [sum((values[k][j] * basis[k] for k in range(3)), flint.fmpq_poly([])) for j in range(len(values[0]))]


def _discriminant(function, inv):
    """``b^2 - 4 n c`` of a generated quadratic ``(n, b, c)`` in one unknown, as an exact
    integer polynomial in ``t2`` (its roots are where the two branches meet)."""
    n, b, c = _in_t2(function, inv)
    return (b * b - 4 * n * c).numer()


def _meet_at(factor, discriminant) -> bool:
    """Whether ``discriminant`` vanishes at the roots of the irreducible integer polynomial
    ``factor`` (the two branches meet there): exactly when ``factor`` divides it."""
    return discriminant.is_zero() or factor.gcd(discriminant).degree() >= 1


def _branches(n, b, c, exact_zero: bool) -> tuple[list, bool]:
    """Real-ball enclosures of the real roots of ``n x^2 + b x + c`` (``n > 0``) and whether
    both are provably real (no enclosure when they are provably not real).
    ``exact_zero``: the discriminant is known to vanish (a double real root)."""
    if exact_zero:
        return [-b / (2 * n)], True
    disc = b * b - 4 * n * c
    if disc > 0:
        root = disc.sqrt()
        return [(-b + root) / (2 * n), (-b - root) / (2 * n)], True
    if disc < 0:
        return [], False
    half = flint.arb(0, float(abs(disc).upper()) ** 0.5 * (1 + BALL_WIDENING) + TINY) / (2 * n)
    return [-b / (2 * n) + half], False


def _fibre(Q, u, d, inv, t2, multiplicity: int, double: tuple, others: list) -> tuple[list | None, bool]:
    """The real solutions over the irrational real root ``t2`` (an arb ball): a list of
    points (3 arb) and whether the root is singular; None when this precision does not
    resolve it.  ``double``: whether the branches of ``t1`` and of ``t3`` meet exactly there;
    ``others``: the other real roots (a zero's ``t2`` is one of the real roots)."""
    n1, a1, b1 = (_arb(x) for x in conic1(t2, inv))
    n3, a3, b3 = (_arb(x) for x in conic2(t2, inv))
    t1s, real1 = _branches(n1, a1, b1, double[0])
    t3s, real3 = _branches(n3, a3, b3, double[1])
    standing = []
    for t1, t3 in itertools.product(t1s, t3s):
        f3 = _arb(conic3(t3, t1, inv))
        if f3.contains(0):
            standing.append([t1, t2, t3])
    if not standing:
        return [], False
    proved, boxes = [], []
    for enclosure in standing:
        center = [flint.arb(x.mid()) for x in enclosure]
        found = _krawczyk(Q, u, d, center, enclosure)
        if found is None:
            break
        if not found[1][1].overlaps(t2):  # the box's one zero lies over another root: none here
            continue
        if any(found[1][1].overlaps(other) for other in others):  # over this root or another one
            return None, False
        boxes.append(found)
    else:
        for k, (_X, image) in enumerate(boxes):  # distinct unless one's zero lies in another's box
            same = [j for j in range(k) if all(boxes[j][0][c].contains(image[c]) for c in range(3))]
            overlap = [j for j in range(k) if all(boxes[j][1][c].overlaps(image[c]) for c in range(3))]
            if set(overlap) - set(same):
                return None, False
            if not same:
                proved.append(image)
        return proved, False
    if len(standing) == 1 and real1 and real3:  # the only combination left is the solution
        return [standing[0]], multiplicity >= 2
    return None, False


def _exact_fibre(Q, u, d, inv, t2: flint.fmpq) -> list[tuple[list, bool]]:
    """Every real solution over the exact rational root ``t2``, each with whether it is a
    multiple solution: ``[(point (3 Surd), singular)]``.

    The proof is exact.  Every solution with this ``t2`` has ``f1(t1, t2) = 0`` and
    ``f2(t2, t3) = 0``: ``t1`` and ``t3`` are roots of rational quadratics, ``p +- q sqrt(D)``
    (:func:`ppsfda_fast.engine.surds.quadratic_roots`; none real when ``D < 0``).  A
    combination is a solution exactly when the three distance equations vanish there, in
    ``Q(sqrt(D1), sqrt(D3))`` (:class:`~ppsfda_fast.engine.surds.Surd`); a solution is
    multiple (a singular configuration, two or more modes merged) exactly when the
    determinant of its Jacobian vanishes, else it is simple."""
    n1, a1, b1 = (flint.fmpq(np.asarray(x, dtype=object).item()) for x in conic1(t2, inv))
    n3, a3, b3 = (flint.fmpq(np.asarray(x, dtype=object).item()) for x in conic2(t2, inv))
    (t1s, D1), (t3s, D3) = quadratic_roots(n1, a1, b1), quadratic_roots(n3, a3, b3)
    found = []
    for (p1, q1), (p3, q3) in itertools.product(t1s, t3s):
        point = [Surd((p1, q1, 0, 0), D1, D3), Surd((t2, 0, 0, 0), D1, D3), Surd((p3, 0, q3, 0), D1, D3)]
        f, jac = _distances(Q, u, d, point, flint.fmpq, list)
        if all(v.is_zero() for v in f):
            found.append((point, _det3(jac).is_zero()))
    return found


def _det3(m: list) -> Any:
    """The determinant of a 3x3 matrix (rows of ring elements)."""
    return (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )


def _separation_bits(factor) -> float:
    """A lower bound on ``-log2`` of the distance between two roots of the squarefree integer
    polynomial ``factor`` (Mahler: ``sep >= sqrt(3 |disc|) n^-(n+2)/2 ||g||_2^-(n-1)``)."""
    n = factor.degree()
    disc = int(abs(factor.discriminant()))
    norm = max(int(abs(c)).bit_length() for c in factor.coeffs()) + 0.5 * np.log2(n + 1)
    return -(0.5 * (np.log2(3) + disc.bit_length() - 1) - (n + 2) / 2 * np.log2(n) - (n - 1) * norm)


def _isolate(factor, bits: int, separated: bool) -> list[tuple[Any, bool]] | None:
    """Isolating balls (acb) of the roots of the irreducible integer polynomial ``factor``
    (degree at least 2, so no root is rational), each with whether it is real; None when
    the current precision does not isolate them.  The work is bounded either way.
    ``separated``: Mahler's bound keeps the roots ``2^-SEPARATION_BITS`` apart, so Arb's
    ``complex_roots`` (which raises its own precision until the roots are isolated, exactly
    real or not) stops within about that many bits.  Otherwise Arb's Durand-Kerner iteration
    and its validation (``acb_poly.roots``) run up to the current precision and no further
    (Mahler's bound is pessimistic by thousands of bits on far or near-parallel frames);
    a root ball is real when its mirror image meets no other ball: the mirror image of its
    one root is a root, in some ball, so in this one, and is the root."""
    if separated:
        return [(z, z.imag == 0) for z, _ in factor.complex_roots()]
    prec = flint.ctx.prec
    try:
        flint.ctx.prec = max(prec, bits + 64)  # the coefficients exactly
        poly = flint.acb_poly(factor)
    finally:
        flint.ctx.prec = prec
    coeffs = factor.coeffs()
    lead = abs(int(coeffs[-1]))
    # Cauchy: every root is at most 1 + max |a_k / a_n|; the balls are refined to 2^-(prec/2) of it
    size = 1 + flint.fmpq(max(abs(int(c)) for c in coeffs[:-1]), lead)
    try:
        balls = poly.roots(tol=flint.arb(size * flint.fmpq(1, 2 ** (prec // 2))).upper(), maxprec=prec)
    except ValueError:
        return None
    out = []
    for k, z in enumerate(balls):
        if not z.imag.contains(0):
            out.append((z, False))
        elif any(z.conjugate().overlaps(w) for j, w in enumerate(balls) if j != k):
            return None
        else:
            out.append((flint.acb(z.real), True))
    return out


def certify_problem(P: np.ndarray, u: np.ndarray, d: np.ndarray) -> Resolved:
    """Every real mode of one problem ``B_i = P_i + t_i u_i``, ``|B_i - B_j| = d_k``
    (``P``, ``u`` (3, 3), ``d`` (3,), floats taken as the rationals they are)."""
    Q, ux, dx, s, factor = exact_problem(P, u, d)
    inv = invariants(Q, ux, dx)
    poly = flint.fmpq_poly([flint.fmpq(c) for c in octic(inv)])
    if poly.is_zero():
        return Resolved(
            roots=np.full(8, np.nan + 0j),
            passive=np.empty((0, 3)),
            residual_raw=np.empty(0),
            residual=np.empty(0),
            certified=False,  # no mode is proved: the row is degenerate (undecided, never "no mode")
            singular=False,
            at_infinity=0,
            infinite=True,
        )
    degree = poly.degree()
    numerator = poly.numer()
    bits = max(int(abs(c)).bit_length() for c in numerator.coeffs())
    if bits > MAX_BITS:
        return Resolved(
            roots=np.full(8, np.nan + 0j),
            passive=np.empty((0, 3)),
            residual_raw=np.empty(0),
            residual=np.empty(0),
            certified=False,
            singular=False,
            at_infinity=8 - degree,
            notes=[f"the exact octic has {bits}-bit coefficients (more than {MAX_BITS}): not isolated"],
        )
    # irreducible factors over Z: a factor of degree 1 is an exact rational root, solved
    # exactly; the roots of the others are irrational, isolated by Arb
    factors = [(g, int(m)) for g, m in numerator.factor()[1]]
    rational = [(flint.fmpq(-g[0], g[1]), m) for g, m in factors if g.degree() == 1]
    irrational = [(g, m, _separation_bits(g) <= SEPARATION_BITS) for g, m in factors if g.degree() > 1]
    exact = [found for root, _ in rational for found in _exact_fibre(Q, ux, dx, inv, root)]
    discriminants = [_discriminant(conic1, inv), _discriminant(conic2, inv)]
    saved = flint.ctx.prec
    points: list[list[Any]] = []
    singular, certified = False, False
    roots: list[Any] = []
    try:
        ladder = list(PRECISIONS)
        for prec in ladder:
            flint.ctx.prec = prec
            isolated = [(_isolate(g, bits, separated), m, g) for g, m, separated in irrational]
            if any(balls is None for balls, _, _ in isolated):
                continue
            roots = [(z, m, g) for balls, m, g in isolated for z, _ in balls or []]
            real = [(z.real, m, g) for balls, m, g in isolated for z, is_real in balls or [] if is_real]
            real_rational = [flint.arb(root) for root, _ in rational]
            Qa, ua, da = _balls(Q, ux, dx)
            points, singular, resolved = [], False, True
            for k, (t2, m, g) in enumerate(real):
                double = tuple(_meet_at(g, disc) for disc in discriminants)
                others = [r for j, (r, _, _) in enumerate(real) if j != k] + real_rational
                found, multiple = _fibre(Qa, ua, da, inv, t2, m, double, others)
                if found is None:
                    resolved = False
                    break
                points += found
                singular |= multiple
            if resolved:
                certified = True
                if prec >= TIGHTEN_PRECISION or not any(_wide(p) for p in points):
                    break
                # a point proved without Krawczyk (the one combination left) is as wide as its
                # root's ball: the same proof once more at the precision of the tightening
                ladder[ladder.index(prec) + 1 :] = [TIGHTEN_PRECISION]
        flint.ctx.prec = max(flint.ctx.prec, TIGHTEN_PRECISION)
        points = [_tighten(*_balls(Q, ux, dx), p) for p in points]
        points += [[x.arb() for x in point] for point, _ in exact]
        singular |= any(multiple for _, multiple in exact)
        if len(points) > degree:  # never: a bug, not an answer
            points, certified = [], False
        notes = (
            []
            if certified
            else [
                f"the exact path could not resolve every real root of the octic at "
                f"{PRECISIONS[-1]} bits: real modes may be missing"
            ]
        )
        sx, fx = [flint.arb(x) for x in s], flint.arb(factor)
        travels = np.array([[float((p[c] * fx + sx[c]).mid()) for c in range(3)] for p in points]).reshape(-1, 3)
        numeric = [
            complex(float((r.real * fx + sx[1]).mid()), float((r.imag * fx).mid()))
            for r, m, _ in roots
            for _ in range(m)
        ] + [float(flint.arb(root * factor + s[1]).mid()) + 0j for root, m in rational for _ in range(m)]
    finally:
        flint.ctx.prec = saved
    order = np.argsort(travels[:, 1], kind="stable")
    travels = travels[order]
    t, residual = travels, _residuals(P, u, d, travels)
    rest = list(numeric)
    for mode in travels:  # each mode takes the root nearest its t2
        if rest:
            rest.pop(int(np.argmin([abs(r - mode[1]) for r in rest])))
    rest.sort(key=lambda r: (r.real, r.imag))
    rest += [complex(np.nan, np.nan)] * (degree - len(travels) - len(rest))  # roots never isolated
    all_roots = np.concatenate(
        [travels[:, 1].astype(complex), np.array(rest, dtype=complex), np.full(8 - degree, np.inf + 0j)]
    )[:8]
    return Resolved(
        roots=all_roots,
        passive=t,
        residual_raw=residual,
        residual=residual,
        certified=certified,
        singular=bool(singular),
        at_infinity=8 - degree,
        notes=notes,
    )
