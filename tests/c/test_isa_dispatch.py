"""The C library's variants per instruction set and their dispatch (issue 18, point 7):
``src/libppsfda/isa_*.c`` compile the solver once per instruction set and
``src/libppsfda/dispatch.c`` runs, at every call, the one ``PPSFDA_ISA`` forces or the
best this CPU runs.

- the contracts of the dispatch (codes, names, the variable) are the same in C;
- every unit compiles under ``-std=c99 -Wall -Wextra -Werror -pedantic``;
- dispatch.c alone, linked with stub variants: each value of ``PPSFDA_ISA`` runs the
  variant it names, ``auto`` (unset, empty) the best of this CPU by ``/proc/cpuinfo``, and
  a value that is unknown or does not run here runs none and returns ``CALL_ISA``;
- the extension's variants really are compiled for their instruction sets (objdump: ymm
  in the AVX2 one, zmm in the AVX-512 one, neither in the baseline), and none holds a
  fused multiply-add (it would not round as the baseline does);
- every variant this CPU runs gives the baseline's bytes (roots, real flags, travels,
  residuals, statuses, paths; every field of ``solve_inputs``) on Example 1 rows and on
  rows of every hard family of the sweep; a variant this CPU lacks is skipped, naming the
  missing features;
- a ``PPSFDA_ISA`` that does not run here is one line naming it from every command and
  from the API, exit code 2, nothing written; the C calls return ``CALL_ISA`` and write
  nothing.
"""

from __future__ import annotations

import ctypes
import os
import platform
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from ppsfda_fast.cli.main import main
from tests.c.test_c_library import (
    EXTENSION_FLAGS,
    INCLUDES,
    LIBRARY,
    STRICT,
    A,
    C,
    D,
    RowResult,
    W,
    Z,
    example1_rows,
    extension,
    outputs,
)
from tests.helpers.c_harness import Design
from tests.runtime.test_files_and_refusals import one_line_error

GCC = shutil.which("gcc")
OBJDUMP = shutil.which("objdump")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc is not installed")

NAMES: tuple[str, ...] = C.ISA_NAMES
ENV: str = C.ISA_ENV
#: the variants beyond the baseline exist on x86 only (portable.h)
X86 = platform.machine().lower() in ("x86_64", "amd64", "i386", "i686")
#: the CPU features each variant needs (portable.h's ppsfda_cpu_runs), as /proc/cpuinfo names them
NEEDS = {"baseline": set(), "avx2": {"avx2"}, "avx512": {"avx512f", "avx512dq", "avx512vl"}}
#: a fused multiply-add or -subtract of any width (vfmadd231pd, vfmsubadd132ps, vfnmsub213sd...)
FUSED = re.compile(r"\bvfn?m(?:add|sub|addsub|subadd)\d{3}[ps][sdh]\b")
UNITS = ("dispatch", "isa_baseline", "isa_avx2", "isa_avx512")


