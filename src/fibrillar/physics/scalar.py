"""A part's physics written once, on scalars: run as Python, compiled by numba, broadcast over arrays.

A part (a tip law, a surface, a fibre model) states its physics as plain Python functions of floats, with the
``math`` module, taking first the part's named constants (``c.pull_off``, ``c.mu``), computed once from its
parameters. From that one source the framework derives

* the compiled form the engine calls (``numba.njit``, cached on disk), and
* the array form that plots, ``fibrillar envelope`` and the property tests call,
  broadcasting its arguments as numpy does (a compiled loop over the elements, or, for a function
  numba cannot compile, the Python function itself on each element),

so that the two cannot disagree: they are one function (STYLE: scipy.special's scalar kernels,
``numba.vectorize``). A helper a scalar function calls is marked :func:`scalar` too, at module level
(numba compiles it where it is called from compiled code; Python calls it as it is).

The constants travel as a NamedTuple in Python and, in compiled code (:func:`compiled_params`), as a numpy record
with the same named fields where they are numbers (:func:`record_of`), or as the NamedTuple itself where some are
arrays (a sampled profile's heights), which numba passes as they are; both are read the same way, ``c.name``. A
fibre model's constants are its per-fibre rows (a 2-D float array, ``p[i, column]``), which the rules read too.

:class:`ScalarPart` is what every such part class shares: it finds the ``@scalar`` functions of a subclass's body,
puts their array forms on its instances (:class:`ScalarMethod`), compiles them once per process and constants
type (:func:`compiled_functions`), and says in one line why where numba cannot.
"""

from __future__ import annotations

import functools
import inspect
import logging
import typing
from collections.abc import Callable
from typing import Any, ClassVar, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: the field types a constants record may hold, and their numpy dtypes
_DTYPES = {float: np.float64, bool: np.bool_, int: np.int64}

logger = logging.getLogger("fibrillar")


class Contract(NamedTuple):
    """What one of a part's scalar functions takes after its constants, and what it returns."""

    #: one letter per argument: "f" a float, "i" an int (a row of a fibre model's constants), "a" a row of floats
    #: (an effect's state)
    args: str
    #: how many floats it returns (a tuple of them if more than one)
    outputs: int


def scalar(fn: Callable[..., Any]) -> Any:
    """Mark ``fn`` as written on scalars: it stays a plain Python function, and numba may compile it where
    compiled code calls it (``numba.extending.register_jitable``).

    Typed as returning ``Any``: in a part's class body the function becomes one of the part's scalar
    methods (:class:`ScalarMethod`), whose first argument is the part's constants, not ``self``, so a type
    checker must not read it as a method."""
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


def compiled_params(constants: Any) -> Any:
    """``constants`` as compiled code takes them: a NamedTuple of numbers as its record (:func:`record_of`); one
    that holds arrays (or NamedTuples of them) as it is, each array a contiguous float64 one; an array (a fibre
    model's rows) as a contiguous float64 array."""
    if isinstance(constants, np.ndarray):
        return np.ascontiguousarray(constants, dtype=np.float64)
    if not (isinstance(constants, tuple) and hasattr(constants, "_fields")):
        raise TypeError(f"constants must be a NamedTuple (or a fibre model's rows, an array), got {constants!r}")
    if constants and all(isinstance(v, _NUMBERS) for v in constants):  # (numba takes no record of no fields)
        return record_of(constants)
    return _holding_arrays(constants)


_NUMBERS = (float, int, bool, np.floating, np.integer, np.bool_)


def _holding_arrays(constants: Any) -> Any:
    """A NamedTuple of numbers, arrays and NamedTuples of them, checked as numba takes it: each array a 1-D
    contiguous float64 one (a record cannot be held in a tuple, so a nested NamedTuple stays one)."""
    for name, value in zip(constants._fields, constants, strict=True):
        if isinstance(value, np.ndarray):
            if not (value.dtype == np.float64 and value.ndim == 1 and value.flags.c_contiguous):
                raise TypeError(f"{type(constants).__qualname__}.{name}: an array constant is 1-D, contiguous float64")
        elif isinstance(value, tuple) and hasattr(value, "_fields"):
            _holding_arrays(value)
        elif not isinstance(value, _NUMBERS):
            raise TypeError(f"{type(constants).__qualname__}.{name}: a constant is a number or an array, not {value!r}")
    return constants


