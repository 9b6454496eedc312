"""A zero is reported at the Newton point of the point its test passed at, proved accurate.

Both engines (``engine/kantorovich.py``'s ``refine`` and ``newton_truncation``;
``refine_lanes`` and ``newton_truncation`` in ``src/libppsfda/ppsfda.c``) make Kantorovich's
test from the start itself and accept a zero when its computed Newton point ``x~`` is proved
within ``newton_truncation + noise`` of the zero with ``newton_truncation <= noise``
(the module docstring's "The Newton point").  Checked against exact zeros (python-flint):

- each term of the bound has a case that fails without it: ``K L r_exist^2 / 2`` on
  Kantorovich's quadratic, where it is the Newton point's exact error; ``delta beta`` with a
  ``Y`` 1 % off ``J^-1``; ``noise`` at a start on the zero, where the rest is ~1e-31
  (``EPS size`` is the rounding of ``x - dx`` beyond ``noise``'s ``4 EPS max |x|``, and
  ``K L r_exist^2 / 2 >= EPS size`` wherever ``size`` is not itself at rounding: no case
  isolates it);
- ``refine`` in both engines, from starts 1e-3 to 1e-12 off the zeros of Example 2 and of
  random problems: every accepted zero's reported point is within ``2 noise`` (here 2e-14
  relative) of the exact zero, and starts on a zero need a single test.
"""

from __future__ import annotations

import ctypes
import shutil

import flint
import numpy as np
import pytest

from ppsfda_fast.engine import kantorovich
from ppsfda_fast.generated.contracts import DEGREE, LIPSCHITZ, NEWTON_STEPS
from tests.helpers.c_harness import PRELUDE, build_harness
from tests.runtime.test_kantorovich import example2_zeros
from tests.runtime.test_proof_audit import bound_at, exact_equations, quadratic, quadratic_zeros

GCC = shutil.which("gcc")
EPS = kantorovich.EPS
#: the reported points of accepted zeros, against the exact zeros: 2 noise, relative
ACCURATE = 2e-14

HARNESS = (
    PRELUDE
    + r"""
/* kantorovich_bound at x with f, jac and the given Y, and the Newton point as refine_lanes
 * computes it: newton (3), and out = {verified, truncation, noise, size, K, delta, beta, r_exist} */
void np_bound(const double complex *x, const double complex *f, const double complex *jac,
              const double complex *y, double ferr, double jerr, double complex *newton, double *out)
{
    double complex J[3][3], Y[3][3];
    memcpy(J, jac, sizeof J);
    memcpy(Y, y, sizeof Y);
    Bound b;
    int ok;
    double exist, unique, size = 0.0;
    kantorovich_bound(x, f, J, Y, ferr, jerr, &b, &ok, &exist, &unique);
    for (int r = 0; r < 3; ++r) {
        double complex dx = times3(Y[r], f);
        size = maxp(size, abs_hi(dx));
        newton[r] = ppsfda_cmake(ppsfda_creal(x[r]) - ppsfda_creal(dx), ppsfda_cimag(x[r]) - ppsfda_cimag(dx));
    }
    out[0] = ok;
    out[1] = newton_truncation(&b, exist, size);
    out[2] = b.noise;
    out[3] = size;
    out[4] = b.K;
    out[5] = b.delta;
    out[6] = b.beta;
    out[7] = exist;
}

/* refine_lanes from the W starts (W x 3) on the lines Q, u, sides d (unit size, exact):
 * the reported points (W x 3), ok and precise (W each); the number of tests returned */
int np_refine(const double *Q, const double *u, const double *d, const double complex *starts,
              double complex *newton, int *ok, int *precise)
{
    Problem pr = problem_of(Q, u, d, 0.0);
    Zero z[W];
    for (int l = 0; l < W; ++l) memcpy(z[l].x, starts + 3 * l, sizeof z[l].x);
    int tests = refine_lanes(&pr, z);
    for (int l = 0; l < W; ++l) {
        memcpy(newton + 3 * l, z[l].newton, sizeof z[l].newton);
        ok[l] = z[l].ok;
        precise[l] = z[l].precise;
    }
    return tests;
}
"""
)


