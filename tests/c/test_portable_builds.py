"""The C library builds on compilers other than GCC with C99 complex, with the same bits.

The solver's complex arithmetic goes through one layer, ``src/libppsfda/cplx.h``: C99
``double complex`` by default, a struct of two doubles on MSVC or with
``-DPPSFDA_STRUCT_COMPLEX``.  Here the library (the dispatch and every instruction-set
variant) is built three ways, each into a shared library loaded by ctypes:

- gcc with setup.py's flags (the extension's build, C99 complex): the reference;
- gcc with the same flags and ``-DPPSFDA_STRUCT_COMPLEX`` (MSVC's layer, compiled here);
- clang, strict (``-std=c99 -pedantic -Werror -Wall -Wextra``, setup.py's flags that it
  accepts: no ``-fcx-limited-range`` before clang 18);

and each solves the same rows: random Example 1 rows and a smooth path through them
(``ppsfda_solve_inputs``, every field of the batch: the sweep's extrapolated path too), the
same rows as lines (``ppsfda_solve_rows``), and hard rows of the sweep's families (the
branch starts, undecided rows), on the universal octic and, on the paper base, the CGA one.  Every output is compared byte for byte
with the reference's, NaNs and signed zeros included.  ``make clib`` still builds with
``-Werror -pedantic``, and setup.py builds with MSVC where it is installed (its flags).
"""

from __future__ import annotations

import ctypes
import re
import runpy
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import setuptools
from setuptools import Distribution, Extension
from setuptools.command.build_ext import build_ext
from setuptools.errors import PlatformError

from tests.c.test_c_library import A, C, D, W, Z  # contracts; Example 1, l actuated: P_i = A_i + l_i w_i, u_i = z_i
from tests.helpers.c_harness import EXTENSION_FLAGS, Design

ROOT = Path(__file__).resolve().parents[2]
LIBRARY = ROOT / "src" / "libppsfda"
GCC = shutil.which("gcc")
CLANG = shutil.which("clang")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc is not installed")

#: the library's translation units (setup.py's sources but the binding)
UNITS = ["dispatch.c", "isa_baseline.c", "isa_avx2.c", "isa_avx512.c"]
STRICT = ["-std=c99", "-pedantic", "-Werror", "-Wall", "-Wextra"]
DEGREE = C.DEGREE

INPUTS = np.array([5.0, 5.0, 5.0])  # Example 1's l
RANDOM_ROWS = 300
PATH_ROWS = 100


#: ppsfda_batch's fields in order, with their dtype and the shape of a row
BATCH = [
    ("roots", np.float64, (DEGREE, 2)),
    ("real", np.int8, (DEGREE,)),
    ("n_real", np.intc, ()),
    ("t", np.float64, (DEGREE, 3)),
    ("l", np.float64, (DEGREE, 3)),
    ("B", np.float64, (DEGREE, 3, 3)),
    ("rotation", np.float64, (DEGREE, 3, 3)),
    ("position", np.float64, (DEGREE, 3)),
    ("residual", np.float64, (DEGREE,)),
    ("residual_raw", np.float64, (DEGREE,)),
    ("status", np.intc, ()),
    ("path", np.int8, ()),
]


class Batch(ctypes.Structure):
    """ppsfda_batch"""

    _fields_ = [(name, ctypes.c_void_p) for name, _, _ in BATCH]


def _ptr(a: np.ndarray) -> ctypes.c_void_p:
    return ctypes.c_void_p(a.ctypes.data)


