"""The paper's CGA construction (Sec. 4), one function per step.

Every function cites the equation it implements.  Angles enter through
``c_i = cos gamma_i``, ``s_i = sin gamma_i``; the rotors of Eq. 10 need the half
angles, which are symbols ``ch_i, sh_i`` removed after each sandwich (Eq. 13) by
``ch^2 = (1 + c)/2``, ``sh^2 = (1 - c)/2``, ``ch sh = s/2``.

Scaled points: Eq. 27 divides by ``einf . PP*``; we keep the numerator and its
weight instead (a point ``w B``), so every quantity stays polynomial in ``t2`` and
``k3``.  A sphere (Eqs. 29-30) built on ``w B`` is the same sphere scaled by ``w``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import sympy as sp
from galgebra.mv import Mv

from ppsfda_derive.model.algebra import (
    E0,
    E1,
    E2,
    E3,
    EINF,
    EUCLID,
    components,
    dual,
    map_coefficients,
    rotor,
    sandwich,
    sphere,
    translator,
    vector,
)

#: the passive travel of limb 2, the octic's unknown (Eq. 37)
T2 = sp.Symbol("t2")
#: ``k3 = sqrt(PP* . PP*)`` of Eq. 28, kept as a symbol with ``k3^2 = q(t2)``
K3 = sp.Symbol("k3")


@dataclass(frozen=True)
class Limb:
    """One limb: base point ``A_i``, limb frame rows ``(x_i, y_i, z_i)``, and the
    symbols of its design (``gamma_i`` through ``c, s`` and half angles) and input ``l_i``."""

    base: tuple[sp.Expr, sp.Expr, sp.Expr]
    frame: tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...], tuple[sp.Expr, ...]]
    c: sp.Symbol
    s: sp.Symbol
    ch: sp.Symbol
    sh: sp.Symbol
    l: sp.Symbol

    def reduce(self, expr: sp.Expr) -> sp.Expr:
        """Remove this limb's half angles from a polynomial even in them."""
        poly = sp.Poly(sp.expand(expr), self.ch, self.sh)
        out = sp.Integer(0)
        for (a, b), coef in poly.terms():
            if (a + b) % 2:
                raise ValueError("odd power of a half angle: not the image of a sandwich")
            if a % 2:
                term = self.s / 2 * ((1 + self.c) / 2) ** (a // 2) * ((1 - self.c) / 2) ** (b // 2)
            else:
                term = ((1 + self.c) / 2) ** (a // 2) * ((1 - self.c) / 2) ** (b // 2)
            out += coef * term
        return sp.expand(out)


def frame_rotor(frame: Sequence[Sequence[sp.Expr]]) -> Mv:
    """Rotor taking ``e1, e2, e3`` to the limb frame ``x_i, y_i, z_i`` (Eqs. 16-20).

    Eqs. 16-19 give the frame of the default rule as ``Rz(beta_i) Rx(alpha_i)``;
    for any frame, ``R`` is proportional to ``1 + sum_k f_k e_k`` (the frame's
    rotation is never a half turn for the frames used here)."""
    unnormalised = 1 + sum((vector(f) * e for f, e in zip(frame, EUCLID)), 0 * E1)
    norm_squared = sp.expand((unnormalised * unnormalised.rev()).scalar())
    if abs(norm_squared) < 1e-12:
        raise ValueError("frame is a half turn from the base frame")
    return unnormalised / sp.sqrt(norm_squared)


def axis_angles(z: Sequence[float]) -> tuple[float, float]:
    """``(alpha_i, beta_i)`` of the limb axis ``z_i`` (Eqs. 16-19), radians."""
    zx, zy, zz = (float(v) for v in z)
    if zy != 0:
        alpha = math.acos(zz) if zy < 0 else -math.acos(zz)  # Eq. 16
        return alpha, math.atan(-zx / zy)  # Eq. 17
    alpha = -math.acos(zz) if zx > 0 else math.acos(zz)  # Eq. 18 (its test reads z_ix)
    return alpha, 0.0  # Eq. 19


def axis_rotor(z: Sequence[float]) -> Mv:
    """``Rz(beta_i) Rx(alpha_i)`` (Eqs. 16-20): the rotor of the default limb frame.

    Eq. 20 prints ``Rx = cos + e12 sin`` and ``Rz = cos + e23 sin``; the planes of
    rotation about x and z are ``e23`` and ``e12``, which is what is used here."""
    alpha, beta = axis_angles(z)
    return rotor(E1 * E2, math.cos(beta / 2), math.sin(beta / 2)) * rotor(
        E2 * E3, math.cos(alpha / 2), math.sin(alpha / 2)
    )


def base_motor(limb: Limb) -> Mv:
    """``M_i = T_xi T_yi T_zi R_i``: universe frame to limb frame ``O_i`` (Eq. 20)."""
    return translator(limb.base) * frame_rotor(limb.frame)


def spin_about_z(limb: Limb) -> Mv:
    """``R_iz = cos(gamma_i/2) - e12 sin(gamma_i/2)`` (Eqs. 21, 24, 31)."""
    return rotor(E1 * E2, limb.ch, limb.sh)


def motor_b2(limb2: Limb, t2: sp.Expr = T2) -> Mv:
    """``Mb2 = M2 T2z R2z T2x`` (Eq. 21)."""
    return base_motor(limb2) * translator((0, 0, t2)) * spin_about_z(limb2) * translator((limb2.l, 0, 0))


def point_b2(limb2: Limb, t2: sp.Expr = T2) -> Mv:
    """``B2 = Mb2 e0 Mb2~`` (Eq. 22), a conformal point with one unknown ``t2``."""
    return sandwich(motor_b2(limb2, t2), E0, limb2.reduce)


def rotated_plane(limb: Limb) -> Mv:
    """The ``x_i z_i``-plane turned by ``gamma_i`` about ``z_i``: ``pi1`` (Eq. 24), ``pi3`` (Eq. 31)."""
    return sandwich(base_motor(limb) * spin_about_z(limb), E2, limb.reduce)


def offset_plane(limb: Limb) -> Mv:
    """The ``x_i z_i``-plane moved by ``l_i sin gamma_i`` along ``y_i``: ``pi2`` (Eq. 25), ``pi4`` (Eq. 32)."""
    motor = base_motor(limb) * translator((0, limb.l * limb.s, 0))
    return sandwich(motor, E2, limb.reduce)


def point_pair_b3(b2: Mv, d2: sp.Expr, limb3: Limb) -> Mv:
    """OPNS point pair of ``B3``: the dual of ``S_b2b3 ^ pi1 ^ pi2`` (Eqs. 23-26)."""
    sphere_b2b3 = sphere(b2, d2**2)  # Eq. 23
    ipns = sphere_b2b3 ^ rotated_plane(limb3) ^ offset_plane(limb3)  # Eq. 26
    return map_coefficients(dual(ipns), sp.expand)


def k3_squared(pair: Mv) -> sp.Expr:
    """``k3^2 = PP* . PP*`` (Eq. 28), a polynomial in ``t2``."""
    return sp.expand((pair | pair).scalar())


def scaled_point_b3(pair: Mv, k3: sp.Expr = K3) -> Mv:
    """``w B3 = -(k3 + PP*)(einf . PP*)``: Eq. 27 times its denominator ``(einf . PP*)^2``.

    Grade 1 once ``k3^2`` is replaced by Eq. 28; the sign of ``k3`` picks one
    point of the pair."""
    return -(k3 + pair) * (EINF | pair)


def four_blade_b1(b2: Mv, b3_scaled: Mv, d1: sp.Expr, d3: sp.Expr, limb1: Limb) -> Mv:
    """``B*_b1 = S_b3b1 ^ S_b2b1 ^ pi3 ^ pi4`` (Eqs. 29-33)."""
    sphere_b2b1 = sphere(b2, d1**2)  # Eq. 29
    sphere_b3b1 = sphere(b3_scaled, d3**2)  # Eq. 30
    return sphere_b3b1 ^ sphere_b2b1 ^ rotated_plane(limb1) ^ offset_plane(limb1)


def point_b1(four_blade: Mv) -> Mv:
    """The vector dual to the 4-blade (Eq. 33): a point, up to scale, exactly when Eq. 34 holds."""
    return dual(four_blade)


@dataclass(frozen=True)
class Construction:
    """The pieces of Sec. 4 for one mechanism, polynomial in ``t2`` and ``k3``."""

    b2: Mv  # Eq. 22
    k3_squared: sp.Expr  # q(t2), Eq. 28
    b3_scaled: Mv  # w B3, Eq. 27, k3 reduced to degree one
    b1_dual: Mv  # the vector dual to the 4-blade of Eq. 33
    eq35: tuple[sp.Expr, sp.Expr, sp.Expr]  # a1, a2, a3 of Eq. 35

    def euclidean(self, point: Mv) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
        """Euclidean coordinates and weight of a scaled point, ``k3`` reduced."""
        return tuple(reduce_k3(e, self.k3_squared) for e in components(point))


def reduce_k3(expr: sp.Expr, q: sp.Expr) -> sp.Expr:
    """``expr`` with ``k3^2`` replaced by ``q(t2)`` (Eq. 28)."""
    return sp.Poly(expr, K3).rem(sp.Poly(K3**2 - q, K3)).as_expr()


def construct(limbs: Sequence[Limb], d: Sequence[sp.Expr], reduce: Callable[[sp.Expr], sp.Expr]) -> Construction:
    """Sec. 4 from Eq. 22 to Eq. 35 for limbs 1, 2, 3 and sides ``d``; ``reduce``
    normalises every polynomial (modulo ``s^2 + c^2 = 1`` for symbolic angles)."""
    limb1, limb2, limb3 = limbs
    b2 = point_b2(limb2)
    pair = point_pair_b3(b2, d[1], limb3)
    q = reduce(k3_squared(pair))
    b3 = map_coefficients(scaled_point_b3(pair), lambda e: reduce(reduce_k3(e, q)))
    x1 = map_coefficients(point_b1(four_blade_b1(b2, b3, d[0], d[2], limb1)), sp.expand)
    eq35 = tuple(reduce(a) for a in eq35_coefficients((x1 | x1).scalar(), K3))
    return Construction(b2, q, b3, x1, eq35)


def eq35_coefficients(b1_square: sp.Expr, k3: sp.Symbol = K3) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """``(a1, a2, a3)`` of Eq. 35: ``B1 . B1 = a1 k3^2 + a2 k3 + a3`` (Eq. 34 expanded)."""
    poly = sp.Poly(sp.expand(b1_square), k3)
    if poly.degree() > 2:
        raise ValueError("B1 . B1 is not quadratic in k3")
    return tuple(poly.coeff_monomial(k3**n) for n in (2, 1, 0))
