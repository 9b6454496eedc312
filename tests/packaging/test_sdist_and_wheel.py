"""The package as a user installs it: the sdist and the binary wheel, each built here and
installed into a fresh venv (no system site-packages; the dependencies from the package
index, as ``make`` installs them).

- The sdist ships every file the build of the compiled engine reads, and installing it
  builds the engine: ``compiled.AVAILABLE``, Example 2 solved on the compiled engine.
- With a compiler present, a failed build fails the install, with the compiler's message.
- With no compiler on the PATH, the sdist installs without the engine and says so once:
  a warning at ``import ppsfda_fast``, ``ppsfda --version``, ``--engine compiled``.
- ``make wheel`` makes a manylinux wheel (auditwheel) that runs the compiled engine where
  no compiler is on the PATH.

Every venv builds nothing twice: the sdist is built once per module; the wheels of the
dependencies come from pip's cache, but ppsfda itself is always built anew
(``--no-cache-dir``), so one test's build is never another's.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tarfile
import tomllib
from pathlib import Path

import pytest

from ppsfda_fast.engine.fallback import HINT, NOT_BUILT, STATE
from ppsfda_fast.generated.contracts import ISA_NAMES

pytestmark = pytest.mark.packaging

ROOT = Path(__file__).resolve().parents[2]
#: the runtime's dependencies, as pyproject.toml declares them
DEPENDENCIES = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
#: Example 2 on the compiled engine, through the API: the engine in use, its variant, its modes
SOLVE_EXAMPLE2 = """
import warnings
warnings.simplefilter("error")  # no fallback warning where the engine is built
from ppsfda_fast import load_mechanism, solve_batch
from ppsfda_fast.engine import compiled
mech = load_mechanism("example2")
result = solve_batch(mech, [mech.inputs], engine="compiled")
print(compiled.AVAILABLE, compiled.isa(), int(result.n_real[0]))
"""


def run(*command: str | Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """``command``, its output captured (never raises on a failure: the tests read it)."""
    return subprocess.run([str(c) for c in command], capture_output=True, text=True, env=env)


def checked(*command: str | Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """:func:`run`, failing the test with the command's output when it fails."""
    done = run(*command, env=env)
    assert done.returncode == 0, f"{' '.join(map(str, command))}\n{done.stdout}\n{done.stderr}"
    return done


def no_compiler_env(venv: Path) -> dict[str, str]:
    """The environment with only the venv's programs on the PATH (no gcc, no cc) and no CC."""
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "CFLAGS", "LDSHARED", "VIRTUAL_ENV")}
    env["PATH"] = str(venv / "bin")
    for compiler in ("gcc", "cc", "clang"):
        assert shutil.which(compiler, path=env["PATH"]) is None, f"{compiler} is on {env['PATH']}"
    return env


def fresh_venv(path: Path) -> Path:
    """A new venv at ``path`` (no system site-packages) with the runtime's dependencies."""
    checked(sys.executable, "-m", "venv", path)
    checked(path / "bin" / "python", "-m", "pip", "install", "--quiet", *DEPENDENCIES)
    return path


