"""Assembly modes of many inputs at once: precondition -> octic -> roots -> branches ->
verified zeros -> real modes; the rows that floating point cannot decide go to the exact path.

Every array has a leading batch axis ``N``; the NumPy path has no Python loop per row
except for the rare rows that need every branch or the exact path.

1. Each problem is preconditioned (:mod:`ppsfda_fast.engine.precondition`): line origins near
   the platform, unit size.
2. The octic of Eq. 37 (the generated CGA octic on the paper base, the universal
   octic elsewhere) gives the 8 roots in ``t2``; companion eigenvalues.
3. At each root, ``t3`` from ``f2`` and ``t1`` from ``f1`` (both branches each, over the
   complex numbers); the combination with the smallest ``|f3|`` starts Newton on the
   three distance equations.
4. The 8 zeros are verified by Kantorovich's theorem (:mod:`ppsfda_fast.engine.kantorovich`): 8
   distinct verified zeros are every solution; each is real or not by its ball.
5. A row not decided so (two roots of the octic that are one ``t2`` of two modes, a
   cluster) starts Newton from all four combinations at every root, 32 starts, and
   keeps the distinct verified zeros.
6. A row still not decided (a fold, a double mode, roots at infinity, near-parallel
   axes) is solved by the exact path (:mod:`ppsfda_fast.engine.certify`).

Real modes are polished by Newton on the user's lines, and reported in the user's
parametrisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ppsfda_fast.engine import cga, invariants, kantorovich
from ppsfda_fast.engine.certify import Resolved, certify_problem, certify_zeros
from ppsfda_fast.engine.equations import polish_travels, side_error
from ppsfda_fast.engine.precondition import Preconditioned, precondition
from ppsfda_fast.engine.roots import batched_roots

#: two line directions whose cross product is at most this are parallel to rounding
PARALLEL_TOL = 4 * float(np.finfo(float).eps)
#: how a row was decided (:attr:`Modes.path`)
PATH_DIRECT, PATH_BRANCHES, PATH_EXACT = 0, 1, 2
#: reason codes of :attr:`Modes.degenerate`; rows with code 1 are still solved
DEGENERATE = {
    0: "",
    1: "the leading coefficient a8 = 16 det(Gram(u1, u2, u3))^2 vanishes: the three line directions "
       "are coplanar and some roots are at infinity",
    2: "the octic's coefficients are not finite",
    3: "all three axes are parallel: the platform slides along them freely (infinitely many solutions)",
}
#: the fields a degenerate code points at
DEGENERATE_FIELDS = {1: "Z, X, gamma", 2: "A, Z, X, gamma, d, inputs (too large?)", 3: "Z, X, gamma"}


@dataclass(frozen=True)
class Modes:
    """All roots and the real assembly modes of ``N`` problems.

    Slots are ordered real modes first (by ``t2``), then the other roots."""

    roots: np.ndarray  # (N, 8) complex roots t2 of the octic; inf at infinity
    real: np.ndarray  # (N, 8) bool: the slot is a real assembly mode
    travels: np.ndarray  # (N, 8, 3) passive travels, polished; NaN where not real
    residual: np.ndarray  # (N, 8) largest | |Bi - Bj| - d | after polishing; NaN where not real
    residual_raw: np.ndarray  # (N, 8) the same at the back-substituted root, before Newton
    degenerate: np.ndarray  # (N,) int: a key of DEGENERATE, 0 when the row is regular
    method: np.ndarray  # (N,) str: the octic that served, "cga" or "universal"
    certified: np.ndarray  # (N,) bool: the exact path proved every real mode (python-flint)
    singular: np.ndarray  # (N,) bool: a real mode is a multiple solution (proved)
    path: np.ndarray  # (N,) int8: PATH_DIRECT, PATH_BRANCHES or PATH_EXACT
    undecided: np.ndarray  # (N,) bool: not even the exact path resolved every real root
    at_infinity: np.ndarray  # (N,) int: roots at infinity (decided exactly)

    @property
    def n_real(self) -> np.ndarray:
        return self.real.sum(axis=-1)


def problem_scale(P: np.ndarray, d: np.ndarray, travels: np.ndarray | None = None) -> np.ndarray:
    """Length scale per row: the largest side, line-point coordinate or finite travel."""
    scale = np.maximum(np.abs(d).max(axis=-1), np.abs(P).max(axis=(-2, -1)))
    if travels is not None:
        finite = np.where(np.isfinite(travels), np.abs(travels), 0.0).reshape(scale.shape[0], -1)
        scale = np.maximum(scale, finite.max(axis=1, initial=0.0))
    return np.maximum(scale, 1e-300)


def parallel_axes(u: np.ndarray) -> np.ndarray:
    """Rows (N, 3, 3) whose three line directions are parallel to rounding."""
    sine = np.abs(np.cross(u, np.roll(u, -1, axis=1))).max(axis=-1)
    return (sine <= PARALLEL_TOL).all(axis=-1)


def branch_starts(t2: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """Every ``(t1, t2, t3)`` (K, M, 4, 3) from both roots of ``f1`` in ``t1`` and of ``f2`` in
    ``t3`` at the roots ``t2`` (K, M), complex; ``inv`` (15, K).  Roots of each quadratic
    ``n x^2 + b x + c`` by the stable pair ``q / n``, ``c / q``."""
    args = inv[:, :, None]

    def pair(n: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        r = np.sqrt(b * b - 4 * n * c + 0j)
        q = -(b + np.where((np.conj(b) * r).real >= 0, r, -r)) / 2
        return np.stack([q / n, np.where(q != 0, c / np.where(q != 0, q, 1), q)], axis=-1)

    t1 = pair(*invariants.generated.conic1_in_t1(t2, *args))
    t3 = pair(*invariants.generated.conic2_in_t3(t2, *args))
    t1c = np.repeat(t1, 2, axis=-1)  # combinations (t1 a, t3 b): a = k // 2, b = k % 2
    t3c = np.tile(t3, 2)
    return np.stack([t1c, np.broadcast_to(t2[..., None], t1c.shape), t3c], axis=-1)


def best_start(starts: np.ndarray, inv: np.ndarray) -> np.ndarray:
    """Of the four combinations (K, M, 4, 3), the one with the smallest ``|f3|`` (K, M, 3)."""
    f3 = invariants.generated.conic3(starts[..., 2], starts[..., 0], *inv[:, :, None, None])
    size = kantorovich.upper(f3)
    k = np.argmin(np.where(np.isfinite(size), size, np.inf), axis=-1)
    return np.take_along_axis(starts, k[..., None, None], axis=-2)[..., 0, :]


@dataclass
class _Zeros:
    """Verified zeros of the rows the floating-point path decided."""

    rows: np.ndarray  # (K,) indices into the batch
    x: np.ndarray  # (K, 8, 3) complex zeros in the preconditioned problem
    real: np.ndarray  # (K, 8) bool
    start: np.ndarray  # (K, 8, 3) the back-substituted start of each zero
    path: np.ndarray  # (K,) PATH_DIRECT or PATH_BRANCHES


def octic_roots(pre: Preconditioned, rows: np.ndarray, cga: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Roots (K, 8) in ``t2`` of the preconditioned rows whose octic has degree 8 in floating
    point, those rows, and the rows whose coefficients are not finite."""
    Q, d = pre.Q[rows], pre.d[rows]
    if cga:
        params = cga.parameters_from_lines(Q, d)
        coefficients = cga.coefficients(params)
    else:
        coefficients = invariants.coefficients(invariants.invariants(Q, pre.u[rows], d))
    finite = np.isfinite(coefficients).all(axis=-1)
    full = finite & (coefficients[:, 8] != 0)
    roots = batched_roots(coefficients[full])
    if cga:  # the CGA octic's t2 is B2's second coordinate: the line's point has Q2[1] ~ 0 there
        roots = roots - Q[full, 1, 1, None]
    return roots, rows[full], rows[~finite]


