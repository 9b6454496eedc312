"""Symbolic derivation of the 3-PPS forward-displacement octic (Huang, Ma, Su 2019).

The data flows one way: :mod:`ppsfda_derive.algebra` (G(4,1) on galgebra) ->
:mod:`ppsfda_derive.construction` (the paper's Sec. 4, one function per equation) ->
:mod:`ppsfda_derive.octic` (Eqs. 34-37) -> :mod:`ppsfda_derive.emit` (shared subexpressions,
Jinja templates) -> ``generated/``.
"""