#: (part class, the functions' names, the compiled constants' numba type) -> (the compiled functions, or None
#: where numba cannot compile one of them, and then why)
_COMPILED: dict[tuple[type, tuple[str, ...], Any], tuple[dict[str, Any] | None, str]] = {}


def foreign_constants(fn: Any, params: Any) -> bool:
    """True if ``params`` is a NamedTuple of another module than ``fn``'s (a part's constants, with a function it
    inherits from a base class: an effect's default law_scale, say). numba keeps every signature a function was
    compiled for in one index beside the function's source, and a NamedTuple in a signature is kept as a reference
    to its class: once that class's module cannot be imported (renamed, removed, a script's ``__main__``), the
    index cannot be read, and every later part that uses the function fails to compile (tests/test_scalar.py).
    Such a function is compiled afresh in each process (its part's own functions, and records, are cached)."""
    kind = type(params)
    return isinstance(params, tuple) and hasattr(kind, "_fields") and kind.__module__ != getattr(fn, "__module__", None)


def compiled_functions(cls: type, functions: dict[str, Any], contract: dict[str, Contract], params: Any) -> Any:
    """The scalar ``functions`` of the part class ``cls`` compiled by numba (``cache=True``: kept on disk for the
    next process, but where the constants are another module's: :func:`foreign_constants`), each for ``params``
    (:func:`compiled_params`) and its :class:`Contract`'s arguments; None, with a one-line warning naming the
    reason, if numba cannot compile one of them (the rules then run as Python with it). Compiled once per process
    for each class and type of constants."""
    import numba

    key = (cls, tuple(functions), numba.typeof(params))
    if key not in _COMPILED:
        if jit_disabled():  # everything runs as Python (to profile it): the functions as they are
            _COMPILED[key] = (dict(functions), "")
            return _COMPILED[key][0]
        kinds = {"f": numba.float64, "i": numba.int64, "a": numba.float64[::1]}
        compiled: dict[str, Any] = {}
        problem = ""
        for name, fn in functions.items():
            try:
                # without numba's reference counting, as the rules that call it run: code that allocates
                # (an array, a dict, a string) fails here, rather than slowing every call in the engine
                cached = not foreign_constants(fn, params)
                dispatcher = numba.njit(cache=cached, error_model="numpy", _nrt=False)(fn)  # type: ignore[call-overload]
                dispatcher.compile((key[2], *[kinds[k] for k in contract[name].args]))
            except Exception as exc:  # numba's typing and lowering errors: the part still runs, uncompiled
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                problem = f"numba cannot compile {name}: {first}"
                logger.warning(
                    "%s %r: %s; the engine's rules run as Python with it, 100-1000 times slower "
                    "(docs/extending.md, %s)",
                    getattr(cls, "PART", "part"),
                    getattr(cls, "name", cls.__qualname__),
                    problem,
                    getattr(cls, "SECTION", "section 2"),
                )
                break
            compiled[name] = dispatcher
        _COMPILED[key] = (None if problem else compiled, problem)
    return _COMPILED[key][0]


def compiled_problem(cls: type, functions: dict[str, Any], contract: dict[str, Contract], params: Any) -> str:
    """Why numba cannot compile :func:`compiled_functions` ('' if it can)."""
    import numba

    compiled_functions(cls, functions, contract, params)
    return _COMPILED[(cls, tuple(functions), numba.typeof(params))][1]


