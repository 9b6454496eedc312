"""Follow one assembly mode along a trajectory of inputs, every step proved.

The first row is solved whole by the NumPy engine, the reference
(:func:`ppsfda_fast.api.batch.solve_batch`), whichever engine runs the steps, and the mode to
follow is picked there.  From each row to the next the mode is continued by one certified
step (:mod:`ppsfda_fast.engine.track_step`, in C ``ppsfda_track_step``, the same operations):
along the segment of inputs between the rows, Krawczyk's test over sub-intervals of it
proves that one zero of the distance equations moves continuously from the pose given to
the pose reported, with no other mode in its boxes.  So the mode reported at step ``k`` is
the continuation of the one at step ``k - 1``, whatever other modes pass close by; a step
that cannot be proved is never reported as a continuation.  Both engines give the same
track, bit for bit (the same start, the same steps, the same events).

Events (the step's ``event`` field):

- ``fold``: the continuation stops inside the step (at ``s``, its sub-interval fell below
  ``2^-TRACK_MIN_LEVEL``, or it took ``TRACK_MAX_SUBSTEPS`` sub-intervals), and the verified solves (NumPy engine, the exact path where
  floating point cannot decide) count fewer real modes at a point of the segment after the
  stop than at an earlier one, from the stop on (:func:`_loss`).  The real solutions of
  the distance equations change in number only at a singular pose: a simple real zero
  persists (the implicit function theorem), and none goes to infinity while the octic's
  leading coefficient ``a8`` does not vanish (rows with coplanar axes, where it does, are
  not counted).  So two real modes meet between those two rows; the event names them (the
  interval narrowed), their counts, and where the continuation stopped.  Tracking stops;
  later steps have no pose.
- ``undecided``: the continuation stops inside the step and no loss of real modes is
  proved; the event says where, and what the verified solves counted.  Tracking stops too.
- ``approaching a fold``: the smallest singular value of the passive Jacobian
  (:func:`ppsfda_fast.model.kinematics.conditioning`), falling as it falls between the last two
  steps, would vanish within ``FOLD_WARN_STEPS`` steps: a fold is ahead.  Marked at the
  first step of each approach.
- ``singular``: at step ``k`` the passive Jacobian is close to losing rank (its condition
  number is at least ``COND_TOL``).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import TextIO

import numpy as np

from ppsfda_fast.api.batch import solve_batch
from ppsfda_fast.engine import compiled
from ppsfda_fast.engine.choice import engine_in_use
from ppsfda_fast.engine.track_step import Ticks, enclose, tick
from ppsfda_fast.errors import InputError, shown
from ppsfda_fast.generated.contracts import (
    COND_TOL,
    DEGENERATE_NONE,
    FOLD_WARN_STEPS,
    SCHEMA_VERSION,
    TRACK_CONTINUED,
    TRACK_MAX_SUBSTEPS,
    TRACK_MIN_LEVEL,
    TRACK_NOT_RUN,
    TRACK_UNDECIDED,
)
from ppsfda_fast.model.kinematics import conditioning
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.model.readers import as_inputs

#: steps between two progress reports of the NumPy engine's steps
_REPORT_EVERY = 256


@dataclass(frozen=True)
class Track:
    """One mode followed along ``N`` steps; NaN from the step where it is lost."""

    inputs: np.ndarray  # (N, 3)
    start_slot: int  # the mode's slot among the first row's real modes (solve_batch's order)
    certified: np.ndarray  # (N,) bool: step k's pose is proved the continuation of step k - 1's
    substeps: np.ndarray  # (N,) int64: Krawczyk sub-intervals of the step (0 at step 0 and once lost)
    radius: np.ndarray  # (N,) proved bound of |passive - exact passive| (infinity norm); NaN once lost
    t: np.ndarray  # (N, 3)
    l: np.ndarray  # (N, 3)
    B: np.ndarray  # (N, 3, 3)
    cond: np.ndarray  # (N,) condition number of the passive Jacobian at the tracked pose
    sigma_min: np.ndarray  # (N,) its smallest singular value: the distance to a singular pose
    events: dict[int, str]  # step -> what happened there
    lost_at: int | None  # first step without the tracked mode

    @property
    def kept(self) -> np.ndarray:
        """(N,) bool: the steps that have the tracked mode (step 0's is the solve's, proved
        simple when ``certified[0]``)."""
        return np.isfinite(self.B[:, 0, 0])


def start_slot(B: np.ndarray, n_real: int, index: int | None = None, pose: np.ndarray | None = None) -> int:
    """The starting mode among the first step's ``n_real`` real modes ``B`` (8, 3, 3):
    ``index`` (counted from 0, as ``Solution.poses``), else the one nearest ``pose``
    (3, 3) in the Frobenius norm, else the first.  The squared distances are compared
    exactly, in rationals (every double is one), so a huge coordinate neither overflows nor
    ties the modes by rounding; of equally near modes, the first."""
    if n_real == 0:
        raise InputError("inputs: the first step has no real assembly mode")
    if index is not None:
        if not 0 <= index < n_real:
            raise InputError(
                f"start index: {index} is out of range " f"(the first step has {n_real} real modes: 0..{n_real - 1})"
            )
        return index
    if pose is not None:
        target = np.asarray(pose, dtype=float)
        if target.shape != (3, 3) or not np.isfinite(target).all():
            raise InputError("start pose: expected 9 finite numbers (B1, B2, B3), got " + shown(pose))
        given = [Fraction(x) for x in target.ravel().tolist()]

        def distance2(mode: np.ndarray) -> Fraction:
            return sum(((Fraction(b) - g) ** 2 for b, g in zip(mode.ravel().tolist(), given, strict=True)), Fraction(0))

        return min(range(n_real), key=lambda k: distance2(B[k]))
    return 0


def _singular(kept: np.ndarray, cond: np.ndarray) -> dict[int, str]:
    """Events of the steps with the tracked mode (``kept``) whose Jacobian is close to
    rank loss (``cond``)."""
    return {
        int(k): f"singular: the constraint Jacobian is close to losing rank (condition number {cond[k]:.3g})"
        for k in np.flatnonzero(kept & ~(cond < COND_TOL))
    }


def _approaching(kept: np.ndarray, sigma_min: np.ndarray) -> dict[int, str]:
    """The first step of each run of steps where ``sigma_min``, falling as it fell from the
    previous step, would reach 0 within ``FOLD_WARN_STEPS`` steps."""
    drop = np.zeros(len(kept))
    both = kept[1:] & kept[:-1]
    drop[1:][both] = sigma_min[:-1][both] - sigma_min[1:][both]
    ahead = (drop > 0) & (sigma_min <= FOLD_WARN_STEPS * drop)
    first = np.flatnonzero(ahead[1:] & ~ahead[:-1]) + 1
    return {
        int(k): (
            f"approaching a fold: the passive Jacobian's smallest singular value fell from "
            f"{sigma_min[k - 1]:.3g} to {sigma_min[k]:.3g}, at this rate 0 in about "
            f"{sigma_min[k] / drop[k]:.1f} step(s)"
        )
        for k in first
    }


@dataclass(frozen=True)
class _Steps:
    """The certified steps from row 0 on: row ``k`` is the step from row ``k - 1`` to ``k``."""

    status: np.ndarray  # (N,) TRACK_*: TRACK_CONTINUED up to the first step that is not, TRACK_NOT_RUN after it
    substeps: np.ndarray  # (N,) int
    s: np.ndarray  # (N,) how far along its segment the step proved the mode (1 when continued)
    passive: np.ndarray  # (N, 3) the passive travels, NaN from the first step not continued
    radius: np.ndarray  # (N,)


def _steps_numpy(
    mech: Mechanism, inputs: np.ndarray, passive: np.ndarray, radius: float, progress: Callable[[float], None] | None
) -> _Steps:
    """The NumPy engine's steps, as ``ppsfda_track_inputs`` of the C library: a
    :func:`~ppsfda_fast.engine.track_step.tick` from each row to the next (in a tube, else a
    step of its segment)."""
    n = len(inputs)
    status, substeps, along = np.full(n, TRACK_NOT_RUN), np.zeros(n, dtype=int), np.full(n, np.nan)
    out, radii = np.full((n, 3), np.nan), np.full(n, np.nan)
    status[0], along[0], out[0], radii[0] = TRACK_CONTINUED, 1.0, passive, radius
    P, u = mech.lines(inputs)
    z, r = [float(x) for x in passive], radius
    x, ticks = inputs.tolist(), Ticks()
    for k in range(1, n):
        found = tick(x[k - 1], x[k], P[k - 1], P[k], u[k], mech.d, z, r, ticks, lambda xb: mech.lines(np.array(xb))[0])
        substeps[k], along[k] = found.substeps, found.s
        if not found.continued:
            status[k] = TRACK_UNDECIDED
            return _Steps(status, substeps, along, out, radii)
        status[k], out[k], radii[k] = TRACK_CONTINUED, found.t, found.radius
        z, r = found.t, found.radius
        if progress is not None and k % _REPORT_EVERY == 0:
            progress(k / n)
    return _Steps(status, substeps, along, out, radii)


#: the verified solves' points of the segment beyond the stop: s_stop + 2^(j - TRACK_MIN_LEVEL),
#: solved this many at a time until one has fewer real modes
_BEYOND = [2.0 ** (j - TRACK_MIN_LEVEL) for j in range(TRACK_MIN_LEVEL + 1)]
_BEYOND_BATCH = 4
#: at most this many halvings of an interval where real modes are lost (the doubles' resolution)
_NARROW_ROUNDS = 64


def _shown_inputs(x: np.ndarray) -> str:
    return "(" + ", ".join(repr(float(v)) for v in x) + ")"


def _along(x0: np.ndarray, x1: np.ndarray, s: float) -> np.ndarray:
    """The inputs at ``s`` of the segment from ``x0`` to ``x1``, in doubles (``x1`` at ``s = 1``)."""
    return x1 if s == 1.0 else x0 + s * (x1 - x0)


def _counts(mech: Mechanism, rows: np.ndarray) -> list[int | None]:
    """The real modes of each row by the verified solve of the NumPy engine (the exact path
    where floating point cannot decide); None where that solve does not decide the count
    (undecided, a proved multiple mode, or degenerate)."""
    found = solve_batch(mech, rows, engine="numpy")
    bad = found.undecided | found.singular | (found.degenerate != DEGENERATE_NONE)
    return [None if b else int(c) for b, c in zip(bad.tolist(), found.n_real.tolist(), strict=True)]


#: a point of a segment: its ``s``, its inputs (in doubles), the verified solve's count of real modes
_Point = tuple[float, np.ndarray, int]


def _first_drop(lo: _Point, ahead: list[_Point]) -> tuple[_Point, _Point | None]:
    """Scanning ``ahead`` in order from ``lo``: the first point with fewer real modes than
    the point before it, and that point before (None and the last point when there is none)."""
    for point in ahead:
        if point[2] < lo[2]:
            return lo, point
        lo = point
    return lo, None


def _loss(mech: Mechanism, x0: np.ndarray, x1: np.ndarray, s_stop: float) -> tuple[_Point, _Point | None, int]:
    """Where the verified solves prove real modes lost after the stop ``s_stop`` of the
    segment ``x0 + s (x1 - x0)``.  Returns ``lo``, ``hi`` and how many points after the stop
    had a decided count.  The anchor is the stop, or ``s = 0`` when the stop's count is not
    decided (count -1 when neither is).  The points after it are ``s_stop + 2^(j -
    TRACK_MIN_LEVEL)`` up to ``s = 1`` (``x1`` itself), ``_BEYOND_BATCH`` at a time; the
    first of them with fewer real modes than the decided point before it is ``hi`` and that
    point ``lo`` (from the anchor on, :func:`_first_drop`).  The interval is then halved
    (``lo``'s count kept above ``hi``'s) until its inputs differ by at most ``2^-TRACK_MIN_LEVEL``
    times their magnitude (at least 1), the step's own floor relative to the inputs rather
    than to the segment.  ``hi`` is None when no point has fewer (``lo``: the anchor).  What
    is proved is about the rows solved, ``x_lo`` and ``x_hi`` (the inputs at ``s`` in doubles)."""

    def solved(ss: list[float]) -> list[_Point]:
        rows = np.array([_along(x0, x1, s) for s in ss])
        return [(s, r, c) for s, r, c in zip(ss, rows, _counts(mech, rows), strict=True) if c is not None]

    back = solved(sorted({0.0, s_stop}))
    if not back:
        return (s_stop, _along(x0, x1, s_stop), -1), None, 0
    beyond = sorted({min(1.0, s_stop + e) for e in _BEYOND})
    lo, hi, decided = back[-1], None, 0
    for first in range(0, len(beyond), _BEYOND_BATCH):
        ahead = solved(beyond[first : first + _BEYOND_BATCH])
        decided += len(ahead)
        lo, hi = _first_drop(lo, ahead)
        if hi is not None:
            break
    if hi is None:
        return back[-1], None, decided
    for _ in range(_NARROW_ROUNDS):
        floor = 2.0**-TRACK_MIN_LEVEL * max(1.0, float(np.abs(lo[1]).max()))
        mid = 0.5 * (lo[0] + hi[0])
        if float(np.abs(hi[1] - lo[1]).max()) <= floor or not lo[0] < mid < hi[0]:
            break
        got = solved([mid])
        if not got:  # the count at mid is not decided: the interval stays as it is
            break
        lo, found = _first_drop(lo, got)  # no fewer at mid: lo (now mid)'s count is still above hi's
        hi = hi if found is None else found
    return lo, hi, decided


def _stop_event(mech: Mechanism, inputs: np.ndarray, s_stop: float, substeps: int, k: int) -> str:
    """The event of step ``k``, the first not continued, stopped at ``s_stop`` of its
    segment after ``substeps`` proved sub-intervals: a fold when the verified solves prove
    real modes lost after the stop (:func:`_loss`), else undecided; each says what was
    proved.  It depends on ``s_stop`` and ``substeps`` alone, which both engines give in the
    same bits, so both write the same event."""
    x0, x1 = inputs[k - 1], inputs[k]
    segment = f"of the segment from step {k - 1} to step {k}"
    stop_at = _along(x0, x1, s_stop)
    why = (
        f"it took {TRACK_MAX_SUBSTEPS} sub-intervals, the most a step takes"
        if substeps >= TRACK_MAX_SUBSTEPS
        else f"its sub-interval fell below 2^-{TRACK_MIN_LEVEL}"
    )
    stop = (
        f"the certified continuation of the tracked mode stops at s = {s_stop!r} {segment}, inputs "
        f"{_shown_inputs(stop_at)} ({why})"
    )
    (a, x_a, c_a), lost, decided = _loss(mech, x0, x1, s_stop)
    if lost is not None:
        b, x_b, c_b = lost
        return (
            f"fold between steps {k - 1} and {k}: real modes are lost between s = {a!r} and s = {b!r} {segment}: "
            f"the verified solves count {c_a} real modes at inputs {_shown_inputs(x_a)} and {c_b} at "
            f"{_shown_inputs(x_b)}, and real modes vanish only where two meet (a singular pose); {stop}; "
            f"tracking stops"
        )
    if c_a < 0:
        counted = "the verified solves do not decide the count of real modes at the stop nor at the segment's start"
    else:
        counted = (
            f"the verified solves count {c_a} real modes at s = {a!r} and no fewer at the {decided} points "
            f"after the stop, up to s = 1, where they decide"
        )
    return f"undecided: {stop}; no loss of real modes proved ({counted}); tracking stops"


def _poses(
    mech: Mechanism, inputs: np.ndarray, passive: np.ndarray, kept: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The joints ``t``, ``l`` and vertices ``B`` of the mode at the passive travels
    ``passive`` (N, 3), NaN where not ``kept`` (as C's ``ppsfda_track_step``: the same
    operations)."""
    t, l = (np.array(a, dtype=float) for a in mech.joints(passive, inputs))
    P, u = mech.lines(inputs)
    B = P + passive[:, :, None] * u
    for a in (t, l, B):
        a[~kept] = np.nan
    return t, l, B


