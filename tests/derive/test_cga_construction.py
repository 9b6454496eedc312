"""The paper's CGA construction (ppsfda_derive.model: motors, Eqs. 16-37) on numbers, against
the frames of the runtime and the universal octic (a different elimination)."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast import load_mechanism
from ppsfda_fast.engine.invariants import invariants
from ppsfda_fast.generated import universal_octic as universal_generated
from ppsfda_fast.model.mechanism import Mechanism

sp = pytest.importorskip("sympy")
pytest.importorskip("galgebra")

from ppsfda_derive.model.algebra import E1, E2, E3, components, sandwich  # noqa: E402
from ppsfda_derive.model.construction import T2, Limb, axis_rotor, construct, frame_rotor  # noqa: E402
from ppsfda_derive.model.octic import squared_octic  # noqa: E402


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
        limbs.append(
            Limb(
                base=tuple(sp.Float(v) for v in mech.A[i]),
                frame=tuple(tuple(sp.Float(v) for v in row) for row in mech.frames[i]),
                c=sp.Float(np.cos(mech.gamma[i])),
                s=sp.Float(np.sin(mech.gamma[i])),
                ch=ch,
                sh=sh,
                l=sp.Float(mech.inputs[i]),
            )
        )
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
