"""The compiled path: the extension ``_fastmodes`` runs :mod:`ppsfda_fast.engine.modes`'
floating-point algorithm row by row in C (generated headers, Aberth-Ehrlich roots,
Kantorovich's test); the rows it cannot decide go to the exact path.

``AVAILABLE`` is False when the package was installed without a C compiler (then
``import ppsfda_fast`` has warned once: :mod:`ppsfda_fast.engine.fallback`).  The
extension runs the variant of the C solver compiled for the best instruction set of
this CPU, or the one ``PPSFDA_ISA`` forces (:func:`isa`); the results are the same bits.
"""

from __future__ import annotations

import numpy as np

from ppsfda_fast.engine import cga_path
from ppsfda_fast.engine.modes import Modes, find_modes, merge_rows, unsolved
from ppsfda_fast.generated.contracts import DEGREE, PATH_EXACT, ROW_DEGENERATE, ROW_EXACT, ROW_OK, TRACK_CONTINUED
from ppsfda_fast.model.mechanism import Mechanism

try:
    from ppsfda_fast.engine import _fastmodes  # type: ignore[attr-defined]
except ImportError:  # built without a C compiler
    _fastmodes = None

AVAILABLE = _fastmodes is not None
_DEGENERATE = np.array(ROW_DEGENERATE)

#: what :func:`solve_inputs` can write: name -> (shape after the row axis, dtype)
BATCH_FIELDS: dict[str, tuple[tuple[int, ...], type]] = {
    "roots": ((DEGREE,), np.complex128),
    "real": ((DEGREE,), np.int8),
    "n_real": ((), np.intc),
    "t": ((DEGREE, 3), np.float64),
    "l": ((DEGREE, 3), np.float64),
    "B": ((DEGREE, 3, 3), np.float64),
    "rotation": ((DEGREE, 3, 3), np.float64),
    "position": ((DEGREE, 3), np.float64),
    "residual": ((DEGREE,), np.float64),
    "residual_raw": ((DEGREE,), np.float64),
}


def isa() -> str:
    """The instruction set (``ISA_NAMES``: "baseline", "avx2", "avx512") the compiled
    solver runs next: the one the environment variable ``ISA_ENV`` (``PPSFDA_ISA``) forces,
    or the best this build runs on this CPU.  Raises :class:`~ppsfda_fast.errors.InputError`
    (one line naming ``PPSFDA_ISA``) when it names none, or one that does not run here;
    every compiled call then raises the same."""
    if not AVAILABLE:
        raise RuntimeError("the compiled extension is not built")
    return str(_fastmodes.isa())


def solve_inputs(
    A: np.ndarray,
    w: np.ndarray,
    z: np.ndarray,
    d: np.ndarray,
    actuated_t: bool,
    cga: bool,
    inputs: np.ndarray,
    threads: int,
    wanted: tuple[str, ...] = tuple(BATCH_FIELDS),
    lead: int = 0,
) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """One design (base points ``A``, axes ``w``, ``z`` (3, 3), sides ``d``) at every row of
    ``inputs`` (N, 3), in C: the lines, the modes, the joints and ``B``, split over
    ``threads`` threads with the GIL released.  Returns the ``wanted`` fields of
    :data:`BATCH_FIELDS`, the row statuses (``ROW_*``) and paths.  Rows whose status is
    ``ROW_EXACT`` are left for the exact path (NaN here).  The first ``lead`` rows of
    ``inputs`` are context only, not returned: the rows of a larger batch that precede these
    in their block of ``BLOCK_ROWS`` (row 0 of ``inputs`` starts a block), from which the C
    solver takes its sweep candidates, so each row's result is the one it has in that batch.  A signal handler that raises
    meanwhile (Ctrl-C) stops the rows within a block of ``STOP_ROWS`` and its exception
    propagates from here."""
    if not AVAILABLE:
        raise RuntimeError("the compiled extension is not built")
    n = inputs.shape[0]
    out = {name: np.empty((n, *shape), dtype) for name, (shape, dtype) in BATCH_FIELDS.items() if name in wanted}
    status = np.empty(n, np.intc)
    path = np.empty(n, np.int8)
    design = [np.ascontiguousarray(a, dtype=np.float64) for a in (A, w, z, d)]
    _fastmodes.solve_inputs(
        *design,
        bool(actuated_t),
        bool(cga),
        int(threads),
        int(lead),
        np.ascontiguousarray(inputs, dtype=np.float64),
        *(out.get(name) for name in BATCH_FIELDS),
        status,
        path,
    )
    return {name: array[lead:] for name, array in out.items()}, status[lead:], path[lead:]


