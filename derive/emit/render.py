"""Rendering: the Jinja templates, and writing or diffing the generated tree.

Every generated file starts with the do-not-edit banner of ``templates/_header.j2``
(its template, the command that made it, the SymPy version and the operation count).
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

import jinja2
import sympy as sp
from sympy.printing.codeprinter import CodePrinter

from ppsfda_derive.emit import contracts
from ppsfda_derive.emit.printers import Backend, complex_program
from ppsfda_derive.emit.spec import Lowered, Module, lower

TEMPLATES = Path(__file__).parent / "templates"
COMMAND = "make derive  (python -m ppsfda_derive --out generated)"
NO_ARITHMETIC = "0 (no arithmetic)"
PACKAGE_INIT_TEMPLATE = "numpy/package_init.py.j2"


def _render(template_name: str, **context: object) -> str:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        undefined=jinja2.StrictUndefined,
    )
    env.filters["py"] = repr
    common = {"command": COMMAND, "sympy_version": sp.__version__, "template": template_name}
    return env.get_template(template_name).render(**common, **context)


def render_module(module: Module, backend: Backend) -> str:
    """One generated module for ``backend``: its functions after ``cse``."""
    printer = backend.printer()
    lowered = [lower(f) for f in module.functions]
    total = sum(f.operations for f in lowered)
    summary = f"{total} (" + ", ".join(f"{f.function.name} {f.operations}" for f in lowered) + ")"
    return _render(
        backend.module_template,
        module=module.name,
        doc=module.doc,
        group=module.group[0],
        operation_summary=summary,
        has_complex=any(f.function.complex_args for f in lowered),
        needs=_needs(module, any(f.function.complex_args for f in lowered)),
        machine_epsilon="EPS" in module.constants,
        contracts=[c for c in module.constants if c != "EPS"],
        functions=[_printed(f, printer, backend.complex_variants) for f in lowered],
    )


def _printed(f: Lowered, printer: CodePrinter, complex_variants: bool) -> dict[str, object]:
    """The template's view of one lowered function: its text, and with ``complex_variants``,
    where it has complex arguments, its ``_complex`` variant's (:func:`complex_program`)."""
    temporaries = [(str(s), printer.doprint(e)) for s, e in f.temporaries]
    results = [printer.doprint(e) for e in f.results]
    complex_args = [str(a) for a in f.function.complex_args]
    complex_temporaries, complex_results = (
        complex_program(temporaries, results, complex_args) if complex_variants and complex_args else ([], [])
    )
    return {
        "name": f.function.name,
        "doc": f.function.doc,
        "args": [str(a) for a in f.function.args],
        "complex_args": complex_args,
        "operations": f.operations,
        "temporaries": temporaries,
        "results": results,
        "complex_temporaries": complex_temporaries,
        "complex_results": complex_results,
    }


def _needs(module: Module, has_complex: bool) -> str:
    """What a C header of ``module`` includes, in words."""
    needs = ["<math.h>", *(["<float.h>"] if "EPS" in module.constants else [])]
    needs += [
        *(["cplx.h"] if has_complex else []),
        *(["contracts.h"] if any(c != "EPS" for c in module.constants) else []),
    ]
    return ", ".join(needs[:-1]) + " and " + needs[-1] if len(needs) > 1 else needs[0]


CONTRACTS_DOC = (
    "Contracts shared by the Python runtime and the C solver: constants and tolerances, "
    "row status, path and degenerate codes, the side order, and the argument names of "
    "every generated function.  Their one source is derive/emit/contracts.py."
)


def _c_value(value: int | float | str | tuple) -> str:
    """A constant as C writes it: a string as a literal, a tuple as an initializer list."""
    if isinstance(value, tuple):
        return "{ " + ", ".join(_c_value(v) for v in value) + " }"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(float(value)) if isinstance(value, float) else str(value)


def render_contracts(modules: Sequence[Module], backend: Backend) -> str:
    """``contracts.py`` or ``contracts.h``: :mod:`ppsfda_derive.emit.contracts` and the argument
    names of ``modules``' functions."""
    groups = {}
    for m in modules:
        name, symbols = m.group
        groups[name] = {
            "name": name,
            "prefix": name.split("_")[0],
            "doc": f"the design arguments of generated/{m.name}",
            "args": [str(s) for s in symbols],
        }
    row_names = [m.name for m in next(g for g in contracts.CODES if g.name == "ROW").members]
    degenerate = next(g for g in contracts.CODES if g.name == "DEGENERATE").members
    return _render(
        backend.contracts_template,
        doc=CONTRACTS_DOC,
        operation_summary=NO_ARITHMETIC,
        constants=[
            {
                "name": c.name,
                "doc": c.doc,
                "c": c.c,
                "py": repr(c.value),
                "c_value": _c_value(c.value) if c.c else None,
            }
            for c in contracts.CONSTANTS
        ],
        sides=repr(contracts.SIDES),
        sides_list=contracts.SIDES,
        sides_doc=contracts.SIDES_DOC,
        codes=contracts.CODES,
        degenerate=degenerate,
        row_degenerate=[contracts.ROW_DEGENERATE[name] for name in row_names],
        groups=list(groups.values()),
        arguments=[(f"{m.name}.{f.name}", tuple(str(a) for a in f.args)) for m in modules for f in m.functions],
    )


def render_package_init(modules: Mapping[str, str]) -> str:
    """``generated/__init__.py``: names the generated modules."""
    return _render(PACKAGE_INIT_TEMPLATE, operation_summary=NO_ARITHMETIC, modules=modules)


def write_tree(files: Mapping[str, str], out_dir: Path) -> None:
    """Write ``files`` (relative name to text) under ``out_dir``, byte for byte."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, text in sorted(files.items()):
        (out_dir / name).write_bytes(text.encode("utf-8"))


def diff_tree(files: Mapping[str, str], out_dir: Path) -> str:
    """Unified diff from what ``out_dir`` holds to ``files``; empty when equal."""
    chunks = []
    present = {p.name for p in out_dir.iterdir() if p.is_file()} if out_dir.exists() else set()
    for name in sorted(set(files) | present):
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