# --- the engines behind one interface ------------------------------------------------------


class PythonNewton:
    name = "numpy"

    def bound(self, x, f, jac, Y, f_error=0.0, jac_error=0.0) -> dict:
        b = bound_at(x, f, jac, f_error, jac_error, Y)
        size = kantorovich.upper(b.step).max(axis=-1)
        return {
            "verified": bool(b.verified[0]),
            "newton": np.asarray(x, complex) - b.step[0],
            "truncation": float(kantorovich.newton_truncation(b, size)[0]),
            "noise": float(b.noise[0]),
            "size": float(size[0]),
            "K": float(b.K[0]),
            "delta": float(b.delta[0]),
            "beta": float(b.beta[0]),
            "r_exist": float(b.r_exist[0]),
        }

    def refine(self, Q, u, d, starts) -> tuple[np.ndarray, np.ndarray, int]:
        k = len(starts)
        rep = np.zeros(k, dtype=int)
        r = kantorovich.refine(Q[None][rep], u[None][rep], d[None][rep], starts, np.zeros(k))
        return r.newton, r.verified & r.precise, -1


class CNewton:
    name = "c"

    def __init__(self, lib: ctypes.CDLL) -> None:
        self.lib = lib

    def bound(self, x, f, jac, Y, f_error=0.0, jac_error=0.0) -> dict:
        bufs = [np.ascontiguousarray(a, complex) for a in (x, f, jac, Y)]
        newton, out = np.zeros(3, complex), np.zeros(8)
        self.lib.np_bound(*(b.ctypes.data for b in bufs), f_error, jac_error, newton.ctypes.data, out.ctypes.data)
        names = ("truncation", "noise", "size", "K", "delta", "beta", "r_exist")
        return {"verified": bool(out[0]), "newton": newton} | dict(zip(names, map(float, out[1:]), strict=True))

    def refine(self, Q, u, d, starts) -> tuple[np.ndarray, np.ndarray, int]:
        newton, ok, precise = np.zeros((DEGREE, 3), complex), np.zeros(DEGREE, np.intc), np.zeros(DEGREE, np.intc)
        bufs = [np.ascontiguousarray(a, float) for a in (Q, u, d)] + [np.ascontiguousarray(starts, complex)]
        tests = self.lib.np_refine(
            *(b.ctypes.data for b in bufs), newton.ctypes.data, ok.ctypes.data, precise.ctypes.data
        )
        return newton, ok.astype(bool) & precise.astype(bool), tests


@pytest.fixture(scope="module", params=["numpy", "c"])
def engine(request, tmp_path_factory):
    if request.param == "numpy":
        return PythonNewton()
    if GCC is None:
        pytest.skip("gcc is not installed")
    lib = build_harness(HARNESS, tmp_path_factory.mktemp("newton_point"))
    p = ctypes.c_void_p
    lib.np_bound.argtypes = [p, p, p, p, ctypes.c_double, ctypes.c_double, p, p]
    lib.np_bound.restype = None
    lib.np_refine.argtypes = [p] * 7
    lib.np_refine.restype = ctypes.c_int
    return CNewton(lib)


# --- exact values ------------------------------------------------------------------------------


def _gap(newton: np.ndarray, exact: list) -> flint.arb:
    """``max_c |newton_c - exact_c|``, an upper bound in ball arithmetic."""
    gaps = [abs(flint.acb(float(z.real), float(z.imag)) - e) for z, e in zip(newton, exact)]
    top = gaps[0]
    for g in gaps[1:]:
        top = top.max(g)
    return top


def _holds(gap: flint.arb, bound: float) -> bool:
    """``gap < bound`` proved (the ball's upper end below it)."""
    return bool(gap < flint.arb(bound))


