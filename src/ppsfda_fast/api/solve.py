"""Forward displacement analysis of one mechanism: the Python API.

``solve`` returns all 8 roots of the octic in ``t2`` (Eq. 37) and the real
assembly modes, each checked by inverse kinematics: the three distances
``|B1 B2| = d1``, ``|B2 B3| = d2``, ``|B3 B1| = d3``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ppsfda_fast.engine import cga_path, compiled
from ppsfda_fast.engine.choice import mode_finder
from ppsfda_fast.errors import DegenerateError
from ppsfda_fast.generated.contracts import (
    DEGENERATE_COPLANAR,
    DEGENERATE_FIELDS,
    DEGENERATE_TEXT,
    DEGENERATE_UNSOLVED,
    ROW_OK,
)
from ppsfda_fast.model.kinematics import Jacobians, jacobians, platform_frames
from ppsfda_fast.model.mechanism import Mechanism


@dataclass(frozen=True)
class Pose:
    """One assembly mode.

    ``rotation`` has the platform frame's axes as columns: origin ``B1``, ``x``
    toward ``B2``, ``z`` normal to the platform (``(B2 - B1) x (B3 - B1)``);
    ``position`` is ``B1``.  ``residual`` is the largest ``| |Bi - Bj| - d |``."""

    t: np.ndarray  # (3,) travels t_i along z_i
    l: np.ndarray  # (3,) lengths l_i
    B: np.ndarray  # (3, 3) rows B1, B2, B3
    rotation: np.ndarray  # (3, 3)
    position: np.ndarray  # (3,)
    residual: float
    residual_raw: float  # before Newton on the distance equations


@dataclass(frozen=True)
class Solution:
    """All roots of the octic and the real assembly modes of ``mechanism`` at its inputs.

    The octic's unknown is limb 2's passive joint (:attr:`unknown`): ``t2`` when ``l`` is
    actuated, ``l2`` when ``t`` is."""

    roots: np.ndarray  # (8,) complex, real modes first; inf for a root at infinity, NaN when undecided
    poses: list[Pose]
    method: str
    certified: bool = False  # the exact path proved every real mode (python-flint)
    singular: bool = False  # two assembly modes coincide (proved)
    notes: list[str] = field(default_factory=list)
    at_infinity: int = 0  # roots of the octic at infinity (decided exactly)
    undecided: bool = False  # not even the exact path resolved every real root: real modes may be missing
    mechanism: Mechanism | None = field(default=None, repr=False, compare=False)  # at the solved inputs

    @property
    def unknown(self) -> str:
        """The octic's unknown: ``"t2"`` (``l`` actuated) or ``"l2"`` (``t`` actuated)."""
        return "l2" if self.mechanism is not None and self.mechanism.actuated == "t" else "t2"

    @functools.cached_property
    def jacobians(self) -> Jacobians:
        """The Jacobians, velocity maps and distances to a singular pose of :attr:`poses`
        (:func:`ppsfda_fast.model.kinematics.jacobians`), computed when first asked for."""
        if self.mechanism is None:
            raise ValueError("jacobians: the solution does not hold its mechanism")
        return jacobians(self.mechanism, np.array([p.B for p in self.poses]).reshape(-1, 3, 3), self.singular)


_POSE_FIELDS = ("roots", "real", "t", "l", "B", "rotation", "position", "residual", "residual_raw")


