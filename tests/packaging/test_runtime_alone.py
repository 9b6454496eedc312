"""The runtime ships alone (issue 19, point 3).

- The wheel of ``ppsfda`` (the repository's pyproject.toml) installs ``ppsfda_fast`` and
  nothing else at the top level, and registers only the runtime's own commands.
- The wheel of ``ppsfda-derive`` (``packaging/ppsfda-derive``) installs ``ppsfda_derive``
  and ``ppsfda_tools`` (never ``derive`` nor ``tools``), their data files, and the
  commands ``appendix-diff``, ``bench``, ``sweep``; its sdist builds the same wheel alone.
- In a fresh venv with the runtime wheel alone, ``ppsfda --help`` lists no command that
  cannot run, and those commands say in one line how to install ppsfda-derive; with the
  ppsfda-derive wheel added but not its dependencies, ``python -m ppsfda_derive`` and
  ``ppsfda appendix-diff`` say what they need in one line.
- The editable install of ``make setup`` serves the repository's folders.

The wheels are built from a copy of the working tree (no stale ``build/`` of the
checkout can leak into them); the venv installs NumPy, click and python-flint from the
package index that ``make`` uses.
"""

from __future__ import annotations

import email
import importlib.util
import os
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from ppsfda_fast.cli.support import DERIVE_COMMANDS, DERIVE_INSTALL

ROOT = Path(__file__).resolve().parents[2]
DERIVE_DIST = Path("packaging") / "ppsfda-derive"
#: what the copy of the working tree leaves out: environments, build products, caches
NOT_COPIED = shutil.ignore_patterns(
    ".git", ".venv*", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis", "*.so"
)
RUNTIME_COMMANDS = {"batch", "examples", "map", "plot", "solve", "track"}


def run(*args: str | Path, **kwargs) -> subprocess.CompletedProcess:
    """Run ``args`` outside the checkout (only installed packages import), capturing text."""
    kwargs.setdefault("cwd", "/")
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, **kwargs)


