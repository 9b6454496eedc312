"""What a generated function is, and its shared subexpressions.

A :class:`Function` is arguments, outputs and a docstring; :func:`lower` runs its
outputs through :func:`sympy.cse` together and counts the operations that will be
printed.  Arguments are grouped: the leading unknowns (``t2``, ``k3``...) and one
named group of design quantities (the paper base's parameters, or the universal
invariants), which the contracts (:mod:`ppsfda_derive.emit.contracts`) publish by name.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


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
    #: a given evaluation order (``(name, expression)`` steps in the arguments and the earlier
    #: names; ``outputs`` are over them), printed as it is, without ``cse``: for code whose
    #: rounding is counted operation by operation (``ppsfda_derive.model.distance_equations``)
    program: tuple[tuple[sp.Symbol, sp.Expr], ...] | None = None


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
    """Share common subexpressions among the outputs of ``function`` (``sympy.cse``), or
    take its given program."""
    if function.program is not None:
        return Lowered(function, function.program, function.outputs)
    temporaries, results = sp.cse(list(function.outputs), symbols=sp.numbered_symbols("x"), order="canonical")
    return Lowered(function, tuple(temporaries), tuple(results))


@dataclass(frozen=True)
class Module:
    """One generated module: its functions and the argument group they share."""

    name: str
    doc: str
    functions: tuple[Function, ...]
    #: (contract name, symbols): the design quantities every function takes after its unknowns
    group: tuple[str, tuple[sp.Symbol, ...]]
    #: named constants the functions print (upper-case symbols): ``EPS``, the machine epsilon,
    #: and contracts (``PPSFDA_<NAME>`` in C, imported from ``contracts`` in NumPy)
    constants: tuple[str, ...] = ()
