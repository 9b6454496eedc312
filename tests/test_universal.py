"""The universal octic: random mechanisms around known poses, an exact elimination as oracle."""

from __future__ import annotations

import random
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from ppsfda_fast import load_mechanism, solve
from ppsfda_fast.model.mechanism import mechanism_from_dict
from ppsfda_fast.engine.modes import find_modes


t1, t2, t3 = sp.symbols("t1 t2 t3")


def rational_unit(rng: random.Random) -> list[Fraction]:
    """A unit vector with rational coordinates (inverse stereographic projection)."""
    a, b = (Fraction(rng.randint(-30, 30), rng.randint(1, 15)) for _ in range(2))
    n = 1 + a * a + b * b
    return [(1 - a * a - b * b) / n, 2 * a / n, 2 * b / n]


def exact_problem(rng: random.Random):
    """Rational lines ``B_i = P_i + t_i u_i`` and a known rational pose; ``d^2`` from it."""
    P = [[Fraction(rng.randint(-100, 100), 10) for _ in range(3)] for _ in range(3)]
    u = [rational_unit(rng) for _ in range(3)]
    t = [Fraction(rng.randint(-100, 100), 10) for _ in range(3)]
    B = [[P[i][c] + t[i] * u[i][c] for c in range(3)] for i in range(3)]
    d2 = [sum((B[i][c] - B[j][c]) ** 2 for c in range(3)) for i, j in ((0, 1), (1, 2), (2, 0))]
    return P, u, t, d2


def eliminate(P, u, d2) -> sp.Poly:
    """SymPy resultants of the distance equations in Cartesian form (no invariants)."""
    q = lambda x: sp.Rational(x.numerator, x.denominator)  # noqa: E731
    T = (t1, t2, t3)
    B = [sp.Matrix([q(P[i][c]) + T[i] * q(u[i][c]) for c in range(3)]) for i in range(3)]
    f = [((B[i] - B[j]).T * (B[i] - B[j]))[0] - q(d2[k]) for k, (i, j) in enumerate(((0, 1), (1, 2), (2, 0)))]
    return sp.Poly(sp.resultant(sp.resultant(f[0], f[2], t1), f[1], t3), t2)


def test_random_mechanisms_against_exact_elimination():
    rng = random.Random(137)
    checked = 0
    for _ in range(200):
        P, u, t, d2 = exact_problem(rng)
        Pf, uf = np.array(P, dtype=float), np.array(u, dtype=float)
        df = np.sqrt(np.array(d2, dtype=float))
        modes = find_modes(Pf[None], uf[None], df[None])
        assert modes.degenerate[0] == 0
        ours = modes.passive[0][modes.real[0]]
        # the known pose is among the reported modes
        assert np.min(np.max(np.abs(ours - np.array(t, dtype=float)), axis=1)) < 1e-7
        assert np.all(modes.residual[0][modes.real[0]] < 1e-9 * max(df.max(), 1))
        # the real modes are the real roots of the exact eliminant (real t2 gives real t1, t3 generically)
        exact = eliminate(P, u, d2)
        assert exact.degree() == 8
        roots = sorted(float(r) for r in exact.real_roots())
        distinct = sorted(set(round(r, 9) for r in roots))
        if len(distinct) != len(roots):
            continue  # a double root: a singular configuration, left to the certified classification
        assert np.allclose(sorted(ours[:, 1]), roots, rtol=1e-7, atol=1e-7), (sorted(ours[:, 1]), roots)
        checked += 1
    assert checked >= 190


def test_example1_matches_table2():
    """Table 2 (Sec. 5.1), t2 and B to about 1e-3, except its misprints."""
    solution = solve(load_mechanism("example1"))
    assert solution.method == "universal"
    assert len(solution.poses) == 4
    table2 = {  # t2: (B1, B2, B3) as printed
        -0.8025: ((15.035, 9.674, 4.613), (11.818, 4.637, -3.403), (5.404, 7.089, 3.866)),
        -6.9077: ((-0.969, -3.754, -7.448), (6.168, 2.58, -4.462), (7.934, -7.261, -4.546)),
        -13.575: ((7.994, 3.766, -0.693), (-0.002, 0.335, -5.619), (7.672, -5.773, -3.674)),
    }
    poses = sorted(solution.poses, key=lambda p: p.t[1])
    for pose, (printed_t2, printed_B) in zip(poses[:3], sorted(table2.items())):
        assert abs(pose.t[1] - printed_t2) < 1.5e-3
        assert np.max(np.abs(pose.B - np.array(printed_B))) < 4e-3
    # row 1 of Table 2 prints t2 = 0.2414 and B2_x = 12.263; the constraints give these:
    last = poses[3]
    assert abs(last.t[1] - 0.0016016) < 1e-6
    np.testing.assert_allclose(last.B, [[3.757, 0.211, -3.886], [12.563, 4.908, -3.264], [5.487, 6.62, 3.591]], atol=1.5e-3)
    for pose in poses:
        assert pose.residual < 1e-12 * 10


def random_mechanism(rng: np.random.Generator, actuated: str, explicit_x: bool) -> tuple[dict, np.ndarray]:
    """A random mechanism file (dict) built around a known pose; returns it and the passive joints."""
    A = rng.uniform(-10, 10, (3, 3))
    Z = rng.normal(size=(3, 3))
    Z /= np.linalg.norm(Z, axis=1)[:, None]
    gamma = rng.uniform(-np.pi, np.pi, 3)
    data = {"angle_unit": "rad", "actuated": actuated, "A": A.tolist(), "Z": Z.tolist(), "gamma": gamma.tolist()}
    if explicit_x:
        X = np.cross(Z, rng.normal(size=(3, 3)))
        data["X"] = (X / np.linalg.norm(X, axis=1)[:, None]).tolist()
    inputs = rng.uniform(-8, 8, 3)
    passive = rng.uniform(-8, 8, 3)
    data[actuated] = inputs.tolist()
    data["d"] = [1.0, 1.0, 1.0]
    P, u = mechanism_from_dict(data).lines()
    B = P + passive[:, None] * u
    data["d"] = np.linalg.norm(B - np.roll(B, -1, axis=0), axis=1).tolist()
    return data, passive


@pytest.mark.parametrize("actuated", ["l", "t"])
@pytest.mark.parametrize("explicit_x", [False, True])
def test_random_mechanisms_recover_the_known_pose(actuated, explicit_x):
    rng = np.random.default_rng([ord(actuated), int(explicit_x)])
    for _ in range(100):
        data, passive = random_mechanism(rng, actuated, explicit_x)
        solution = solve(mechanism_from_dict(data))
        inputs = np.array([p.l if actuated == "l" else p.t for p in solution.poses])
        found = np.array([p.t if actuated == "l" else p.l for p in solution.poses])
        assert np.allclose(inputs, data[actuated], rtol=0, atol=1e-12)
        assert np.min(np.max(np.abs(found - passive), axis=1)) < 1e-7
        assert all(p.residual < 1e-9 for p in solution.poses)


def test_paper_base_both_paths_agree():
    rng = np.random.default_rng(3)
    mech = load_mechanism("example2")
    for _ in range(50):
        l = rng.uniform(2, 12, 3)
        a, b = solve(mech, l, method="cga"), solve(mech, l, method="universal")
        assert a.method == "cga" and b.method == "universal"
        assert len(a.poses) == len(b.poses)
        for p, q in zip(a.poses, b.poses):
            np.testing.assert_allclose(p.B, q.B, atol=1e-8)
