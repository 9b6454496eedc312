"""Fuzz (issue 6, item 4): random and mutated mechanism files and command-line values.

Cases start from the built-in examples and apply seeded random mutations: keys
deleted or unknown, values of the wrong type or shape, special numbers (NaN,
infinities, zero, negative, huge, tiny, integers beyond a float), axes that are
zero, parallel or huge, explicit frames that are not perpendicular, angle units,
the actuated joint, broken TOML, bytes that are not UTF-8, random bytes; and
``--l``/``--t``/``--method`` values.  The loader and ``ppsfda solve`` must then:

- never raise anything but :class:`MechanismError` (the loader) or exit (the command);
- exit with 0 or 2 (degenerate machines are refused with 2 too); on 2 print nothing
  on stdout and exactly one line on stderr,
  ``error: <field>: <problem>``, naming a field (or the file); print no Python warning;
- on 0 with ``--json``, print valid JSON with finite numbers only;
- load only mechanisms with finite values and unit axes.

The inputs the fuzz found refused badly are kept, exactly, as regressions
(``REGRESSIONS``, with what went wrong before the fixes of issue 6).
"""

from __future__ import annotations

import copy
import datetime
import json
import math
import random
import re
import tomllib
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast.cli.main import main
from ppsfda_fast.engine.cga_path import METHODS
from ppsfda_fast.model.frames import limb_frames
from ppsfda_fast.model.mechanism import BUILTIN_EXAMPLES, Mechanism, MechanismError, load_mechanism, mechanism_from_dict

SEED = 20190606
CLI_CASES = 2000
LOADER_CASES = 2000
EXAMPLES = {
    name: resources.files("ppsfda_fast").joinpath("examples", f"{name}.toml").read_text() for name in BUILTIN_EXAMPLES
}
NUMERIC_KEYS = ("A", "Z", "X", "gamma", "d", "l", "t")
#: what an error line may name: a field of the file (with indices) or an option
FIELD = re.compile(r"(?:--[a-z-]+|name|angle_unit|actuated|method|A|Z|X|gamma|d|l|t|inputs)(?:\[\d+\])*")
#: an option named inside a message (click's wording: "Option '--l' requires 3 arguments")
QUOTED_OPTION = re.compile(r"'--[a-z-]+'")
UNKNOWN_KEYS = ("colour", "D", "gamma2", "inputs", "", " ", "a b", "é", "x" * 300, "a\nb", "tab\tkey")
WEIRD_VALUES: tuple[Any, ...] = (
    "",
    "10",
    "abc",
    True,
    False,
    0,
    -1,
    1.5,
    [],
    [[]],
    [1, 2],
    [1, 2, 3, 4],
    [[1, 2, 3]] * 2,
    [[1, 2]] * 3,
    [[1, 2, 3, 4]] * 3,
    [["a", 1, 2]] * 3,
    [[[1, 2, 3]]] * 3,
    [True, 1, 2],
    [1, "2", 3],
    {"x": 1},
    {},
    datetime.date(2019, 3, 25),
    datetime.time(12, 0),
    [datetime.date(2019, 3, 25)] * 3,
)
SPECIAL_NUMBERS: tuple[Any, ...] = (
    math.nan,
    math.inf,
    -math.inf,
    0,
    0.0,
    -0.0,
    -1,
    -1e-9,
    1e308,
    1.7976931348623157e308,
    1e300,
    1e200,
    1e154,
    1e100,
    1e30,
    1e-300,
    5e-324,
    1e-12,
    2**63 - 1,
    -(2**63),
    10**400,
    -(10**400),
    True,
    "1",
)
SCALES = (0.0, -1.0, 1e-300, 1e-12, 1e12, 1e200, 1e300)
CLI_VALUES = (
    "0",
    "-0",
    "1",
    "2.5",
    "-3",
    "10",
    "1e3",
    "1e-3",
    "nan",
    "inf",
    "-inf",
    "1e309",
    "1e-320",
    "1e300",
    "abc",
    "",
    "1_0",
    " 5",
    "0x10",
    "1,5",
)