def build(folder: Path, compiler: str, flags: list[str]) -> ctypes.CDLL:
    """The library compiled by ``compiler`` with ``flags`` into ``folder``/libppsfda.so, loaded."""
    folder.mkdir(parents=True, exist_ok=True)
    sources = [str(LIBRARY / unit) for unit in UNITS]
    include = ["-I", str(ROOT / "generated"), "-I", str(LIBRARY)]
    out = folder / "libppsfda.so"
    cmd = [compiler, *flags, "-shared", "-fPIC", *include, *sources, "-o", str(out), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{' '.join(cmd)}\n{done.stderr}"
    return ctypes.CDLL(str(out))


def solve_inputs(lib: ctypes.CDLL, design: Design, inputs: np.ndarray) -> dict[str, bytes]:
    """Every field of ppsfda_solve_inputs on ``inputs`` (n, 3), as bytes."""
    n = len(inputs)
    arrays = {name: np.zeros((n, *shape), dtype) for name, dtype, shape in BATCH}
    batch = Batch(**{name: _ptr(a) for name, a in arrays.items()})
    inputs = np.ascontiguousarray(inputs, dtype=float)
    code = lib.ppsfda_solve_inputs(
        ctypes.byref(design), _ptr(inputs), ctypes.c_size_t(0), ctypes.c_size_t(n), ctypes.byref(batch), None, None
    )
    assert code == 0
    return {name: a.tobytes() for name, a in arrays.items()}


def solve_rows(lib: ctypes.CDLL, P: np.ndarray, u: np.ndarray, d: np.ndarray, cga: int) -> dict[str, bytes]:
    """Every output of ppsfda_solve_rows on the lines P, u (n, 3, 3) and sides d (n, 3), as bytes."""
    n = len(P)
    out = {
        "roots": np.zeros((n, DEGREE, 2)),
        "real": np.zeros((n, DEGREE), np.int8),
        "travels": np.zeros((n, DEGREE, 3)),
        "residual": np.zeros((n, DEGREE)),
        "residual_raw": np.zeros((n, DEGREE)),
        "status": np.zeros(n, np.intc),
        "path": np.zeros(n, np.int8),
    }
    P, u, d = (np.ascontiguousarray(x, dtype=float) for x in (P, u, d))
    code = lib.ppsfda_solve_rows(
        ctypes.c_size_t(n), _ptr(P), _ptr(u), _ptr(d), ctypes.c_int(cga), *map(_ptr, out.values())
    )
    assert code == 0
    return {name: a.tobytes() for name, a in out.items()}


def example1_inputs() -> np.ndarray:
    """Random rows around Example 1's inputs, then a smooth path (the sweep extrapolates along it)."""
    rng = np.random.default_rng(19)
    random = INPUTS + rng.uniform(-1, 1, (RANDOM_ROWS, 3))
    s = np.linspace(0, 2 * np.pi, PATH_ROWS)[:, None]
    path = INPUTS + 0.8 * np.hstack([np.cos(s), np.sin(s), np.sin(2 * s)])
    return np.vstack([random, path])


#: hard rows (lines P, u and sides d), drawn by ppsfda_tools.sweep's families: what gcc's
#: build gives them (status, path) is in each comment; the paper-base ones (symmetric, folds)
#: are solved on the CGA octic too
HARD = [
    # symmetric: status 0, path 0
    (
        [
            [0.0, -43.825605955758334, -88.83195524569787],
            [-88.83195524569787, 0.0, -43.825605955758334],
            [-43.825605955758334, -88.83195524569787, 0.0],
        ],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [177.45807365850624, 177.45807365850624, 177.45807365850624],
    ),
    # symmetric: status 0, path 1
    (
        [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.04167165749694265, 0.04167165749694265, 0.04167165749694265],
    ),
    # long-rails: status 0, path 1
    (
        [[-7.335217311830035, 0.001, 0.001], [0.001, -7.335217311830035, 0.001], [0.001, 0.001, -7.335217311830035]],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [0.49262522228344885, 0.1409800882409347, 0.4879073515680687],
    ),
    # mixed-scale: status 1, path 0
    (
        [
            [45.154249010090105, 791.628220152578, 483.20282259883345],
            [16.05169033489506, 805.4674594549166, 464.5135756368448],
            [42.743865991716454, 793.0133993490203, 481.0974000159459],
        ],
        [
            [0.6257011689294939, -0.41453168345920416, 0.6608037005107819],
            [-0.8009092087481351, 0.36377832184825776, -0.47561515103674057],
            [-0.4270080485106689, 0.4374624778849657, -0.79138530877813],
        ],
        [0.014867639226445595, 0.011585510148516073, 0.022269517875312367],
    ),
    # near-parallel: status 1, path 0
    (
        [
            [-0.6215784792568493, -3.2276057552067106, 4.546698878593521],
            [1.4267811474213585, 3.3882269034149584, 1.8525419155784433],
            [-0.08345159190983281, 0.45989206953731776, 0.8664876299537224],
        ],
        [
            [-0.23795253560092758, -0.38472623312307785, -0.8918320000695291],
            [0.4659884660326634, -0.3434496024044357, -0.8154122393812594],
            [-0.18458946553057484, 0.3849259630777378, 0.9043001338957176],
        ],
        [8.118937518584435, 4.194860319962549, 5.115666194342938],
    ),
    # mirror: status 1, path 0
    (
        [
            [1.849809050149032e-15, 51.98346010681085, 29.002309971933276],
            [-2.6855870951740446, -11.710157018912724, 21.282357055590115],
            [2.6855870951740446, -11.710157018912724, 21.282357055590115],
        ],
        [
            [0.0, 0.0, 1.0],
            [-3.265485333533007e-08, 1.6984897058643307e-08, 0.9999999999999993],
            [3.265485333533007e-08, 1.6984897058643307e-08, 0.9999999999999993],
        ],
        [64.21594047605376, 5.371170984767564, 64.21594047605376],
    ),
    # coplanar: status 1, path 0
    (
        [
            [-15.248354773507222, -8.91613150793752, 6.079691763612305],
            [18.09846629407766, 15.565789298277945, 33.42604534451564],
            [27.50854746214184, -20.741695966499627, 36.281609677727914],
        ],
        [
            [-0.6301150719965007, 0.776501768216174, -3.413662079686247e-10],
            [0.0359071501632008, -0.9993551303551493, 0.0],
            [-0.8466202597553255, 0.5321974593812201, 3.413662079686247e-10],
        ],
        [54.57871756846609, 33.7439663901798, 85.13354497466791],
    ),
    # folds: status 0, path 0
    (
        [[0.0, 4.8819361571619355, 0.0], [0.0, 0.0, 4.901360776259381], [5.685732526474303, 0.0, 0.0]],
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [4.901664696900156, 8.500465841605614, 7.546629284350383],
    ),
]
PAPER_BASE = [0, 1, 7]


def solve_everything(lib: ctypes.CDLL) -> dict[str, bytes]:
    """The outputs of every row of this test, keyed by where they come from."""
    inputs = example1_inputs()
    design = Design(
        (ctypes.c_double * 9)(*A.ravel()),
        (ctypes.c_double * 9)(*W.ravel()),
        (ctypes.c_double * 9)(*Z.ravel()),
        (ctypes.c_double * 3)(*D),
        0,
        0,
    )
    results = {f"inputs.{k}": v for k, v in solve_inputs(lib, design, inputs).items()}
    P = A[None] + inputs[:, :, None] * W[None]
    u = np.broadcast_to(Z, P.shape)
    d = np.broadcast_to(D, (len(P), 3))
    results.update({f"rows.{k}": v for k, v in solve_rows(lib, P, u, d, 0).items()})
    P, u, d = (np.array([row[k] for row in HARD]) for k in range(3))
    results.update({f"hard.{k}": v for k, v in solve_rows(lib, P, u, d, 0).items()})
    paper = (P[PAPER_BASE], u[PAPER_BASE], d[PAPER_BASE])
    results.update({f"cga.{k}": v for k, v in solve_rows(lib, *paper, 1).items()})
    return results


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, bytes]:
    """The outputs of gcc's build with setup.py's flags (C99 complex)."""
    lib = build(tmp_path_factory.mktemp("gcc"), GCC, ["-std=c99", *EXTENSION_FLAGS])
    return solve_everything(lib)