def _fails(gap: flint.arb, bound: float) -> bool:
    """``gap > bound`` proved."""
    return bool(gap > flint.arb(bound))


def exact_zero(Q, u, d, x0) -> list:
    """The zero of the distance equations of ``Q, u, d`` near ``x0``: Newton in 256-bit balls."""
    x = [flint.acb(float(z.real), float(z.imag)) for z in x0]
    for _ in range(12):
        x = [z.mid() for z in x]
        f, jac = exact_equations(Q, u, d, x)
        step = jac.solve(f)
        x = [x[i] - step[i, 0] for i in range(3)]
    return x


# --- each term of the bound ---------------------------------------------------------------------


def _without(got: dict, term: str) -> float:
    """``newton_truncation`` from the test's fields with one term left out (generously: no
    rounding up), to show a case the bound would get wrong without it."""
    terms = {
        "quadratic": got["K"] * LIPSCHITZ * got["r_exist"] ** 2 / 2,
        "defect": got["delta"] * got["beta"],
        "size": EPS * got["size"],
    }
    return 2 * sum(v for k, v in terms.items() if k != term)


def test_the_quadratic_term_is_the_newton_points_error(engine):
    """Kantorovich's quadratic at 0: the Newton point is ``beta0`` (exact) and the zero
    ``2 beta0 / (1 + sqrt(1 - 16 beta0))``; their gap is exactly ``K L r_exist^2 / 2`` (the bound
    is sharp there): within the bound, and beyond it without that term."""
    with flint.ctx.workprec(256):
        for beta0 in (1e-7, 1e-5, 1e-3, 0.02, 0.06):
            x, f, jac, f_error, jac_error = quadratic(beta0)
            got = engine.bound(x, f, jac, np.diag([-1.0, 1, 1]).astype(complex), f_error, jac_error)
            assert got["verified"]
            zero = 2 * flint.arb(beta0) / (1 + (1 - 16 * flint.arb(beta0)).sqrt())
            gap = _gap(got["newton"], [flint.acb(zero), flint.acb(0), flint.acb(0)])
            assert _holds(gap, got["truncation"] + got["noise"])
            assert _fails(gap, _without(got, "quadratic") + got["noise"]), beta0


def test_the_defect_term_covers_a_y_off_the_inverse(engine):
    """With ``Y`` 1 % off ``J^-1`` the Newton point ``x - Y f`` is ``delta beta`` off the exact
    Newton point: within the bound, and beyond it without ``delta beta``."""
    with flint.ctx.workprec(256):
        for beta0 in (1e-12, 1e-10, 1e-8):
            x, f, jac, f_error, jac_error = quadratic(beta0)
            Y = np.diag([-1.01, 1.0, 1.0]).astype(complex)
            got = engine.bound(x, f, jac, Y, f_error, jac_error)
            assert got["verified"]
            zero = 2 * flint.arb(beta0) / (1 + (1 - 16 * flint.arb(beta0)).sqrt())
            gap = _gap(got["newton"], [flint.acb(zero), flint.acb(0), flint.acb(0)])
            assert _holds(gap, got["truncation"] + got["noise"])
            assert got["delta"] > 0.005
            assert _fails(gap, _without(got, "defect") + got["noise"]), beta0


