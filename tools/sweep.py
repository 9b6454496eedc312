"""``ppsfda sweep``: random mechanisms built around known poses, solved in chunks (issue 6).

Row ``r`` of a sweep is a random 3-PPS: base points ``A``, axes ``Z``, angles
``gamma`` (each exactly 0 one time in twenty), default or explicit limb frames,
``l`` or ``t`` actuated, random inputs (all exactly 0 one row in twenty) and a
random length scale ``10^U(-3, 3)``;
one row in ten sits on the paper base
(solved by the CGA octic, as :func:`ppsfda_fast.api.solve.solve` does).  The passive
joints of a known pose are drawn too, ``B_i = P_i + lambda_i u_i`` on the lines of
:meth:`Mechanism.lines`, and the sides of that pose are the design's ``d``: so
the pose is a real assembly mode that the solver must report.

Every row takes its draws from one stream seeded by ``seed``, ``DRAWS`` uniforms
per row, so a row is the same whatever ``chunk``.  Chunks are solved at once by
the batched core (the compiled extension when built), then checked:

- missed: the known pose is not among the reported modes (to ``MISS_TOL`` relative);
- false: a reported mode whose residual exceeds ``RESIDUAL_TOL`` relative, or
  one that repeats another mode of its row (to ``SAME_POSE_TOL``);
- the largest residual of a reported mode relative to the row's scale
  (``max(|d|, |P|)``, :func:`ppsfda_fast.engine.modes.problem_scale`), after and
  before polishing;
- on a subsample (every row with ``exact``), on the rows that left the direct path
  and on those with an odd number of real modes, the number of real modes against
  the number the exact path proves (:func:`ppsfda_fast.engine.certify.certify_problem`).

Besides the random designs, ``FAMILIES`` draws the hard ones: symmetric designs and
inputs, long rails, mixed scale, near-parallel and mirror-symmetric near-parallel
axes, coplanar and near-coplanar axes (with either joint actuated) and folds.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field, replace

import click
import numpy as np

from ppsfda_fast.api.batch import CHUNK
from ppsfda_fast.cli.support import refusals
from ppsfda_fast.engine import certify, cga_path, compiled
from ppsfda_fast.engine.choice import ENGINES, engine_in_use, mode_finder
from ppsfda_fast.engine.modes import Modes, merge_rows, problem_scale
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import (
    DEGENERATE_UNSOLVED,
    MISS_TOL,
    PATH_BRANCHES,
    PATH_DIRECT,
    PATH_EXACT,
    RESIDUAL_GOAL,
    RESIDUAL_TOL,
    SAME_POSE_TOL,
)
from ppsfda_fast.model.mechanism import Mechanism

#: rows compared with the certified count unless ``exact``
SUBSAMPLE = 1000
#: share of rows on the paper base (l actuated, solved by the CGA octic)
PAPER_SHARE = 0.1
#: coordinates, inputs and passive joints are uniform in [-SPAN, SPAN] times the row's scale
SPAN = 10.0
#: the row's scale is 10^U(-DECADES, DECADES)
DECADES = 3.0
#: reproducers kept per kind of failure
EXAMPLES = 5
#: share of angles gamma_i set to exactly 0 (sin gamma_i = 0: a special case of the octics)
ZERO_ANGLE_SHARE = 0.05
#: share of rows with every input exactly 0 (on the paper base: three lines through the origin)
ZERO_INPUTS_SHARE = 0.05
#: uniforms per row: scale, paper base, actuation, explicit frames, A (9), Z (6),
#: frame angles (3), gamma (3), inputs (3), passive joints (3), zero angles (3), zero inputs
DRAWS = 35
_PAPER_X = np.roll(np.eye(3), 1, axis=1)  # x_i = e_(i+1): the paper base's cyclic frames


@dataclass(frozen=True)
class Draws:
    """The random designs of some rows, decoded from their uniforms (arrays over rows)."""

    rows: np.ndarray  # (K,) global row numbers
    A: np.ndarray  # (K, 3, 3)
    Z: np.ndarray  # (K, 3, 3) unit axes
    X: np.ndarray  # (K, 3, 3) explicit x_i, used where ``explicit``
    explicit: np.ndarray  # (K,) bool
    gamma: np.ndarray  # (K, 3) radians
    actuated: np.ndarray  # (K,) "l" or "t"
    inputs: np.ndarray  # (K, 3)
    passive: np.ndarray  # (K, 3) the known pose's passive joints
    side_shift: np.ndarray | None = None  # (K,) d1 *= 1 + side_shift: the known pose moved off (folds)

    def mechanism(self, k: int, d: np.ndarray) -> Mechanism:
        """Row ``k`` as a :class:`Mechanism` with sides ``d``."""
        return Mechanism(
            A=self.A[k],
            Z=self.Z[k],
            gamma=self.gamma[k],
            d=d,
            inputs=self.inputs[k],
            actuated=str(self.actuated[k]),
            X=self.X[k] if self.explicit[k] else None,
            name=f"sweep row {self.rows[k]}",
        )

    def as_dict(self, k: int, d: np.ndarray) -> dict:
        """Row ``k`` in the mechanism-file format (angles in radians), for
        :func:`ppsfda_fast.model.mechanism.mechanism_from_dict`."""
        out = {
            "name": f"sweep row {self.rows[k]}",
            "angle_unit": "rad",
            "actuated": str(self.actuated[k]),
            "A": self.A[k].tolist(),
            "Z": self.Z[k].tolist(),
            "gamma": self.gamma[k].tolist(),
            "d": d.tolist(),
            str(self.actuated[k]): self.inputs[k].tolist(),
        }
        if self.explicit[k]:
            out["X"] = self.X[k].tolist()
        return out


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def decode(rows: np.ndarray, w: np.ndarray) -> Draws:
    """The designs of ``rows`` from their uniforms ``w`` (K, DRAWS)."""
    k = w.shape[0]
    scale = 10.0 ** (DECADES * (2 * w[:, 0] - 1))
    paper = w[:, 1] < PAPER_SHARE
    span = (SPAN * scale)[:, None]
    cos_theta, phi = 2 * w[:, 13:16] - 1, 2 * np.pi * w[:, 16:19]
    sin_theta = np.sqrt(1 - cos_theta**2)
    Z = np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), cos_theta], axis=-1)
    # x_i: a random unit vector perpendicular to z_i, from a basis (e, z x e) of its plane
    helper = np.eye(3)[np.argmin(np.abs(Z), axis=-1)]
    e = _unit(np.cross(Z, helper))
    psi = 2 * np.pi * w[:, 19:22, None]
    X = np.cos(psi) * e + np.sin(psi) * np.cross(Z, e)
    Z[paper], X[paper] = np.eye(3), _PAPER_X
    A = (span * (2 * w[:, 4:13] - 1)).reshape(k, 3, 3)
    A[paper] = 0.0
    gamma = np.where(w[:, 31:34] < ZERO_ANGLE_SHARE, 0.0, np.pi * (2 * w[:, 22:25] - 1))
    return Draws(
        rows=rows,
        A=A,
        Z=Z,
        X=X,
        explicit=paper | (w[:, 3] < 0.5),
        gamma=gamma,
        actuated=np.where(~paper & (w[:, 2] < 0.5), "t", "l"),
        inputs=np.where(w[:, 34:35] < ZERO_INPUTS_SHARE, 0.0, span * (2 * w[:, 25:28] - 1)),
        passive=span * (2 * w[:, 28:31] - 1),
    )


def problems(draws: Draws) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lines ``P, u`` (K, 3, 3) of every row (:meth:`Mechanism.lines`) and the sides ``d``
    (K, 3) of the known pose ``B_i = P_i + lambda_i u_i`` (``d1`` then moved by ``side_shift``)."""
    lines = [draws.mechanism(k, np.ones(3)).lines() for k in range(len(draws.rows))]
    P, u = np.array([p for p, _ in lines]), np.array([v for _, v in lines])
    B = P + draws.passive[..., None] * u
    d = np.linalg.norm(B - np.roll(B, -1, axis=1), axis=-1)
    if draws.side_shift is not None:
        d[:, 0] *= 1 + draws.side_shift
    return P, u, d