def cpu_flags() -> set[str] | None:
    """The features of this CPU as the kernel reports them (those the OS does not enable
    are left out), or None where there is no /proc/cpuinfo."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    found = re.search(r"^flags\s*:(.*)$", text, re.M)
    return set(found.group(1).split()) if found else None


FLAGS = cpu_flags()


def runs_here(name: str) -> bool:
    """Whether the variant ``name`` exists here and this CPU runs it, by /proc/cpuinfo (not
    by the dispatcher under test)."""
    if name == "baseline":
        return True
    return X86 and FLAGS is not None and NEEDS[name] <= FLAGS


def best() -> str:
    """The variant ``auto`` must run: the last of ``NAMES`` that runs here."""
    if FLAGS is None and X86:
        pytest.skip("no /proc/cpuinfo to tell which instruction sets this CPU has")
    return [name for name in NAMES if runs_here(name)][-1]


def require(name: str) -> None:
    """Skip, naming what is missing, when this CPU does not run the variant ``name``."""
    if not X86:
        pytest.skip(f"{platform.machine()} is not x86: only the baseline variant is built")
    if FLAGS is None:
        pytest.skip("no /proc/cpuinfo to tell which instruction sets this CPU has")
    if not runs_here(name):
        pytest.skip(f"this CPU does not run {name}: {', '.join(sorted(NEEDS[name] - FLAGS))} missing")


@pytest.fixture
def module():
    found = extension()
    if found is None:
        pytest.skip("the extension ppsfda_fast.engine._fastmodes is not built")
    return found


@pytest.fixture
def library(module) -> ctypes.CDLL:
    """The extension's own shared object, through ctypes: the library's C functions."""
    lib = ctypes.CDLL(module.__file__)
    lib.ppsfda_isa.restype = ctypes.c_int
    lib.ppsfda_isa.argtypes = []
    lib.ppsfda_isa_runs.restype = ctypes.c_int
    lib.ppsfda_isa_runs.argtypes = [ctypes.c_int]
    lib.ppsfda_isa_name.restype = ctypes.c_char_p
    lib.ppsfda_isa_name.argtypes = [ctypes.c_int]
    return lib


def _compile_and_run(tmp_path: Path, sources: list[Path], env_value: str | None = None) -> str:
    exe = tmp_path / "harness"
    if not exe.exists():
        built = subprocess.run(
            [GCC, *STRICT, "-O1", *INCLUDES, *map(str, sources), "-o", str(exe)],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert built.returncode == 0, built.stderr
    env = {k: v for k, v in os.environ.items() if k != ENV}
    if env_value is not None:
        env[ENV] = env_value
    ran = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60, env=env, check=False)
    assert ran.returncode == 0, ran.stderr
    return ran.stdout


# --- the contracts and the build ----------------------------------------------------------------


def test_the_isa_contracts_are_the_same_in_c(tmp_path):
    source = tmp_path / "contracts.c"
    source.write_text(
        "#include <stdio.h>\n"
        '#include "contracts.h"\n'
        "int main(void) {\n"
        "    const char *names[] = PPSFDA_ISA_NAMES;\n"
        '    printf("%s %s %d\\n", PPSFDA_ISA_ENV, PPSFDA_ISA_AUTO, PPSFDA_CALL_ISA);\n'
        '    printf("%d %d %d %d\\n", (int)(sizeof names / sizeof names[0]), PPSFDA_ISA_BASELINE, PPSFDA_ISA_AVX2,\n'
        "           PPSFDA_ISA_AVX512);\n"
        '    for (size_t k = 0; k < sizeof names / sizeof names[0]; ++k) printf("%s\\n", names[k]);\n'
        "    return 0;\n"
        "}\n"
    )
    lines = _compile_and_run(tmp_path, [source]).splitlines()
    assert lines[0].split() == [C.ISA_ENV, C.ISA_AUTO, str(C.CALL_ISA)]
    assert lines[1].split() == [str(len(NAMES)), str(C.ISA_BASELINE), str(C.ISA_AVX2), str(C.ISA_AVX512)]
    assert tuple(lines[2:]) == NAMES == ("baseline", "avx2", "avx512")
    assert [NAMES[C.ISA_BASELINE], NAMES[C.ISA_AVX2], NAMES[C.ISA_AVX512]] == list(NAMES)


@pytest.mark.parametrize("unit", UNITS)
def test_every_unit_compiles_strictly(unit):
    """Each variant and the dispatch, with the extension's flags and -Werror -pedantic: the
    target pragmas and the included solver raise no warning (syntax only, to be quick;
    ``make clib`` compiles them so at -O3)."""
    done = subprocess.run(
        [GCC, *STRICT, *EXTENSION_FLAGS, *INCLUDES, "-fsyntax-only", str(LIBRARY / f"{unit}.c")],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""


# --- dispatch.c alone, over stub variants -------------------------------------------------------

STUBS = r"""
#include <stdio.h>
#include "ppsfda.h"

