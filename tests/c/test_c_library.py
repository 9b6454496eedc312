"""The C99 solver library ``src/libppsfda`` on its own, without Python or the Makefile.

- it compiles with ``gcc -std=c99 -Wall -Wextra -Werror -pedantic`` without the
  Python headers into a static library, and includes no Python.h;
- the controller example (``examples/c/controller.c``) builds against the header and
  that library alone, runs, and tracks the pose the Python solver finds;
- ``ppsfda_solve_rows`` through ctypes (a shared build with setup.py's flags) gives
  sane, ordered results on Example 1 rows, agrees with ``ppsfda_solve_row``, and is
  byte for byte the extension ``ppsfda_fast.engine._fastmodes`` when it is built;
- the extension refuses every malformed buffer with a ValueError naming it.
"""

from __future__ import annotations

import ctypes
import importlib
import importlib.util
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.helpers.c_harness import EXTENSION_FLAGS

ROOT = Path(__file__).resolve().parents[2]
LIBRARY = ROOT / "src" / "libppsfda"
CONTROLLER = ROOT / "examples" / "c" / "controller.c"
GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc is not installed")

INCLUDES = ["-I", str(ROOT / "generated"), "-I", str(LIBRARY)]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
RESIDUAL_LIMIT = 1e-9


def _contracts():
    """generated/contracts.py, read from its file (it imports nothing)."""
    spec = importlib.util.spec_from_file_location("_ppsfda_contracts", ROOT / "generated" / "contracts.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


C = _contracts()
DEG = C.DEGREE

# Example 1 (src/ppsfda_fast/examples/example1.toml), l actuated: P_i = A_i + l_i w_i, u_i = z_i;
# w and z as in examples/c/controller.c (Mechanism.axes(), printed with %.17g)
A = np.array([[2, 2, 1], [11, 7, 1], [2, 12, 2]], dtype=float)
W = np.array(
    [
        [0.65310080024337247, -0.10468722541930819, -0.74999995303698064],
        [0.3123242681566375, -0.41841218618752524, -0.85286856781698595],
        [0.56759428169726833, -0.33961270915101871, 0.74999995944511089],
    ]
)
Z = np.array(
    [
        [0.66341412462368177, 0.55667010457160226, 0.50000009392602651],
        [0.92541669518213476, 0.33682388905545002, 0.17364794280306861],
        [0.15038002439457437, -0.8528691383520165, -0.50000008110976979],
    ]
)
D = np.array([10.0, 10.0, 10.0])


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60, **kw)
    assert done.returncode == 0, f"{' '.join(cmd)}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def build(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("libppsfda")


@pytest.fixture(scope="module")
def static_library(build) -> Path:
    """build/libppsfda.a: the library alone, strict C99, no Python include path."""
    if shutil.which("ar") is None:
        pytest.skip("ar is not installed")
    objects = []
    for unit in ("ppsfda", "track"):  # the baseline solver and the certified step
        objects.append(build / f"{unit}.o")
        _run([GCC, *STRICT, "-O2", *INCLUDES, "-c", str(LIBRARY / f"{unit}.c"), "-o", str(objects[-1])])
    lib = build / "libppsfda.a"
    _run(["ar", "rcs", str(lib), *map(str, objects)])
    return lib


@pytest.fixture(scope="module")
def controller_output(build, static_library) -> str:
    exe = build / "controller"
    _run([GCC, *STRICT, "-O2", *INCLUDES, str(CONTROLLER), str(static_library), "-lm", "-o", str(exe)])
    return _run([str(exe)]).stdout


@pytest.fixture(scope="module")
def shared_library(build) -> ctypes.CDLL:
    so = build / "libppsfda.so"
    _run(
        [GCC, *STRICT, *EXTENSION_FLAGS, "-shared", "-fPIC", *INCLUDES, str(LIBRARY / "ppsfda.c"), "-o", str(so), "-lm"]
    )
    lib = ctypes.CDLL(str(so))
    ptr = np.ctypeslib.ndpointer
    lib.ppsfda_solve_rows.restype = None
    lib.ppsfda_solve_rows.argtypes = [
        ctypes.c_size_t,
        ptr(np.float64, flags="C"),
        ptr(np.float64, flags="C"),
        ptr(np.float64, flags="C"),
        ctypes.c_int,
        ptr(np.complex128, flags="C"),
        ptr(np.int8, flags="C"),
        ptr(np.float64, flags="C"),
        ptr(np.float64, flags="C"),
        ptr(np.float64, flags="C"),
        ptr(np.intc, flags="C"),
        ptr(np.int8, flags="C"),
    ]
    lib.ppsfda_solve_row.restype = ctypes.c_int
    lib.ppsfda_solve_row.argtypes = [
        ptr(np.float64, flags="C"),
        ptr(np.float64, flags="C"),
        ptr(np.float64, flags="C"),
        ctypes.c_int,
        ctypes.POINTER(RowResult),
    ]
    return lib