def _frames_w(draws: Draws) -> tuple[np.ndarray, np.ndarray]:
    """Axes ``z_i`` and ``w_i = cos gamma_i x_i + sin gamma_i y_i`` (K, 3, 3) of every row."""
    axes = [draws.mechanism(k, np.ones(3)).axes() for k in range(len(draws.rows))]
    return np.array([z for _, z in axes]), np.array([w for w, _ in axes])


def _passive_axes(draws: Draws) -> np.ndarray:
    """The axis (K, 3, 3) along which each limb's passive joint runs."""
    z, w = _frames_w(draws)
    return np.where((draws.actuated == "l")[:, None, None], z, w)


def _general(draws: Draws) -> Draws:
    """No row on the paper base (the hard families below are built on general designs)."""
    paper = np.all(draws.A == 0, axis=(1, 2)) & np.all(draws.Z == np.eye(3), axis=(1, 2))
    A = draws.A.copy()
    A[paper] = 1e-3  # off the paper base: the design is general
    return replace(draws, A=A)


def family_symmetric(rows: np.ndarray, w: np.ndarray) -> Draws:
    """The paper base with gamma, l and the known pose's joints equal in every limb: the
    platform is equilateral and several modes share one t2 (fourfold roots)."""
    draws = decode(rows, w)
    k = len(rows)
    paper = np.ones(k, dtype=bool)
    Z, X = np.broadcast_to(np.eye(3), (k, 3, 3)).copy(), np.broadcast_to(_PAPER_X, (k, 3, 3)).copy()
    scale = 10.0 ** (DECADES * (2 * w[:, 0] - 1))
    half = np.round(SPAN * (2 * w[:, 25] - 1) * 2) / 2  # inputs on a grid of 0.5, times the scale
    return replace(
        draws,
        A=np.zeros((k, 3, 3)),
        Z=Z,
        X=X,
        explicit=paper,
        actuated=np.full(k, "l"),
        gamma=np.repeat(draws.gamma[:, :1], 3, axis=1),
        inputs=np.repeat((half * scale)[:, None], 3, axis=1),
        passive=np.repeat(draws.passive[:, :1], 3, axis=1),
    )


