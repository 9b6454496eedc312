"""Comparisons of batch results and written outputs, byte for byte."""

from __future__ import annotations

from dataclasses import fields as dataclass_fields

import numpy as np

from ppsfda_fast import load_mechanism
from ppsfda_fast.api import output
from ppsfda_fast.api.batch import BatchResult


def example1_rows(rows: int, seed: int):
    """Example 1 and ``rows`` random inputs around its own."""
    mech = load_mechanism("example1")
    return mech, mech.inputs + np.random.default_rng(seed).uniform(-1, 1, (rows, 3))


def assert_same_result(a: BatchResult, b: BatchResult) -> None:
    """Every field equal byte for byte (NaNs and signed zeros too); extras None on both or neither."""
    for f in dataclass_fields(BatchResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if x is None or y is None:  # an extra neither computed
            assert x is None and y is None, f.name
            continue
        assert x.shape == y.shape and x.dtype == y.dtype, f.name
        if x.dtype == object:
            assert np.array_equal(x, y), f.name
        else:
            assert x.tobytes() == y.tobytes(), f.name


def assert_holds(data: dict[str, np.ndarray], reference: BatchResult, names=output.DEFAULT_FIELDS) -> None:
    """A written output holds exactly ``names`` of ``reference``, as the writers write them."""
    assert sorted(data) == sorted(names)
    for name in names:
        expected = output.field_rows(reference, name)
        assert data[name].dtype == expected.dtype and data[name].shape == expected.shape, name
        assert data[name].tobytes() == expected.tobytes(), name
