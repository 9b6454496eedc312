"""One printer and one configuration per backend.

- NumPy: :class:`sympy.printing.numpy.NumPyPrinter`, so a function that needed a
  square root would print ``numpy.sqrt`` and broadcast (every output today is a
  polynomial, so the printed text has no function calls at all).
- C99: small integer powers as products, so the hot path has no ``pow``.

Upper-case symbols are named constants: ``EPS`` (the machine epsilon, ``DBL_EPSILON``
in C) and the contracts (``PPSFDA_<NAME>`` in C); NumPy prints them by name.

The ``_complex`` variants of the C functions are the real ones' printed text, read as C
reads it (:func:`complex_program`): every operation with a complex operand becomes a call
of the complex layer ``src/libppsfda/cplx.h`` (``ppsfda_cmul`` ...), mixed ones where an
operand is real, so each part rounds as C99's ``double complex`` arithmetic rounds it,
and the real subexpressions stay as printed.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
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
    #: whether its functions with complex arguments get a ``_complex`` variant (:func:`complex_program`)
    complex_variants: bool = False


NUMPY = Backend("numpy", ArrayPrinter, "numpy/module.py.j2", "numpy/contracts.py.j2", ".py")
C99 = Backend("c", CPrinter, "c/header.h.j2", "c/contracts.h.j2", ".h", complex_variants=True)
BACKENDS = (NUMPY, C99)


#: the layer's call for each operation, by (left complex, right complex)
_COMPLEX_CALLS = {
    ("+", True, True): "ppsfda_cadd({a}, {b})",
    ("+", True, False): "ppsfda_caddr({a}, {b})",
    ("+", False, True): "ppsfda_caddr({b}, {a})",
    ("-", True, True): "ppsfda_csub({a}, {b})",
    ("-", True, False): "ppsfda_csubr({a}, {b})",
    ("-", False, True): "ppsfda_crsub({a}, {b})",
    ("*", True, True): "ppsfda_cmul({a}, {b})",
    ("*", True, False): "ppsfda_cscale({b}, {a})",
    ("*", False, True): "ppsfda_cscale({a}, {b})",
    ("/", True, True): "ppsfda_cdiv({a}, {b})",
    ("/", True, False): "ppsfda_cdivr({a}, {b})",
    ("/", False, True): "ppsfda_crdiv({a}, {b})",
}
_TOKEN = re.compile(r"\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|[A-Za-z_]\w*|\S")


class _Expression:
    """One C expression of the C printer (numbers, names, calls, ``+ - * /``, unary
    signs, parentheses), parsed with C's precedence and left-to-right association;
    :meth:`parse` gives it as layer calls.  A real subexpression keeps its printed text."""

    def __init__(self, text: str, complex_names: frozenset[str]) -> None:
        self.text = text
        self.complex_names = complex_names
        self.tokens = [(m.start(), m.group()) for m in _TOKEN.finditer(text)]
        self.at = 0

    def parse(self) -> tuple[str, bool]:
        """The expression as layer calls, and whether it is complex."""
        parsed = self._binary("+-")
        if self.at != len(self.tokens):
            raise ValueError(f"unexpected {self._peek()!r} in {self.text!r}")
        return parsed

    def _peek(self) -> str:
        return self.tokens[self.at][1] if self.at < len(self.tokens) else ""

    def _take(self) -> str:
        token = self._peek()
        self.at += 1
        return token

    def _since(self, start: int) -> str:
        """The printed text from token ``start`` to the last one taken."""
        pos, token = self.tokens[self.at - 1]
        return self.text[self.tokens[start][0] : pos + len(token)]

    def _binary(self, operators: str) -> tuple[str, bool]:
        """A left-associated chain of ``operators`` ("+-" over products, "*/" over unary terms)."""
        start = self.at
        operand = self._unary if operators == "*/" else lambda: self._binary("*/")
        text, is_complex = operand()
        while self._peek() and self._peek() in operators:
            op = self._take()
            right, right_complex = operand()
            if is_complex or right_complex:
                text, is_complex = _COMPLEX_CALLS[op, is_complex, right_complex].format(a=text, b=right), True
            else:
                text = self._since(start)
        return text, is_complex

    def _unary(self) -> tuple[str, bool]:
        start = self.at
        if self._peek() in ("-", "+"):
            sign = self._take()
            text, is_complex = self._unary()
            if is_complex:
                return (f"ppsfda_cneg({text})" if sign == "-" else text), True
            return self._since(start), False
        return self._primary()

    def _primary(self) -> tuple[str, bool]:
        start = self.at
        token = self._take()
        if token == "(":
            text, is_complex = self._binary("+-")
            self._expect(")")
            return (text if is_complex else self._since(start)), is_complex
        if not (token[:1].isalnum() or token[:1] in "._"):
            raise ValueError(f"unexpected {token!r} in {self.text!r}")
        if self._peek() == "(":  # a call of a real function: its arguments must be real
            self._take()
            while True:
                if self._binary("+-")[1]:
                    raise ValueError(f"{token}() of a complex argument in {self.text!r}")
                if self._peek() != ",":
                    break
                self._take()
            self._expect(")")
            return self._since(start), False
        return token, token in self.complex_names

    def _expect(self, token: str) -> None:
        if self._take() != token:
            raise ValueError(f"expected {token!r} in {self.text!r}")


def complex_program(
    temporaries: Sequence[tuple[str, str]], results: Sequence[str], complex_args: Sequence[str]
) -> tuple[list[tuple[str, str, str]], list[str]]:
    """The ``_complex`` variant of a C function from its real text: its temporaries as
    ``(C type, name, value)`` (``ppsfda_complex`` where the value depends on a complex
    argument, else ``double``) and its results, all ``ppsfda_complex`` (a real one as
    ``ppsfda_cmake(value, 0.0)``)."""
    complex_names = set(complex_args)
    program = []
    for name, value in temporaries:
        text, is_complex = _Expression(value, frozenset(complex_names)).parse()
        if is_complex:
            complex_names.add(name)
        program.append(("ppsfda_complex" if is_complex else "double", name, text))
    outputs = []
    for value in results:
        text, is_complex = _Expression(value, frozenset(complex_names)).parse()
        outputs.append(text if is_complex else f"ppsfda_cmake({text}, 0.0)")
    return program, outputs