def track(
    mech: Mechanism,
    inputs: np.ndarray,
    start_index: int | None = None,
    start_pose: np.ndarray | None = None,
    progress: Callable[[float], None] | None = None,
    engine: str = "auto",
) -> Track:
    """Follow one mode along the rows of ``inputs`` (N, 3), starting from the mode
    ``start_index`` of the first row, or the one nearest ``start_pose`` (3, 3), or the
    first, by certified steps from row to row (the module's docstring).  ``engine``: where
    the steps run (``"compiled"``, ``"numpy"`` or ``"auto"``); the first row is solved by
    the NumPy engine for both, so that both start from the same bits and give the same
    track, bit for bit.  ``progress`` is called with the fraction of the work done."""
    inputs = as_inputs(inputs)
    in_use = engine_in_use(engine)
    n = len(inputs)
    first = solve_batch(mech, inputs[:1], engine="numpy")
    if first.undecided[0]:
        raise InputError(
            "inputs: the first step is undecided (its real modes are not known: `ppsfda solve` on it says why); "
            "start elsewhere"
        )
    slot = start_slot(first.B[0], int(first.n_real[0]), start_index, start_pose)
    passive0 = (first.t if mech.actuated == "l" else first.l)[0, slot]
    P0, u0 = mech.lines(inputs[0])
    radius0 = enclose(P0, u0, mech.d, passive0)
    events: dict[int, str] = {}
    poses = None  # (t, l, B) of the mode, when the steps gave them
    if radius0 is None:  # no box is proved to hold the start alone (a multiple mode, or beyond the doubles)
        status = np.r_[TRACK_CONTINUED, np.full(n - 1, TRACK_NOT_RUN)]
        passive = np.r_[[passive0], np.full((n - 1, 3), np.nan)]
        steps = _Steps(status, np.zeros(n, dtype=int), np.full(n, np.nan), passive, np.full(n, np.nan))
        if n > 1:
            why = (
                "the solve proves it a multiple mode (a singular pose)"
                if first.singular[0]
                else "the solve does not prove it multiple"
            )
            events[1] = (
                "undecided: the tracked mode of step 0 is not proved simple (Krawczyk's test at its pose fails in "
                f"doubles; {why}); tracking stops"
            )
    elif in_use == "compiled":
        found = compiled.track_inputs(mech, inputs, passive0, radius0)
        steps = _Steps(found["status"], found["substeps"], found["s"], found["passive"], found["radius"])
        poses = found["t"], found["l"], found["B"]
    else:
        steps = _steps_numpy(mech, inputs, passive0, radius0, progress)
    kept = steps.status == TRACK_CONTINUED
    t, l, B = _poses(mech, inputs, steps.passive, kept) if poses is None else poses
    stopped = np.flatnonzero(~kept)
    lost_at = int(stopped[0]) if len(stopped) else None
    if lost_at is not None and lost_at not in events:
        events[lost_at] = _stop_event(mech, inputs, float(steps.s[lost_at]), int(steps.substeps[lost_at]), lost_at)
    proved_singular = np.zeros(n, dtype=bool)
    proved_singular[0] = bool(first.singular[0])
    sigma_min, cond = conditioning(mech, B, proved_singular)  # sigma_min 0 at a proved singular first step
    if progress is not None:
        progress(1.0)
    events = {**_approaching(kept, sigma_min), **_singular(kept, cond), **events}
    certified = kept.copy()
    certified[0] = radius0 is not None
    return Track(
        inputs=inputs,
        start_slot=slot,
        certified=certified,
        substeps=steps.substeps.astype(np.int64),  # the same dtype from both engines
        radius=steps.radius,
        t=t,
        l=l,
        B=B,
        cond=cond,
        sigma_min=sigma_min,
        events=dict(sorted(events.items())),
        lost_at=lost_at,
    )


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _summary(tr: Track, mech: Mechanism) -> dict:
    """The document's fields before ``steps`` (schema :data:`SCHEMA_VERSION`)."""
    return {
        "schema_version": SCHEMA_VERSION,
        "mechanism": mech.name,
        "actuated": mech.actuated,
        "start_slot": tr.start_slot,
        "n_steps": len(tr.inputs),
        "lost_at": tr.lost_at,
        "events": [{"index": k, "event": e} for k, e in tr.events.items()],
    }