/* variant `code`: every entry point returns 100 + code, and writes nothing */
#define STUB(suffix, code)                                                                                \
    int ppsfda_solve_row##suffix(const double P[3][3], const double u[3][3], const double d[3], int cga,  \
                                 ppsfda_row_result *out)                                                  \
    { (void)P; (void)u; (void)d; (void)cga; (void)out; return 100 + code; }                               \
    int ppsfda_solve_rows##suffix(size_t n, const double *P, const double *u, const double *d, int cga,   \
                                  double *roots, signed char *real, double *travels, double *residual,   \
                                  double *residual_raw, int *status, signed char *path)                   \
    { (void)n; (void)P; (void)u; (void)d; (void)cga; (void)roots; (void)real; (void)travels;              \
      (void)residual; (void)residual_raw; (void)status; (void)path; return 100 + code; }                  \
    int ppsfda_solve_inputs##suffix(const ppsfda_design *design, const double *inputs, size_t first,       \
                                    size_t count, const ppsfda_batch *out, const volatile int *stop,       \
                                    size_t *done)                                                         \
    { (void)design; (void)inputs; (void)first; (void)count; (void)out; (void)stop; *done = 7;             \
      return 100 + code; }
STUB(_baseline, 0)
STUB(_avx2, 1)
STUB(_avx512, 2)

