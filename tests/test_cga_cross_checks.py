"""The paper's CGA construction against the universal octic, on any base."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from derive.model.algebra import E1, E2, E3, components, sandwich
from derive.model.construction import T2, Limb, axis_rotor, construct, frame_rotor
from derive.model.octic import squared_octic
from ppsfda_fast import load_mechanism
from ppsfda_fast.generated import cga_octic as cga_generated
from ppsfda_fast.generated import universal_octic as universal_generated
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.engine.invariants import invariants


def test_default_frame_rotor_is_eqs_16_to_20():
    """``Rz(beta) Rx(alpha)`` of Eqs. 16-19 and the rotor of the default frame agree."""
    mech = load_mechanism("example1")
    for z, frame in zip(mech.Z, mech.frames):
        paper = axis_rotor(z)
        ours = frame_rotor([[sp.Float(v) for v in row] for row in frame])
        for e, expected in zip((E1, E2, E3), frame):
            for r in (paper, ours):
                image = components(sandwich(r, e, sp.expand))[:3]
                np.testing.assert_allclose([float(v) for v in image], expected, atol=1e-12)


def _numeric_limbs(mech: Mechanism) -> list[Limb]:
    limbs = []
    for i in range(3):
        ch, sh = sp.symbols(f"ch{i + 1} sh{i + 1}")
        limbs.append(Limb(
            base=tuple(sp.Float(v) for v in mech.A[i]),
            frame=tuple(tuple(sp.Float(v) for v in row) for row in mech.frames[i]),
            c=sp.Float(np.cos(mech.gamma[i])), s=sp.Float(np.sin(mech.gamma[i])),
            ch=ch, sh=sh, l=sp.Float(mech.inputs[i]),
        ))
    return limbs


def test_cga_construction_on_example1_gives_the_universal_octic():
    """Motors from ``A_i`` and the limb frames (Eqs. 16-21), numbers, ``t2`` symbolic."""
    mech = load_mechanism("example1")
    cga = construct(_numeric_limbs(mech), [sp.Float(v) for v in mech.d], sp.expand)
    poly = sp.Poly(squared_octic(*cga.eq35, cga.k3_squared), T2)
    c = np.array([float(v) for v in poly.all_coeffs()[::-1]])
    scale = 20.0
    weighted = np.abs(c) * scale ** np.arange(c.size)
    # terms above t2^8 cancel in exact arithmetic; here they are rounding noise
    assert np.all(weighted[9:] < 1e-12 * weighted.max())
    P, u = mech.lines()
    ref = np.asarray(universal_generated.coefficients(*invariants(P, u, mech.d)), dtype=float)
    np.testing.assert_allclose(c[:9] / c[8], ref / ref[8], rtol=1e-8)


def test_paper_base_octics_agree_up_to_a_factor():
    rng = np.random.default_rng(11)
    mech = load_mechanism("example2")
    for _ in range(100):
        d, gamma, l = rng.uniform(2, 15, 3), rng.uniform(-np.pi, np.pi, 3), rng.uniform(1, 12, 3)
        m = Mechanism(A=mech.A, Z=mech.Z, X=mech.X, gamma=gamma, d=d, inputs=l)
        P, u = m.lines()
        ours = np.asarray(cga_generated.coefficients(*d, *np.cos(gamma), *np.sin(gamma), *l), dtype=float)
        ref = np.asarray(universal_generated.coefficients(*invariants(P, u, d)), dtype=float)
        ratio = ref[8] / ours[8]
        assert np.max(np.abs(ours * ratio - ref)) <= 1e-9 * np.max(np.abs(ref))


@pytest.mark.parametrize("value", [0.0, 1e-13])
def test_gamma3_zero_on_paper_base_is_solved(value):
    """sin(gamma_3) = 0: the CGA back substitution of Eq. 27 divides by it, the octic stays
    valid; the runtime's back substitution (the conics) does not divide, so the CGA octic
    serves, and the modes are those the exact path proves."""
    from ppsfda_fast import solve

    mech = load_mechanism("example2")
    m = Mechanism(A=mech.A, Z=mech.Z, X=mech.X, gamma=np.array([0.7, 0.9, value]), d=mech.d, inputs=mech.inputs)
    solution = solve(m)
    assert solution.method == "cga"
    exact = solve(m, certify=True)
    assert exact.certified and len(solution.poses) == len(exact.poses) >= 2
    np.testing.assert_allclose([p.t for p in solution.poses], [p.t for p in exact.poses], atol=1e-9)
    assert all(p.residual < 1e-9 for p in solution.poses)
    # the CGA octic (content removed) is still the right one there
    P, u = m.lines()
    ours = np.asarray(cga_generated.coefficients(*m.d, *np.cos(m.gamma), *np.sin(m.gamma), *m.inputs), dtype=float)
    ref = np.asarray(universal_generated.coefficients(*invariants(P, u, m.d)), dtype=float)
    np.testing.assert_allclose(ours / ours[8], ref / ref[8], rtol=1e-9, atol=1e-9 * np.max(np.abs(ref / ref[8])))


def test_paper_back_substitution_gives_the_modes():
    """The paper's back substitution (Eqs. 27, 28, 33, 35: B3 from the point pair, B1 from
    the 4-blade) at each real mode's t2 of Example 2 gives that mode's t1 and t3."""
    from ppsfda_fast import solve
    from ppsfda_fast.engine import cga_path

    mech = load_mechanism("example2")
    P, _ = mech.lines()
    solution = solve(mech)
    assert len(solution.poses) == 8
    t2 = np.array([p.t[1] for p in solution.poses])
    params = np.repeat(cga_path.parameters_from_lines(P[None], mech.d[None]), len(t2), axis=1)
    travels, real = cga_path.back_substitute(t2, params, np.full(len(t2), 1e-9))
    assert real.all()
    np.testing.assert_allclose(travels, [p.t for p in solution.poses], atol=1e-8)