class ScalarMethod:
    """One of a part's ``@scalar`` functions, on its class: the scalar function itself
    (``JKR.hold_margin(c, normal, tangential, peel_angle)``); on an instance, its array form
    (``law.hold_margin(normal, tangential, peel_angle)``, arrays broadcast together)."""

    def __init__(self, name: str, fn: Callable[..., Any]) -> None:
        self.name, self.fn = name, fn
        functools.update_wrapper(self, fn)  # type: ignore[arg-type]  # a descriptor, not a callable: its name and doc

    def __get__(self, part: ScalarPart | None, owner: type) -> Any:
        if part is None:
            return self.fn
        return functools.partial(part._broadcast, self.name)


class ScalarPart:
    """What a part written on scalars shares (a tip law, a surface, a fibre model): its class names the functions
    it may write on scalars (:attr:`CONTRACT`) and those it must write to be one (:attr:`REQUIRED`); a subclass
    writes them as ``@scalar`` functions of its constants and floats and returns its constants from
    :meth:`constants`. Each becomes a :class:`ScalarMethod`: the function on the class, its array form on an
    instance, computed by the compiled function (:meth:`_broadcast`)."""

    #: the functions a part of this kind may write on scalars: name -> Contract
    CONTRACT: ClassVar[dict[str, Contract]] = {}
    #: the ones it must write, all of them, to be written on scalars (the others are optional)
    REQUIRED: ClassVar[tuple[str, ...]] = ()
    #: what the part is called in messages, and the section of docs/extending.md that says how to write one
    PART: ClassVar[str] = "part"
    SECTION: ClassVar[str] = "section 2"
    #: a part written on scalars: the NamedTuple of its named constants (floats, bools, ints; a surface's may be
    #: arrays too), computed once from its parameters by :meth:`constants`; None for a part of numpy methods
    Constants: ClassVar[type[Any] | None] = None
    #: the scalar functions (name -> function), its own and inherited; empty for a part of numpy methods
    scalar_functions: ClassVar[dict[str, Any]] = {}
    #: True for a part whose required functions are all scalar ones: it gets its kernel from them
    on_scalars: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        marked = {name: vars(cls)[name] for name in cls.CONTRACT if is_scalar(vars(cls).get(name))}
        cls.scalar_functions = {**cls.scalar_functions, **marked}
        for name, fn in marked.items():
            setattr(cls, name, ScalarMethod(name, fn))
        # written on scalars: each required function is a scalar one (none overridden by a numpy method)
        cls.on_scalars = bool(cls.REQUIRED) and all(
            isinstance(inspect.getattr_static(cls, n), ScalarMethod) for n in cls.REQUIRED
        )
        if marked and not cls.on_scalars:
            raise TypeError(
                f"{cls.__qualname__}: write all of {', '.join(cls.REQUIRED)} as @scalar functions, or none "
                f"(@scalar here: {', '.join(marked)}): docs/extending.md, {cls.SECTION}"
            )
        constants = cls.Constants
        if cls.on_scalars and not (
            constants is np.ndarray or (isinstance(constants, type) and hasattr(constants, "_fields"))
        ):
            raise TypeError(f"{cls.__qualname__}: a {cls.PART} written on scalars declares Constants, a NamedTuple")

    def constants(self) -> Any:
        """The part's named constants (an instance of :attr:`Constants`), computed from its parameters: what its
        scalar functions take first. A part written on scalars overrides this."""
        raise NotImplementedError(f"{type(self).__name__} declares no constants(): docs/extending.md, {self.SECTION}")

    @functools.cached_property
    def _scalar_state(self) -> tuple[Any, Any, dict[str, Any] | None]:
        """(constants, as compiled code takes them, the compiled functions or None where numba cannot compile
        them)."""
        constants = self.constants()
        if self.Constants is None or not isinstance(constants, self.Constants):
            raise TypeError(f"{type(self).__name__}.constants() must return its Constants, got {constants!r}")
        params = compiled_params(constants)
        return constants, params, compiled_functions(type(self), self.scalar_functions, self.CONTRACT, params)

    def _compiled_kernel(self) -> tuple[dict[str, Any], Any] | None:
        """(the compiled functions, the params the engine passes them) of a part written on scalars, or None (a part
        of numpy methods, or one numba cannot compile). Under NUMBA_DISABLE_JIT the rules run as Python, which read
        the constants from the NamedTuple itself."""
        if not self.on_scalars:
            return None
        constants, params, compiled = self._scalar_state
        if compiled is None:
            return None
        return compiled, (constants if jit_disabled() else params)

    def _broadcast(self, name: str, *args: Any) -> Any:
        """The scalar function ``name`` on every element of ``args`` broadcast together (compiled where it compiles)."""
        constants, params, compiled = self._scalar_state
        fn = self.scalar_functions[name]
        fast = None if compiled is None or jit_disabled() else compiled[name]
        contract = self.CONTRACT[name]
        return broadcast(fn, fast, constants, params, contract.outputs, *args, kinds=contract.args)


