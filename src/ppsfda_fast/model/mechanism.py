"""The mechanism model: design, inputs, TOML loading and validation.

A 3-PPS (paper Sec. 3, Fig. 3): limb ``i`` starts at ``A_i``, slides ``t_i``
along the unit axis ``z_i`` and carries a second prismatic joint of length
``l_i`` at angle ``gamma_i`` in its limb frame, ending in the spherical joint
``B_i = A_i + l_i (cos gamma_i x_i + sin gamma_i y_i) + t_i z_i``.  The moving
platform has sides ``d1 = |B1 B2|``, ``d2 = |B2 B3|``, ``d3 = |B3 B1|``.

Either joint of a limb may be actuated (Sec. 3): with ``actuated = "l"`` the
inputs are the ``l_i`` and ``B_i`` runs on the line through
``P_i = A_i + l_i w_i`` along ``z_i`` (``w_i = cos gamma_i x_i + sin gamma_i y_i``);
with ``actuated = "t"`` the inputs are the ``t_i`` and ``B_i`` runs on the line
through ``P_i = A_i + t_i z_i`` along ``w_i``.

Every error is a :class:`MechanismError` whose message is one line naming the
field and what is wrong with it.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ppsfda_fast.errors import InputError, MechanismError, cut, shown
from ppsfda_fast.examples import BUILTIN_EXAMPLES, builtin_text
from ppsfda_fast.generated.contracts import MAX_MAGNITUDE, MECHANISM_MAX_BYTES, SIDE_RESOLUTION, X_PERPENDICULAR_TOL
from ppsfda_fast.model.frames import limb_frames
from ppsfda_fast.model.readers import open_regular

_KEYS = {"name", "angle_unit", "length_unit", "actuated", "A", "Z", "X", "gamma", "d", "l", "t"}
ACTUATED = ("l", "t")
#: the largest magnitude of any number in a mechanism: products of a few of them stay finite
_ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}


@dataclass(frozen=True)
class Mechanism:
    """Design and inputs of one 3-PPS; arrays are float, angles in radians."""

    A: np.ndarray  # (3, 3) base points A_i, one per row
    Z: np.ndarray  # (3, 3) unit prismatic axes z_i
    gamma: np.ndarray  # (3,) angles gamma_i
    d: np.ndarray  # (3,) platform sides d1 = |B1B2|, d2 = |B2B3|, d3 = |B3B1|
    inputs: np.ndarray | None = None  # (3,) values of the actuated joints, if given
    actuated: str = "l"  # which joint of each limb is actuated: "l" or "t"
    X: np.ndarray | None = None  # (3, 3) explicit x_i axes, else the default rule
    name: str = "mechanism"
    length_unit: str = ""  # the file's unit of length, for labels only ("" when not given)
    notes: tuple[str, ...] = ()  # what was done to the data on the way in (an X re-orthogonalised)
    frames: np.ndarray = field(init=False, repr=False, compare=False)  # (3, 3, 3) rows x_i, y_i, z_i
    _axes: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)  # (w, z), from the frames

    def __post_init__(self) -> None:
        """Validated as a file is: three base points, three non-zero axes (normalised), a
        proper triangle of sides, three angles, ``X`` (if given) perpendicular to ``Z``, a
        string name and a short length unit.  Every array is then read-only: a validated
        mechanism cannot be changed behind its checks."""
        if self.actuated not in ACTUATED:
            raise MechanismError(f"actuated: must be 'l' or 't', got {shown(self.actuated)}")
        _label(self.name)
        _length_unit(self.length_unit)
        object.__setattr__(self, "A", _matrix(self.A, "A"))
        object.__setattr__(self, "Z", _unit_rows(_matrix(self.Z, "Z"), "Z"))
        object.__setattr__(self, "gamma", _vector(self.gamma, "gamma", positive=False))
        object.__setattr__(self, "d", _triangle(_vector(self.d, "d", positive=True)))
        if self.inputs is not None:
            object.__setattr__(self, "inputs", _vector(self.inputs, self.actuated, positive=False))
        if self.X is not None:
            X, notes = _perpendicular(_unit_rows(_matrix(self.X, "X"), "X"), self.Z)
            object.__setattr__(self, "X", X)
            object.__setattr__(self, "notes", (*self.notes, *notes))
        object.__setattr__(self, "frames", limb_frames(self.Z, self.X))
        x, y, z = self.frames[:, 0], self.frames[:, 1], self.frames[:, 2]
        w = np.cos(self.gamma)[:, None] * x + np.sin(self.gamma)[:, None] * y
        object.__setattr__(self, "_axes", (_read_only(w), _read_only(z.copy())))
        self.check_resolution(self.inputs)
        for key in ("A", "Z", "gamma", "d", "inputs", "X", "frames"):
            if getattr(self, key) is not None:
                object.__setattr__(self, key, _read_only(getattr(self, key)))

    def with_inputs(self, values: Any) -> Mechanism:
        """The same design with the actuated joints at ``values`` (validated).  A copy,
        not a new mechanism: the limb frames, which depend on the design only, are kept."""
        moved = copy.copy(self)
        object.__setattr__(moved, "inputs", _read_only(_vector(values, self.actuated, positive=False)))
        self.check_resolution(moved.inputs)
        return moved

    def check_resolution(self, inputs: np.ndarray | None = None, field: str | None = None, start: int = 0) -> None:
        """Refuse a scale no float computation resolves: the smallest side ``d`` must be at
        least ``SIDE_RESOLUTION`` (one ulp of 1) times the largest magnitude of ``A``, ``d``
        and the ``inputs`` (3,) or (N, 3), or the platform is smaller than the rounding of
        the lines' positions (``d = 1e-300`` beside lengths of 1, an entry of ``1e149``
        beside sides of 10) and every row would be undecided, slowly.  One line naming
        ``d``, or ``field`` (default: the actuated joints) and the row for the inputs (numbered
        from ``start``: the first row of a block)."""
        smallest = float(self.d.min())
        largest = smallest / SIDE_RESOLUTION  # the largest magnitude a length may have
        design = float(max(np.abs(self.A).max(), self.d.max()))
        if design > largest:
            raise MechanismError(
                f"d: the smallest side {smallest:.3g} is below {SIDE_RESOLUTION:.3g} times the largest length "
                f"{design:.3g} of A and d (their rounding): no float computation resolves the platform"
            )
        values = np.asarray(inputs if inputs is not None else (), dtype=float)
        if values.size and max(values.max(), -values.min()) > largest:  # reductions: no copy of N rows
            top = np.abs(values).reshape(-1, 3).max(axis=1)
            beyond = np.flatnonzero(top > largest)
            where = f"row {start + beyond[0]} " if values.ndim == 2 else ""
            error = MechanismError if field is None else InputError
            raise error(
                f"{field or self.actuated}: {where}has a value of {top[beyond[0]]:.3g}, and the smallest side "
                f"d = {smallest:.3g} is below {SIDE_RESOLUTION:.3g} times it (its rounding): no float computation "
                "resolves the platform"
            )

    def lines(self, inputs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Points ``P_i`` and unit directions ``u_i`` of the lines ``B_i = P_i + lambda_i u_i``
        that the inputs leave (``lambda_i``: the passive joints).  ``inputs`` (..., 3)
        default to the mechanism's; the result has shape (..., 3, 3)."""
        if inputs is None:
            if self.inputs is None:
                flag = "--l L1 L2 L3" if self.actuated == "l" else "--t T1 T2 T3"
                raise MechanismError(
                    f"{self.actuated}: no inputs given (set {self.actuated} in the file or pass {flag})"
                )
            inputs = self.inputs
        w, z = self.axes()
        moving, fixed = (w, z) if self.actuated == "l" else (z, w)
        P = self.A + np.asarray(inputs, dtype=float)[..., :, None] * moving
        return P, np.broadcast_to(fixed, P.shape)

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """``w_i = cos gamma_i x_i + sin gamma_i y_i`` and ``z_i`` (rows, (3, 3) each): the
        axes of the two prismatic joints of every limb."""
        return self._axes

    def joints(self, passive: np.ndarray, inputs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(t, l)`` of every limb from the passive joints and the inputs (broadcast)."""
        given = self.inputs if inputs is None else inputs
        if given is None:
            raise MechanismError(f"{self.actuated}: no inputs given")
        inputs = np.broadcast_to(given, np.shape(passive))
        return (passive, inputs) if self.actuated == "l" else (inputs, passive)


def _read_only(array: np.ndarray) -> np.ndarray:
    """A copy of ``array`` over an immutable buffer (``bytes``): read-only for good, since
    NumPy refuses ``flags.writeable = True`` on an array whose memory cannot be written."""
    return np.frombuffer(np.ascontiguousarray(array).tobytes(), dtype=array.dtype).reshape(array.shape)


#: the longest mechanism name (a file name's stem) and length unit accepted
NAME_MAX, LENGTH_UNIT_MAX = 255, 16


def _label(value: Any) -> str:
    """The mechanism's ``name``: a string of at most :data:`NAME_MAX` characters."""
    if not isinstance(value, str) or len(value) > NAME_MAX:
        raise MechanismError(f"name: expected a string of at most {NAME_MAX} characters, got {shown(value)}")
    return value


def _length_unit(value: Any) -> str:
    """The ``length_unit`` label: a string of one line and at most :data:`LENGTH_UNIT_MAX` characters."""
    if not isinstance(value, str) or len(value) > LENGTH_UNIT_MAX or "\n" in value:
        raise MechanismError(
            f'length_unit: expected a name such as "mm", one line of at most {LENGTH_UNIT_MAX} characters, '
            f"got {shown(value)}"
        )
    return value


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer | np.floating):
        raise MechanismError(f"{name}: expected a number, got {type(value).__name__} {shown(value)}")
    try:
        out = float(value)
    except OverflowError:  # an integer beyond the range of float
        out = math.inf
    if not math.isfinite(out):
        raise MechanismError(f"{name}: must be finite, got {shown(value)}")
    if abs(out) > MAX_MAGNITUDE:
        raise MechanismError(
            f"{name}: must be at most {MAX_MAGNITUDE:g} in magnitude (its square would overflow "
            f"where it meets the others), got {out:g}"
        )
    return out


