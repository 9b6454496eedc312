"""Assembly modes of many inputs at once: precondition -> octic -> roots -> branches ->
verified zeros -> real modes; the rows that floating point cannot decide go to the exact path.

Every array has a leading batch axis ``N``; the NumPy path has no Python loop per row
except for the rare rows that need every branch or the exact path.

1. Each problem is preconditioned (:mod:`ppsfda_fast.engine.precondition`): line origins near
   the platform, unit size.
2. (:mod:`ppsfda_fast.engine.float_path`) The octic of Eq. 37 (the generated CGA octic on the paper base, the universal
   octic elsewhere) gives the 8 roots in ``t2``; companion eigenvalues.
3. (:mod:`ppsfda_fast.engine.branches`) At each root, ``t3`` from ``f2`` and ``t1`` from ``f1`` (both branches each, over the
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

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from ppsfda_fast.engine.equations import polish_travels, side_error
from ppsfda_fast.engine.float_path import Zeros, float_path
from ppsfda_fast.engine.precondition import Preconditioned, precondition
from ppsfda_fast.generated.contracts import (
    DEGENERATE_COPLANAR,
    DEGENERATE_NONE,
    DEGENERATE_NOT_FINITE,
    DEGENERATE_PARALLEL,
    DEGENERATE_UNSOLVED,
    DEGREE,
    PARALLEL_TOL,
    PATH_EXACT,
    TINY,
)

if TYPE_CHECKING:
    from ppsfda_fast.engine.certify import Resolved


@dataclass(frozen=True)
class Modes:
    """All roots and the real assembly modes of ``N`` problems.

    Slots are ordered real modes first (by ``t2``), then the other roots."""

    roots: np.ndarray  # (N, 8) complex roots t2 of the octic; inf at infinity
    real: np.ndarray  # (N, 8) bool: the slot is a real assembly mode
    passive: np.ndarray  # (N, 8, 3) passive travels, polished; NaN where not real
    residual: np.ndarray  # (N, 8) largest | |Bi - Bj| - d | after polishing; NaN where not real
    residual_raw: np.ndarray  # (N, 8) the same at the back-substituted root, before Newton
    degenerate: np.ndarray  # (N,) int: a DEGENERATE_* code of the contracts, DEGENERATE_NONE when regular
    method: np.ndarray  # (N,) str: the octic that served, "cga" or "universal"
    certified: np.ndarray  # (N,) bool: the exact path proved every real mode (python-flint)
    singular: np.ndarray  # (N,) bool: a real mode is a multiple solution (proved)
    path: np.ndarray  # (N,) int8: PATH_DIRECT, PATH_BRANCHES or PATH_EXACT
    undecided: np.ndarray  # (N,) bool: not even the exact path resolved every real root, or an unsolved degenerate row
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
    return np.maximum(scale, TINY)


def parallel_axes(u: np.ndarray) -> np.ndarray:
    """Rows (N, 3, 3) whose three line directions are parallel to rounding."""
    sine = np.abs(np.cross(u, np.roll(u, -1, axis=1))).max(axis=-1)
    return (sine <= PARALLEL_TOL).all(axis=-1)


def unsolved(degenerate: np.ndarray) -> np.ndarray:
    """Rows (N,) whose ``DEGENERATE_*`` code is one that is not solved (parallel axes,
    an octic that is not finite): they are undecided, never "no real mode"."""
    return np.isin(degenerate, DEGENERATE_UNSOLVED)


def merge_rows(n: int, parts: list[tuple[np.ndarray, Modes]]) -> Modes:
    """One :class:`Modes` of ``n`` rows from the modes of row subsets ``(rows, modes)``;
    a later part overwrites the rows it shares with an earlier one."""
    merged = {}
    for f in fields(Modes):
        first = getattr(parts[0][1], f.name)
        merged[f.name] = np.empty((n, *first.shape[1:]), dtype=first.dtype)
        for rows, part in parts:
            merged[f.name][rows] = getattr(part, f.name)
    return Modes(**merged)


class _Table:
    """The arrays of :class:`Modes` while rows are being filled in, by whichever stage
    decides them."""

    def __init__(self, n: int) -> None:
        self.roots = np.full((n, DEGREE), np.nan + 0j)
        self.real = np.zeros((n, DEGREE), dtype=bool)
        self.passive = np.full((n, DEGREE, 3), np.nan)
        self.residual = np.full((n, DEGREE), np.nan)
        self.residual_raw = np.full((n, DEGREE), np.nan)
        self.degenerate = np.full(n, DEGENERATE_NONE, dtype=int)
        self.method = np.full(n, "universal", dtype=object)
        self.certified = np.zeros(n, dtype=bool)
        self.singular = np.zeros(n, dtype=bool)
        self.path = np.full(n, PATH_EXACT, dtype=np.int8)
        self.undecided = np.zeros(n, dtype=bool)
        self.at_infinity = np.zeros(n, dtype=int)

    def store_zeros(
        self, zeros: Zeros, P: np.ndarray, u: np.ndarray, d: np.ndarray, pre: Preconditioned, cga: bool
    ) -> None:
        """Real zeros polished on the user's lines; every zero's ``t2`` as the row's roots."""
        rows = zeros.rows
        sub = Preconditioned(
            Q=pre.Q[rows],
            u=pre.u[rows],
            d=pre.d[rows],
            shift=pre.shift[rows],
            factor=pre.factor[rows],
            origin=pre.origin[rows],
        )
        roots = sub.t2_back(zeros.x[..., 1])
        raw = np.full(zeros.real.shape, np.nan)
        passive = np.full((*zeros.real.shape, 3), np.nan)
        r, s = np.nonzero(zeros.real)
        if r.size:
            start = zeros.start[r, s].real
            f_start = side_error(sub.Q[r], sub.u[r], sub.d[r], start) * sub.factor[r]
            t = zeros.x[r, s].real * sub.factor[r, None] + sub.shift[r]
            t, _, after = polish_travels(P[rows[r]], u[rows[r]], d[rows[r]], t)
            passive[r, s] = t
            raw[r, s] = f_start
            self.residual[rows[r], s] = after
            roots[r, s] = t[:, 1]
        self.roots[rows] = roots
        self.real[rows] = zeros.real
        self.passive[rows] = passive
        self.residual_raw[rows] = raw
        self.path[rows] = zeros.path
        self.method[rows] = "cga" if cga else "universal"

    def prove_zeros(self, zeros: Zeros, P: np.ndarray, u: np.ndarray, d: np.ndarray, pre: Preconditioned) -> np.ndarray:
        """Prove the verified zeros of each row (:func:`ppsfda_fast.engine.certify.certify_zeros`);
        returns the rows where that failed."""
        from ppsfda_fast.engine import certify  # python-flint loads on the first row that needs it

        failed = []
        for k, row in enumerate(zeros.rows):
            t = zeros.x[k] * pre.factor[row] + pre.shift[row]
            res = certify.certify_zeros(P[row], u[row], d[row], t, zeros.real[k])
            if res is None:
                failed.append(row)
            else:
                self.store_resolved(int(row), res)
        return np.array(failed, dtype=int)

    def store_resolved(self, row: int, res: Resolved) -> None:
        """A row proved by :mod:`ppsfda_fast.engine.certify`."""
        k = len(res.passive)
        self.roots[row] = res.roots
        self.real[row] = np.arange(DEGREE) < k
        self.passive[row] = np.nan
        self.passive[row, :k] = res.passive
        self.residual_raw[row], self.residual[row] = np.nan, np.nan
        self.residual_raw[row, :k], self.residual[row, :k] = res.residual_raw, res.residual
        self.certified[row], self.singular[row] = res.certified, res.singular
        self.undecided[row] = not res.certified
        self.at_infinity[row] = res.at_infinity
        self.degenerate[row] = (
            DEGENERATE_PARALLEL if res.infinite else DEGENERATE_COPLANAR if res.at_infinity else DEGENERATE_NONE
        )

    def store_exact(self, row: int, P: np.ndarray, u: np.ndarray, d: np.ndarray) -> None:
        """Step 6: one row by the exact path."""
        from ppsfda_fast.engine import certify  # python-flint loads on the first row that needs it

        self.store_resolved(row, certify.certify_problem(P, u, d))
        self.path[row], self.method[row] = PATH_EXACT, "universal"

    def modes(self) -> Modes:
        """The table as :class:`Modes`, real modes first by ``t2`` (modes that share it, as on
        symmetric machines, by ``t1``, then ``t3``), then the other roots by (re, im)."""
        t1, t3 = self.passive[..., 0], self.passive[..., 2]
        order = np.lexsort((t3, t1, self.roots.imag, self.roots.real, ~self.real), axis=-1)
        slots = {
            key: np.take_along_axis(getattr(self, key), order, axis=-1)
            for key in ("roots", "real", "residual", "residual_raw")
        }
        return Modes(
            **slots,
            passive=np.take_along_axis(self.passive, order[..., None], axis=-2),
            degenerate=self.degenerate,
            method=self.method,
            certified=self.certified,
            singular=self.singular,
            path=self.path,
            undecided=self.undecided,
            at_infinity=self.at_infinity,
        )


