"""An effect: a part a scene selects (``[effects.<name>]``), with its own state per fibre and hooks the rules call.

The core effects (sliding, buckling, side contact, re-attachment) are switches of the rules
(``[effects] sliding = true``). An effect written as a part adds physics the rules do not know, such as
a tip whose work of adhesion falls at each detachment (contamination, wear), without touching them:

* its **parameters**, a :class:`fibrillar.KindParams` model, validated from the scene's
  ``[effects.<name>]`` table;
* its **constants**, a ``typing.NamedTuple`` of floats computed once from the parameters
  (:meth:`Effect.constants`), what its hooks read (``c.fraction``);
* its **state**: named columns per fibre with their initial values (:attr:`Effect.state`), which the
  engine allocates beside the state of the rules and hands to the hooks as one row, ``state[0]``,
  ``state[1]``, ... in the order declared;
* its **hooks**, plain Python on floats marked :func:`fibrillar.scalar` (numba compiles them into
  the rules; nobody writing one needs to know numba):

  ``on_transition(c, state, before, after, cause)``
      called each time the fibre changes mode, after the change (``before``, ``after``: the
      :class:`fibrillar.Mode` codes; ``cause``: the :class:`fibrillar.Cause` code, as floats); it
      may change ``state``;
  ``law_scale(c, state) -> float``
      the factor ``a > 0`` by which this fibre's tip law is scaled in force from then on: the law
      the fibre's tip sees is ``a`` times the scene's envelope (``docs/model.md`` 9.19). It is
      asked after every ``on_transition``; the default, 1, leaves the law as it is.

Where and how the hooks are called, and what a law scale means, is ``docs/model.md`` section 9.19.
"""

from __future__ import annotations

import functools
import typing
from typing import Any, ClassVar, NamedTuple

from fibrillar.physics import scalar as sc
from fibrillar.physics.params import KindParams

#: the hooks an effect may write: what each takes after its constants (its state row, then floats) and returns
HOOKS = {"on_transition": sc.Contract("afff", 0), "law_scale": sc.Contract("a", 1)}


class NoConstants(NamedTuple):
    """The constants of an effect that needs none."""


@sc.scalar
def _no_transition(c: Any, state: Any, before: float, after: float, cause: float) -> None:
    return None


@sc.scalar
def _unit_scale(c: Any, state: Any) -> float:
    return 1.0


class Effect:
    """Base of an effect a scene selects by ``[effects.<name>]`` (see the module docstring).

    Subclass it, give it a ``name`` (an identifier: the table's name), a ``Params`` model, its
    ``Constants`` and ``state``, and write the hooks it needs as ``@fibrillar.scalar`` functions of
    ``(c, state, ...)``; return the class from a ``fibrillar_effects`` hook implementation
    (``docs/extending.md``, "Adding an effect").
    """

    name: ClassVar[str]
    #: how the one-line warning of a hook numba cannot compile names it (fibrillar.physics.scalar.compiled_functions)
    PART: ClassVar[str] = "effect"
    SECTION: ClassVar[str] = "'Adding an effect'"
    Params: ClassVar[type[KindParams]] = KindParams
    #: the NamedTuple of the constants the hooks read, floats only
    Constants: ClassVar[type] = NoConstants
    #: the state per fibre: column name -> initial value, in the order the hooks index them
    state: ClassVar[dict[str, float]] = {}
    on_transition: ClassVar[Any] = _no_transition
    law_scale: ClassVar[Any] = _unit_scale

    def __init__(self, params: KindParams) -> None:
        if not isinstance(params, self.Params):
            raise TypeError(f"{type(self).__name__} takes {self.Params.__name__}, got {type(params).__name__}")
        self.params = params

    def constants(self) -> Any:
        """The effect's constants (an instance of :attr:`Constants`), computed from its parameters. An effect
        with constants overrides this; the default is for one without (``NoConstants``)."""
        return self.Constants()

    @classmethod
    def scales_law(cls) -> bool:
        """True if the effect may change what the tip law sees (it writes ``law_scale``)."""
        return cls.law_scale is not _unit_scale

    @classmethod
    def contract_problem(cls) -> str | None:
        """Why this class is not a usable effect (None if it is): what the registry refuses it for."""
        if not (isinstance(cls.Constants, type) and hasattr(cls.Constants, "_fields")):
            return f"{cls.__name__}.Constants must be a typing.NamedTuple"
        hints = typing.get_type_hints(cls.Constants)
        bad = [f for f in cls.Constants._fields if hints.get(f, float) is not float]
        if bad:
            return f"{cls.__name__}.Constants: every constant is a float ({', '.join(bad)} is not)"
        if not isinstance(cls.state, dict) or not all(
            isinstance(k, str) and isinstance(v, int | float) and not isinstance(v, bool) for k, v in cls.state.items()
        ):
            return f"{cls.__name__}.state must map column names to initial values (floats)"
        for hook in HOOKS:
            if not sc.is_scalar(getattr(cls, hook)):
                return f"{cls.__name__}.{hook} must be a @fibrillar.scalar function (docs/extending.md, effects)"
        return None


@functools.cache
def compile_problem(cls: type[Effect]) -> str:
    """Why numba cannot compile the effect ``cls``'s hooks ('' if it can), each for its constants (a NamedTuple of
    floats), its state (a row of floats) and floats, without numba's reference counting, as the rules that call
    them run (code that allocates fails here): :func:`fibrillar.physics.scalar.compiled_problem`, as for a tip
    law, with its one-line warning where it fails; the engine then runs its rules in Python
    (fibrillar.engine.compiled.build, ``python``)."""
    constants = cls.Constants(*[0.0] * len(cls.Constants._fields))  # type: ignore[attr-defined]  # a NamedTuple class
    return sc.compiled_problem(cls, {name: getattr(cls, name) for name in HOOKS}, HOOKS, constants)