def _vector(value: Any, name: str, positive: bool) -> np.ndarray:
    if not isinstance(value, list | tuple | np.ndarray) or len(value) != 3:
        raise MechanismError(f"{name}: expected a list of 3 numbers, got {shown(value)}")
    out = np.array([_number(v, f"{name}[{i}]") for i, v in enumerate(value)])
    if positive:
        for i, v in enumerate(out):
            if v <= 0:
                raise MechanismError(f"{name}[{i}]: must be positive, got {v:g}")
    return out


def _matrix(value: Any, name: str) -> np.ndarray:
    if not isinstance(value, list | tuple | np.ndarray) or len(value) != 3:
        raise MechanismError(f"{name}: expected 3 rows of 3 numbers, got {shown(value)}")
    return np.array([_vector(row, f"{name}[{i}]", positive=False) for i, row in enumerate(value)])


def _unit_rows(m: np.ndarray, name: str) -> np.ndarray:
    """Rows normalised; a direction has no scale, so each row is first divided by its
    largest entry (no overflow, no absolute threshold): only an all-zero row is refused."""
    out = np.empty_like(m)
    for i, row in enumerate(m):
        top = np.max(np.abs(row))
        if top == 0:
            raise MechanismError(f"{name}[{i}]: axis is zero")
        row = row / top
        out[i] = row / np.linalg.norm(row)
    return out