def find_modes_compiled(P: np.ndarray, u: np.ndarray, d: np.ndarray, cga: bool = False) -> Modes:
    """:func:`ppsfda_fast.engine.modes.find_modes`, row by row in C; rows it cannot decide are
    solved by the exact path (:mod:`ppsfda_fast.engine.certify`)."""
    if not AVAILABLE:
        raise RuntimeError("the compiled extension is not built")
    n = P.shape[0]
    P = np.ascontiguousarray(P, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    d = np.ascontiguousarray(np.broadcast_to(d, (n, 3)), dtype=float)
    roots = np.empty((n, 8), complex)
    real = np.empty((n, 8), np.int8)
    passive = np.empty((n, 8, 3))
    residual = np.empty((n, 8))
    residual_raw = np.empty((n, 8))
    status = np.empty(n, np.intc)
    path = np.empty(n, np.int8)
    _fastmodes.solve_rows(P, u, d, cga, roots, real, passive, residual, residual_raw, status, path)
    modes = Modes(
        roots=roots,
        real=real.astype(bool),
        passive=passive,
        residual=residual,
        residual_raw=residual_raw,
        degenerate=_DEGENERATE[status],
        method=np.full(n, "cga" if cga else "universal", dtype=object),
        certified=np.zeros(n, dtype=bool),
        singular=np.zeros(n, dtype=bool),
        path=np.where(status == ROW_OK, path, PATH_EXACT).astype(np.int8),
        undecided=unsolved(_DEGENERATE[status]),
        at_infinity=np.zeros(n, dtype=int),
    )
    rows = np.flatnonzero(status == ROW_EXACT)
    if rows.size:
        sub = find_modes(P[rows], u[rows], d[rows], cga, exact_rows=np.arange(rows.size))
        modes = merge_rows(n, [(np.arange(n), modes), (rows, sub)])
    return modes


#: what :func:`track_steps` returns: name -> (shape after the row axis, dtype)
TRACK_FIELDS: dict[str, tuple[tuple[int, ...], type]] = {
    "status": ((), np.intc),
    "substeps": ((), np.intc),
    "s": ((), np.float64),
    "passive": ((3,), np.float64),
    "radius": ((), np.float64),
    "t": ((3,), np.float64),
    "l": ((3,), np.float64),
    "B": ((3, 3), np.float64),
    "residual": ((), np.float64),
}


def _design(mech: Mechanism) -> tuple:
    """The design's arguments of the compiled calls: ``A, w, z, d, actuated_t, cga``."""
    w, z = mech.axes()
    design = (np.ascontiguousarray(a, dtype=np.float64) for a in (mech.A, w, z, mech.d))
    return (*design, mech.actuated == "t", cga_path.uses_cga(mech, "auto"))


def track_start(mech: Mechanism, start: np.ndarray, passive: np.ndarray) -> float | None:
    """``ppsfda_track_start`` in C: the radius of the proved enclosure of the zero near the
    passive travels ``passive`` (3,) at the inputs ``start`` (3,), or None when Krawczyk's
    test fails there (:func:`ppsfda_fast.engine.track_step.enclose`, the same bits)."""
    if not AVAILABLE:
        raise RuntimeError("the compiled extension is not built")
    found = _fastmodes.track_start(*_design(mech), *(np.ascontiguousarray(a, np.float64) for a in (start, passive)))
    return None if found is None else float(found)


def track_steps(
    mech: Mechanism, start: np.ndarray, passive: np.ndarray, radius: float, inputs: np.ndarray
) -> dict[str, np.ndarray]:
    """The certified steps along a trajectory, in C with the GIL released
    (``ppsfda_track_inputs``; each step is a :func:`ppsfda_fast.engine.track_step.tick`, the
    same bits).  The mode starts within ``radius`` of the passive travels ``passive`` (3,) at
    the inputs ``start`` (3,); row ``r`` of the result is the step from row ``r - 1`` of
    ``inputs`` (N, 3) (from ``start`` for ``r = 0``) to row ``r``.  Returns the arrays of
    :data:`TRACK_FIELDS`: ``status`` (``TRACK_*``; after the first row not continued,
    ``TRACK_NOT_RUN`` and NaN), ``substeps``, ``s``, ``passive`` and ``radius`` (where not
    continued: the last enclosure proved, at ``s`` of the segment), the joints ``t``, ``l``,
    the vertices ``B`` and ``residual`` (NaN where not continued).  A signal handler that
    raises meanwhile (Ctrl-C) stops the steps within ``STOP_ROWS`` rows and its exception
    propagates from here (as :func:`solve_inputs`)."""
    if not AVAILABLE:
        raise RuntimeError("the compiled extension is not built")
    inputs = np.ascontiguousarray(inputs, dtype=np.float64)
    out: dict[str, np.ndarray] = {
        name: np.empty((len(inputs), *shape), dtype) for name, (shape, dtype) in TRACK_FIELDS.items()
    }
    state = (np.ascontiguousarray(start, np.float64), np.ascontiguousarray(passive, np.float64), float(radius))
    _fastmodes.track_inputs(*_design(mech), *state, inputs, *out.values())
    return out


def track_inputs(mech: Mechanism, inputs: np.ndarray, passive: np.ndarray, radius: float) -> dict[str, np.ndarray]:
    """:func:`track_steps` from row 0 of ``inputs`` (N, 3), where the mode is within
    ``radius`` of ``passive`` (3,): row ``k`` is the step from row ``k - 1`` to ``k`` (row 0:
    the start itself, continued, ``s`` 1, 0 sub-steps).  Returns ``status``, ``substeps``,
    ``s``, ``passive`` (N, 3), ``radius`` (N,) and the joints ``t``, ``l`` (N, 3) and
    vertices ``B`` (N, 3, 3) of the mode, all but the first three NaN from the first step not
    continued on (as the NumPy engine's steps in :mod:`ppsfda_fast.api.track`; row 0's joints
    and vertices are NumPy's, by the same operations as C's)."""
    steps = track_steps(mech, inputs[0], passive, radius, inputs[1:])
    P0, u0 = mech.lines(inputs[0])
    t0, l0 = mech.joints(np.asarray(passive, dtype=float), inputs[0])
    first = {"passive": passive, "radius": radius, "t": t0, "l": l0, "B": P0 + np.asarray(passive)[:, None] * u0}
    out = {"status": np.r_[TRACK_CONTINUED, steps["status"]], "substeps": np.r_[0, steps["substeps"]]}
    out["s"] = np.r_[1.0, steps["s"]]
    lost = out["status"] != TRACK_CONTINUED
    for name, value in first.items():
        out[name] = np.concatenate([np.asarray(value, dtype=float)[None], steps[name]])
        out[name][lost] = np.nan
    return out


def float_texts(a: np.ndarray) -> list[str]:
    """``repr`` of each ``a[i].tolist()``, as ``list(map(repr, a.tolist()))`` gives them:
    by the extension (``src/fastmodes/float_repr.c``, the same texts, 3.7x faster) for
    ``a`` of shape ``(m,)``, ``(m, w)`` or ``(m, g, w)`` (``g, w >= 1``), else (another
    shape, or the extension not built) by ``repr``."""
    values = np.ascontiguousarray(a, dtype=np.float64)
    if _fastmodes is None or values.ndim not in (1, 2, 3) or 0 in values.shape[1:]:
        return list(map(repr, values.tolist()))
    width = values.shape[-1] if values.ndim > 1 else 0
    texts: list[str] = _fastmodes.float_texts(values, width, values.shape[1] if values.ndim == 3 else 0)
    return texts