int main(void)
{
    size_t done = 99;
    printf("isa %d\n", ppsfda_isa());
    printf("row %d\n", ppsfda_solve_row(NULL, NULL, NULL, 0, NULL));
    printf("rows %d\n", ppsfda_solve_rows(0, NULL, NULL, NULL, 0, NULL, NULL, NULL, NULL, NULL, NULL, NULL));
    int code = ppsfda_solve_inputs(NULL, NULL, 0, 0, NULL, NULL, &done);
    printf("inputs %d done %d\n", code, (int)done);
    for (int isa = -1; isa <= 3; ++isa) {
        const char *name = ppsfda_isa_name(isa);
        printf("variant %d %s %d\n", isa, name ? name : "(null)", ppsfda_isa_runs(isa));
    }
    return 0;
}
"""

#: PPSFDA_ISA's values, and the variant each must run (None: the best of this CPU)
FORCED = [(None, None), ("", None), ("auto", None), *((name, name) for name in NAMES)]
REFUSED = ["bogus", "AVX2", "avx2 ", "baseline,avx2"]


@pytest.fixture
def stub_harness(tmp_path) -> list[Path]:
    (tmp_path / "stubs.c").write_text(STUBS)
    return [LIBRARY / "dispatch.c", tmp_path / "stubs.c"]


def _dispatched(stdout: str) -> dict[str, str]:
    return {
        line.split()[0] + (line.split()[1] if line.startswith("variant") else ""): line for line in stdout.splitlines()
    }


@pytest.mark.parametrize("value, runs", FORCED + [(value, "") for value in REFUSED])
def test_dispatch_runs_the_variant_asked_for_or_none(stub_harness, tmp_path, value, runs):
    """Each entry point runs the variant ``PPSFDA_ISA`` names (``auto``, empty or unset: the
    best this CPU runs, by /proc/cpuinfo); one that is unknown or does not run here runs
    none: CALL_ISA, and ``*done`` is 0."""
    want = best() if runs is None else runs
    if want and not runs_here(want):
        want = ""  # a variant this CPU lacks (or that is not built here) must be refused
    out = _dispatched(_compile_and_run(tmp_path, stub_harness, value))
    code = NAMES.index(want) if want else C.CALL_ISA
    called = 100 + code if want else C.CALL_ISA
    assert out["isa"] == f"isa {code}"
    assert out["row"] == f"row {called}" and out["rows"] == f"rows {called}"
    assert out["inputs"] == f"inputs {called} done {7 if want else 0}"


def test_dispatch_names_and_runs_each_variant(stub_harness, tmp_path):
    out = _dispatched(_compile_and_run(tmp_path, stub_harness))
    assert out["variant-1"] == "variant -1 (null) 0" and out["variant3"] == f"variant {len(NAMES)} (null) 0"
    for code, name in enumerate(NAMES):
        assert out[f"variant{code}"] == f"variant {code} {name} {int(runs_here(name))}"


# --- the extension's variants -------------------------------------------------------------------


def _instructions(tmp_path_factory) -> dict[str, str]:
    """The disassembly of each variant, all its functions (the solver's static functions,
    where the lane loops are, included): each wrapper ``isa_<name>.c`` compiled as setup.py
    compiles it for the extension: name -> text."""
    if OBJDUMP is None:
        pytest.skip("objdump is not installed")
    if not X86:
        pytest.skip(f"{platform.machine()} is not x86: only the baseline variant is built")
    build = tmp_path_factory.mktemp("variants")
    bodies = {}
    for name in NAMES:
        obj = build / f"isa_{name}.o"
        cmd = [GCC, "-std=c99", *EXTENSION_FLAGS, *INCLUDES, "-c", str(LIBRARY / f"isa_{name}.c"), "-o", str(obj)]
        subprocess.run(cmd, check=True, capture_output=True, timeout=300)
        text = subprocess.run(
            [OBJDUMP, "-d", "--no-show-raw-insn", str(obj)], capture_output=True, text=True, timeout=120, check=True
        ).stdout
        assert f"<ppsfda_solve_row_{name}>:" in text, f"ppsfda_solve_row_{name} is not in isa_{name}.c's object"
        bodies[name] = text
    return bodies


@pytest.fixture(scope="module")
def variants(tmp_path_factory) -> dict[str, str]:
    return _instructions(tmp_path_factory)


def test_each_variant_is_compiled_for_its_instruction_set(variants):
    """The target pragma took effect on the solver (and on the generated headers' inline
    functions, inlined there): ymm registers in the AVX2 variant, zmm in the AVX-512 one,
    neither in the baseline."""
    bodies = variants
    assert "%ymm" not in bodies["baseline"] and "%zmm" not in bodies["baseline"]
    assert "%ymm" in bodies["avx2"] and "%zmm" not in bodies["avx2"]
    assert "%zmm" in bodies["avx512"]


def test_no_variant_fuses_a_multiply_and_an_add(variants):
    """No fused multiply-add in any variant: each would round once where the baseline
    rounds twice.  -ffp-contract=off is not enough: GCC 12 fuses SLP-vectorized complex
    products when FMA or AVX-512F is on (isa_avx2.c, isa_avx512.c).  This guards the
    AVX-512 variant where the CPU cannot run it.  (The solver calls no fma(); one that it
    called would show here too.)"""
    for name, body in variants.items():
        assert FUSED.findall(body) == [], name


def test_auto_runs_the_best_variant_of_this_cpu(module, library, monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    want = best()
    assert module.isa() == want
    assert library.ppsfda_isa() == NAMES.index(want)
    for code, name in enumerate(NAMES):
        assert library.ppsfda_isa_runs(code) == int(runs_here(name)), name
        assert library.ppsfda_isa_name(code).decode() == name
    assert library.ppsfda_isa_name(len(NAMES)) is None and library.ppsfda_isa_name(-1) is None
    monkeypatch.setenv(ENV, "auto")
    assert module.isa() == want


def _hard_rows() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Example 1's rows (every status but ROW_EXACT) and 12 rows of every hard family of
    the sweep (``ppsfda_tools.sweep.FAMILIES``)."""
    sweep = pytest.importorskip("ppsfda_tools.sweep")
    parts = [example1_rows()]
    for k, family in enumerate(sweep.FAMILIES.values()):
        parts.append(sweep.problems(family(np.arange(12), np.random.default_rng(k).random((12, sweep.DRAWS)))))
    return tuple(np.ascontiguousarray(np.concatenate(p)) for p in zip(*parts))