def track_to_json(tr: Track, mech: Mechanism) -> dict:
    """``steps`` (each with ``index``, ``inputs``, ``t``, ``l``, ``B``, ``event``, whether it is
    ``certified`` the continuation of the step before, its ``substeps``, the proved
    ``radius`` of its passive travels, and the Jacobian's ``cond`` and ``sigma_min``) and a
    summary (schema :data:`SCHEMA_VERSION`), as one document in memory (about 4 KB a step:
    :func:`write_track_json` writes its text in bounded memory)."""
    steps = []
    kept = tr.kept
    for k in range(len(tr.inputs)):
        steps.append(
            {
                "index": k,
                "inputs": tr.inputs[k].tolist(),
                "t": tr.t[k].tolist() if kept[k] else None,
                "l": tr.l[k].tolist() if kept[k] else None,
                "B": tr.B[k].tolist() if kept[k] else None,
                "event": tr.events.get(k),
                "certified": bool(tr.certified[k]),
                "substeps": int(tr.substeps[k]),
                "radius": _finite(tr.radius[k]),
                "cond": _finite(tr.cond[k]),
                "sigma_min": _finite(tr.sigma_min[k]),
            }
        )
    return {**_summary(tr, mech), "steps": steps}


#: steps formatted and written at a time by :func:`write_track_json`
JSON_CHUNK_ROWS = 4096

