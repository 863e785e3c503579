"""A part's physics written once, on scalars: run as Python, compiled by numba, broadcast over arrays.

A tip law (and, in time, a surface or a fibre model) states its physics as plain Python functions of
floats, with the ``math`` module, taking first a record of the part's named constants (``c.pull_off``,
``c.mu``), computed once from its parameters. From that one source the framework derives

* the compiled form the engine calls (``numba.njit``, cached on disk), and
* the array form that plots, ``fibrillar envelope`` and the property tests call,
  broadcasting its arguments as numpy does (a compiled loop over the elements, or, for a function
  numba cannot compile, the Python function itself on each element),

so that the two cannot disagree: they are one function (STYLE: scipy.special's scalar kernels,
``numba.vectorize``). A helper a scalar function calls is marked :func:`scalar` too, at module level
(numba compiles it where it is called from compiled code; Python calls it as it is).

The constants travel as a NamedTuple in Python and as a numpy record with the same named fields in
compiled code (:func:`record_of`); both are read the same way, ``c.name``.
"""

from __future__ import annotations

import functools
import typing
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: the field types a constants record may hold, and their numpy dtypes
_DTYPES = {float: np.float64, bool: np.bool_, int: np.int64}


def scalar(fn: Callable[..., Any]) -> Any:
    """Mark ``fn`` as written on scalars: it stays a plain Python function, and numba may compile it where
    compiled code calls it (``numba.extending.register_jitable``).

    Typed as returning ``Any``: in a tip law's class body the function becomes one of the law's envelope
    methods (:class:`fibrillar.physics.laws.ScalarMethod`), whose first argument is the law's constants,
    not ``self``, so a type checker must not read it as a method."""
    from numba.extending import register_jitable

    register_jitable(fn)
    fn.__fibrillar_scalar__ = True  # type: ignore[attr-defined]
    return fn


def jit_disabled() -> bool:
    """True under ``NUMBA_DISABLE_JIT=1``: numba compiles nothing, and compiled code runs as Python."""
    import numba

    return bool(numba.config.DISABLE_JIT)  # type: ignore[attr-defined]  # set from the environment at import


def is_scalar(obj: object) -> bool:
    """True for a function marked with :func:`scalar`."""
    return getattr(obj, "__fibrillar_scalar__", False) is True


def record_dtype(constants_type: type) -> np.dtype[np.void]:
    """The numpy record type of a constants NamedTuple: one field per field, typed by its annotation
    (float, bool or int)."""
    hints = typing.get_type_hints(constants_type)
    fields = []
    for name in constants_type._fields:  # type: ignore[attr-defined]  # a NamedTuple class
        kind = hints.get(name, float)
        if kind not in _DTYPES:
            raise TypeError(
                f"{constants_type.__qualname__}.{name}: a constant must be a float, bool or int, not {kind!r}"
            )
        fields.append((name, _DTYPES[kind]))
    return np.dtype(fields)


def record_of(constants: tuple[Any, ...]) -> np.void:
    """``constants`` as a numpy record with the same named fields: what compiled code reads ``c.name`` from."""
    array = np.zeros(1, dtype=record_dtype(type(constants)))
    array[0] = tuple(constants)
    return array[0]


# -- compiled loops that broadcast a compiled scalar function (numba takes it as an argument) --------------


@functools.cache
def _loops() -> dict[tuple[int, int], Any]:
    """The compiled loops, built on first use (importing numba's jit machinery costs start-up time)."""
    import numba

    @numba.njit
    def loop1(f: Any, c: np.void, a: NDArray[np.float64], out: NDArray[np.float64]) -> None:
        for k in range(out.size):
            out[k] = f(c, a[k])

    @numba.njit
    def loop2_2(
        f: Any,
        c: np.void,
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        out1: NDArray[np.float64],
        out2: NDArray[np.float64],
    ) -> None:
        for k in range(out1.size):
            out1[k], out2[k] = f(c, a[k], b[k])

    @numba.njit
    def loop3(
        f: Any,
        c: np.void,
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        d: NDArray[np.float64],
        out: NDArray[np.float64],
    ) -> None:
        for k in range(out.size):
            out[k] = f(c, a[k], b[k], d[k])

    return {(1, 1): loop1, (2, 2): loop2_2, (3, 1): loop3}


def broadcast(
    py: Callable[..., Any],
    compiled: Any | None,
    constants: tuple[Any, ...],
    record: np.void | None,
    nout: int,
    *args: ArrayLike,
) -> NDArray[np.float64] | tuple[NDArray[np.float64], ...]:
    """``py`` (or its ``compiled`` form, where there is one) on every element of ``args`` broadcast
    together, as float arrays of their shape (0-d for scalar arguments); a tuple of ``nout`` arrays if
    ``nout`` > 1."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in args))
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(a).ravel() for a in arrays]
    outs = [np.empty(flat[0].size) for _ in range(nout)]
    if compiled is not None:
        _loops()[(len(args), nout)](compiled, record, *flat, *outs)
    else:
        for k in range(flat[0].size):
            value = py(constants, *(float(a[k]) for a in flat))
            if nout == 1:
                outs[0][k] = value
            else:
                for out, v in zip(outs, value, strict=True):
                    out[k] = v
    shaped = tuple(o.reshape(shape) for o in outs)
    return shaped[0] if nout == 1 else shaped