def _perpendicular(X: np.ndarray, Z: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Unit ``X`` rows made exactly perpendicular to the unit ``Z`` rows when they are so to
    ``X_PERPENDICULAR_TOL`` (an ``X`` typed to 6 decimals), with a note; refused beyond."""
    out, notes = X.copy(), []
    for i in range(3):
        dot = float(X[i] @ Z[i])
        if abs(dot) > X_PERPENDICULAR_TOL:
            raise MechanismError(
                f"X[{i}]: not perpendicular to Z[{i}] (dot product {dot:.3g}; at most {X_PERPENDICULAR_TOL:g} "
                "is re-orthogonalised)"
            )
        if dot != 0.0:
            row = X[i] - dot * Z[i]
            out[i] = row / np.linalg.norm(row)
        if abs(dot) > 8 * np.finfo(float).eps:  # more than the rounding of two unit vectors
            notes.append(f"X[{i}] was {abs(dot):.2g} from perpendicular to Z[{i}]: re-orthogonalised")
    return out, notes


def _triangle(d: np.ndarray) -> np.ndarray:
    """``d`` when the sides make a proper triangle; the platform's joints are never collinear."""
    for k, name in enumerate(("d1", "d2", "d3")):
        if d[k] >= d[(k + 1) % 3] + d[(k + 2) % 3]:
            raise MechanismError(
                f"d: the sides {d[0]:g}, {d[1]:g}, {d[2]:g} make no triangle "
                f"({name} is not less than the sum of the other two)"
            )
    return d


def mechanism_from_dict(data: dict[str, Any], name: str = "mechanism") -> Mechanism:
    """Build and validate a :class:`Mechanism` from a dict in the file format
    (``docs/mechanism-format.md``): the keys ``A``, ``Z``, ``gamma``, ``d`` and optionally
    ``X``, ``angle_unit`` (``"deg"``, the default, or ``"rad"``), ``actuated``, ``l`` or
    ``t``, ``name``, ``length_unit``.  Refuses what a file would be refused for."""
    if not isinstance(data, dict):
        raise MechanismError(f"mechanism: expected a table of keys, got {type(data).__name__}")
    unknown = sorted(set(data) - _KEYS, key=str)
    if unknown:
        key = cut(unknown[0] if isinstance(unknown[0], str) and unknown[0].isprintable() else repr(unknown[0]))
        raise MechanismError(f"{key}: unknown key (allowed: {', '.join(sorted(_KEYS))})")
    for key in ("A", "Z", "gamma", "d"):
        if key not in data:
            raise MechanismError(f"{key}: missing")
    unit = data.get("angle_unit", "deg")
    if not isinstance(unit, str) or unit not in _ANGLE_UNITS:
        raise MechanismError(f"angle_unit: must be 'deg' or 'rad', got {shown(unit)}")
    actuated = data.get("actuated", "l")
    if (
        not isinstance(actuated, str) or actuated not in ACTUATED
    ):  # checked here too: the message below needs a valid value
        raise MechanismError(f"actuated: must be 'l' or 't', got {shown(actuated)}")
    idle = "t" if actuated == "l" else "l"
    if idle in data:
        raise MechanismError(f'{idle}: given, but the actuated joints are {actuated} (set actuated = "{idle}")')
    label = _label(data.get("name", name))
    length_unit = _length_unit(data.get("length_unit", ""))
    mech = Mechanism(
        A=_matrix(data["A"], "A"),
        Z=_matrix(data["Z"], "Z"),
        gamma=_vector(data["gamma"], "gamma", positive=False) * _ANGLE_UNITS[unit],
        d=_triangle(_vector(data["d"], "d", positive=True)),
        actuated=actuated,
        X=_matrix(data["X"], "X") if "X" in data else None,
        name=label,
        length_unit=length_unit,
    )
    return mech.with_inputs(data[actuated]) if actuated in data else mech


def mechanism_from_arrays(
    A: Any,
    Z: Any,
    gamma: Any,
    d: Any,
    *,
    angle_unit: str,
    inputs: Any = None,
    actuated: str = "l",
    X: Any = None,
    name: str = "mechanism",
    length_unit: str = "",
) -> Mechanism:
    """A :class:`Mechanism` from arrays (lists, tuples or NumPy): base points ``A`` and axes
    ``Z`` (3, 3), angles ``gamma`` (3,) in ``angle_unit`` (``"deg"`` or ``"rad"``: required,
    so that no angle is read in the wrong unit), sides ``d`` (3,), and optionally the
    actuated joints' ``inputs``, ``X``.  Validated exactly as a file is."""
    data: dict[str, Any] = {
        "A": _listed(A),
        "Z": _listed(Z),
        "gamma": _listed(gamma),
        "d": _listed(d),
        "angle_unit": angle_unit,
        "actuated": actuated,
        "name": name,
        "length_unit": length_unit,
    }
    if X is not None:
        data["X"] = _listed(X)
    if inputs is not None:
        data[actuated if actuated in ACTUATED else "l"] = _listed(inputs)
    return mechanism_from_dict(data, name)


def _listed(value: Any) -> Any:
    """NumPy arrays as nested lists of Python floats (what the validators read)."""
    return np.asarray(value).tolist() if isinstance(value, np.ndarray) else value


#: the shape each array of a mechanism file must have, checked on the parsed file before any
#: value is converted (a 3-million-element gamma is refused at once, by its length)
_SHAPES = {"A": (3, 3), "Z": (3, 3), "X": (3, 3), "gamma": (3,), "d": (3,), "l": (3,), "t": (3,)}


def _check_shapes(data: dict[str, Any]) -> None:
    """Refuse, by its length alone, an array of the parsed file that is not 3 (by 3) long."""
    for key, shape in _SHAPES.items():
        value = data.get(key)
        rows = [(key, value)] if isinstance(value, list) else []
        if len(shape) == 2 and isinstance(value, list) and len(value) == 3:
            rows += [(f"{key}[{i}]", row) for i, row in enumerate(value) if isinstance(row, list)]
        for name, items in rows:
            if len(items) != 3:
                what = "3 rows of 3 numbers" if name == key and len(shape) == 2 else "a list of 3 numbers"
                raise MechanismError(f"{name}: expected {what}, got a list of {len(items)} items")


def _read_file(path: Path) -> str:
    """The text of a mechanism file: a regular file (a FIFO or a device is refused without
    blocking) of at most ``MECHANISM_MAX_BYTES``, UTF-8 (a byte-order mark is taken)."""
    where = cut(str(path))
    try:
        with open_regular(path, where, MechanismError) as handle:
            raw = handle.read(MECHANISM_MAX_BYTES + 1)
    except OSError as exc:
        reason = cut(exc.strerror or str(exc))
        raise MechanismError(f"{where}: cannot read ({exc.__class__.__name__}: {reason})") from None
    if len(raw) > MECHANISM_MAX_BYTES:
        raise MechanismError(
            f"{where}: larger than {MECHANISM_MAX_BYTES} bytes, the most a mechanism file may be; it is not read"
        )
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MechanismError(f"{where}: cannot read (UnicodeDecodeError: {cut(str(exc))})") from None


def load_mechanism(source: str | Path) -> Mechanism:
    """Load a mechanism file, or a built-in example by name (``example1``, ``example2``)."""
    path = Path(source)
    try:
        exists = path.exists()
    except OSError:  # a name too long: reading it says so
        exists = True
    if str(source) in BUILTIN_EXAMPLES and not exists:
        text = builtin_text(str(source))
        name = str(source)
    else:
        if not exists and not path.suffix and os.sep not in str(source):
            raise MechanismError(
                f"{cut(str(source))}: no such file, and not a built-in example (built-ins: {', '.join(BUILTIN_EXAMPLES)})"
            )
        text = _read_file(path)
        name = path.stem
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MechanismError(f"{cut(name)}: not valid TOML ({cut(str(exc))})") from None
    except RecursionError:
        raise MechanismError(f"{cut(name)}: not a mechanism file (values nested too deeply)") from None
    _check_shapes(data)
    return mechanism_from_dict(data, name)