def _collect(x: np.ndarray, ok: np.ndarray, r_exist: np.ndarray, r_unique: np.ndarray) -> np.ndarray | None:
    """Indices of 8 distinct verified zeros among candidates ``x`` (M, 3), or None."""
    kept: list[int] = []
    for k in np.argsort(np.where(ok, r_exist, np.inf)):
        if not ok[k]:
            break
        if any(float(kantorovich.upper(x[k] - x[j]).max()) + r_exist[k] < r_unique[j] for j in kept):
            continue  # the zero of an earlier candidate
        if not all(float(kantorovich.lower(x[k] - x[j]).max()) > r_exist[k] + r_exist[j] for j in kept):
            return None
        kept.append(int(k))
    return np.array(kept) if len(kept) == 8 else None


def coordinate_error(pre: Preconditioned, rows: np.ndarray) -> np.ndarray:
    """A bound (K,) on the error of each coordinate of the preconditioned lines ``pre.Q``
    of ``rows``: the rounding of ``P + s u - v``, so that verified zeros are the user's."""
    Q = pre.Q[rows]
    return 8 * kantorovich.EPS * (np.abs(pre.origin[rows]).max(axis=-1) + np.abs(pre.shift[rows]).max(axis=-1)
                             + np.abs(Q).max(axis=(-2, -1)) * pre.factor[rows]) / pre.factor[rows]