#: one step of the document as JSON text (``json.dumps`` of a step of :func:`track_to_json`)
_STEP_TEXT = (
    '{"index": %d, "inputs": %s, "t": %s, "l": %s, "B": %s, "event": %s, "certified": %s, "substeps": %d, '
    '"radius": %s, "cond": %s, "sigma_min": %s}'
)


def _array_texts(
    a: np.ndarray, kept: np.ndarray | None = None, like: tuple[np.ndarray, list[str]] | None = None
) -> list[str]:
    """Each row of ``a`` (m, ...) as ``json.dumps(a[i].tolist())`` writes it, ``null`` where
    not ``kept``.  A list's ``repr`` is that text when its floats are finite (``float.__repr__``,
    the shortest string that reads back to the same double, and the separator ``", "``), so the
    rows are formatted as ``repr`` in one pass (:func:`~ppsfda_fast.engine.compiled.float_texts`:
    the same texts); a row holding NaN or an infinity is left to
    ``json.dumps`` (``NaN``, ``Infinity``).  ``like``: ``(b, texts)``, the texts of the rows
    of ``b``; a row of ``a`` equal to ``b``'s bit for bit (``==`` and the same signs) takes
    its text, unformatted (the actuated joints of a track are its inputs)."""
    flat = a.reshape(len(a), -1)
    if like is None:
        fresh = np.ones(len(a), dtype=bool)
        texts = compiled.float_texts(a)
    else:
        b = like[0].reshape(len(a), -1)
        fresh = ~((flat == b) & (np.signbit(flat) == np.signbit(b))).all(axis=1)
        texts = list(like[1])
        for i, text in zip(np.flatnonzero(fresh), compiled.float_texts(a[fresh])):
            texts[i] = text
    odd = fresh & ~np.isfinite(flat).all(axis=1)
    if kept is not None:
        odd &= kept
        for i in np.flatnonzero(~kept):
            texts[i] = "null"
    for i in np.flatnonzero(odd):
        texts[i] = json.dumps(a[i].tolist())
    return texts


