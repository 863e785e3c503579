"""A compiled function called by its address (engine/compiled/native.py): the same result as a direct call, its
errors raised in the caller, and as Python the function itself."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from fibrillar.engine.compiled import native


@numba.njit(_nrt=False)  # type: ignore[call-overload]  # _nrt: numba's own option
def _count_above(values, level, out, start):
    """How many of values[start:] exceed level, each written into out; raises on a NaN level."""
    if level != level:
        raise ValueError("a NaN level")
    n = np.int64(0)
    for k in range(start, values.shape[0]):
        if values[k] > level:
            out[n] = values[k]
            n += 1
    return n


@numba.njit
def _through(address, values, level, out, start):
    return native.call_i64(address, (values, level, out, start))


def _args(level):
    values = np.array([0.5, 2.0, -1.0, 3.0, 4.0])
    return values, level, np.zeros(5), np.int64(1)


def test_a_call_through_the_address_is_the_direct_call():
    args = _args(1.0)
    address = native.address(_count_above, args)
    assert isinstance(address, int) and address != 0
    out_direct = np.zeros(5)
    direct = _count_above(args[0], args[1], out_direct, args[3])
    through = _through(address, *args)
    assert through == direct == 3
    assert np.array_equal(args[2], out_direct)  # the callee wrote into the caller's array


def test_the_callees_error_is_raised_in_the_caller():
    args = _args(1.0)
    address = native.address(_count_above, args)
    with pytest.raises(ValueError, match="a NaN level"):
        _through(address, *_args(float("nan")))


def test_as_python_the_address_is_the_function():
    def plain(values, level, out, start):
        return int(np.sum(values[start:] > level))

    args = _args(1.0)
    assert native.address(plain, args) is plain
    assert native.call_i64(plain, args) == 3