def assert_same_bytes(got: dict[str, bytes], expected: dict[str, bytes]) -> None:
    """Every output byte for byte, naming the first that differs."""
    assert got.keys() == expected.keys()
    differ = [name for name in expected if got[name] != expected[name]]
    assert not differ, f"outputs that differ from gcc's C99-complex build: {differ}"


def test_the_reference_rows_are_hard_enough(reference):
    """The rows reach every path of the C solver: the octic directly, the branch starts, the
    sweep's extrapolation, and undecided rows (left to the exact path)."""
    paths = set(np.frombuffer(reference["inputs.path"], np.int8)) | set(np.frombuffer(reference["hard.path"], np.int8))
    statuses = set(np.frombuffer(reference["hard.status"], np.intc))
    assert {C.PATH_DIRECT, C.PATH_BRANCHES, C.PATH_EXTRAPOLATED} <= paths, paths
    assert {C.ROW_OK, C.ROW_EXACT} <= statuses, statuses


def test_struct_complex_gives_the_same_bytes(tmp_path, reference):
    """gcc -DPPSFDA_STRUCT_COMPLEX (the layer MSVC takes) solves every row as C99 complex does."""
    lib = build(
        tmp_path,
        GCC,
        ["-std=c99", *EXTENSION_FLAGS, "-DPPSFDA_STRUCT_COMPLEX", "-Wall", "-Wextra", "-Werror", "-pedantic"],
    )
    assert_same_bytes(solve_everything(lib), reference)