def test_the_noise_covers_a_start_on_the_zero(engine):
    """At the double nearest a zero (Kantorovich's quadratic, and random problems) the Newton
    point is off the zero by rounding alone, which ``noise`` bounds and nothing else does."""
    rng = np.random.default_rng(40)
    with flint.ctx.workprec(256):
        for beta0 in (1e-3, 0.01, 0.05):
            near = float(quadratic_zeros(beta0)[0])
            x, f, jac, f_error, jac_error = quadratic(beta0, at=near)
            got = engine.bound(x, f, jac, np.linalg.inv(jac), f_error, jac_error)
            zero = 2 * flint.arb(beta0) / (1 + (1 - 16 * flint.arb(beta0)).sqrt())
            gap = _gap(got["newton"], [flint.acb(zero), flint.acb(0), flint.acb(0)])
            assert got["verified"] and got["truncation"] <= got["noise"]
            assert _holds(gap, got["truncation"] + got["noise"])
            assert _fails(gap, got["truncation"]), beta0
        fails = 0
        for _ in range(20):
            Q, u, d, zero = _random_problem(rng)
            x = np.array([complex(float(z.real.mid()), float(z.imag.mid())) for z in zero])
            f, jac, f_error, jac_error = kantorovich.equations_at(Q[None], u[None], d[None], x[None], np.zeros(1))
            got = engine.bound(x, f[0], jac[0], kantorovich._inverse(jac)[0], float(f_error[0]), float(jac_error[0]))
            gap = _gap(got["newton"], zero)
            assert got["verified"] and _holds(gap, got["truncation"] + got["noise"])
            fails += _fails(gap, got["truncation"])
        assert fails >= 10, fails


# --- refine: every accepted zero is reported accurately --------------------------------------


def _random_problem(rng):
    """Lines of unit size through a known real pose, and that pose (exact, as balls)."""
    Q = rng.uniform(-1.0, 1.0, (3, 3))
    u = rng.standard_normal((3, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    pose = rng.uniform(-0.5, 0.5, 3)
    B = Q + pose[:, None] * u
    d = np.array([np.linalg.norm(B[i] - B[j]) for i, j in ((0, 1), (1, 2), (2, 0))])
    return Q, u, d, exact_zero(Q, u, d, pose.astype(complex))


def _example2():
    """Example 2's preconditioned lines and its 8 real zeros there."""
    pre, tau = example2_zeros()
    return pre.Q[0], pre.u[0], pre.d[0], tau.astype(complex)


@pytest.mark.parametrize("offset", [1e-3, 1e-5, 1e-8, 1e-12, 0.0])
def test_refine_reports_every_accepted_zero_accurately(engine, offset):
    """Example 2's 8 real zeros (its lines preconditioned) from starts ``offset`` off: every
    zero accepted before the last test is reported within ``ACCURATE`` of the exact zero.
    Far starts are not accepted at their first test (a test taking the first Newton point
    for the zero fails here); starts on the zero are, at one test."""
    Q, u, d, tau = _example2()
    rng = np.random.default_rng(int(offset * 1e12) % 1000)
    starts = tau + offset * (rng.standard_normal((DEGREE, 3)) + 1j * rng.standard_normal((DEGREE, 3)))
    newton, accepted, tests = engine.refine(Q, u, d, starts)
    assert accepted.all()
    with flint.ctx.workprec(256):
        for k in range(DEGREE):
            zero = exact_zero(Q, u, d, tau[k])
            size = max(1.0, float(np.abs(tau[k]).max()))
            assert _holds(_gap(newton[k], zero), ACCURATE * size), (k, offset)
    if engine.name == "c" and offset <= 1e-12:
        assert tests == 1
    if engine.name == "c" and offset >= 1e-5:
        assert 1 < tests <= NEWTON_STEPS


def test_refine_on_random_problems(engine):
    """Random problems through a known pose, starts 1e-9 to 1e-4 off it: accepted zeros are
    within ``ACCURATE`` of it."""
    rng = np.random.default_rng(41)
    accepted_count = 0
    with flint.ctx.workprec(256):
        for _ in range(6):
            Q, u, d, zero = _random_problem(rng)
            x = np.array([complex(float(z.real.mid()), float(z.imag.mid())) for z in zero])
            offsets = 10.0 ** rng.uniform(-9, -4, DEGREE)
            starts = x + offsets[:, None] * rng.standard_normal((DEGREE, 3))
            newton, accepted, _ = engine.refine(Q, u, d, starts)
            for k in np.flatnonzero(accepted):
                assert _holds(_gap(newton[k], zero), ACCURATE), (k, offsets[k])
            accepted_count += int(accepted.sum())
    assert accepted_count >= 40
