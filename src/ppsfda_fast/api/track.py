"""Follow one assembly mode along a trajectory of inputs.

Every row is solved at once (:func:`ppsfda_fast.api.batch.solve_batch`); then, step by
step, the real modes of step ``k - 1`` are matched to those of step ``k`` by the
distance of their poses ``B`` (nearest pairs first; the tracked mode is compared
through a linear prediction from its last two steps).  The tracked mode continues
to the mode it is matched with, whatever its slot in the sorted roots.

Events (the step's ``event`` field):

- ``fold``: the number of real modes drops and the tracked mode is one that is left
  unmatched: it met another mode between steps ``k - 1`` and ``k`` and both left the
  real modes (a double root of the octic).  Tracking stops; later steps have no pose.
- ``approaching a fold``: the smallest singular value of the passive Jacobian
  (:func:`ppsfda_fast.model.kinematics.jacobians`), falling as it falls between the last two
  steps, would vanish within ``FOLD_WARN_STEPS`` steps: a fold is ahead.  Marked at the
  first step of each approach.
- ``singular``: at step ``k`` the passive Jacobian (the three distance equations) is
  close to losing rank, or another real mode is within ``CLOSE_TOL`` of the tracked one.  A double root ``t2`` alone is
  not a meeting: two distinct poses may share ``t2`` (Example 2 at ``l1 = l2``).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ppsfda_fast.api.batch import BatchResult, solve_batch
from ppsfda_fast.errors import InputError
from ppsfda_fast.generated.contracts import CLOSE_TOL, COND_TOL, DEGENERATE_TEXT, FOLD_WARN_STEPS, SCHEMA_VERSION
from ppsfda_fast.model.kinematics import jacobians
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.model.readers import as_inputs

#: steps between two progress reports while matching
_REPORT_EVERY = 4096


@dataclass(frozen=True)
class Track:
    """One mode followed along ``N`` steps; NaN (slot -1) from the step where it is lost."""

    inputs: np.ndarray  # (N, 3)
    slot: np.ndarray  # (N,) int: the mode's slot in solve_batch's order, -1 once lost
    t: np.ndarray  # (N, 3)
    l: np.ndarray  # (N, 3)
    B: np.ndarray  # (N, 3, 3)
    n_real: np.ndarray  # (N,) real modes at each step
    cond: np.ndarray  # (N,) condition number of the passive Jacobian at the tracked pose
    sigma_min: np.ndarray  # (N,) its smallest singular value: the distance to a singular pose
    events: dict[int, str]  # step -> what happened there
    lost_at: int | None  # first step without the tracked mode


def start_slot(B: np.ndarray, n_real: int, index: int | None = None, pose: np.ndarray | None = None) -> int:
    """The starting mode among the first step's ``n_real`` real modes ``B`` (8, 3, 3):
    ``index`` (counted from 0, as ``Solution.poses``), else the one nearest ``pose``
    (3, 3), else the first."""
    if n_real == 0:
        raise InputError("inputs: the first step has no real assembly mode")
    if index is not None:
        if not 0 <= index < n_real:
            raise InputError(
                f"start index: {index} is out of range " f"(the first step has {n_real} real modes: 0..{n_real - 1})"
            )
        return index
    if pose is not None:
        return int(np.argmin(np.linalg.norm(B[:n_real] - np.asarray(pose, dtype=float), axis=(-2, -1))))
    return 0


def _match(dist: np.ndarray, row: int) -> int | None:
    """The column matched with ``row`` when rows and columns of ``dist`` are paired
    greedily, nearest pairs first; None when ``row`` is left over (more rows than columns)."""
    used_rows, used_cols = set(), set()
    for flat in np.argsort(dist, axis=None):
        i, j = divmod(int(flat), dist.shape[1])
        if i in used_rows or j in used_cols:
            continue
        if i == row:
            return j
        used_rows.add(i)
        used_cols.add(j)
        if len(used_cols) == dist.shape[1]:
            return None
    return None


def _prediction(B: np.ndarray, inputs: np.ndarray, slots: list[int], k: int) -> np.ndarray:
    """The tracked pose extrapolated to step ``k`` from steps ``k - 1`` and ``k - 2``,
    scaled by the lengths of the input steps."""
    last = B[k - 1, slots[k - 1]]
    if k < 2:
        return last
    before = np.linalg.norm(inputs[k - 1] - inputs[k - 2])
    ratio = np.linalg.norm(inputs[k] - inputs[k - 1]) / before if before > 0 else 0.0
    return last + ratio * (last - B[k - 2, slots[k - 2]])


def _follow(
    result: BatchResult, inputs: np.ndarray, first: int, progress: Callable[[float], None] | None
) -> tuple[list[int], dict[int, str]]:
    """The tracked mode's slot at each step from ``first`` on, until it is lost, and
    the event of the step where it is lost, if it is."""
    n = len(inputs)
    slots = [first]
    for k in range(1, n):
        previous, current = int(result.n_real[k - 1]), int(result.n_real[k])
        rows = result.B[k - 1, :previous].copy()
        rows[slots[k - 1]] = _prediction(result.B, inputs, slots, k)
        dist = np.linalg.norm(rows[:, None] - result.B[k, None, :current], axis=(-2, -1))
        slot = _match(dist, slots[k - 1]) if current else None
        if slot is None:
            if result.undecided[k]:
                return slots, {k: "undecided: the exact path could not resolve this step; tracking stops"}
            if result.degenerate[k]:
                return slots, {k: f"degenerate octic ({DEGENERATE_TEXT[int(result.degenerate[k])]}); tracking stops"}
            return slots, {
                k: f"fold between steps {k - 1} and {k}: the tracked mode meets another and leaves "
                f"the real modes ({previous} -> {current} real modes); tracking stops"
            }
        slots.append(slot)
        if progress is not None and k % _REPORT_EVERY == 0:
            progress(0.5 + k / (2 * n))
    return slots, {}


def _singular(mech: Mechanism, kept: np.ndarray, cond: np.ndarray, nearest: np.ndarray) -> dict[int, str]:
    """Events of the steps with the tracked mode (``kept``) whose Jacobian is close to
    rank loss (``cond``) or where another real mode is close (``nearest``, its distance)."""
    close = CLOSE_TOL * mech.d.max()
    events = {}
    for k in np.flatnonzero(kept & ~((cond < COND_TOL) & (nearest >= close))):
        reasons = []
        if not cond[k] < COND_TOL:
            reasons.append(f"the constraint Jacobian is close to losing rank (condition number {cond[k]:.3g})")
        if nearest[k] < close:
            reasons.append(f"another real mode is {nearest[k]:.3g} away")
        events[int(k)] = "singular: " + "; ".join(reasons)
    return events


def _approaching(kept: np.ndarray, sigma_min: np.ndarray) -> dict[int, str]:
    """The first step of each run of steps where ``sigma_min``, falling as it fell from the
    previous step, would reach 0 within ``FOLD_WARN_STEPS`` steps."""
    events: dict[int, str] = {}
    warned = False
    for k in range(1, len(kept)):
        drop = sigma_min[k - 1] - sigma_min[k] if kept[k] and kept[k - 1] else 0.0
        ahead = drop > 0 and sigma_min[k] <= FOLD_WARN_STEPS * drop
        if ahead and not warned:
            events[k] = (
                f"approaching a fold: the passive Jacobian's smallest singular value fell from "
                f"{sigma_min[k - 1]:.3g} to {sigma_min[k]:.3g}, at this rate 0 in about "
                f"{sigma_min[k] / drop:.1f} step(s)"
            )
        warned = bool(ahead)
    return events


def track(
    mech: Mechanism,
    inputs: np.ndarray,
    start_index: int | None = None,
    start_pose: np.ndarray | None = None,
    progress: Callable[[float], None] | None = None,
) -> Track:
    """Follow one mode along the rows of ``inputs`` (N, 3), starting from the mode
    ``start_index`` of the first row, or the one nearest ``start_pose`` (3, 3), or the
    first.  ``progress`` is called with the fraction of the work done."""
    inputs = as_inputs(inputs)
    n = len(inputs)
    result = solve_batch(mech, inputs, progress=None if progress is None else lambda rows: progress(rows / (2 * n)))
    if result.undecided[0]:
        raise InputError(
            "inputs: the first step is undecided (its real modes are not known: `ppsfda solve` on it says why); "
            "start elsewhere"
        )
    first = start_slot(result.B[0], int(result.n_real[0]), start_index, start_pose)
    slots, lost = _follow(result, inputs, first, progress)
    slot = np.full(n, -1)
    slot[: len(slots)] = slots
    kept, steps = slot >= 0, np.arange(n)
    pick = np.where(kept, slot, 0)
    t, l, B = (a[steps, pick] for a in (result.t, result.l, result.B))  # copies
    for a in (t, l, B):
        a[~kept] = np.nan
    kin = jacobians(mech, B, result.singular)  # sigma_min 0 at a proved singular step
    cond, sigma_min = np.where(kept, kin.condition, np.nan), np.where(kept, kin.sigma_min, np.nan)
    others = np.linalg.norm(result.B - B[:, None], axis=(-2, -1))  # NaN at slots without a real mode
    others[steps, pick] = np.nan
    nearest = np.where(np.isnan(others), np.inf, others).min(axis=1)
    if progress is not None:
        progress(1.0)
    events = {**_approaching(kept, sigma_min), **_singular(mech, kept, cond, nearest), **lost}
    return Track(
        inputs=inputs,
        slot=slot,
        t=t,
        l=l,
        B=B,
        n_real=result.n_real,
        cond=cond,
        sigma_min=sigma_min,
        events=dict(sorted(events.items())),
        lost_at=next(iter(lost), None),
    )


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def track_to_json(tr: Track, mech: Mechanism) -> dict:
    """``steps`` (each with ``index``, ``inputs``, ``t``, ``l``, ``B``, ``event``, and the
    mode's ``slot``, the step's ``n_real`` and the Jacobian's ``cond``) and a summary."""
    steps = []
    for k in range(len(tr.inputs)):
        kept = tr.slot[k] >= 0
        steps.append(
            {
                "index": k,
                "inputs": tr.inputs[k].tolist(),
                "t": tr.t[k].tolist() if kept else None,
                "l": tr.l[k].tolist() if kept else None,
                "B": tr.B[k].tolist() if kept else None,
                "event": tr.events.get(k),
                "slot": int(tr.slot[k]) if kept else None,
                "n_real": int(tr.n_real[k]),
                "cond": _finite(tr.cond[k]),
                "sigma_min": _finite(tr.sigma_min[k]),
            }
        )
    return {
        "schema_version": SCHEMA_VERSION,
        "mechanism": mech.name,
        "actuated": mech.actuated,
        "start_slot": int(tr.slot[0]),
        "n_steps": len(steps),
        "lost_at": tr.lost_at,
        "events": [{"index": k, "event": e} for k, e in tr.events.items()],
        "steps": steps,
    }


def json_text(doc: dict) -> str:
    """``track_to_json``'s document as JSON text: the summary indented, one line per step."""
    summary = json.dumps({k: v for k, v in doc.items() if k != "steps"}, indent=1)  # ends with "\n}"
    steps = ",\n  ".join(json.dumps(step) for step in doc["steps"])
    return f'{summary[:-2]},\n "steps": [\n  {steps}\n ]\n}}\n'
