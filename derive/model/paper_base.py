"""The derivation on the paper's symbolic base: octic and back substitution.

The base of the appendix (docs/mechanism-format.md): every ``A_i = 0``, ``z_i = e_i`` and the
cyclic limb frames ``x_i = e_(i+1)``, ``y_i = e_(i+2)``.  The design ``d_i``,
``gamma_i`` (as ``c_i, s_i``) and the inputs ``l_i`` stay symbolic.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ppsfda_derive.model.construction import K3, T2, Limb, construct
from ppsfda_derive.model.octic import TrigRing, primitive_monic, squared_octic

D = sp.symbols("d1:4")
C = sp.symbols("c1:4")
S = sp.symbols("s1:4")
L = sp.symbols("l1:4")
#: argument order of every generated function of the paper base
PARAMETERS: tuple[sp.Symbol, ...] = (*D, *C, *S, *L)

_AXES = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def paper_limbs() -> tuple[Limb, Limb, Limb]:
    """The three limbs of the paper base, frames ``(e_(i+1), e_(i+2), e_i)``."""
    zero = (sp.Integer(0),) * 3
    limbs = []
    for i in range(3):
        frame = tuple(tuple(sp.Integer(v) for v in _AXES[(i + k) % 3]) for k in (1, 2, 0))
        ch, sh = sp.symbols(f"ch{i + 1} sh{i + 1}")
        limbs.append(Limb(zero, frame, C[i], S[i], ch, sh, L[i]))
    return tuple(limbs)


@dataclass(frozen=True)
class PaperBaseDerivation:
    """Everything the runtime needs, each entry a SymPy expression in ``PARAMETERS``
    (and ``t2``, ``k3`` where named)."""

    octic: tuple[sp.Expr, ...]  # a0..a8 of Eq. 37
    k3_squared: sp.Expr  # q(t2), Eq. 28
    eq35: tuple[sp.Expr, sp.Expr, sp.Expr]  # a1, a2, a3 of Eq. 35
    b2: tuple[sp.Expr, sp.Expr, sp.Expr]  # Eq. 22
    b3: tuple[sp.Expr, sp.Expr, sp.Expr]  # Eq. 27
    b1: tuple[sp.Expr, sp.Expr, sp.Expr]  # Eq. 33, the dual vector normalised


def derive_paper_base() -> PaperBaseDerivation:
    """Run Sec. 4 on the paper base: Eqs. 22-37 and the back substitution of Sec. 4.6."""
    ctx = TrigRing(T2, PARAMETERS, tuple(zip(C, S)), extra=(K3,))
    cga = construct(paper_limbs(), D, lambda e: ctx.reduce(e).as_expr())
    a1, a2, a3 = (ctx.reduce(a) for a in cga.eq35)
    octic = primitive_monic(ctx, squared_octic(a1, a2, a3, ctx.reduce(cga.k3_squared)))

    def euclidean(point) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
        *xyz, weight = cga.euclidean(point)
        return tuple(sp.cancel(ctx.reduce(e).as_expr() / ctx.reduce(weight).as_expr()) for e in xyz)

    return PaperBaseDerivation(
        octic=tuple(c.as_expr() for c in octic),
        k3_squared=cga.k3_squared,
        eq35=cga.eq35,
        b2=euclidean(cga.b2),
        b3=euclidean(cga.b3_scaled),
        b1=euclidean(cga.b1_dual),
    )
