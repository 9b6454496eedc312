"""Emission: the spec of a generated function, one printer per backend, the templates,
and the contracts shared by Python and C."""
