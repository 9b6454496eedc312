"""What ``generated/`` holds: each module's functions, taken from the derivations, and
the contracts."""

from __future__ import annotations

import sympy as sp

from ppsfda_derive.emit.printers import BACKENDS
from ppsfda_derive.emit.render import render_contracts, render_module, render_package_init
from ppsfda_derive.emit.spec import Function, Module
from ppsfda_derive.model.construction import K3, T2
from ppsfda_derive.model.distance_equations import CONSTANTS, LINES, derive_distance_equations
from ppsfda_derive.model.paper_base import PARAMETERS, derive_paper_base
from ppsfda_derive.model.universal import INVARIANTS, T1, T3, derive_universal

CGA_DOC = (
    "FDA of the 3-PPS on the paper's base (all A_i = 0, z_i = e_i, cyclic limb frames), "
    "derived by the CGA construction of Huang, Ma, Su (2019), Sec. 4."
)


def cga_module() -> Module:
    """The octic (Eq. 37) and the back substitution (Sec. 4.6) on the paper base."""
    r = derive_paper_base()
    design = PARAMETERS
    return Module(
        "cga_octic",
        CGA_DOC,
        (
            Function(
                "coefficients", design, r.octic, "a0..a8 of Eq. 37 (ascending powers of t2), content removed, a8 = 1."
            ),
            Function("k3_squared", (T2, *design), (r.k3_squared,), "k3^2 = PP* . PP* of Eq. 28, a polynomial in t2."),
            Function("eq35", (T2, *design), r.eq35, "a1, a2, a3 of Eq. 35: B1 . B1 = a1 k3^2 + a2 k3 + a3."),
            Function("point_b2", (T2, *design), r.b2, "B2 = Mb2 e0 Mb2~ (Eq. 22), Euclidean coordinates."),
            Function(
                "point_b3", (T2, K3, *design), r.b3, "B3 from the point pair (Eq. 27); the sign of k3 picks the point."
            ),
            Function(
                "point_b1",
                (T2, K3, *design),
                r.b1,
                "B1: the vector dual to the 4-blade of Eq. 33, normalised (a point where Eq. 34 holds).",
            ),
        ),
        ("CGA_PARAMETERS", design),
    )


UNIVERSAL_DOC = (
    "FDA of any 3-PPS, either actuated joint: the octic in t2 over the invariants "
    "c_k = u_i.u_j, p_k = u_i.(P_i - P_j), q_k = u_j.(P_i - P_j), e_k = |P_i - P_j|^2 - d_k^2 "
    "of the sides (i, j) = (1, 2), (2, 3), (3, 1), and n_i = u_i.u_i."
)


def universal_module() -> Module:
    """``Res_t3(Res_t1(f1, f3), f2)`` and the polynomials of its back substitution."""
    u = derive_universal()
    inv = INVARIANTS
    t1_in_f1 = sp.Poly(u.conic1, T1).all_coeffs()  # [n1, a, b]
    t3_in_f2 = sp.Poly(u.conic2, T3).all_coeffs()
    return Module(
        "universal_octic",
        UNIVERSAL_DOC,
        (
            Function(
                "coefficients",
                inv,
                u.octic,
                f"a0..a8 of the octic in t2 (ascending); expanded it has {u.octic_expanded_terms} terms.",
            ),
            Function(
                "conic2_in_t3",
                (T2, *inv),
                tuple(t3_in_f2),
                "(n3, b, c) with f2(t2, t3) = n3 t3^2 + b t3 + c: the two branches of t3.",
                complex_args=(T2,),
            ),
            Function(
                "conic1_in_t1",
                (T2, *inv),
                tuple(t1_in_f1),
                "(n1, a, b) with f1(t1, t2) = n1 t1^2 + a t1 + b: the two branches of t1.",
                complex_args=(T2,),
            ),
            Function(
                "conic3",
                (T3, T1, *inv),
                (u.conic3,),
                "f3(t3, t1) = |B3 - B1|^2 - d3^2: zero on the branch of t1 that belongs to (t2, t3).",
                complex_args=(T3, T1),
            ),
        ),
        ("UNIVERSAL_INVARIANTS", inv),
    )


DISTANCE_DOC = (
    "The distance equations f_k = |B_i - B_j|^2 - d_k^2 of the sides (i, j) = (1, 2), (2, 3), (3, 1), "
    "B_i = Q_i + t_i u_i (Eqs. 23, 29, 30), their Jacobian, and the bounds of their rounding, for "
    "Kantorovich's test; each function evaluates in the order of derive/model/distance_equations.py, "
    "whose roundings the bounds count."
)


def distance_module() -> Module:
    """The evaluations of :func:`ppsfda_derive.model.distance_equations.derive_distance_equations`."""
    r = derive_distance_equations()
    return Module(
        "distance_equations",
        DISTANCE_DOC,
        tuple(
            Function(e.name, e.args, e.results, e.doc, complex_args=e.complex_args, program=e.temporaries)
            for e in r.evaluations
        ),
        ("DISTANCE_LINES", LINES),
        tuple(str(c) for c in CONSTANTS),
    )


def generated_files() -> dict[str, str]:
    """Every file of ``generated/``, name to text."""
    modules = (cga_module(), universal_module(), distance_module())
    files = {
        "__init__.py": render_package_init(
            {
                **{m.name: m.doc for m in modules},
                "contracts": "constants, codes, side order and argument names " "shared by Python and C.",
            }
        )
    }
    for backend in BACKENDS:
        files[f"contracts{backend.suffix}"] = render_contracts(modules, backend)
        for m in modules:
            files[f"{m.name}{backend.suffix}"] = render_module(m, backend)
    return files