def family_long_rails(rows: np.ndarray, w: np.ndarray) -> Draws:
    """Each line's point 10 to 1000 spans back along the passive axis: travels that dwarf the platform."""
    draws = _general(decode(rows, w))
    span = SPAN * 10.0 ** (DECADES * (2 * w[:, 0] - 1))
    rail = span * 10.0 ** (1 + 2 * w[:, 1])
    axis = _passive_axes(draws)
    return replace(draws, A=draws.A - rail[:, None, None] * axis, passive=draws.passive + rail[:, None])


def family_mixed_scale(rows: np.ndarray, w: np.ndarray) -> Draws:
    """A base about 1e3 spans wide, a platform about 1e-2 spans: lines through B_i = c + 1e-2 r_i."""
    draws = _general(decode(rows, w))
    span = SPAN * 10.0 ** (DECADES * (2 * w[:, 0] - 1))
    z, wv = _frames_w(draws)
    moving, passive_axis = np.where((draws.actuated == "l")[:, None, None], wv, z), _passive_axes(draws)
    centre = 1e3 * span[:, None] * (2 * w[:, 4:7] - 1)
    B = centre[:, None, :] + 1e-2 * span[:, None, None] * (2 * w[:, 7:16].reshape(-1, 3, 3) - 1)
    inputs, passive = 1e2 * draws.inputs, 1e2 * draws.passive
    A = B - passive[..., None] * passive_axis - inputs[..., None] * moving
    return replace(draws, A=A, inputs=inputs, passive=passive)


def family_near_parallel(rows: np.ndarray, w: np.ndarray) -> Draws:
    """All three axes within 1e-3 ... 1e-9 rad of one direction."""
    draws = _general(decode(rows, w))
    tilt = 10.0 ** -(3 + 6 * w[:, 1])
    common = draws.Z[:, :1]
    Z = _unit(common + tilt[:, None, None] * (2 * w[:, 4:13].reshape(-1, 3, 3) - 1))
    return replace(draws, Z=Z, explicit=np.zeros(len(rows), dtype=bool))