@dataclass(frozen=True)
class Case:
    """One input: the file's bytes and the arguments after ``solve FILE``."""

    content: bytes
    args: tuple[str, ...]
    mutations: tuple[str, ...]


# --- building files -----------------------------------------------------------------------


def toml_value(value: Any) -> str:
    """``value`` as TOML (floats with their special values, inline tables, dates)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # JSON's escapes are TOML's
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"no TOML for {value!r}")


def toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def toml_text(data: dict[str, Any]) -> str:
    return "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in data.items())


# --- mutations of the parsed file -----------------------------------------------------------


def _numeric_key(rng: random.Random, data: dict[str, Any]) -> str | None:
    keys = [k for k in NUMERIC_KEYS if isinstance(data.get(k), list)]
    return rng.choice(keys) if keys else None


def _delete_key(rng: random.Random, data: dict[str, Any]) -> str:
    key = rng.choice(sorted(data))
    del data[key]
    return f"delete {key}"


def _unknown_key(rng: random.Random, data: dict[str, Any]) -> str:
    key = rng.choice(UNKNOWN_KEYS)
    data[key] = rng.choice([1, "x", [1, 2, 3]])
    return f"unknown key {key!r}"


def _wrong_type(rng: random.Random, data: dict[str, Any]) -> str:
    key = rng.choice(sorted(set(data) | {"name", "angle_unit", "actuated", "X", "l", "t"}))
    data[key] = copy.deepcopy(rng.choice(WEIRD_VALUES))
    return f"{key} = {data[key]!r}"


def _element(rng: random.Random, data: dict[str, Any]) -> str:
    key = _numeric_key(rng, data)
    if key is None:
        return "no numeric key"
    target, path = data[key], [key]
    while isinstance(target, list) and target and isinstance(target[0], list) and rng.random() < 0.9:
        index = rng.randrange(len(target))
        target, path = target[index], [*path, str(index)]
    if not isinstance(target, list) or not target:
        return "no element"
    index = rng.randrange(len(target))
    target[index] = rng.choice(SPECIAL_NUMBERS)
    return f"{'/'.join(path)}[{index}] = {target[index]!r}"


def _scaled(value: Any, factor: float) -> Any:
    if isinstance(value, list):
        return [_scaled(v, factor) for v in value]
    return value * factor if isinstance(value, int | float) and not isinstance(value, bool) else value


def _scale_key(rng: random.Random, data: dict[str, Any]) -> str:
    key = _numeric_key(rng, data)
    if key is None:
        return "no numeric key"
    factor = rng.choice(SCALES)
    data[key] = _scaled(data[key], factor)
    return f"{key} *= {factor:g}"


def _angle_unit(rng: random.Random, data: dict[str, Any]) -> str:
    unit = rng.choice(["deg", "rad", "rad", "grad", "DEG", "", 1, True, ["deg"]])
    data["angle_unit"] = unit
    if unit == "rad" and isinstance(data.get("gamma"), list) and rng.random() < 0.5:
        data["gamma"] = _scaled(data["gamma"], math.pi / 180)
    return f"angle_unit = {unit!r}"


def _actuated(rng: random.Random, data: dict[str, Any]) -> str:
    value = rng.choice(["t", "t", "t", "l", "x", "", 1, True])
    data["actuated"] = value
    if value == "t":
        inputs = data.pop("l", None)
        choice = rng.choice(["move", "drop", "keep", "new"])
        if choice == "move" and inputs is not None:
            data["t"] = inputs
        elif choice == "keep" and inputs is not None:
            data["l"] = inputs
        elif choice == "new":
            data["t"] = [rng.uniform(-10, 10) for _ in range(3)]
        return f"actuated = 't' ({choice} inputs)"
    return f"actuated = {value!r}"


def _frames(rng: random.Random, data: dict[str, Any]) -> str:
    try:
        with np.errstate(all="ignore"):
            Z = np.array(data["Z"], dtype=float)
            Z = Z / np.linalg.norm(Z, axis=1)[:, None]
            X = limb_frames(Z)[:, 0]
    except (KeyError, TypeError, ValueError):
        X = np.eye(3)
        Z = np.roll(np.eye(3), 1, axis=1)
    kind = rng.choice(
        [
            "perpendicular",
            "not perpendicular",
            "nearly perpendicular",
            "zero",
            "tiny",
            "huge",
            "parallel to Z",
            "not unit",
        ]
    )
    row = rng.randrange(3)
    if kind == "not perpendicular":
        X[row] = X[row] + 0.5 * Z[row]
    elif kind == "nearly perpendicular":
        X[row] = X[row] + 1e-8 * Z[row]
    elif kind == "zero":
        X[row] = 0.0
    elif kind == "tiny":
        X[row] = 1e-13 * X[row]
    elif kind == "huge":
        X[row] = 1e200 * X[row]
    elif kind == "parallel to Z":
        X[row] = Z[row]
    elif kind == "not unit":
        X[row] = 7.0 * X[row]
    data["X"] = X.tolist()
    return f"X {kind} (row {row})"


def _axes(rng: random.Random, data: dict[str, Any]) -> str:
    Z = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    if (
        isinstance(data.get("Z"), list)
        and len(data["Z"]) == 3
        and all(isinstance(r, list) and len(r) == 3 for r in data["Z"])
    ):
        Z = copy.deepcopy(data["Z"])
    kind = rng.choice(["zero", "tiny", "small", "huge", "parallel", "coplanar", "antiparallel"])
    row = rng.randrange(3)
    if kind == "zero":
        Z[row] = [0, 0, 0]
    elif kind in ("tiny", "small", "huge"):
        factor = {"tiny": 1e-13, "small": 1e-11, "huge": 1e200}[kind]
        Z[row] = _scaled(Z[row], factor)
    elif kind == "parallel":
        Z = [copy.deepcopy(Z[0]) for _ in range(3)]
    elif kind == "coplanar":
        Z[2] = [a + b for a, b in zip(Z[0], Z[1])] if all(isinstance(v, int | float) for v in Z[0] + Z[1]) else Z[2]
    else:
        Z[row] = _scaled(Z[(row + 1) % 3], -1.0)
    data["Z"] = Z
    return f"Z {kind} (row {row})"


def _name(rng: random.Random, data: dict[str, Any]) -> str:
    data["name"] = rng.choice([1, "", "a\nb", "x" * 1000, "ü", True, [], "tab\there"])
    return f"name = {data['name']!r}"


def _sides(rng: random.Random, data: dict[str, Any]) -> str:
    data["d"] = rng.choice([[1, 1, 100], [1e-6, 1e-6, 1e-6], [1e6, 1e6, 1e6], [10, 10, 20]])
    return f"d = {data['d']}"


MUTATIONS: tuple[Callable[[random.Random, dict[str, Any]], str], ...] = (
    _delete_key,
    _unknown_key,
    _wrong_type,
    _element,
    _element,
    _element,
    _scale_key,
    _angle_unit,
    _actuated,
    _frames,
    _axes,
    _name,
    _sides,
)


def mutated_dict(rng: random.Random) -> tuple[dict[str, Any], list[str]]:
    """A built-in example's data with up to three random mutations (mostly one)."""
    example = rng.choice(sorted(EXAMPLES))
    data = tomllib.loads(EXAMPLES[example])
    done = [example]
    for _ in range(rng.choice([0, 1, 1, 1, 1, 2, 3])):
        done.append(rng.choice(MUTATIONS)(rng, data))
    return data, done


