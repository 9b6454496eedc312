"""What ``ppsfda solve`` prints: the table, and the JSON document (``--json``).

Everything names the unknown that is really solved: the octic's unknown is limb 2's
passive joint (``t2`` when ``l`` is actuated, ``l2`` when ``t`` is).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ppsfda_fast.api.solve import Solution
from ppsfda_fast.errors import cut, printable
from ppsfda_fast.generated.contracts import SCHEMA_VERSION


def _vector(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.6f}" for v in values) + ")"


def _finite(value: Any) -> Any:
    """``value`` with every NaN or infinity (a velocity at a singular pose) as None: JSON has
    no NaN, and strict parsers refuse the bare ``NaN`` Python would write."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _root(r: complex, undecided: bool) -> str:
    if np.isfinite(r):
        return f"  {r.real:+.10g} {r.imag:+.3g}i"
    return "  undecided" if undecided or np.isnan(r) else "  infinity"


def solution_to_json(solution: Solution, source: str | None = None) -> dict:
    """The document of ``solve --json``: the schema version, the mechanism (name, and the
    file or built-in name it came from), the actuation and inputs, the octic's unknown and
    all its ``roots`` as ``[re, im]`` (``null`` at infinity), and per real mode the joints,
    ``B``, the platform frame, both residuals and the first-order kinematics."""
    mech = solution.mechanism
    kin = solution.jacobians if mech is not None and solution.poses else None
    return _finite(
        {
            "schema_version": SCHEMA_VERSION,
            "mechanism": {"name": mech.name if mech is not None else None, "source": source},
            "actuated": mech.actuated if mech is not None else None,
            "inputs": mech.inputs.tolist() if mech is not None and mech.inputs is not None else None,
            "method": solution.method,
            "unknown": solution.unknown,
            "roots": [[float(r.real), float(r.imag)] if np.isfinite(r) else None for r in solution.roots],
            "roots_at_infinity": solution.at_infinity,
            "certified": solution.certified,
            "singular": solution.singular,
            "undecided": solution.undecided,
            "solutions": [
                {
                    "t": p.t.tolist(),
                    "l": p.l.tolist(),
                    "B": p.B.tolist(),
                    "rotation": p.rotation.tolist(),
                    "position": p.position.tolist(),
                    "residual": p.residual,
                    "residual_raw": p.residual_raw,
                    **(
                        {
                            "jacobian_passive": kin.passive[k].tolist(),
                            "jacobian_inputs": kin.inputs[k].tolist(),
                            "velocity": kin.velocity[k].tolist(),
                            "sigma_min": float(kin.sigma_min[k]),
                            "condition": float(kin.condition[k]) if np.isfinite(kin.condition[k]) else None,
                        }
                        if kin is not None
                        else {}
                    ),
                }
                for k, p in enumerate(solution.poses)
            ],
            "notes": solution.notes,
        }
    )


def solution_table(name: str, solution: Solution) -> str:
    """The human-readable report of ``ppsfda solve`` (the mechanism's name cut and its
    control characters escaped, :func:`ppsfda_fast.errors.cut`)."""
    lines = [
        f"{cut(name)}: {len(solution.poses)} real assembly mode(s) of 8 roots ({solution.method})",
        "",
        f"roots {solution.unknown}:",
    ]
    lines += [_root(r, solution.undecided) for r in solution.roots]
    kin = solution.jacobians if solution.mechanism is not None and solution.poses else None
    for k, p in enumerate(solution.poses):
        distance = (
            ""
            if kin is None
            else (
                f"  distance to singularity (sigma_min of the passive Jacobian) "
                f"{kin.sigma_min[k]:.3g}, condition {kin.condition[k]:.3g}"
            )
        )
        lines += [
            "",
            f"mode {k + 1}: t = {_vector(p.t)}  l = {_vector(p.l)}  residual {p.residual:.2e}",
            *(f"  B{i + 1} = ({', '.join(f'{v:10.5f}' for v in b)})" for i, b in enumerate(p.B)),
            *([distance.strip()] if distance else []),
        ]
    lines += [f"note: {printable(n)}" for n in solution.notes]
    return "\n".join(lines)