def _scalar_texts(a: np.ndarray) -> list[str]:
    """Each value of ``a`` (m,) as ``json.dumps(_finite(value))`` writes it: ``repr``, or
    ``null`` where not finite."""
    texts = compiled.float_texts(a)
    for i in np.flatnonzero(~np.isfinite(a)):
        texts[i] = "null"
    return texts


def _steps_text(tr: Track, kept: np.ndarray, events_at: np.ndarray, start: int, stop: int) -> str:
    """Steps ``start`` to ``stop - 1`` of :func:`track_to_json`'s document as the JSON text
    :func:`write_track_json` writes, one step a line, each formatted column by column
    (``events_at``: the steps with an event, sorted)."""
    rows = slice(start, stop)
    events = ["null"] * (stop - start)
    for k in events_at[np.searchsorted(events_at, start) : np.searchsorted(events_at, stop)]:
        events[k - start] = json.dumps(tr.events[int(k)])
    inputs = _array_texts(tr.inputs[rows])
    like = (tr.inputs[rows], inputs)
    columns = (
        range(start, stop),
        inputs,
        *(_array_texts(a[rows], kept[rows], like) for a in (tr.t, tr.l)),
        _array_texts(tr.B[rows], kept[rows]),
        events,
        np.where(tr.certified[rows], "true", "false").tolist(),
        tr.substeps[rows].tolist(),
        *(_scalar_texts(a[rows]) for a in (tr.radius, tr.cond, tr.sigma_min)),
    )
    return ",\n  ".join(map(_STEP_TEXT.__mod__, zip(*columns)))


def write_track_json(tr: Track, mech: Mechanism, file: TextIO) -> None:
    """Write :func:`track_to_json`'s document to ``file`` as JSON text, the summary indented
    and one line per step, :data:`JSON_CHUNK_ROWS` steps at a time: memory stays bounded
    whatever the number of steps, and every double reads back exactly (``repr``)."""
    summary = json.dumps(_summary(tr, mech), indent=1)  # ends with "\n}"
    file.write(f'{summary[:-2]},\n "steps": [\n  ')
    kept, events_at = tr.kept, np.array(sorted(tr.events), dtype=int)
    n = len(tr.inputs)
    for start in range(0, n, JSON_CHUNK_ROWS):
        if start:
            file.write(",\n  ")
        file.write(_steps_text(tr, kept, events_at, start, min(start + JSON_CHUNK_ROWS, n)))
    file.write("\n ]\n}\n")