# --- mutations of the bytes -----------------------------------------------------------------


def mutated_bytes(rng: random.Random, text: str) -> tuple[bytes, str]:
    """``text`` as UTF-8, broken in one random way."""
    raw = text.encode()
    at = rng.randrange(len(raw) + 1)
    kind = rng.choice(
        [
            "truncate",
            "not UTF-8",
            "random bytes",
            "empty",
            "BOM",
            "duplicate line",
            "NUL",
            "CRLF",
            "replace a character",
        ]
    )
    if kind == "truncate":
        return raw[:at], kind
    if kind == "not UTF-8":
        return raw[:at] + rng.choice([b"\xff", b"\xc3\x28", b"\x80", b"\xed\xa0\x80"]) + raw[at:], kind
    if kind == "random bytes":
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200))), kind
    if kind == "empty":
        return b"", kind
    if kind == "BOM":
        return b"\xef\xbb\xbf" + raw, kind
    if kind == "duplicate line":
        lines = raw.splitlines(keepends=True)
        line = rng.choice(lines) if lines else b""
        return raw + line, kind
    if kind == "NUL":
        return raw[:at] + b"\x00" + raw[at:], kind
    if kind == "CRLF":
        return raw.replace(b"\n", b"\r\n"), kind
    return raw[:at] + rng.choice(list(b'[]=,."\n#0123456789 e')).to_bytes(1, "big") + raw[at + 1 :], kind