def _clang_flags() -> list[str]:
    """setup.py's flags that clang accepts (setup.py drops -fcx-limited-range where it is refused)."""
    probe = subprocess.run(
        [CLANG, "-fcx-limited-range", "-x", "c", "-c", "-", "-o", "/dev/null"],
        input="int x;\n",
        capture_output=True,
        text=True,
    )
    return [f for f in EXTENSION_FLAGS if f != "-fcx-limited-range" or probe.returncode == 0]


@pytest.mark.skipif(CLANG is None, reason="clang is not installed")
@pytest.mark.parametrize("layer", ["c99", "struct"])
def test_clang_builds_strictly_and_gives_the_same_bytes(tmp_path, reference, layer):
    """clang -std=c99 -pedantic -Werror -Wall -Wextra builds the library, with either layer,
    and it solves every row as gcc's build does."""
    extra = ["-DPPSFDA_STRUCT_COMPLEX"] if layer == "struct" else []
    lib = build(tmp_path, CLANG, [*STRICT, *_clang_flags(), *extra])
    assert_same_bytes(solve_everything(lib), reference)


def test_only_the_layer_spells_c99_complex():
    """cplx.h is the one place of C99 complex: no other file of the library, of the binding
    or of the generated headers includes <complex.h> or spells `complex`, `I`, creal, cimag."""
    spelled = re.compile(r"<complex\.h>|\bcomplex\b(?!\.h)|\bI\b|\bc(?:real|imag)\s*\(")
    files = [*LIBRARY.glob("*.[ch]"), *(ROOT / "src" / "fastmodes").glob("*.c"), *(ROOT / "generated").glob("*.h")]
    found = []
    for path in files:
        if path.name == "cplx.h":
            continue
        code = re.sub(r"/\*.*?\*/|\"(?:\\.|[^\"\\])*\"", "", path.read_text(), flags=re.S)  # comments, strings
        found += [f"{path.name}: {m.group()}" for m in spelled.finditer(code)]
    assert not found, found


def test_make_clib_builds_strictly(tmp_path):
    """``make clib`` (-Wall -Wextra -Werror -pedantic) builds the library and the controller,
    here into a copy of the tree's sources (the repository's build/ is left alone)."""
    for part in ("src/libppsfda", "generated", "examples/c"):
        shutil.copytree(ROOT / part, tmp_path / part)
    shutil.copy(ROOT / "Makefile", tmp_path / "Makefile")
    done = subprocess.run(["make", "-s", "clib"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "build" / "libppsfda.a").is_file() and (tmp_path / "build" / "controller").is_file()


def _setup_module(monkeypatch) -> dict:
    """setup.py's names, read by running it with setuptools.setup stubbed (nothing is built)."""
    monkeypatch.setattr(setuptools, "setup", lambda **kw: None)
    return runpy.run_path(str(ROOT / "setup.py"))


class _Msvc:
    """A setuptools MSVC compiler as setup.py sees it: initialize() finds Visual C++ or not."""

    compiler_type = "msvc"

    def __init__(self, installed: bool) -> None:
        self.initialized, self.installed = False, installed

    def initialize(self) -> None:
        if not self.installed:
            raise PlatformError("Microsoft Visual C++ 14.0 or greater is required")
        self.initialized = True


def test_setup_builds_with_msvc_where_it_is_installed(monkeypatch):
    """MSVC is a compiler like the others: setup.py builds the engine with it, with
    MSVC's flags (none of GCC's), and skips it only where Visual C++ is not installed."""
    names = _setup_module(monkeypatch)
    assert names["compiler_missing"](_Msvc(installed=True)) is None
    assert names["compiler_missing"](_Msvc(installed=False)).startswith("no C compiler found")
    built = []
    monkeypatch.setattr(build_ext, "build_extensions", lambda self: built.extend(self.extensions))
    command = names["BuildEngine"](Distribution())
    command.compiler = _Msvc(installed=True)
    command.extensions = [Extension("x", ["x.c"], extra_compile_args=["-O3", "-pthread"], extra_link_args=["-pthread"])]
    command.build_extensions()
    assert [(e.extra_compile_args, e.extra_link_args) for e in built] == [(names["MSVC_FLAGS"], [])]
    assert not any(f.startswith("-") for f in names["MSVC_FLAGS"])