def _solve_all(module, P, u, d) -> dict[str, bytes]:
    """Every output of solve_rows (both octics) and of solve_inputs (Example 1's design,
    every field, 1 and 2 threads), as bytes."""
    got = {}
    for cga in (False, True):
        out = outputs(len(P))
        module.solve_rows(P, u, d, cga, *out.values())
        got.update({f"rows cga={cga} {name}": value.tobytes() for name, value in out.items()})
    # random rows, then a smooth loop over three blocks (the sweep's extrapolated path)
    loop = 6 + np.sin(np.linspace(0, 2 * np.pi, 3 * C.BLOCK_ROWS)[:, None] + np.array([0.0, 2.0, 4.0]))
    inputs = np.concatenate([np.random.default_rng(5).uniform(2, 9, (40, 3)), loop])
    n = len(inputs)
    for threads in (1, 2):
        fields = [
            np.empty((n, 8), complex),
            np.empty((n, 8), np.int8),
            np.empty(n, np.intc),
            *(np.empty((n, 8, 3)) for _ in range(2)),
            *(np.empty((n, 8, 3, 3)) for _ in range(2)),
            np.empty((n, 8, 3)),
            *(np.empty((n, 8)) for _ in range(2)),
            np.empty(n, np.intc),
            np.empty(n, np.int8),
        ]
        module.solve_inputs(A, W, Z, D, False, False, threads, 0, inputs, *fields)
        got.update({f"inputs threads={threads} field {k}": f.tobytes() for k, f in enumerate(fields)})
    return got


@pytest.mark.parametrize("name", NAMES)
def test_each_variant_gives_the_baseline_bytes(module, monkeypatch, name):
    require(name)
    P, u, d = _hard_rows()
    monkeypatch.setenv(ENV, "baseline")
    assert module.isa() == "baseline"
    reference = _solve_all(module, P, u, d)
    status = np.frombuffer(reference["rows cga=False status"], np.intc)
    path = np.frombuffer(reference["rows cga=True path"], np.int8)
    assert set(status) == {C.ROW_OK, C.ROW_EXACT, C.ROW_PARALLEL, C.ROW_NOT_FINITE}  # every status compared
    assert {C.PATH_DIRECT, C.PATH_BRANCHES} <= set(path)  # and every float path
    assert C.PATH_EXTRAPOLATED in set(np.frombuffer(reference["inputs threads=1 field 11"], np.int8))
    monkeypatch.setenv(ENV, name)
    assert module.isa() == name
    got = _solve_all(module, P, u, d)
    assert [key for key in reference if got[key] != reference[key]] == []


# --- refusals -----------------------------------------------------------------------------------


def _refused() -> list[tuple[str, str]]:
    """Values of PPSFDA_ISA that must be refused here, with the start of the message."""
    cases = [("bogus", "PPSFDA_ISA: must be one of auto, baseline, avx2, avx512, got 'bogus'")]
    cases += [(name, f"PPSFDA_ISA: '{name}' does not run here") for name in NAMES if not runs_here(name)]
    return cases


@pytest.mark.parametrize("value, message", _refused())
@pytest.mark.parametrize("command", ["batch", "solve", "--version"])
def test_a_refused_isa_is_one_line_and_nothing_written(module, tmp_path, value, message, command):
    rows = tmp_path / "rows.npy"
    np.save(rows, np.random.default_rng(2).uniform(2, 9, (30, 3)))
    out = tmp_path / "modes.npz"
    args = {
        "batch": ["batch", "example1", "--inputs", str(rows), "--out", str(out), "--threads", "2"],
        "solve": ["solve", "example1", "--l", "5", "5", "5"],
        "--version": ["--version"],
    }[command]
    result = CliRunner().invoke(main, args, env={ENV: value})
    one_line_error(result, message)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.npy"]


