"""What the paper prints in its Sec. 5: the two examples, Tables 2 and 3, the timings.

Transcribed as printed (misprints kept) from the text extraction of Huang, Ma, Su,
Mech. Mach. Theory 137 (2019), ``shared/seed/000_70ce46d860c58d52.txt``: Table 2
lines 515-537, Example 1 (Sec. 5.1) lines 551-557, Example 2 (Sec. 5.2) lines
570-574, Table 3 lines 589-625, timings lines 546-547, 562-566, 581-584, 627-629.
"""

from __future__ import annotations

from dataclasses import dataclass

Vector = tuple[float, float, float]


@dataclass(frozen=True)
class PrintedRow:
    """One assembly mode as printed: ``t2`` and the points ``B1, B2, B3`` (x, y, z)."""

    t2: float
    B: tuple[Vector, Vector, Vector]


@dataclass(frozen=True)
class PrintedTable:
    """A table of assembly modes; ``tolerance``: how far an entry may be from the value
    the constraints give and still count as reproduced."""

    name: str
    example: str  # built-in example (src/ppsfda_fast/examples) that it belongs to
    tolerance: float
    rows: tuple[PrintedRow, ...]


def _row(t2: float, x: Vector, y: Vector, z: Vector) -> PrintedRow:
    """A row as the tables print it: the x, y, z lines across B1, B2, B3."""
    return PrintedRow(t2, tuple(zip(x, y, z)))


#: Table 2 (Example 1): B to 3 decimals; the example's Z are printed to 6 digits and
#: the paper's values are about 1e-3 off ours throughout, hence 5e-3.
TABLE2 = PrintedTable(
    "Table 2",
    "example1",
    5e-3,
    (
        _row(0.2414, (3.757, 12.263, 5.487), (0.211, 4.908, 6.62), (-3.886, -3.264, 3.591)),
        _row(-0.8025, (15.035, 11.818, 5.404), (9.674, 4.637, 7.089), (4.613, -3.403, 3.866)),
        _row(-6.9077, (-0.969, 6.168, 7.934), (-3.754, 2.58, -7.261), (-7.448, -4.462, -4.546)),
        _row(-13.575, (7.994, -0.002, 7.672), (3.766, 0.335, -5.773), (-0.693, -5.619, -3.674)),
    ),
)

_C, _S = 7.0711, 5.6569  # 10 cos 45 deg, 8 cos 45 deg as printed
#: Table 3 (Example 2): 4 decimals, exact inputs, hence 1e-3.
TABLE3 = PrintedTable(
    "Table 3",
    "example2",
    1e-3,
    (
        _row(13.959, (9.4714, _S, _C), (_C, 13.9594, _C), (_C, _S, -9.0821)),
        _row(0.1827, (9.4714, _S, _C), (_C, 0.1827, _C), (_C, _S, -9.0821)),
        _row(13.0644, (10.7637, _S, _C), (_C, 13.0644, _C), (_C, _S, -2.2222)),
        _row(1.0777, (10.7637, _S, _C), (_C, 1.0777, _C), (_C, _S, -2.2222)),
        _row(12.4002, (11.4535, _S, _C), (_C, 12.4002, _C), (_C, _S, 2.4063)),
        _row(1.7420, (11.4535, _S, _C), (_C, 1.7420, _C), (_C, _S, 2.4063)),
        _row(9.9400, (12.9896, _S, _C), (_C, 9.9400, _C), (_C, _S, 15.1315)),
        _row(4.2021, (12.9896, _S, _C), (_C, 4.2021, _C), (_C, _S, 15.1315)),
    ),
)

#: Sec. 5.2 as printed; the other design values are those of examples/example2.toml
EXAMPLE2_AS_PRINTED = {"d": (10.0, 8.0, 10.0), "l": (8.0, 10.0, 10.0)}
#: Sec. 5.1 as printed equals examples/example1.toml
EXAMPLE1_AS_PRINTED = {
    "d": (10.0, 10.0, 10.0),
    "gamma_deg": (60.0, 60.0, 60.0),
    "l": (5.0, 5.0, 5.0),
    "A": ((2.0, 2.0, 1.0), (11.0, 7.0, 1.0), (2.0, 12.0, 2.0)),
    "Z": ((0.663414, 0.55667, 0.5), (0.925417, 0.336824, 0.173648), (0.15038, -0.852869, -0.5)),
}

PAPER_MACHINE = "workstation TS P320 (Xeon E3-1230v6, 3.5 GHz, 8 GB RAM), Maple 16"


@dataclass(frozen=True)
class ClaimedTiming:
    """One timing claimed in Sec. 5 (seconds, memory in MB)."""

    task: str
    method: str
    seconds: float
    memory_mb: float


CLAIMED_TIMINGS = (
    ClaimedTiming("Example 1, all configurations", "CGA (this paper)", 4.39, 25.18),
    ClaimedTiming("Example 1, all configurations", "Dixon resultant", 7.68, 42.89),
    ClaimedTiming("Example 2, all configurations", "CGA (this paper)", 1.03, 20.18),
    ClaimedTiming("Example 2, all configurations", "Dixon resultant", 1.95, 36.18),
    ClaimedTiming("Example 2, substituting into Eq. 37", "symbolic a0..a8", 0.15, 4.18),
)