_MIRROR = np.diag([-1.0, 1.0, 1.0])


def family_mirror(rows: np.ndarray, w: np.ndarray) -> Draws:
    """Near-parallel axes mirrored in the plane x = 0 (limb 1 on it, limbs 2 and 3 images of
    each other): complex pairs with tiny imaginary parts, which must not be reported."""
    draws = decode(rows, w)
    k = len(rows)
    span = (SPAN * 10.0 ** (DECADES * (2 * w[:, 0] - 1)))[:, None]
    tilt = 10.0 ** -(3 + 6 * w[:, 1])
    e1, e3 = np.eye(3)[0], np.eye(3)[2]
    z2 = _unit(e3 + tilt[:, None] * (2 * w[:, 4:7] - 1))
    Z = np.stack([np.broadcast_to(e3, (k, 3)), z2, z2 @ _MIRROR], axis=1)
    x2 = _unit(np.cross(z2, np.broadcast_to(np.eye(3)[1], (k, 3))))
    X = np.stack([np.broadcast_to(e1, (k, 3)), x2, x2 @ _MIRROR], axis=1)
    a2 = span * (2 * w[:, 7:10] - 1)
    a1 = span * (2 * w[:, 10:13] - 1) * np.array([0.0, 1, 1])
    A = np.stack([a1, a2, a2 @ _MIRROR], axis=1)
    g2 = np.pi * (2 * w[:, 22] - 1)
    gamma = np.stack([np.full(k, np.pi / 2), g2, -g2], axis=1)
    inputs = np.repeat(draws.inputs[:, 1:2], 3, axis=1)
    passive = np.repeat(draws.passive[:, 1:2], 3, axis=1)
    return replace(
        draws,
        A=A,
        Z=Z,
        X=X,
        explicit=np.ones(k, dtype=bool),
        gamma=gamma,
        actuated=np.full(k, "l"),
        inputs=inputs,
        passive=passive,
    )


def family_coplanar(rows: np.ndarray, w: np.ndarray) -> Draws:
    """Axes in the plane z = 0 (exactly: roots at infinity) one row in two, else lifted out
    of it by 1e-3 ... 1e-12."""
    draws = _general(decode(rows, w))
    phi = 2 * np.pi * w[:, 13:16]
    lift = np.where(w[:, 1] < 0.5, 0.0, 10.0 ** -(3 + 9 * w[:, 2]))
    Z = _unit(np.stack([np.cos(phi), np.sin(phi), lift[:, None] * np.array([-1.0, 0, 1])], axis=-1))
    return replace(draws, Z=Z, explicit=np.zeros(len(rows), dtype=bool))


def family_folds(rows: np.ndarray, w: np.ndarray) -> Draws:
    """The paper base with gamma = 0 at a pose where side 1 is the distance of lines 1 and 2
    (t1 = 0, t2 = l1: a double mode), d1 then moved by +-1e-3 ... 1e-12 (relative): a fold
    approached from either side.  The known pose is off the design: not checked."""
    draws = family_symmetric(rows, w)
    k = len(rows)
    inputs, passive = np.abs(draws.inputs) + 0.5 * np.abs(draws.passive[:, 1:2]) + 1e-3, draws.passive.copy()
    inputs[:, 1:] = inputs[:, 1:] * (1 + w[:, 26:28])
    passive[:, 0], passive[:, 1] = 0.0, inputs[:, 0]
    shift = np.where(w[:, 1] < 0.5, -1.0, 1.0) * 10.0 ** -(3 + 9 * w[:, 2])
    return replace(draws, gamma=np.zeros((k, 3)), inputs=inputs, passive=passive, side_shift=shift)


#: the sweep's families: how the rows' designs are drawn
FAMILIES = {
    "random": decode,
    "symmetric": family_symmetric,
    "long-rails": family_long_rails,
    "mixed-scale": family_mixed_scale,
    "near-parallel": family_near_parallel,
    "mirror": family_mirror,
    "coplanar": family_coplanar,
    "folds": family_folds,
}