def build_wheel(project: Path, out: Path) -> Path:
    """``pip wheel --no-deps project`` into ``out``: the one wheel built."""
    done = run(sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", out, project)
    assert done.returncode == 0, done.stderr
    (wheel,) = out.glob("*.whl")
    return wheel


@pytest.fixture(scope="module")
def wheels(tmp_path_factory) -> dict[str, Path]:
    """The wheels of both distributions, built from a copy of the working tree."""
    tmp = tmp_path_factory.mktemp("split")
    tree = tmp / "tree"
    shutil.copytree(ROOT, tree, ignore=NOT_COPIED, symlinks=True)
    done = run(sys.executable, "-m", "build", "--sdist", "--outdir", tmp / "derive-sdist", tree / DERIVE_DIST)
    assert done.returncode == 0, done.stderr
    (derive_sdist,) = (tmp / "derive-sdist").glob("*.tar.gz")
    return {
        "ppsfda": build_wheel(tree, tmp / "runtime"),
        "ppsfda-derive": build_wheel(tree / DERIVE_DIST, tmp / "derive"),
        "ppsfda-derive from its sdist": build_wheel(derive_sdist, tmp / "derive-from-sdist"),
    }


def wheel_files(wheel: Path) -> list[str]:
    with zipfile.ZipFile(wheel) as archive:
        return archive.namelist()


def top_level(wheel: Path) -> set[str]:
    """The top-level packages and modules a wheel installs (its files, dist-info aside)."""
    tops = {name.split("/")[0] for name in wheel_files(wheel)}
    return {top.removesuffix(".py") for top in tops if not top.endswith((".dist-info", ".data"))}


def dist_info(wheel: Path, member: str) -> str:
    with zipfile.ZipFile(wheel) as archive:
        (name,) = [n for n in archive.namelist() if n.endswith(f".dist-info/{member}")]
        return archive.read(name).decode()


def commands(wheel: Path) -> set[str]:
    """The names the wheel registers in the entry-point group ``ppsfda.commands``."""
    text = dist_info(wheel, "entry_points.txt")
    group = text.split("[ppsfda.commands]", 1)[1].split("\n[", 1)[0] if "[ppsfda.commands]" in text else ""
    return {line.split("=")[0].strip() for line in group.splitlines() if "=" in line}


def test_the_runtime_wheel_installs_ppsfda_fast_alone(wheels):
    wheel = wheels["ppsfda"]
    assert top_level(wheel) == {"ppsfda_fast"}
    assert "ppsfda_fast/generated/contracts.py" in wheel_files(wheel)
    assert "ppsfda_fast/generated/contracts.h" in wheel_files(wheel)
    assert commands(wheel) == {"plot", "track", "map"}


def test_the_derive_wheel_installs_the_derivation_and_the_tools_under_the_projects_names(wheels):
    wheel = wheels["ppsfda-derive"]
    files = wheel_files(wheel)
    assert top_level(wheel) == {"ppsfda_derive", "ppsfda_tools"}
    assert {"ppsfda_derive/__main__.py", "ppsfda_tools/bench.py"} <= set(files)
    # the data files: the templates and the appendix's transcription
    assert "ppsfda_derive/emit/templates/c/contracts.h.j2" in files
    assert "ppsfda_derive/paper/appendix_eq37.toml" in files
    assert commands(wheel) == set(DERIVE_COMMANDS)
    requires = email.message_from_string(dist_info(wheel, "METADATA")).get_all("Requires-Dist")
    assert {"ppsfda==0.1.0", "sympy==1.14.0"} <= set(requires)


def test_the_derive_sdist_builds_alone(wheels):
    """The ppsfda-derive sdist carries the derivation and the tools, which sit outside its
    folder (``packaging/ppsfda-derive/setup.py`` copies them in; setuptools alone would
    leave them out and still say "Successfully built"): the wheel built from the sdist
    alone ships the same files, commands and requirements as the one built from the
    repository."""
    direct, from_sdist = wheels["ppsfda-derive"], wheels["ppsfda-derive from its sdist"]
    assert top_level(from_sdist) == {"ppsfda_derive", "ppsfda_tools"}
    package_files = [sorted(f for f in wheel_files(w) if ".dist-info/" not in f) for w in (direct, from_sdist)]
    assert package_files[0] == package_files[1]
    assert commands(from_sdist) == commands(direct)
    assert dist_info(from_sdist, "METADATA") == dist_info(direct, "METADATA")


@pytest.fixture(scope="module")
def runtime_venv(tmp_path_factory, wheels) -> Path:
    """A fresh venv with the runtime wheel (and its dependencies) only: its ``bin``."""
    env = tmp_path_factory.mktemp("venv") / "runtime"
    venv.create(env, with_pip=True)
    done = run(env / "bin" / "python", "-m", "pip", "install", "--quiet", wheels["ppsfda"])
    assert done.returncode == 0, done.stderr
    return env / "bin"


def one_line_refusal(done: subprocess.CompletedProcess) -> str:
    assert done.returncode == 2, done.stderr
    assert done.stdout == ""
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("error: "), done.stderr
    assert "Traceback" not in done.stderr
    return done.stderr


def listed_commands(help_text: str) -> set[str]:
    """The command names in the ``Commands:`` section of click's help (indented by two
    spaces; a wrapped description by more)."""
    section = help_text.split("Commands:", 1)[1].splitlines()
    return {line.split()[0] for line in section if line.startswith("  ") and not line.startswith("   ")}


def test_without_ppsfda_derive_the_help_lists_only_what_runs(runtime_venv):
    done = run(runtime_venv / "ppsfda", "--help")
    assert done.returncode == 0, done.stderr
    assert listed_commands(done.stdout) == RUNTIME_COMMANDS
    found = run(runtime_venv / "python", "-c", "import importlib.util as u; print(u.find_spec('derive'))")
    assert found.stdout.strip() == "None"


@pytest.mark.parametrize("command", DERIVE_COMMANDS)
def test_without_ppsfda_derive_its_commands_give_the_install_line(runtime_venv, command):
    stderr = one_line_refusal(run(runtime_venv / "ppsfda", command))
    assert stderr == f"error: {command}: needs ppsfda-derive, which is not installed ({DERIVE_INSTALL})\n"


def test_ppsfda_derive_without_its_dependencies_says_what_it_needs(runtime_venv, wheels, tmp_path):
    """The ppsfda-derive wheel installed (a regular install, here into a folder on
    PYTHONPATH) without SymPy, galgebra and jinja2: its commands are listed and each
    refusal is one line."""
    target = tmp_path / "site"
    done = run(
        runtime_venv / "python", "-m", "pip", "install", "--quiet", "--no-deps", "-t", target, wheels["ppsfda-derive"]
    )
    assert done.returncode == 0, done.stderr
    env = {**os.environ, "PYTHONPATH": str(target)}
    listed = run(runtime_venv / "ppsfda", "--help", env=env)
    assert listed.returncode == 0, listed.stderr
    assert listed_commands(listed.stdout) == RUNTIME_COMMANDS | set(DERIVE_COMMANDS)
    for args in (["python", "-m", "ppsfda_derive"], ["ppsfda", "appendix-diff"]):
        stderr = one_line_refusal(run(runtime_venv / args[0], *args[1:], env=env))
        assert DERIVE_INSTALL in stderr and "No module named" in stderr


@pytest.mark.skipif(importlib.util.find_spec("ppsfda_derive") is None, reason="ppsfda-derive is not installed here")
def test_the_editable_install_serves_the_repository_folders():
    """``make setup`` installs both distributions editable: the code imported is the
    repository's ``derive/`` and ``tools/``, and no package named ``derive``."""
    code = "import ppsfda_derive, ppsfda_tools, importlib.util as u; print(ppsfda_derive.__file__, ppsfda_tools.__file__, u.find_spec('derive'))"
    derive_init, tools_init, plain = run(sys.executable, "-c", code).stdout.split()
    assert Path(derive_init).resolve() == ROOT / "derive" / "__init__.py"
    assert Path(tools_init).resolve() == ROOT / "tools" / "__init__.py"
    assert plain == "None"


def test_a_command_whose_module_is_gone_is_one_line(runtime_venv, tmp_path):
    """A ``ppsfda.commands`` entry point left by a package whose code is gone (here a
    dist-info alone on PYTHONPATH): naming the command, or listing the commands, is one
    line, not a traceback."""
    info = tmp_path / "site" / "gone-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: gone\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[ppsfda.commands]\nbench = ppsfda_gone.bench:bench_command\n")
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    for args in (["bench"], ["--help"]):
        stderr = one_line_refusal(run(runtime_venv / "ppsfda", *args, env=env))
        assert stderr.startswith("error: bench: the command's module cannot be imported (ppsfda_gone.bench:"), stderr