# -- compiled loops that broadcast a compiled scalar function (numba takes it as an argument) --------------


#: up to this many elements the compiled function is called from Python (1-2 us a call), not from a compiled loop,
#: which numba compiles afresh in every process for every function (0.2-0.3 s): a run's few calls (the rest
#: tips' heights) then cost no start-up time. The same machine code either way, so the same numbers.
SMALL = 4096


@functools.cache
def _loop(kinds: str, nout: int) -> Any:
    """The compiled loop that calls a compiled scalar function of arguments ``kinds`` (Contract.args) with ``nout``
    outputs on every element of flat arrays, built on first use (importing numba's jit machinery costs start-up
    time)."""
    import numba

    ins = [f"a{j}" for j in range(len(kinds))]
    outs = [f"o{j}" for j in range(nout)]
    call = ", ".join(f"np.int64({a}[k])" if kind == "i" else f"{a}[k]" for a, kind in zip(ins, kinds, strict=True))
    source = (
        f"def loop(f, c, {', '.join(ins + outs)}):\n"
        f"    for k in range(o0.size):\n"
        f"        {', '.join(f'{o}[k]' for o in outs)} = f(c, {call})\n"
    )
    namespace: dict[str, Any] = {"np": np}
    exec(source, namespace)  # one loop per shape of contract: a few lines numba compiles like any other
    return numba.njit(namespace["loop"])


def broadcast(
    py: Callable[..., Any],
    compiled: Any | None,
    constants: Any,
    record: Any,
    nout: int,
    *args: ArrayLike,
    kinds: str | None = None,
) -> NDArray[np.float64] | tuple[NDArray[np.float64], ...]:
    """``py`` (or its ``compiled`` form, where there is one) on every element of ``args`` broadcast
    together, as float arrays of their shape (0-d for scalar arguments); a tuple of ``nout`` arrays if
    ``nout`` > 1. ``kinds`` (Contract.args; default all floats) marks an int argument "i"."""
    kinds = kinds or "f" * len(args)
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in args))
    shape = arrays[0].shape
    flat = [a.ravel() for a in arrays]  # a copy where a is broadcast (strided), contiguous either way
    if compiled is not None and flat[0].size > SMALL:
        outs = [np.empty(flat[0].size) for _ in range(nout)]
        _loop(kinds, nout)(compiled, record, *flat, *outs)
    else:  # the compiled function called from Python, element by element, or the Python function itself
        fn, c = (py, constants) if compiled is None else (compiled, record)
        # the columns as Python numbers (an "i" argument as int), one call per row: indexing numpy arrays element by
        # element was a third of check_law's time (cProfile)
        columns = [a.astype(np.int64).tolist() if k == "i" else a.tolist() for a, k in zip(flat, kinds, strict=True)]
        values = [fn(c, *row) for row in zip(*columns, strict=True)]
        outs = list(np.array(values, dtype=np.float64).reshape(len(values), nout).T.copy())
    shaped = tuple(o.reshape(shape) for o in outs)
    return shaped[0] if nout == 1 else shaped
