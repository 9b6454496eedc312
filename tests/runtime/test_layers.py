"""The layers (docs/architecture.md): the runtime needs numpy, click and python-flint only.

- Every module of the runtime package imports, and ``ppsfda solve`` solves and proves
  every row (the hard ones included), in a subprocess where SymPy, galgebra, jinja2,
  matplotlib, SciPy, ``ppsfda_derive`` and ``ppsfda_tools`` cannot be imported; ``ppsfda solve``
  imports none of them; ``ppsfda appendix-diff`` without SymPy (or without ppsfda-derive)
  says what it needs.
- The sources, read with ``ast``: no runtime module imports ``ppsfda_derive`` or
  ``ppsfda_tools`` at module level (only the CLI may, inside a command); nothing under
  ``src/``, ``tools/`` or ``derive/`` touches ``sys.path``; the distinctive tolerances of
  the contracts are not repeated as literals in the runtime or the tools, nor ``#define``d
  or written as literals in the C sources.
"""

from __future__ import annotations

import ast
import json
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ppsfda_fast.cli.support import DERIVE_INSTALL
from ppsfda_fast.generated import contracts
from ppsfda_fast.generated.contracts import RESIDUAL_TOL

ROOT = Path(__file__).resolve().parents[2]
RUNTIME = ROOT / "src" / "ppsfda_fast"
#: what the runtime must never need: the dependencies of ppsfda-derive, the plot extra, the layers above it
BLOCKED = ("sympy", "galgebra", "jinja2", "matplotlib", "scipy", "ppsfda_derive", "ppsfda_tools")
#: the layers above the runtime (docs/architecture.md: the distribution ppsfda-derive)
UPPER_LAYERS = ("ppsfda_derive", "ppsfda_tools")


def _blocking(*lines: str) -> str:
    """A program that blocks ``BLOCKED`` (any import of them raises ImportError), then runs ``lines``."""
    return "\n".join(["import sys", f"for name in {BLOCKED!r}:", "    sys.modules[name] = None", *lines, ""])


