"""Shared subexpressions, operation counts and the Jinja templates.

Each generated function is a :class:`Function`: arguments, outputs and a
docstring.  Its outputs are run through :func:`sympy.cse` together, the operation
count of what is printed is recorded, and one template per target renders the
module: ``templates/numpy/module.py.j2`` and ``templates/c/header.h.j2``.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import jinja2
import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.pycode import PythonCodePrinter

TEMPLATES = Path(__file__).parent / "templates"
COMMAND = "make derive  (python -m derive --out generated)"


@dataclass(frozen=True)
class Function:
    """One generated function: ``outputs`` as expressions in ``args``."""

    name: str
    args: tuple[sp.Symbol, ...]
    outputs: tuple[sp.Expr, ...]
    doc: str
    #: arguments that may be complex: the C header also gets ``<name>_complex``, in
    #: ``double complex`` for these arguments, the temporaries and the outputs
    complex_args: tuple[sp.Symbol, ...] = ()


@dataclass(frozen=True)
class Lowered:
    """A function after common-subexpression elimination, ready to print."""

    function: Function
    temporaries: tuple[tuple[sp.Symbol, sp.Expr], ...]
    results: tuple[sp.Expr, ...]

    @property
    def operations(self) -> int:
        """Arithmetic operations (additions, multiplications, powers, divisions) printed."""
        return sum(sp.count_ops(e) for _, e in self.temporaries) + sum(sp.count_ops(e) for e in self.results)


def lower(function: Function) -> Lowered:
    """Share common subexpressions among the outputs of ``function`` (``sympy.cse``)."""
    temporaries, results = sp.cse(list(function.outputs), symbols=sp.numbered_symbols("x"), order="canonical")
    return Lowered(function, tuple(temporaries), tuple(results))


class _CPrinter(C99CodePrinter):
    """C99 with small integer powers written as products (no ``pow`` in the hot path)."""

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 1 < abs(int(exp)) <= 8:
            product = "*".join([self.parenthesize(base, 100)] * abs(int(exp)))
            return f"({product})" if exp > 0 else f"(1.0/({product}))"
        return super()._print_Pow(expr)


def _render(template_name: str, **context: object) -> str:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        undefined=jinja2.StrictUndefined,
    )
    return env.get_template(template_name).render(**context)


def _context(module: str, doc: str, functions: Sequence[Function], printer: object, template: str) -> dict:
    lowered = [lower(f) for f in functions]
    return {
        "module": module,
        "doc": doc,
        "template": template,
        "command": COMMAND,
        "sympy_version": sp.__version__,
        "operations": sum(f.operations for f in lowered),
        "has_complex": any(f.function.complex_args for f in lowered),
        "functions": [
            {
                "name": f.function.name,
                "doc": f.function.doc,
                "args": [str(a) for a in f.function.args],
                "complex_args": [str(a) for a in f.function.complex_args],
                "operations": f.operations,
                "temporaries": [(str(s), printer.doprint(e)) for s, e in f.temporaries],
                "results": [printer.doprint(e) for e in f.results],
            }
            for f in lowered
        ],
    }


def render_numpy(module: str, doc: str, functions: Sequence[Function]) -> str:
    """The NumPy module: functions that broadcast over arrays of their arguments."""
    template = "numpy/module.py.j2"
    return _render(template, **_context(module, doc, functions, PythonCodePrinter(), template))


def render_c(module: str, doc: str, functions: Sequence[Function]) -> str:
    """The C99 header: ``static inline`` functions needing only ``math.h``."""
    template = "c/header.h.j2"
    return _render(template, **_context(module, doc, functions, _CPrinter(), template))


def render_package_init(modules: Mapping[str, str]) -> str:
    """``generated/__init__.py``: names the generated modules."""
    template = "numpy/package_init.py.j2"
    return _render(template, template=template, command=COMMAND, sympy_version=sp.__version__, modules=modules)


def write_tree(files: Mapping[str, str], out_dir: Path) -> None:
    """Write ``files`` (relative name to text) under ``out_dir``, byte for byte."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, text in sorted(files.items()):
        (out_dir / name).write_bytes(text.encode("utf-8"))


def diff_tree(files: Mapping[str, str], out_dir: Path) -> str:
    """Unified diff from what ``out_dir`` holds to ``files``; empty when equal."""
    chunks = []
    expected_names = set(files)
    present = {p.name for p in out_dir.iterdir() if p.is_file()} if out_dir.exists() else set()
    for name in sorted(expected_names | present):
        old = (out_dir / name).read_text(encoding="utf-8") if name in present else ""
        new = files.get(name, "")
        if old != new:
            chunks.extend(
                difflib.unified_diff(
                    old.splitlines(keepends=True),
                    new.splitlines(keepends=True),
                    fromfile=f"{out_dir.name}/{name} (checked in)",
                    tofile=f"{out_dir.name}/{name} (derived now)",
                )
            )
    return "".join(chunks)
