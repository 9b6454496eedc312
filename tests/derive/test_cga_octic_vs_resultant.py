"""The generated CGA octic against an elimination sharing no code with it.

The oracle: SymPy resultants of the three distance equations, eliminating ``t1``
then ``t3``, in exact rational arithmetic at random design points whose angles
have rational sines and cosines.
"""

from __future__ import annotations

import random

import numpy as np
import pytest

from ppsfda_fast.generated import cga_octic as generated
from tests.helpers.mechanisms import random_paper_design

sp = pytest.importorskip("sympy")

t1, t2, t3 = sp.symbols("t1 t2 t3")


def resultant_octic(design) -> list[sp.Rational]:
    """Coefficients (ascending) of ``Res_t3(Res_t1(f12, f31), f23)`` on the paper base."""
    d, c, s, l = ([sp.Rational(v.numerator, v.denominator) for v in design[k]] for k in "dcsl")
    B1 = sp.Matrix([t1, l[0] * c[0], l[0] * s[0]])
    B2 = sp.Matrix([l[1] * s[1], t2, l[1] * c[1]])
    B3 = sp.Matrix([l[2] * c[2], l[2] * s[2], t3])
    f12 = ((B1 - B2).T * (B1 - B2))[0] - d[0] ** 2
    f23 = ((B2 - B3).T * (B2 - B3))[0] - d[1] ** 2
    f31 = ((B3 - B1).T * (B3 - B1))[0] - d[2] ** 2
    r = sp.resultant(sp.resultant(f12, f31, t1), f23, t3)
    return sp.Poly(r, t2).all_coeffs()[::-1]


def test_octic_equals_resultant_up_to_a_factor():
    rng = random.Random(20190325)
    for _ in range(60):
        design = random_paper_design(rng)
        exact = resultant_octic(design)
        assert len(exact) == 9, "the resultant is an octic in t2"
        ours = generated.coefficients(*(float(v) for k in "dcsl" for v in design[k]))
        ref = np.array([float(e / exact[-1]) for e in exact])
        ours = ours / ours[-1]
        assert np.max(np.abs(ours - ref)) <= 1e-10 * np.max(np.abs(ref)), (design, ours, ref)