def random_args(rng: random.Random, data: dict[str, Any]) -> tuple[str, ...]:
    """``--json`` (mostly), sometimes inputs, ``--certify`` or ``--method``."""
    args: list[str] = ["--json"] if rng.random() < 0.8 else []
    if rng.random() < 0.5:
        actuated = data.get("actuated", "l") if rng.random() < 0.7 else rng.choice("lt")
        flag = f"--{actuated}" if actuated in ("l", "t") else "--l"
        pool = CLI_VALUES if rng.random() < 0.3 else [f"{rng.uniform(-20, 20):.6g}"]
        args += [flag, *(rng.choice(pool) for _ in range(3))]
    if rng.random() < 0.1:
        args.append("--certify")
    if rng.random() < 0.15:
        args += ["--method", rng.choice([*METHODS, *METHODS, "bogus"])]
    if rng.random() < 0.03:
        args += ["--l", "1", "2"]  # too few values
    return tuple(args)


def random_cases(count: int, seed: int) -> list[Case]:
    """``count`` seeded cases: mutated files (a quarter broken at the byte level) and arguments."""
    rng = random.Random(seed)
    cases = []
    for _ in range(count):
        data, done = mutated_dict(rng)
        content = toml_text(data).encode()
        if rng.random() < 0.25:
            content, kind = mutated_bytes(rng, content.decode())
            done.append(kind)
        cases.append(Case(content=content, args=random_args(rng, data), mutations=tuple(done)))
    return cases


# --- checks ---------------------------------------------------------------------------------


def _names_a_field(message: str, path: Path) -> bool:
    """Whether ``message`` reads ``<field>: <problem>`` with a field of the file, an option,
    an unknown key, or the file itself; or names an option in quotes."""
    field, sep, problem = message.partition(": ")
    if QUOTED_OPTION.search(message):
        return True
    if not sep or not problem:
        return False
    if field in (path.stem, str(path)) or "unknown key" in problem:
        return True
    fields = re.sub(r"\s*\(.*\)$", "", field).split(", ")  # e.g. "A, Z, X (too large?)"
    return all(FIELD.fullmatch(f) for f in fields)


def _finite_json(text: str) -> Any:
    def refuse(constant: str) -> None:
        raise ValueError(f"{constant} in the JSON")

    return json.loads(text, parse_constant=refuse)


def _numbers(value: Any) -> list[float]:
    if isinstance(value, list):
        return [x for v in value for x in _numbers(v)]
    if isinstance(value, dict):
        return [x for v in value.values() for x in _numbers(v)]
    return [value] if isinstance(value, int | float) and not isinstance(value, bool) else []


def run_case(case: Case, path: Path) -> list[str]:
    """Run ``ppsfda solve`` on the case (the file written to ``path``); the problems found."""
    path.write_bytes(case.content)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = CliRunner().invoke(main, ["solve", str(path), *case.args])
    problems = [f"warning on stderr: {w.category.__name__}: {w.message} ({Path(w.filename).name})" for w in caught]
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        trace = "".join(traceback.format_exception(result.exception)).strip()
        return [*problems, f"traceback: {trace}"]
    if result.exit_code not in (0, 2):
        problems.append(f"exit code {result.exit_code}")
    if result.exit_code == 2:
        lines = result.stderr.split("\n")[:-1] if result.stderr.endswith("\n") else result.stderr.split("\n")
        if result.stdout:
            problems.append(f"stdout on error: {result.stdout!r}")
        if len(lines) != 1 or "\r" in result.stderr:
            problems.append(f"not one line on stderr: {result.stderr!r}")
        elif not lines[0].startswith("error: "):
            problems.append(f"no 'error: ' prefix: {lines[0]!r}")
        elif not _names_a_field(lines[0][len("error: ") :], path):
            problems.append(f"names no field: {lines[0]!r}")
    if result.exit_code == 0 and "--json" in case.args:
        try:
            out = _finite_json(result.stdout)
            if not all(math.isfinite(x) for x in _numbers(out)):
                problems.append("a number in the JSON is not finite")
        except ValueError as exc:
            problems.append(f"invalid JSON: {exc}: {result.stdout[:200]!r}")
    return problems