def test_the_process_refuses_in_one_line(module, tmp_path):
    """The whole ``ppsfda batch`` process: exit code 2, one line, no traceback, no file."""
    rows = tmp_path / "rows.npy"
    np.save(rows, np.random.default_rng(2).uniform(2, 9, (30, 3)))
    env = {**os.environ, ENV: "bogus"}
    cmd = [sys.executable, "-m", "ppsfda_fast", "batch", "example1", "--inputs", str(rows), "--out", "m.npz"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path, check=False)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == "error: PPSFDA_ISA: must be one of auto, baseline, avx2, avx512, got 'bogus'\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.npy"]


def test_the_api_refuses_with_an_input_error(module, monkeypatch):
    from ppsfda_fast import InputError, load_mechanism, solve, solve_batch
    from ppsfda_fast.engine import compiled

    monkeypatch.setenv(ENV, "\x1b[31m" + "x" * 500)
    mech = load_mechanism("example1")
    for call in (compiled.isa, lambda: solve_batch(mech, [[5.0, 5.0, 5.0]] * 4, threads=2), lambda: solve(mech)):
        with pytest.raises(InputError) as err:
            call()
        text = str(err.value)
        assert text.startswith("PPSFDA_ISA: must be one of auto, baseline, avx2, avx512, got '\\x1b[31mxxx")
        assert "\n" not in text and "\x1b" not in text and len(text) < 400  # escaped and cut (errors.shown)


class Batch(ctypes.Structure):
    """ppsfda_batch of ppsfda.h: every field a pointer"""

    _fields_ = [
        (name, ctypes.c_void_p)
        for name in (
            "roots",
            "real",
            "n_real",
            "t",
            "l",
            "B",
            "rotation",
            "position",
            "residual",
            "residual_raw",
            "status",
            "path",
        )
    ]


def test_the_c_calls_refuse_and_write_nothing(library, monkeypatch):
    P, u, d = example1_rows()
    n = 4
    P, u, d = P[:n].copy(), u[:n].copy(), d[:n].copy()
    for value, _ in _refused():
        monkeypatch.setenv(ENV, value)
        assert library.ppsfda_isa() == C.CALL_ISA
        out = outputs(n)
        for a in out.values():
            a.view(np.uint8)[...] = 0x5A
        before = {name: a.tobytes() for name, a in out.items()}
        code = library.ppsfda_solve_rows(
            ctypes.c_size_t(n), *(a.ctypes.data_as(ctypes.c_void_p) for a in (P, u, d)), 0,
            *(a.ctypes.data_as(ctypes.c_void_p) for a in out.values()),
        )  # fmt: skip
        assert code == C.CALL_ISA
        assert {name: a.tobytes() for name, a in out.items()} == before
        row = RowResult()
        ctypes.memset(ctypes.byref(row), 0x5A, ctypes.sizeof(row))
        blank = bytes(row)
        args = [a.ctypes.data_as(ctypes.c_void_p) for a in (P[0], u[0], d[0])]
        assert library.ppsfda_solve_row(*args, 0, ctypes.byref(row)) == C.CALL_ISA
        assert bytes(row) == blank
        design = Design()
        inputs = np.full((n, 3), 5.0)
        status = np.full(n, 77, np.intc)
        batch = Batch(status=status.ctypes.data)
        done = ctypes.c_size_t(99)
        code = library.ppsfda_solve_inputs(
            ctypes.byref(design), inputs.ctypes.data_as(ctypes.c_void_p), ctypes.c_size_t(0), ctypes.c_size_t(n),
            ctypes.byref(batch), None, ctypes.byref(done),
        )  # fmt: skip
        assert code == C.CALL_ISA and done.value == 0 and (status == 77).all()