def solve_rows(draws: Draws, P: np.ndarray, u: np.ndarray, d: np.ndarray, engine: str) -> Modes:
    """The modes of every row, vectorised: the paper-base rows with the CGA octic's
    parameters, the others by the universal octic (``solve(method="auto")``'s choice)."""
    solver = mode_finder(engine)
    on_base = np.zeros(len(draws.rows), dtype=bool)
    for k in np.flatnonzero(np.all(draws.A == 0, axis=(1, 2))):  # only these can be on the paper base
        on_base[k] = cga_path.uses_cga(draws.mechanism(k, d[k]), "auto")
    parts = []
    cga = np.flatnonzero(on_base)
    if cga.size:
        parts.append((cga, solver(P[cga], u[cga], d[cga], True)))
    rest = np.flatnonzero(~on_base)
    if rest.size:
        parts.append((rest, solver(P[rest], u[rest], d[rest])))
    return merge_rows(len(draws.rows), parts)


@dataclass(frozen=True)
class Checks:
    """Per-row verdicts of one chunk."""

    missed: np.ndarray  # (K,) bool: the known pose is not reported
    false: np.ndarray  # (K,) int: false modes of the row
    residual: np.ndarray  # (K,) largest residual of a reported mode / scale (0 when none)
    residual_raw: np.ndarray  # (K,) the same before polishing


def check(modes: Modes, passive: np.ndarray, P: np.ndarray, d: np.ndarray, known: bool = True) -> Checks:
    """Missed and false modes and relative residuals of every row (relative to a scale that
    includes the travels).  ``known``: the known pose is a mode (not for the folds)."""
    scale = problem_scale(P, d, np.where(modes.real[..., None], modes.passive, np.nan))
    real = modes.real
    with np.errstate(invalid="ignore"):
        gap = np.where(real, np.max(np.abs(modes.passive - passive[:, None]), axis=-1), np.inf)
        missed = ~(gap.min(axis=1) <= MISS_TOL * scale) & known
        relative = modes.residual / scale[:, None]
        relative_raw = modes.residual_raw / scale[:, None]
        bad = real & ~(relative <= RESIDUAL_TOL)
        pair = np.max(np.abs(modes.passive[:, :, None] - modes.passive[:, None, :]), axis=-1)
    platform = d.max(axis=1)  # two modes are one pose when closer than a fraction of the platform
    same = (pair <= SAME_POSE_TOL * platform[:, None, None]) & real[:, :, None] & real[:, None, :]
    repeated = (same & np.triu(np.ones((8, 8), dtype=bool), k=1)[None]).any(axis=1)  # mode j repeats an earlier k
    finite = real & np.isfinite(relative)
    return Checks(
        missed=missed,
        false=(bad | repeated).sum(axis=1),
        residual=np.where(finite, relative, 0.0).max(axis=1),
        residual_raw=np.where(real & np.isfinite(relative_raw), relative_raw, 0.0).max(axis=1),
    )