def _compiled_solution(mech: Mechanism, inputs: np.ndarray, cga: bool) -> Solution | None:
    """The row in C, lines to platform frames in one call: the lean path of a single
    solve.  None when the C solver did not decide the row (``ROW_OK``): the general
    path then runs (the exact path, or the refusal of a degenerate machine)."""
    w, z = mech.axes()
    f, status, _ = compiled.solve_inputs(
        mech.A, w, z, mech.d, mech.actuated == "t", cga, inputs[None], 1, wanted=_POSE_FIELDS
    )
    if status[0] != ROW_OK:
        return None
    real = np.flatnonzero(f["real"][0])
    poses = [
        Pose(
            t=f["t"][0, s],
            l=f["l"][0, s],
            B=f["B"][0, s],
            rotation=f["rotation"][0, s],
            position=f["position"][0, s],
            residual=float(f["residual"][0, s]),
            residual_raw=float(f["residual_raw"][0, s]),
        )
        for s in real
    ]
    notes = [*mech.notes] + ([] if poses else ["no real assembly mode at these inputs"])
    return Solution(roots=f["roots"][0], poses=poses, method="cga" if cga else "universal", notes=notes, mechanism=mech)


def solve(mech: Mechanism, inputs: np.ndarray | None = None, method: str = "auto", certify: bool = False) -> Solution:
    """All 8 roots of the octic in ``t2`` and every real assembly mode of ``mech``.

    ``inputs`` (the actuated ``l_i``, or ``t_i``) override the mechanism's.
    ``method``: ``"cga"``, the generated CGA octic of Eq. 37 (paper base, ``l``
    actuated); ``"universal"``, the generated invariant octic (any 3-PPS); ``"auto"``,
    the CGA octic where it applies.  Every mode is a verified zero of the distance
    equations (:mod:`ppsfda_fast.engine.modes`); rows floating point cannot decide are proved
    by the exact path.  ``certify``: prove every real mode (python-flint) whether or
    not floating point decided the row.  The compiled extension serves when it is
    built.  Degenerate machines raise :class:`DegenerateError`, except roots at
    infinity, which are noted."""
    if inputs is not None:
        mech = mech.with_inputs(inputs)
    cga = cga_path.uses_cga(mech, method)
    if compiled.AVAILABLE and not certify and mech.inputs is not None:
        decided = _compiled_solution(mech, mech.inputs, cga)
        if decided is not None:
            return decided
    P, u = mech.lines()  # refuses a mechanism without inputs
    modes = mode_finder("auto", certify)(P[None], u[None], mech.d[None], cga)
    code = int(modes.degenerate[0])
    if code in DEGENERATE_UNSOLVED:
        raise DegenerateError(f"{DEGENERATE_FIELDS[code]}: {DEGENERATE_TEXT[code]}")
    notes = [*mech.notes]
    if code == DEGENERATE_COPLANAR:
        notes.append(f"{DEGENERATE_TEXT[code]} ({int(modes.at_infinity[0])} of 8)")
    real = np.flatnonzero(modes.real[0])
    passive = modes.passive[0, real]
    B = P + passive[:, :, None] * u
    t, l = mech.joints(passive)
    rotation, position = platform_frames(B)
    poses = [
        Pose(
            t=t[k].copy(),
            l=np.array(l[k], dtype=float),
            B=B[k],
            rotation=rotation[k],
            position=position[k],
            residual=float(modes.residual[0, s]),
            residual_raw=float(modes.residual_raw[0, s]),
        )
        for k, s in enumerate(real)
    ]
    if modes.singular[0]:
        notes.append(
            "two assembly modes coincide: the machine is at a singular configuration "
            "(there sigma_min is 0, the condition infinite and the velocity map undefined: NaN)"
        )
    if modes.certified[0]:
        notes.append("every real mode proved by the exact path (python-flint: the exact octic, Krawczyk's test)")
    elif modes.undecided[0]:
        notes.append(
            "undecided: the exact path could not resolve every real root of the octic; " "real modes may be missing"
        )
    if not poses and not modes.undecided[0]:
        notes.append("no real assembly mode at these inputs")
    return Solution(
        roots=modes.roots[0],
        poses=poses,
        method=str(modes.method[0]),
        certified=bool(modes.certified[0]),
        singular=bool(modes.singular[0]),
        notes=notes,
        at_infinity=int(modes.at_infinity[0]),
        undecided=bool(modes.undecided[0]),
        mechanism=mech,
    )