def _refined(Q: np.ndarray, u: np.ndarray, d: np.ndarray, starts: np.ndarray, q_error: np.ndarray):
    """:func:`ppsfda_fast.engine.kantorovich.refine` on ``M`` starts (K, M, 3) of each of ``K`` problems,
    results shaped (K, M, ...)."""
    k, m = starts.shape[:2]
    rep = np.repeat(np.arange(k), m)
    x, ok, r_exist, r_unique = kantorovich.refine(Q[rep], u[rep], d[rep], starts.reshape(-1, 3), q_error[rep])
    return x.reshape(k, m, 3), ok.reshape(k, m), r_exist.reshape(k, m), r_unique.reshape(k, m)


def every_branch(Q: np.ndarray, u: np.ndarray, d: np.ndarray, starts: np.ndarray,
                 q_error: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """Step 5: Newton from all four combinations at every root (``starts`` (K, 8, 4, 3)) of
    ``K`` problems; per problem its 8 distinct verified zeros, their classes and their
    starts, or None when they are not 8 or not all classified."""
    every = starts.reshape(starts.shape[0], -1, 3)
    x, ok, r_exist, r_unique = _refined(Q, u, d, every, q_error)
    out: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None] = []
    for i in range(every.shape[0]):
        kept = _collect(x[i], ok[i], r_exist[i], r_unique[i])
        real, classified = (None, None) if kept is None else kantorovich.classify(x[i, kept], r_exist[i, kept],
                                                                             r_unique[i, kept])
        out.append(None if kept is None or not classified.all() else (x[i, kept], real, every[i, kept]))
    return out


def _float_path(pre: Preconditioned, rows: np.ndarray, cga: bool) -> tuple[_Zeros, np.ndarray]:
    """The rows decided in floating point, and the rows with non-finite coefficients."""
    roots, rows, not_finite = octic_roots(pre, rows, cga)
    Q, u, d = pre.Q[rows], pre.u[rows], pre.d[rows]
    inv = invariants.invariants(Q, u, d)
    q_error = coordinate_error(pre, rows)
    k, m = roots.shape
    starts = branch_starts(roots, inv)  # (K, 8, 4, 3)
    first = best_start(starts, inv)
    x, ok, r_exist, r_unique = _refined(Q, u, d, first, q_error)
    real, classified = kantorovich.classify(x, r_exist, r_unique)
    decided = ok.all(axis=1) & kantorovich.distinct(x, r_exist) & classified.all(axis=1) & (m == 8)
    path = np.full(k, PATH_DIRECT, dtype=np.int8)
    start = first.copy()
    again = np.flatnonzero(~decided)
    if again.size:
        for row, found in zip(again, every_branch(Q[again], u[again], d[again], starts[again], q_error[again])):
            if found is not None:
                x[row], real[row], start[row] = found
                decided[row], path[row] = True, PATH_BRANCHES
    keep = np.flatnonzero(decided)
    zeros = _Zeros(rows=rows[keep], x=x[keep], real=real[keep], start=start[keep], path=path[keep])
    return zeros, not_finite


def _empty(n: int) -> dict[str, np.ndarray]:
    return {
        "roots": np.full((n, 8), np.nan + 0j), "real": np.zeros((n, 8), dtype=bool),
        "travels": np.full((n, 8, 3), np.nan), "residual": np.full((n, 8), np.nan),
        "residual_raw": np.full((n, 8), np.nan), "degenerate": np.zeros(n, dtype=int),
        "method": np.full(n, "universal", dtype=object), "certified": np.zeros(n, dtype=bool),
        "singular": np.zeros(n, dtype=bool), "path": np.full(n, PATH_EXACT, dtype=np.int8),
        "undecided": np.zeros(n, dtype=bool), "at_infinity": np.zeros(n, dtype=int),
    }