@dataclass(frozen=True)
class SweepReport:
    """The figures of one sweep; ``examples`` holds reproducers of the first failing rows."""

    n: int
    seed: int
    engine: str  # "compiled" or "numpy"
    family: str  # a key of FAMILIES
    off_direct: dict[str, int]  # rows decided by every branch, or sent to the exact path
    missed: int  # rows whose known pose is not among the reported modes
    false_modes: int  # reported modes that are not real assembly modes, or repeat another
    max_residual: float  # largest residual of a reported mode, relative to the row's scale
    max_residual_raw: float  # the same before polishing
    modes: dict[int, int]  # rows by their number of real modes
    degenerate: dict[int, int]  # rows by code of ppsfda_fast.engine.modes.DEGENERATE (regular rows: 0)
    certified: int  # rows proved by the exact path
    singular: int  # rows flagged singular (two modes coincide)
    cga: int  # rows solved by the CGA octic (paper base)
    exact_checked: int  # rows compared with the exact path (subsample, off the direct path, odd counts)
    exact_mismatches: int  # of those, rows whose count of real modes differs from the proved one
    exact_skipped: int  # of those, rows the exact path could not prove (counted, not compared)
    seconds: dict[str, float]  # build, solve, check, exact, total
    examples: dict[str, list[dict]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """Zero missed, zero false, no count mismatch, and the residual goal met."""
        return (
            self.missed == 0
            and self.false_modes == 0
            and self.exact_mismatches == 0
            and self.max_residual < RESIDUAL_GOAL
        )

    def to_json(self) -> dict:
        """The report as a JSON-ready dict (with ``passed`` and the tolerances)."""
        return {
            **asdict(self),
            "passed": self.passed,
            "tolerances": {
                "miss": MISS_TOL,
                "residual": RESIDUAL_TOL,
                "same_pose": SAME_POSE_TOL,
                "residual_goal": RESIDUAL_GOAL,
            },
        }


@dataclass(frozen=True)
class Chunk:
    """Rows solved together: their designs, problems and modes."""

    draws: Draws
    P: np.ndarray  # (K, 3, 3)
    u: np.ndarray  # (K, 3, 3)
    d: np.ndarray  # (K, 3)
    modes: Modes

    def reproducer(self, k: int, **extra: object) -> dict:
        """Row ``k`` for a bug report: its mechanism file, known pose and reported modes, and
        its exact problem ``P, u, d`` (loading the file renormalises ``Z``, which may move
        the last bits)."""
        real = self.modes.real[k]
        return {
            "row": int(self.draws.rows[k]),
            "mechanism": self.draws.as_dict(k, self.d[k]),
            "passive": self.draws.passive[k].tolist(),
            "P": self.P[k].tolist(),
            "u": self.u[k].tolist(),
            "d": self.d[k].tolist(),
            "reported": self.modes.passive[k][real].tolist(),
            "residual": self.modes.residual[k][real].tolist(),
            **extra,
        }


@dataclass
class _Tally:
    """The running figures of a sweep."""

    counts: dict[str, int] = field(
        default_factory=lambda: dict.fromkeys(
            (
                "missed",
                "false_modes",
                "certified",
                "singular",
                "cga",
                "exact_checked",
                "exact_mismatches",
                "exact_skipped",
            ),
            0,
        )
    )
    modes: dict[int, int] = field(default_factory=dict)
    degenerate: dict[int, int] = field(default_factory=dict)
    max_residual: float = 0.0
    max_residual_raw: float = 0.0
    off_direct: dict[str, int] = field(default_factory=lambda: {"branches": 0, "exact": 0})
    examples: dict[str, list[dict]] = field(
        default_factory=lambda: {"missed": [], "false": [], "count mismatch": [], "largest residual": []}
    )

    def add(self, chunk: Chunk, verdict: Checks) -> None:
        """Count the verdicts of one chunk and keep reproducers of its first failures."""
        modes = chunk.modes
        for name, value in (
            ("missed", verdict.missed.sum()),
            ("false_modes", verdict.false.sum()),
            ("certified", modes.certified.sum()),
            ("singular", modes.singular.sum()),
            ("cga", np.sum(modes.method == "cga")),
        ):
            self.counts[name] += int(value)
        self.off_direct["branches"] += int(np.sum(modes.path == PATH_BRANCHES))
        self.off_direct["exact"] += int(np.sum(modes.path == PATH_EXACT))
        for histogram, values in ((self.modes, modes.n_real), (self.degenerate, modes.degenerate)):
            for key, value in zip(*np.unique(values, return_counts=True)):
                histogram[int(key)] = histogram.get(int(key), 0) + int(value)
        for kind, bad in (("missed", verdict.missed), ("false", verdict.false > 0)):
            for k in np.flatnonzero(bad)[: EXAMPLES - len(self.examples[kind])]:
                self.examples[kind].append(chunk.reproducer(k))
        k = int(np.argmax(verdict.residual))
        if verdict.residual[k] > self.max_residual:
            self.max_residual = float(verdict.residual[k])
            self.examples["largest residual"] = [chunk.reproducer(k, relative_residual=self.max_residual)]
        self.max_residual_raw = max(self.max_residual_raw, float(verdict.residual_raw.max()))

    def compare_certified(self, chunk: Chunk, rows: np.ndarray) -> None:
        """Compare the real modes of ``rows`` (not refused as parallel) with those the exact
        path proves (:func:`ppsfda_fast.engine.certify.certify_problem`): every row counts,
        multiple roots, clusters and singular rows included."""
        modes = chunk.modes
        for k in rows[~np.isin(modes.degenerate[rows], DEGENERATE_UNSOLVED)]:
            self.counts["exact_checked"] += 1
            proved = certify.certify_problem(chunk.P[k], chunk.u[k], chunk.d[k])
            if not proved.certified:
                self.counts["exact_skipped"] += 1
                continue
            count = len(proved.passive)
            if count != modes.n_real[k]:
                self.counts["exact_mismatches"] += 1
                if len(self.examples["count mismatch"]) < EXAMPLES:
                    self.examples["count mismatch"].append(
                        chunk.reproducer(k, n_real=int(modes.n_real[k]), certified_n_real=int(count))
                    )


def run_sweep(
    n: int,
    seed: int,
    engine: str = "auto",
    chunk: int = CHUNK,
    subsample: int = SUBSAMPLE,
    exact: bool = False,
    family: str = "random",
) -> SweepReport:
    """Solve ``n`` mechanisms of ``family`` (a key of ``FAMILIES``) built around known
    poses, ``chunk`` rows at a time.

    ``engine``: ``"compiled"``, ``"numpy"`` or ``"auto"`` (compiled when built).
    About ``subsample`` rows, spread evenly (every row with ``exact``), are compared
    with the modes the exact path proves, and so are the rows the floating-point path
    did not decide and those with an odd number of real modes."""
    if family not in FAMILIES:
        raise InputError(f"family: must be one of {', '.join(FAMILIES)}, got {family!r}")
    if n < 1 or chunk < 1 or subsample < 0:
        raise InputError(
            f"n, chunk, subsample: need n >= 1, chunk >= 1, subsample >= 0, " f"got {n}, {chunk}, {subsample}"
        )
    used = engine_in_use(engine)
    rng = np.random.default_rng(seed)
    stride = 1 if exact else max(1, n // max(subsample, 1))
    compare = exact or subsample > 0
    tally = _Tally()
    seconds = dict.fromkeys(("build", "solve", "check", "exact"), 0.0)
    start = time.perf_counter()
    for first in range(0, n, chunk):
        tick = time.perf_counter()
        draws = FAMILIES[family](np.arange(first, min(first + chunk, n)), rng.random((min(chunk, n - first), DRAWS)))
        P, u, d = problems(draws)
        seconds["build"] += time.perf_counter() - tick
        tick = time.perf_counter()
        part = Chunk(draws, P, u, d, solve_rows(draws, P, u, d, used))
        seconds["solve"] += time.perf_counter() - tick
        tick = time.perf_counter()
        tally.add(part, check(part.modes, draws.passive, P, d, known=draws.side_shift is None))
        seconds["check"] += time.perf_counter() - tick
        tick = time.perf_counter()
        if compare:
            modes = part.modes
            suspect = (modes.path != PATH_DIRECT) | (modes.n_real % 2 == 1)
            tally.compare_certified(part, np.flatnonzero((draws.rows % stride == 0) | suspect))
        seconds["exact"] += time.perf_counter() - tick
    seconds["total"] = time.perf_counter() - start
    notes: list[str] = []
    return SweepReport(
        n=n,
        seed=seed,
        engine=used,
        family=family,
        off_direct=tally.off_direct,
        max_residual=tally.max_residual,
        max_residual_raw=tally.max_residual_raw,
        modes=dict(sorted(tally.modes.items())),
        degenerate=dict(sorted(tally.degenerate.items())),
        seconds=seconds,
        examples={k: v for k, v in tally.examples.items() if v},
        notes=notes,
        **tally.counts,
    )


def format_report(report: SweepReport) -> str:
    """The report as a short table."""
    goal = "met" if report.max_residual < RESIDUAL_GOAL else "NOT met"
    degenerate = ", ".join(f"{code}: {count}" for code, count in report.degenerate.items() if code) or "none"
    s = report.seconds
    lines = [
        f"sweep: {report.n} mechanisms of family {report.family} around known poses, seed {report.seed}, "
        f"engine {report.engine}",
        f"  missed modes                  {report.missed}",
        f"  false modes                   {report.false_modes}",
        f"  largest residual / scale      {report.max_residual:.3g}  (goal < {RESIDUAL_GOAL:g}: {goal})",
        f"  the same before Newton        {report.max_residual_raw:.3g}",
        f"  rows by real modes            {', '.join(f'{k}: {v}' for k, v in report.modes.items())}",
        f"  degenerate rows (code: rows)  {degenerate}",
        (
            f"  off the direct path           {report.off_direct['branches']} by every branch, "
            f"{report.off_direct['exact']} by the exact path"
        ),
        f"  certified / singular rows     {report.certified} / {report.singular}",
        f"  rows solved by the CGA octic  {report.cga}",
        (
            f"  exact-path count check        {report.exact_checked} rows, {report.exact_mismatches} mismatch(es), "
            f"{report.exact_skipped} not proved by the exact path"
        ),
        (
            f"  time                          {s['total']:.1f} s (build {s['build']:.1f}, solve {s['solve']:.1f} = "
            f"{1e6 * s['solve'] / report.n:.3g} us per pose, check {s['check']:.1f}, exact count {s['exact']:.1f})"
        ),
    ]
    failing = [kind for kind in report.examples if kind != "largest residual"]
    if failing:
        lines.append(f"  failing rows: {', '.join(failing)} (reproducers with --json)")
    lines += [f"note: {note}" for note in report.notes]
    lines.append("passed" if report.passed else "FAILED")
    return "\n".join(lines)


def format_summary(reports: list[SweepReport]) -> str:
    """One line per family and engine: the figures the issue asks for."""
    lines = [
        "| family | engine | rows | missed | false | count mismatches | largest residual / scale | "
        "us per pose | every branch | exact path |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in reports:
        lines.append(
            f"| {r.family} | {r.engine} | {r.n} | {r.missed} | {r.false_modes} | {r.exact_mismatches} | "
            f"{r.max_residual:.2g} | {1e6 * r.seconds['solve'] / r.n:.3g} | {r.off_direct['branches']} | "
            f"{r.off_direct['exact']} |"
        )
    return "\n".join(lines)


@click.command("sweep")
@click.option("--n", "n", type=click.IntRange(1), default=100_000, show_default=True, help="Mechanisms per family.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the random designs.")
@click.option(
    "--family",
    type=click.Choice([*FAMILIES, "all"]),
    default="random",
    show_default=True,
    help="How the designs are drawn; all: every family in turn.",
)
@click.option(
    "--engine",
    type=click.Choice([*ENGINES, "both"]),
    default="auto",
    show_default=True,
    help="compiled: the C extension; numpy: the vectorised NumPy path; both: one, then the other.",
)
@click.option("--chunk", type=click.IntRange(1), default=CHUNK, show_default=True, help="Rows solved together.")
@click.option(
    "--subsample",
    type=click.IntRange(0),
    default=SUBSAMPLE,
    show_default=True,
    help="Rows compared with the modes the exact path proves.",
)
@click.option("--exact", is_flag=True, help="Compare every row with the exact path (slow: a few ms a row).")
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print JSON (a list with several families or engines), " "with reproducers of failing rows.",
)
def sweep_command(
    n: int, seed: int, family: str, engine: str, chunk: int, subsample: int, exact: bool, as_json: bool
) -> None:
    """Solve N mechanisms built around known real poses and report missed modes, false
    modes, the largest relative residual and mismatches with the modes the exact path
    proves.  Exit code 1 when a figure misses its goal."""
    families = list(FAMILIES) if family == "all" else [family]
    engines = [e for e in ("compiled", "numpy") if e == "numpy" or compiled.AVAILABLE] if engine == "both" else [engine]
    with refusals():
        reports = [run_sweep(n, seed, e, chunk, subsample, exact, f) for f in families for e in engines]
    if as_json:
        payload = [r.to_json() for r in reports]
        click.echo(json.dumps(payload[0] if len(payload) == 1 else payload, indent=2))
    else:
        click.echo("\n\n".join(format_report(r) for r in reports))
        if len(reports) > 1:
            click.echo("\n" + format_summary(reports))
    if not all(r.passed for r in reports):
        raise SystemExit(1)
