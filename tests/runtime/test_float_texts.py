"""``repr`` of doubles in C (``src/fastmodes/float_repr.c``, for the JSON of ``ppsfda track``):
the same text as Python's ``repr`` on every value, decided by integers on nearly every value
of the range it takes, and CPython's own where it is left to it."""

from __future__ import annotations

import numpy as np
import pytest

from ppsfda_fast.engine import compiled

pytestmark = pytest.mark.skipif(not compiled.AVAILABLE, reason="the compiled extension is not built")
TWO53 = 2.0**53


def fast():
    from ppsfda_fast.engine import _fastmodes

    return _fastmodes


def reprs(values: np.ndarray) -> list[str]:
    return list(map(repr, values.tolist()))


def families() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20190325)
    n = 100_000
    short = [float(f"{v:.{k}f}") for v, k in zip(rng.uniform(-100, 100, n), rng.integers(0, 8, n))]
    big = rng.integers(2**33, 2**53, n).astype(np.float64) / 2.0 ** rng.integers(0, 4, n)  # .5, .25, .125: ties
    powers10 = 10.0 ** np.arange(-6, 18)
    powers2 = 2.0 ** np.arange(-20, 60)
    return {
        "poses: uniform 1 to 10": rng.uniform(1, 10, n),
        "log-uniform 1e-4 to 2^53, both signs": 10 ** rng.uniform(-4, np.log10(TWO53), n) * rng.choice([-1, 1], n),
        "random bits (every exponent, NaN)": rng.integers(0, 2**64, n, dtype=np.uint64).view(np.float64),
        "short decimals": np.array(short),
        "integers": rng.integers(-(2**53), 2**53, n).astype(np.float64),
        "halves, quarters, eighths of large integers (ties)": big,
        "powers of 10 and their neighbours": np.concatenate(
            [powers10, np.nextafter(powers10, 0), np.nextafter(powers10, np.inf)]
        ),
        "powers of 2 and their neighbours": np.concatenate(
            [powers2, np.nextafter(powers2, 0), np.nextafter(powers2, np.inf)]
        ),
        "the range's ends and specials": np.array(
            [1e-4, np.nextafter(1e-4, 0), np.nextafter(1e-4, 1), TWO53, np.nextafter(TWO53, 0), TWO53 + 2, 0.0, -0.0]
            + [np.inf, -np.inf, np.nan, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 1200.0, 1e15, 0.1]
        ),
    }


@pytest.mark.parametrize("name", sorted(families()))
def test_the_texts_are_repr(name):
    values = families()[name]
    assert fast().float_texts(values, 0, 0) == reprs(values)


@pytest.mark.parametrize(
    "name", ["poses: uniform 1 to 10", "log-uniform 1e-4 to 2^53, both signs", "integers", "short decimals"]
)
def test_nearly_every_value_in_range_is_decided_by_integers(name):
    """A formatter that left every value to CPython would pass the test above: the share
    decided by integers, and each of them equal to repr."""
    values = families()[name][:20_000]
    decided = [fast().repr_by_integers(v) for v in values.tolist()]
    share = sum(text is not None for text in decided) / len(values)
    assert share >= 0.985, share
    assert all(text is None or text == repr(v) for text, v in zip(decided, values.tolist()))


def test_ties_are_decided_by_integers():
    """x = k + 5/8 for a large k: 17 digits, and fewer, fall on exact ties (dtoa takes the even)."""
    values = families()["halves, quarters, eighths of large integers (ties)"][:20_000]
    decided = [fast().repr_by_integers(v) for v in values.tolist()]
    assert sum(text is not None for text in decided) >= 0.99 * len(values)
    assert all(text is None or text == repr(v) for text, v in zip(decided, values.tolist()))


def test_what_is_left_to_cpython():
    for v in [0.0, -0.0, np.nan, np.inf, 5e-324, 2.0**-10, 2.0**40, 9.99e-5, TWO53, 1e300]:
        assert fast().repr_by_integers(v) is None, v


@pytest.mark.parametrize("shape", [(7,), (7, 3), (7, 3, 3), (0, 3), (5, 1), (4, 2, 1), (5, 0), (2, 0, 3), (2, 3, 0)])
def test_float_texts_is_repr_of_each_row(shape, monkeypatch):
    a = np.random.default_rng(1).uniform(-9, 9, shape)
    a.flat[::4] = np.nan  # left to CPython within a row
    expected = list(map(repr, a.tolist()))
    assert compiled.float_texts(a) == expected
    assert compiled.float_texts(np.asfortranarray(a)) == expected
    monkeypatch.setattr(compiled, "_fastmodes", None)  # built without a C compiler: repr itself
    assert compiled.float_texts(a) == expected


def test_float_texts_refuses_what_it_cannot_lay_out():
    with pytest.raises(ValueError, match="float64"):
        fast().float_texts(np.zeros(3, np.float32), 0, 0)
    with pytest.raises(ValueError, match="not texts of"):
        fast().float_texts(np.zeros(7), 3, 0)
    with pytest.raises(ValueError, match="not texts of"):
        fast().float_texts(np.zeros(9), 0, 3)
    # widths whose product wraps (2^32 * 2^32 is 0; 7 * 7905747460161236407 is 1 mod 2^64)
    # killed the process (SIGFPE; a heap write past the line)
    assert fast().float_texts(np.zeros(0), 2**32, 2**32) == []
    with pytest.raises(ValueError, match="not texts of"):
        fast().float_texts(np.arange(1.0, 4.0), 7, 7905747460161236407)
    assert fast().float_texts(np.zeros(0), 3, 2) == []