def load_problems(load: Callable[[], Mechanism]) -> list[str]:
    """Problems of a loader call: an exception other than MechanismError, a message
    that is not one line naming a field, a warning, or a mechanism that is not usable."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            mech = load()
        except MechanismError as exc:
            message = str(exc)
            ok = "\n" not in message and "\r" not in message and _names_a_field(message, Path("fuzz"))
            problems = [] if ok else [f"bad message: {message!r}"]
        except Exception as exc:  # noqa: BLE001 - the point of the test
            problems = [f"traceback: {''.join(traceback.format_exception(exc)).strip()}"]
        else:
            problems = mechanism_problems(mech)
    return [f"warning: {w.category.__name__}: {w.message} ({Path(w.filename).name})" for w in caught] + problems


def mechanism_problems(mech: Mechanism) -> list[str]:
    """A loaded mechanism must have finite arrays and unit axes."""
    arrays = {"A": mech.A, "Z": mech.Z, "gamma": mech.gamma, "d": mech.d, "frames": mech.frames}
    problems = [
        f"{name} is not finite: {value.tolist()}" for name, value in arrays.items() if not np.isfinite(value).all()
    ]
    norms = np.linalg.norm(mech.Z, axis=1)
    if not np.allclose(norms, 1.0):
        problems.append(f"Z rows are not unit after loading: norms {norms.tolist()}")
    return problems


# --- regressions ----------------------------------------------------------------------------


def _file(example: str, old: str, new: str) -> bytes:
    assert old in EXAMPLES[example]
    return EXAMPLES[example].replace(old, new).encode()


#: inputs the fuzz found refused badly (before the fixes of issue 6), exactly
REGRESSIONS = {
    "integer beyond a float": (
        "OverflowError traceback in mechanism._number (float(value)), exit code 1",
        Case(_file("example1", "d = [10, 10, 10]", "d = [1" + "0" * 400 + ", 10, 10]"), ("--json",), ()),
    ),
    "angle_unit not hashable": (
        "TypeError traceback (unhashable type: 'list') in mechanism_from_dict, exit code 1",
        Case(_file("example1", 'angle_unit = "deg"', 'angle_unit = ["deg"]'), ("--json",), ()),
    ),
    "unknown key with a newline": (
        "the key printed raw: a two-line error",
        Case(EXAMPLES["example1"].encode() + b'"a\\nb" = 1\n', ("--json",), ()),
    ),
    "name with a newline": (
        "the name printed raw in '--t: the actuated joints of <name> are l': a two-line error",
        Case(_file("example1", 'name = "example1"', 'name = "a\\nb"'), ("--t", "1", "2", "3"), ()),
    ),
    "value click refuses": (
        "click's usage message on stderr ('Usage: ...', 'Error: Invalid value for ...'): four lines",
        Case(EXAMPLES["example1"].encode(), ("--l", "x", "1", "2"), ()),
    ),
    "too few values": (
        "click's 'Error: Option '--l' requires 3 arguments.', without the 'error: ' prefix",
        Case(EXAMPLES["example1"].encode(), ("--l", "1", "2"), ()),
    ),
    "unknown method": (
        "click's usage message for --method bogus",
        Case(EXAMPLES["example1"].encode(), ("--method", "bogus"), ()),
    ),
    "huge axis": (
        "Z[0] = [1e200, 1e200, 0.5] overflowed in the norm: the axis became zero (a RuntimeWarning) "
        "and the machine was solved without it, exit code 0",
        Case(_file("example1", "Z = [[0.663414, 0.55667, 0.5]", "Z = [[1e200, 1e200, 0.5]"), ("--json",), ()),
    ),
    "huge sides": (
        "d = 1e300 overflowed in the generated octic: NumPy RuntimeWarnings on stderr before the error line",
        Case(_file("example1", "d = [10, 10, 10]", "d = [1e300, 1e300, 1e300]"), ("--json", "--certify"), ()),
    ),
}


def _example(example: str, **changes: Any) -> dict[str, Any]:
    return {**tomllib.loads(EXAMPLES[example]), **changes}


#: data the fuzz found refused badly by the loader (before the fixes of issue 6), exactly
LOADER_REGRESSIONS = {
    "key with a newline": ("a two-line MechanismError", _example("example1", **{"a\nb": 1})),
    "angle_unit not hashable": ("TypeError (unhashable type: 'list')", _example("example1", angle_unit=["deg"])),
    "integer beyond a float": ("OverflowError", _example("example1", d=[10**400, 10, 10])),
    "huge axis": (
        "the axis normalised to zero (a RuntimeWarning)",
        _example("example1", Z=[[1e200, 1e200, 0.5], [0, 1, 0], [0, 0, 1]]),
    ),
}


def report(case: Case, problems: list[str]) -> str:
    return (
        f"mutations: {case.mutations}\nfile: {case.content!r}\ncommand: ppsfda solve FILE {' '.join(case.args)}\n"
        + "\n".join(problems)
    )


# --- tests ----------------------------------------------------------------------------------


def test_cli_fuzz(tmp_path: Path) -> None:
    """Random and mutated files and values through ``ppsfda solve``."""
    failures = []
    for k, case in enumerate(random_cases(CLI_CASES, SEED)):
        problems = run_case(case, tmp_path / f"case{k}.toml")
        if problems:
            failures.append(report(case, problems))
    assert not failures, f"{len(failures)} case(s) failed; the first:\n\n" + "\n\n".join(failures[:5])


def test_loader_fuzz(tmp_path: Path) -> None:
    """The same mutations through ``mechanism_from_dict`` (with values TOML cannot write:
    None, tuples) and ``load_mechanism`` on the files."""
    rng = random.Random(SEED + 1)
    failures = []
    for _ in range(LOADER_CASES):
        data, done = mutated_dict(rng)
        if rng.random() < 0.2:
            data[rng.choice(sorted(data) or ["d"])] = rng.choice([None, (1, 2, 3), ((0, 0, 1),) * 3])
            done.append("python value")
        problems = load_problems(partial(mechanism_from_dict, data, "fuzz"))
        if all(
            isinstance(v, str | int | float | bool | list | dict | datetime.date | datetime.time) for v in data.values()
        ):
            path = tmp_path / "fuzz.toml"
            path.write_text(toml_text(data), encoding="utf-8")
            problems += load_problems(partial(load_mechanism, path))
        if problems:
            failures.append(f"mutations: {done}\ndata: {data!r}\n" + "\n".join(problems))
    assert not failures, f"{len(failures)} case(s) failed; the first:\n\n" + "\n\n".join(failures[:5])


@pytest.mark.parametrize("name", REGRESSIONS)
def test_regression(name: str, tmp_path: Path) -> None:
    """Each input the fuzz found refused badly: now one line naming the field, or a good answer."""
    before, case = REGRESSIONS[name]
    problems = run_case(case, tmp_path / "m.toml")
    assert not problems, f"before the fix: {before}\n" + report(case, problems)


@pytest.mark.parametrize("name", LOADER_REGRESSIONS)
def test_loader_regression(name: str) -> None:
    """Each dict the fuzz found refused badly by the loader: now a one-line MechanismError
    naming the field, or a usable mechanism."""
    before, data = LOADER_REGRESSIONS[name]
    problems = load_problems(partial(mechanism_from_dict, data, "fuzz"))
    assert not problems, f"before the fix: {before}\n" + "\n".join(problems)
