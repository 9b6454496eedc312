"""One printer and one configuration per backend.

- NumPy: :class:`sympy.printing.numpy.NumPyPrinter`, so a function that needed a
  square root would print ``numpy.sqrt`` and broadcast (every output today is a
  polynomial, so the printed text has no function calls at all).
- C99: small integer powers as products, so the hot path has no ``pow``.

Upper-case symbols are named constants: ``EPS`` (the machine epsilon, ``DBL_EPSILON``
in C) and the contracts (``PPSFDA_<NAME>`` in C); NumPy prints them by name.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter


class CPrinter(C99CodePrinter):
    """C99 with small integer powers written as products (no ``pow`` in the hot path)."""

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 1 < abs(int(exp)) <= 8:
            product = "*".join([self.parenthesize(base, 100)] * abs(int(exp)))
            return f"({product})" if exp > 0 else f"(1.0/({product}))"
        return super()._print_Pow(expr)

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        if expr.name == "EPS":
            return "DBL_EPSILON"
        if expr.name.isupper():
            return f"PPSFDA_{expr.name}"
        return super()._print_Symbol(expr)


class ArrayPrinter(NumPyPrinter):
    """NumPy, with integer powers kept integer (``x**(-2)``, not ``x**(-2.0)``)."""

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exp = expr.as_base_exp()
        if exp.is_Integer:
            return self._hprint_Pow(expr, rational=True)
        return super()._print_Pow(expr, rational=rational)


@dataclass(frozen=True)
class Backend:
    """A target language: its printer, the template of a module, and its file suffix."""

    name: str
    printer: type
    module_template: str
    contracts_template: str
    suffix: str


NUMPY = Backend("numpy", ArrayPrinter, "numpy/module.py.j2", "numpy/contracts.py.j2", ".py")
C99 = Backend("c", CPrinter, "c/header.h.j2", "c/contracts.h.j2", ".h")
BACKENDS = (NUMPY, C99)