def find_modes(
    P: np.ndarray,
    u: np.ndarray,
    d: np.ndarray,
    cga: bool = False,
    certify_all: bool = False,
    exact_rows: np.ndarray | None = None,
) -> Modes:
    """Modes of the problems ``B_i = P_i + t_i u_i``, ``|B_i - B_j| = d_k``.

    ``P``, ``u``: (N, 3, 3); ``d``: (N, 3).  ``cga``: the rows are on the paper base and
    their octic is the generated CGA octic of Eq. 37 (else the universal octic).
    ``certify_all``: every row proved (python-flint): the zeros floating point verified by
    Krawczyk's operator, the other rows by the exact octic.  ``exact_rows``: rows known to need
    the exact path (the compiled path's undecided rows), sent there directly."""
    n = P.shape[0]
    d = np.broadcast_to(d, (n, 3))
    table = _Table(n)
    with np.errstate(all="ignore"):
        parallel = parallel_axes(u)
        table.degenerate[parallel] = DEGENERATE_PARALLEL
        rest = np.flatnonzero(~parallel)
        pre = precondition(P, u, d)
        if exact_rows is not None:
            exact = np.intersect1d(rest, exact_rows)
        else:
            zeros, not_finite = float_path(pre, rest, cga)
            table.store_zeros(zeros, P, u, d, pre, cga)
            table.degenerate[not_finite] = DEGENERATE_NOT_FINITE
            exact = np.setdiff1d(rest, np.concatenate([zeros.rows, not_finite]))
            if certify_all:  # the decided rows too: their 8 zeros proved, else the exact octic
                exact = np.union1d(exact, table.prove_zeros(zeros, P, u, d, pre))
        for row in exact:  # rare rows, one by one
            table.store_exact(int(row), P[row], u[row], d[row])
        table.undecided |= unsolved(table.degenerate)
        return table.modes()