def run_python(code: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -c code args`` in ``cwd`` (not the checkout: only installed packages import)."""
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd)


# --- the runtime alone --------------------------------------------------------------------------


def runtime_modules() -> list[str]:
    """Every module of the runtime package, found by pkgutil in src/ppsfda_fast (the C
    extension too where it is built in place) and generated/ (installed as
    ``ppsfda_fast.generated``), without importing any."""
    names = ["ppsfda_fast", "ppsfda_fast.generated"]

    def walk(folder: Path, prefix: str) -> None:
        for info in pkgutil.iter_modules([str(folder)]):
            names.append(prefix + info.name)
            if info.ispkg:
                walk(folder / info.name, f"{prefix}{info.name}.")

    walk(RUNTIME, "ppsfda_fast.")
    walk(ROOT / "generated", "ppsfda_fast.generated.")
    return sorted(set(names))


#: imports each module named in argv[1]; a ``__main__`` module runs its program, here
#: with ``solve --help`` (output discarded), and must exit with 0
IMPORT_EACH = _blocking(
    "import contextlib, importlib, io, json",
    "failed = {}",
    "for name in json.loads(sys.argv[1]):",
    "    main = name.endswith('.__main__')",
    "    sys.argv = ['ppsfda', 'solve', '--help'] if main else sys.argv",
    "    try:",
    "        with contextlib.redirect_stdout(io.StringIO()):",
    "            importlib.import_module(name)",
    "    except SystemExit as exc:",
    "        if not main or exc.code not in (0, None):",
    "            failed[name] = f'SystemExit: {exc.code}'",
    "    except BaseException as exc:",
    "        failed[name] = f'{type(exc).__name__}: {exc}'",
    "print(json.dumps(failed))",
)


def test_every_runtime_module_imports_with_the_extras_and_upper_layers_blocked(tmp_path):
    modules = runtime_modules()
    expected = {
        "ppsfda_fast.cli.main",
        "ppsfda_fast.cli.viz_commands",
        "ppsfda_fast.viz.plot",
        "ppsfda_fast.engine.certify",
        "ppsfda_fast.api.batch",
        "ppsfda_fast.generated.contracts",
        "ppsfda_fast.generated.cga_octic",
    }
    assert expected <= set(modules), "the walk missed modules"
    out = run_python(IMPORT_EACH, json.dumps(modules), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == {}, f"modules that need {', '.join(BLOCKED)}: {out.stdout}"


SOLVE_EXAMPLE2 = """
import atexit, json, sys
atexit.register(lambda: print("MODULES " + json.dumps(sorted(sys.modules))))
from ppsfda_fast.cli.main import main
main(["solve", "example2"])
"""


def test_solve_command_imports_no_extra_and_no_upper_layer(tmp_path):
    """``ppsfda solve example2`` loads neither the tools, the derivation, nor the
    plot extra and the dependencies of ppsfda-derive (the modules loaded, printed at exit)."""
    out = run_python(SOLVE_EXAMPLE2, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "example2: 8 real assembly mode(s)" in out.stdout
    modules = json.loads(out.stdout.splitlines()[-1].removeprefix("MODULES "))
    assert "ppsfda_fast.cli.main" in modules and "ppsfda_fast.engine.modes" in modules
    loaded = sorted(m for m in modules if m.split(".")[0] in BLOCKED)
    assert not loaded, f"ppsfda solve loaded {loaded}"


SOLVE_BLOCKED = _blocking(
    "from ppsfda_fast.cli.main import main",
    'sys.argv = ["ppsfda", "solve", "example2", "--json", *sys.argv[1:]]',
    "main()",
)


def run_blocked(tmp_path, *args: str) -> dict:
    out = run_python(SOLVE_BLOCKED, *args, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_solver_runs_with_the_extras_unimportable(tmp_path):
    result = run_blocked(tmp_path)
    assert len(result["roots"]) == 8
    assert len(result["solutions"]) == 8
    assert max(s["residual"] for s in result["solutions"]) < RESIDUAL_TOL


@pytest.mark.parametrize("inputs, modes", [(("100", "100", "100"), 8), (("0", "0", "0"), 8), (("10", "10", "10"), 8)])
@pytest.mark.parametrize("certify", [False, True])
def test_hard_rows_are_decided_without_the_derivation(tmp_path, inputs, modes, certify):
    """Symmetric and far inputs of Example 2 (0 or 6 modes were reported, and --certify
    answered 'certified: false', when python-flint was optional and absent)."""
    result = run_blocked(tmp_path, "--l", *inputs, *(["--certify"] if certify else []))
    assert len(result["solutions"]) == modes
    assert result["certified"] is certify


APPENDIX_WITHOUT_SYMPY = """
import sys
sys.modules["sympy"] = None
from ppsfda_fast.cli.main import main
main(["appendix-diff"])
"""


def test_appendix_diff_without_sympy_says_what_it_needs(tmp_path):
    out = run_python(APPENDIX_WITHOUT_SYMPY, cwd=tmp_path)
    assert out.returncode == 2
    assert out.stdout == ""
    assert out.stderr.count("\n") == 1 and DERIVE_INSTALL in out.stderr


# --- the sources, read with ast -----------------------------------------------------------------


def python_files(*folders: Path) -> list[Path]:
    return sorted(p for folder in folders for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


def relative(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def scopes(tree: ast.AST):
    """``(node, function)`` for every node: ``function`` is the qualified name of the
    innermost enclosing function (``None`` at module level, class bodies included)."""
    stack: list[tuple[ast.AST, str | None, str]] = [(tree, None, "")]
    while stack:
        node, function, prefix = stack.pop()
        yield node, function
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                name = getattr(child, "name", "<lambda>")
                stack.append((child, prefix + name, prefix + name + "."))
            elif isinstance(child, ast.ClassDef):
                stack.append((child, function, prefix + child.name + "."))
            else:
                stack.append((child, function, prefix))


def imported_modules(node: ast.AST) -> list[str]:
    """The absolute modules ``node`` imports: import statements, and
    ``importlib.import_module`` / ``__import__`` called with a literal name."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if isinstance(node, ast.ImportFrom):
        return [node.module] if node.module and node.level == 0 else []
    if isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
        func = node.func
        name = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else ""
        if name in ("import_module", "__import__") and isinstance(node.args[0].value, str):
            return [node.args[0].value]
    return []


def upper_layer_imports(files: list[Path]) -> list[str]:
    """Imports of ``ppsfda_derive`` or ``ppsfda_tools`` in runtime modules, at module level or in a
    function: none (the upper layers' commands are plugins, found by entry point)."""
    found = []
    for path in files:
        for node, function in scopes(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            for module in imported_modules(node):
                if module.split(".")[0] in UPPER_LAYERS:
                    where = f"in {function}()" if function else "at module level"
                    found.append(f"{relative(path)}:{node.lineno}: imports {module} {where}")
    return found


def test_runtime_imports_no_upper_layer():
    files = python_files(RUNTIME)
    assert len(files) > 20
    assert upper_layer_imports(files) == []


def sys_path_uses(files: list[Path]) -> list[str]:
    """Every use of ``sys.path`` (any alias of ``sys``), ``from sys import path``,
    ``site.addsitedir`` and ``PYTHONPATH``."""
    found = []
    for path in files:
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        aliases = {"sys"} | {
            a.asname
            for n in ast.walk(tree)
            if isinstance(n, ast.Import)
            for a in n.names
            if a.name == "sys" and a.asname
        }
        for node in ast.walk(tree):
            hit = (
                (
                    isinstance(node, ast.Attribute)
                    and node.attr == "path"
                    and isinstance(node.value, ast.Name)
                    and node.value.id in aliases
                )
                or (
                    isinstance(node, ast.ImportFrom)
                    and node.module == "sys"
                    and any(a.name == "path" for a in node.names)
                )
                or (isinstance(node, ast.Attribute) and node.attr == "addsitedir")
                or (isinstance(node, ast.Constant) and node.value == "PYTHONPATH")
            )
            if hit:
                found.append(f"{relative(path)}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_nothing_manipulates_sys_path():
    files = python_files(ROOT / "src", ROOT / "tools", ROOT / "derive")
    assert len(files) > 40
    assert sys_path_uses(files) == []


#: contract floats too common to be told from other numbers (1/2, 8); every other float of
#: the contracts is distinctive
COMMON_FLOATS = {"INVERSE_DEFECT_MAX", "LIPSCHITZ", "H_MAX"}


def contract_tolerances() -> dict[float, str]:
    """The distinctive float values of the contracts -> their names."""
    values: dict[float, list[str]] = {}
    for name, value in vars(contracts).items():
        if name.isupper() and isinstance(value, float) and name not in COMMON_FLOATS:
            values.setdefault(value, []).append(name)
    return {value: " = ".join(sorted(names)) for value, names in values.items()}


def test_the_distinctive_tolerances_include_those_of_the_checks():
    """The scans below look for every distinctive float of the contracts; among them at
    least these (a contract added later is looked for too)."""
    assert set(contract_tolerances()) >= {1e-10, 1e-12, 1e150, 1e6, 1e-6, 1e-7, 1e-9, 1e-300, 2.0**-50}


def _number(node: ast.AST) -> float | int | None:
    """The value of a literal number, or of a constant expression of them (``2**-50``)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float) and not isinstance(node.value, bool):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        value = _number(node.operand)
        return None if value is None else -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow | ast.Mult | ast.Div):
        left, right = _number(node.left), _number(node.right)
        if left is None or right is None or (isinstance(node.op, ast.Pow) and abs(right) > 1100):
            return None
        try:
            return (
                left**right
                if isinstance(node.op, ast.Pow)
                else left * right
                if isinstance(node.op, ast.Mult)
                else left / right
            )
        except (ArithmeticError, ValueError):
            return None
    return None


def tolerance_literals(files: list[Path]) -> list[tuple[str, str | None, float, str]]:
    """``(file, function, value, source)`` of every float literal (or constant expression)
    equal to a distinctive tolerance of the contracts."""
    wanted = contract_tolerances()
    found = []
    for path in files:
        text = path.read_text(encoding="utf-8")
        for node, function in scopes(ast.parse(text, str(path))):
            value = _number(node)
            if isinstance(value, float) and value in wanted:
                found.append((relative(path), function, value, ast.get_source_segment(text, node) or ""))
    return found


#: Literals equal to a contract tolerance that are not that tolerance, each named and
#: reported (not silently whitelisted): (file, function, value) -> why.  A new literal
#: fails the test, and so does an entry that no longer occurs.
KNOWN_LITERALS = {
    (
        "src/ppsfda_fast/viz/plot.py",
        "_draw_mode",
        1e-09,
    ): "a drawing tolerance: labels of points that coincide in the picture",
    ("src/ppsfda_fast/viz/plot.py", "_cube", 1e-09): "a drawing size: the smallest half-width of the plotted cube",
    ("tools/bench.py", None, 1e-300): "data, not the floor TINY: an entry of A in the exact path's latency family",
    ("tools/bench.py", "_duration", 1e-06): "unit: microseconds",
    ("tools/core_bench.py", None, 16.0): "a speed goal of issue 18 (16x the old core in raster order), not a tolerance",
    ("tools/bench.py", "_duration", 1e-09): "unit: nanoseconds",
    ("tools/reproduction.py", "_timings_section", 1000000.0): "unit: microseconds",
    ("tools/sweep.py", "format_report", 1000000.0): "unit: microseconds",
    ("tools/sweep.py", "format_summary", 1000000.0): "unit: microseconds",
    ("tools/targets.py", "measure_targets", 1000000.0): "unit: microseconds",
}


def test_contract_tolerances_are_not_repeated_as_literals():
    found = tolerance_literals(python_files(RUNTIME, ROOT / "tools"))
    names = contract_tolerances()
    new = [
        f"{f}:{fn or '<module>'}: {src} (the value of {names[v]})"
        for f, fn, v, src in found
        if (f, fn, v) not in KNOWN_LITERALS
    ]
    assert not new, "contract tolerances written as literals (use ppsfda_fast.generated.contracts):\n" + "\n".join(new)
    stale = set(KNOWN_LITERALS) - {(f, fn, v) for f, fn, v, _ in found}
    assert not stale, f"KNOWN_LITERALS entries that no longer occur: {sorted(stale)}"


C_SOURCES = ("src/libppsfda/*.c", "src/libppsfda/*.h", "src/fastmodes/*.c")
#: comments and string or character literals (blanked before the C sources are scanned)
C_COMMENT_OR_STRING = re.compile(r"/\*.*?\*/|//[^\n]*|\"(?:\\.|[^\"\\\n])*\"|'(?:\\.|[^'\\\n])*'", re.S)
#: a C floating literal (decimal with a point or an exponent, or hexadecimal with p)
C_FLOAT = re.compile(
    r"(?<![\w.])(0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)[pP][+-]?\d+"
    r"|(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)[fFlL]?(?![\w.])"
)
C_DEFINE = re.compile(r"^[ \t]*#[ \t]*define[ \t]+(\w+)", re.M)


def contracts_h_names() -> set[str]:
    """The macros and enumerators that generated/contracts.h defines, with and without
    their ``PPSFDA_`` prefix."""
    text = C_COMMENT_OR_STRING.sub(" ", (ROOT / "generated" / "contracts.h").read_text(encoding="utf-8"))
    names = set(C_DEFINE.findall(text)) - {"PPSFDA_CONTRACTS_H"}
    for body in re.findall(r"enum\s+\w+\s*\{(.*?)\}", text, re.S):
        names |= set(re.findall(r"(\w+)\s*(?:=[^,]*)?(?:,|$)", body.strip()))
    return names | {n.removeprefix("PPSFDA_") for n in names}


def c_problems(files: list[Path]) -> list[str]:
    """``#define`` of a contracts.h name, or a literal equal to a distinctive contract
    tolerance, in the C sources (comments and strings aside)."""
    defined, wanted = contracts_h_names(), contract_tolerances()
    found = []
    for path in files:
        text = C_COMMENT_OR_STRING.sub(lambda m: re.sub(r"[^\n]", " ", m.group()), path.read_text(encoding="utf-8"))
        for match in C_DEFINE.finditer(text):
            if match.group(1) in defined:
                line = text.count("\n", 0, match.start()) + 1
                found.append(f"{relative(path)}:{line}: #define {match.group(1)} (contracts.h defines it)")
        for match in C_FLOAT.finditer(text):
            token = match.group(1)
            value = float.fromhex(token) if token[:2].lower() == "0x" else float(token)
            if value in wanted:
                line = text.count("\n", 0, match.start()) + 1
                found.append(f"{relative(path)}:{line}: {match.group()} (the value of {wanted[value]})")
    return found


def test_c_sources_do_not_repeat_the_contracts():
    files = sorted(p for pattern in C_SOURCES for p in ROOT.glob(pattern))
    assert {p.name for p in files} >= {"ppsfda.c", "ppsfda.h", "fastmodes.c"}
    assert {"PPSFDA_TINY", "TINY", "PPSFDA_PATH_EXACT", "DEGENERATE_COPLANAR"} <= contracts_h_names()
    assert c_problems(files) == []


@pytest.mark.parametrize("project", [".", "packaging/ppsfda-derive"], ids=["ppsfda", "ppsfda-derive"])
def test_every_package_directory_is_declared(root, project):
    """``pip install .`` warns "Package ... is absent from the packages configuration" for a
    directory of installed files that pyproject.toml does not list: every directory with
    files under the installed trees is a declared package, in both distributions (the
    runtime, and ppsfda-derive, whose folders are ``derive/`` and ``tools/``)."""
    import tomllib

    base = (root / project).resolve()
    tool = tomllib.loads((base / "pyproject.toml").read_text())["tool"]
    declared = set(tool["setuptools"]["packages"])
    # ppsfda-derive's package-dir is made by its setup.py from its folders at the repository's top
    folders = tool.get("ppsfda-derive", {}).get("folders", {})
    package_dir = tool["setuptools"].get("package-dir") or {p: f"../../{f}" for p, f in folders.items()}
    assert package_dir, "no package-dir"
    for package, folder in package_dir.items():
        tree = (base / folder).resolve()
        for path in tree.rglob("*"):
            if path.is_dir() and "__pycache__" not in path.parts and any(p.is_file() for p in path.iterdir()):
                name = ".".join([package, *path.relative_to(tree).parts])
                assert name in declared, f"{name} ({path.relative_to(root)}) is not in [tool.setuptools] packages"