class RowResult(ctypes.Structure):
    """ppsfda_row_result of ppsfda.h"""

    _fields_ = [
        ("roots", ctypes.c_double * 2 * DEG),
        ("real", ctypes.c_byte * DEG),
        ("travels", ctypes.c_double * 3 * DEG),
        ("residual", ctypes.c_double * DEG),
        ("residual_raw", ctypes.c_double * DEG),
        ("path", ctypes.c_int),
        ("status", ctypes.c_int),
    ]


def example1_rows() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Example 1 at l = (5, 5, 5) and at 40 random inputs, then a row with parallel axes
    and one with a NaN: every status but ROW_EXACT."""
    l = np.vstack([[5.0, 5.0, 5.0], np.random.default_rng(3).uniform(2, 9, (40, 3))])
    P = A + l[:, :, None] * W
    u = np.broadcast_to(Z, P.shape).copy()
    d = np.broadcast_to(D, (len(P), 3)).copy()
    P, u, d = np.concatenate([P, P[:2]]), np.concatenate([u, u[:2]]), np.concatenate([d, d[:2]])
    u[-2] = Z[0]
    P[-1, 1, 2] = np.nan
    return P, u, d


def outputs(n: int) -> dict[str, np.ndarray]:
    return dict(
        roots=np.empty((n, DEG), complex),
        real=np.empty((n, DEG), np.int8),
        travels=np.empty((n, DEG, 3)),
        residual=np.empty((n, DEG)),
        residual_raw=np.empty((n, DEG)),
        status=np.empty(n, np.intc),
        path=np.empty(n, np.int8),
    )


def python_modes(l: np.ndarray) -> np.ndarray | None:
    """The real modes' travels (k, 3) of the Python solver at Example 1's inputs l, or
    None when the package cannot be used (it may be mid-restructure)."""
    try:
        from ppsfda_fast import load_mechanism, solve

        mech = load_mechanism("example1")
        return np.array([pose.t for pose in solve(mech, l).poses])
    except Exception:  # noqa: BLE001 - any failure of the package: fall back, then skip
        pass
    try:  # the NumPy engine directly
        from ppsfda_fast import load_mechanism
        from ppsfda_fast.engine.modes import find_modes

        P, u = load_mechanism("example1").lines(l)
        modes = find_modes(P[None], u[None], D[None])
        return modes.travels[0, modes.real[0]]
    except Exception:  # noqa: BLE001
        return None


def extension():
    """ppsfda_fast.engine._fastmodes, through the package or, when the package does not
    import, from its file; None when it is not built."""
    try:
        return importlib.import_module("ppsfda_fast.engine._fastmodes")
    except Exception:  # noqa: BLE001
        pass
    for path in sorted((ROOT / "src" / "ppsfda_fast" / "engine").glob("_fastmodes*.so")) + sorted(
        (ROOT / "src" / "ppsfda_fast" / "engine").glob("_fastmodes*.pyd")
    ):
        try:
            spec = importlib.util.spec_from_file_location("_fastmodes", path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
        except Exception:  # noqa: BLE001 - a stale build for another interpreter
            continue
    return None


# --- (a), (b): the library alone ----------------------------------------------------------------


def test_library_builds_strictly_without_python(static_library):
    assert static_library.stat().st_size > 0
    include = re.compile(r'^\s*#\s*include\s*[<"]Python\.h[>"]', re.M)
    for name in ("ppsfda.c", "ppsfda.h", "track.c", "axes.h"):
        text = (LIBRARY / name).read_text()
        assert not include.search(text), f"{name} includes Python.h"
        assert "PyObject" not in text and "Py_" not in text, name
    if shutil.which("nm"):
        undefined = _run(["nm", "-u", str(static_library)]).stdout.split()
        assert not [s for s in undefined if s.lstrip("_").startswith("Py")], undefined


# --- (c): the controller example ----------------------------------------------------------------

TICK = re.compile(r"^tick +(\d+) l (\S+) (\S+) (\S+) status (\d+) substeps (\d+) t (\S+) (\S+) (\S+) radius (\S+)$")


def _ticks(output: str) -> list[tuple]:
    return [TICK.match(line).groups() for line in output.splitlines() if TICK.match(line)]


def test_controller_runs_and_every_tick_is_continued(controller_output):
    ticks = _ticks(controller_output)
    assert len(ticks) == 11, controller_output  # ticks 0, 100, ..., 900 and the last, 999
    for tick in ticks:
        assert int(tick[4]) == C.TRACK_CONTINUED
        assert int(tick[5]) >= (1 if int(tick[0]) else 0)  # tick 0 is the start: no step
        assert 0 < float(tick[9]) < 1e-9  # a proved enclosure, small
    summary = re.search(
        r"^summary ticks (\d+) held (\d+) faults (\d+) max_substeps (\d+) max_residual (\S+) max_radius (\S+) "
        r"us_per_tick (\S+)$",
        controller_output,
        re.M,
    )
    assert summary, controller_output
    n, held, faults, substeps, worst, radius, _ = summary.groups()
    assert (int(n), int(held), int(faults)) == (1000, 0, 0)
    assert int(substeps) >= 1 and float(worst) < RESIDUAL_LIMIT and float(radius) < 1e-9


def test_controller_tracks_the_mode_of_the_python_track(controller_output):
    """At the first tick it takes the first real mode (smallest t2); at every printed tick
    its pose is one of the Python solver's real modes, and the one the Python certified
    step reaches along the same ticks (engine/track_step.py)."""
    ticks = _ticks(controller_output)
    for tick in (ticks[0], ticks[len(ticks) // 2], ticks[-1]):
        l = np.array([float(x) for x in tick[1:4]])
        t = np.array([float(x) for x in tick[6:9]])
        modes = python_modes(l)
        if modes is None:
            pytest.skip("the Python package ppsfda_fast cannot be imported or solve right now")
        assert len(modes) == 4
        gap = np.abs(modes - t).max(axis=1)
        assert gap.min() <= 1e-9 * max(1.0, np.abs(t).max()), (tick, modes)
        if tick is ticks[0]:
            assert np.argmin(gap) == np.argmin(modes[:, 1])
    python = python_track([float(x) for x in ticks[0][6:9]], 500)
    if python is None:
        pytest.skip("the Python package ppsfda_fast cannot be imported right now")
    half = ticks[len(ticks) // 2]
    assert int(half[0]) == 500
    assert [float(x) for x in half[6:9]] == python  # the same bits (printed with %.17g)


def python_track(t: list[float], ticks: int) -> list[float] | None:
    """The travels after ``ticks`` certified Python ticks (tubes and all) along the controller's
    trajectory (its inputs_at, TICKS = 1000) from its start ``t``; None when the package
    cannot be used."""
    try:
        from ppsfda_fast.engine import track_step as ts
    except Exception:  # noqa: BLE001 - the package may be mid-restructure
        return None
    two_pi = 6.283185307179586
    path = np.array(  # math's sin and cos: the C library's (NumPy's may differ by an ulp)
        [
            [5 + 1.5 * math.sin(two_pi * s), 5 + 1.0 * math.sin(2 * two_pi * s), 5 + 0.8 * (1 - math.cos(two_pi * s))]
            for s in (tick / 1000 for tick in range(ticks + 1))
        ]
    )
    P = A + path[:, :, None] * W  # the controller's lines (Mechanism.lines' operations)
    r = ts.enclose(P[0], Z, D, t)
    x, state = path.tolist(), ts.Ticks()
    for k in range(1, ticks + 1):
        got = ts.tick(x[k - 1], x[k], P[k - 1], P[k], Z, D, t, r, state, lambda xb: A + np.array(xb)[:, None] * W)
        assert got.continued, k
        t, r = got.t, got.radius
    return t


# --- (d): ppsfda_solve_rows through ctypes ------------------------------------------------------


def _solve_ctypes(lib, P, u, d, cga=0) -> dict[str, np.ndarray]:
    out = outputs(len(P))
    lib.ppsfda_solve_rows(len(P), P, u, d, cga, *out.values())
    return out


def test_solve_rows_through_ctypes(shared_library):
    P, u, d = example1_rows()
    out = _solve_ctypes(shared_library, P, u, d)
    status = out["status"]
    assert status[:-2].tolist() == [C.ROW_OK] * (len(P) - 2)
    assert status[-2:].tolist() == [C.ROW_PARALLEL, C.ROW_NOT_FINITE]
    ok = status == C.ROW_OK
    assert np.isfinite(out["roots"][ok]).all()
    assert out["real"][0].sum() == 4  # Example 1 at l = (5, 5, 5): 4 real modes
    real = out["real"].astype(bool)
    assert (out["residual"][real] < RESIDUAL_LIMIT).all()
    assert np.isnan(out["travels"][~real]).all() and np.isnan(out["residual"][~real]).all()
    for k in np.flatnonzero(ok):  # real modes first by t2, then complex roots by (re, im)
        r, flags = out["roots"][k], real[k]
        assert not np.any(np.diff(flags.astype(int)) > 0)
        assert np.all(np.diff(r[flags].real) >= 0)
        assert np.array_equal(r[flags].real, out["travels"][k, flags, 1]) and not r[flags].imag.any()
        pairs = list(zip(r[~flags].real, r[~flags].imag))
        assert pairs == sorted(pairs)
    assert np.isnan(out["roots"][~ok]).all() and not out["real"][~ok].any() and not out["path"][~ok].any()
    # one row at a time: ppsfda_solve_row fills the same numbers
    for k in (0, 1, len(P) - 2):
        row = RowResult()
        assert shared_library.ppsfda_solve_row(P[k], u[k], d[k], 0, ctypes.byref(row)) == status[k]
        assert row.status == status[k] and row.path == out["path"][k]
        assert bytes(row.roots) == out["roots"][k].tobytes()
        assert bytes(row.travels) == out["travels"][k].tobytes()
        assert bytes(row.residual) == out["residual"][k].tobytes()
        assert bytes(row.residual_raw) == out["residual_raw"][k].tobytes()
        assert bytes(row.real) == out["real"][k].tobytes()


def test_solve_rows_is_the_extension_byte_for_byte(shared_library):
    module = extension()
    if module is None:
        pytest.skip("the extension ppsfda_fast.engine._fastmodes is not built")
    P, u, d = example1_rows()
    for cga in (0, 1):  # (the CGA octic is meant for the paper base; any row must still agree)
        ours = _solve_ctypes(shared_library, P, u, d, cga)
        theirs = outputs(len(P))
        module.solve_rows(P, u, d, bool(cga), *theirs.values())
        for name in ours:
            assert ours[name].tobytes() == theirs[name].tobytes(), (cga, name)


# --- the binding's checks -----------------------------------------------------------------------


def _arguments(n: int) -> list:
    P, u, d = example1_rows()
    return [P[:n].copy(), u[:n].copy(), d[:n].copy(), False, *outputs(n).values()]


@pytest.mark.parametrize(
    "index, value, message",
    [
        (6, np.empty((5, 8)), "travels: expected shape (5, 8, 3), got (5, 8)"),
        (0, np.empty((5, 3)), "P: expected shape (n, 3, 3), got (5, 3)"),
        (2, np.empty((4, 3)), "d: expected shape (5, 3), got (4, 3)"),
        (
            1,
            np.empty((5, 3, 3), np.float32),
            "u: expected float64 (format 'd', itemsize 8), got format 'f' (itemsize 4)",
        ),
        (4, np.empty((5, 8)), "roots: expected complex128 (format 'Zd', itemsize 16), got format 'd' (itemsize 8)"),
        (5, np.empty((5, 8), np.uint8), "real: expected int8 (format 'b', itemsize 1), got format 'B' (itemsize 1)"),
        (9, np.empty(5, np.int64), "status: expected intc (format 'i', itemsize 4), got format"),
        (10, np.empty((5, 1), np.int8), "path: expected shape (5,), got (5, 1)"),
        (7, np.empty((5, 16))[:, ::2], "residual: expected a writable C-contiguous float64 array"),
        (8, None, "residual_raw: expected a writable C-contiguous float64 array, got NoneType"),
    ],
)
def test_the_extension_checks_every_buffer(index, value, message):
    module = extension()
    if module is None:
        pytest.skip("the extension ppsfda_fast.engine._fastmodes is not built")
    args = _arguments(5)
    module.solve_rows(*args)  # well formed
    assert (args[9] == C.ROW_OK).all()
    args[index] = value
    with pytest.raises(ValueError) as err:
        module.solve_rows(*args)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_the_extension_refuses_read_only_outputs():
    module = extension()
    if module is None:
        pytest.skip("the extension ppsfda_fast.engine._fastmodes is not built")
    args = _arguments(3)
    args[4].flags.writeable = False
    with pytest.raises(ValueError, match=r"^roots: expected a writable C-contiguous complex128 array"):
        module.solve_rows(*args)