def _store_zeros(out: dict, zeros: _Zeros, P, u, d, pre: Preconditioned, cga: bool) -> None:
    """Real zeros polished on the user's lines; every zero's ``t2`` as the row's roots."""
    rows = zeros.rows
    sub = Preconditioned(Q=pre.Q[rows], u=pre.u[rows], d=pre.d[rows], shift=pre.shift[rows],
                         factor=pre.factor[rows], origin=pre.origin[rows])
    roots = sub.t2_back(zeros.x[..., 1])
    raw = np.full(zeros.real.shape, np.nan)
    travels = np.full((*zeros.real.shape, 3), np.nan)
    r, s = np.nonzero(zeros.real)
    if r.size:
        start = zeros.start[r, s].real
        f_start = side_error(sub.Q[r], sub.u[r], sub.d[r], start) * sub.factor[r]
        t = zeros.x[r, s].real * sub.factor[r, None] + sub.shift[r]
        t, _, after = polish_travels(P[rows[r]], u[rows[r]], d[rows[r]], t)
        travels[r, s] = t
        raw[r, s] = f_start
        out["residual"][rows[r], s] = after
        roots[r, s] = t[:, 1]
    out["roots"][rows] = roots
    out["real"][rows] = zeros.real
    out["travels"][rows] = travels
    out["residual_raw"][rows] = raw
    out["path"][rows] = zeros.path
    out["method"][rows] = "cga" if cga else "universal"


def _prove_zeros(out: dict, zeros: _Zeros, P, u, d, pre: Preconditioned) -> np.ndarray:
    """Prove the verified zeros of each row (:func:`ppsfda_fast.engine.certify.certify_zeros`);
    returns the rows where that failed."""
    failed = []
    for k, row in enumerate(zeros.rows):
        t = zeros.x[k] * pre.factor[row] + pre.shift[row]
        res = certify_zeros(P[row], u[row], d[row], t, zeros.real[k])
        if res is None:
            failed.append(row)
        else:
            _store_resolved(out, int(row), res)
    return np.array(failed, dtype=int)


def _store_resolved(out: dict, row: int, res: Resolved) -> None:
    k = len(res.travels)
    out["roots"][row] = res.roots
    out["real"][row] = np.arange(8) < k
    out["travels"][row] = np.nan
    out["travels"][row, :k] = res.travels
    out["residual_raw"][row], out["residual"][row] = np.nan, np.nan
    out["residual_raw"][row, :k], out["residual"][row, :k] = res.residual_raw, res.residual
    out["certified"][row], out["singular"][row] = res.certified, res.singular
    out["undecided"][row] = not res.certified
    out["at_infinity"][row] = res.at_infinity
    out["degenerate"][row] = 3 if res.infinite else (1 if res.at_infinity else 0)


def _store_exact(out: dict, row: int, P, u, d) -> None:
    _store_resolved(out, row, certify_problem(P, u, d))
    out["path"][row], out["method"][row] = PATH_EXACT, "universal"


def _order(out: dict) -> None:
    """Real modes first by ``t2``, then the other roots by (re, im)."""
    roots = out["roots"]
    order = np.lexsort((roots.imag, roots.real, ~out["real"]), axis=-1)
    for key in ("roots", "real", "residual", "residual_raw"):
        out[key] = np.take_along_axis(out[key], order, axis=-1)
    out["travels"] = np.take_along_axis(out["travels"], order[..., None], axis=-2)


def find_modes(P: np.ndarray, u: np.ndarray, d: np.ndarray, cga: bool = False, certify_all: bool = False,
               exact_rows: np.ndarray | None = None) -> Modes:
    """Modes of the problems ``B_i = P_i + t_i u_i``, ``|B_i - B_j| = d_k``.

    ``P``, ``u``: (N, 3, 3); ``d``: (N, 3).  ``cga``: the rows are on the paper base and
    their octic is the generated CGA octic of Eq. 37 (else the universal octic).
    ``certify_all``: every row proved (python-flint): the zeros floating point verified by
    Krawczyk's operator, the other rows by the exact octic.  ``exact_rows``: rows known to need
    the exact path (the compiled path's undecided rows), sent there directly."""
    n = P.shape[0]
    d = np.broadcast_to(d, (n, 3))
    out = _empty(n)
    with np.errstate(all="ignore"):
        parallel = parallel_axes(u)
        out["degenerate"][parallel] = 3
        pre = precondition(P, u, d)
        rest = np.flatnonzero(~parallel)
        exact = rest
        if exact_rows is None:
            zeros, not_finite = _float_path(pre, rest, cga)
            _store_zeros(out, zeros, P, u, d, pre, cga)
            out["degenerate"][not_finite] = 2
            exact = np.setdiff1d(rest, np.concatenate([zeros.rows, not_finite]))
            if certify_all:  # the decided rows too: their 8 zeros proved, else the exact octic
                exact = np.union1d(exact, _prove_zeros(out, zeros, P, u, d, pre))
        else:
            exact = np.intersect1d(rest, exact_rows)
        for row in exact:  # rare rows, one by one
            _store_exact(out, int(row), P[row], u[row], d[row])
        _order(out)
    return Modes(**out)