def install(venv: Path, target: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """``pip install`` of the sdist or wheel ``target`` into ``venv``, built anew."""
    return run(venv / "bin" / "python", "-m", "pip", "install", "--no-deps", "--no-cache-dir", target, env=env)


@pytest.fixture(scope="module")
def sdist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The sdist of this checkout (``python -m build --sdist``)."""
    out = tmp_path_factory.mktemp("sdist")
    checked(sys.executable, "-m", "build", "--sdist", "--outdir", out, ROOT)
    (archive,) = out.glob("ppsfda-*.tar.gz")
    return archive


def test_the_sdist_ships_every_file_the_engine_build_reads(sdist: Path) -> None:
    """All of src/libppsfda and src/fastmodes, the generated headers, setup.py and LICENSE."""
    with tarfile.open(sdist) as archive:
        shipped = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
    needed = {"setup.py", "LICENSE", "pyproject.toml"}
    for folder, pattern in (("src/libppsfda", "*"), ("src/fastmodes", "*"), ("generated", "*.h")):
        needed |= {str(p.relative_to(ROOT)) for p in (ROOT / folder).glob(pattern) if p.is_file()}
    assert needed <= shipped, f"missing from the sdist: {sorted(needed - shipped)}"


def test_the_sdist_installs_the_compiled_engine(sdist: Path, tmp_path: Path) -> None:
    venv = fresh_venv(tmp_path / "venv")
    done = install(venv, sdist)
    assert done.returncode == 0, done.stdout + done.stderr
    done = checked(venv / "bin" / "python", "-c", SOLVE_EXAMPLE2)
    available, isa, n_real = done.stdout.split()
    assert (available, n_real) == ("True", "8") and isa in ISA_NAMES
    version = checked(venv / "bin" / "ppsfda", "--version").stdout
    assert f"compiled engine: {isa}" in version and "not built" not in version


def test_a_failed_build_with_a_compiler_fails_the_install(sdist: Path, tmp_path: Path) -> None:
    """gcc is there, the build breaks (an option gcc refuses): no quiet NumPy-only install."""
    env = {**os.environ, "CFLAGS": "-fno-such-option"}
    done = run(sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-cache-dir", "-w", tmp_path, sdist, env=env)
    assert done.returncode != 0
    assert "-fno-such-option" in done.stdout + done.stderr  # the compiler's own message
    assert not list(tmp_path.glob("*.whl"))


def test_without_a_compiler_the_sdist_installs_and_says_so_once(sdist: Path, tmp_path: Path) -> None:
    venv = fresh_venv(tmp_path / "venv")
    env = no_compiler_env(venv)
    done = install(venv, sdist, env=env)
    assert done.returncode == 0, done.stdout + done.stderr
    python = venv / "bin" / "python"
    # the warning: at the import, and never again, though the engine is imported and a solve runs
    script = (
        "import warnings\nwarnings.simplefilter('always')\n"
        "with warnings.catch_warnings(record=True) as at_import:\n"
        "    import ppsfda_fast\n"
        "with warnings.catch_warnings(record=True) as later:\n"
        "    from ppsfda_fast.engine import compiled, fallback\n"
        "    fallback.announce()\n"
        "    mech = ppsfda_fast.load_mechanism('example2')\n"
        "    print(len(ppsfda_fast.solve(mech).poses))\n"
        "print(compiled.AVAILABLE, [type(w.message).__name__ for w in at_import], len(later))\n"
        "print(at_import[0].message)\n"
        "try:\n"
        "    ppsfda_fast.solve_batch(mech, [mech.inputs], engine='compiled')\n"
        "except ppsfda_fast.InputError as error:\n"
        "    print(error)\n"
    )
    shown = checked(python, "-c", script, env=env).stdout.splitlines()
    assert shown == ["8", "False ['EngineFallbackWarning'] 0", NOT_BUILT, f"engine: {NOT_BUILT}"]
    assert "apt install gcc" in HINT
    version = checked(venv / "bin" / "ppsfda", "--version", env=env)
    assert f"compiled engine: {STATE}" in version.stdout
    assert version.stderr.splitlines() == [f"ppsfda_fast:0: EngineFallbackWarning: {NOT_BUILT}"]  # one line


def test_make_wheel_runs_the_compiled_engine_without_a_compiler(tmp_path: Path) -> None:
    """``make wheel`` (the sdist, its wheel, then auditwheel repair): a manylinux wheel, installed where
    no compiler is on the PATH, solves Example 2 on the compiled engine."""
    dist = tmp_path / "dist"
    checked(
        "make", "-C", ROOT, "-o", ".venv/.installed", "wheel",
        f"PY={sys.executable}", f"WHEEL_BUILD={tmp_path / 'built'}", f"WHEEL_DIST={dist}",
    )  # fmt: skip
    (wheel,) = dist.glob("ppsfda-*.whl")
    assert "manylinux" in wheel.name
    venv = fresh_venv(tmp_path / "venv")
    env = no_compiler_env(venv)
    done = install(venv, wheel, env=env)
    assert done.returncode == 0, done.stdout + done.stderr
    done = checked(venv / "bin" / "python", "-c", SOLVE_EXAMPLE2, env=env)
    available, isa, n_real = done.stdout.split()
    assert (available, n_real) == ("True", "8") and isa in ISA_NAMES
