"""Controlled paths: a load path that decides where the surface goes next from the force the array carries.

A displacement-controlled path (:class:`fibrillar.physics.path.LoadPath`) knows every surface position in
advance. A gripper does not move that way: it presses until the pad pushes back with a force, holds a
load, pulls until the pad lets go. A :class:`ControlledPath` drives the array itself, one trial step at a
time (``docs/model.md`` 9.2, and :mod:`fibrillar.engine.stepping`): it asks for the array's force with the
surface moved to a trial position, keeps that step or tries another, and ends when it is done. Each kept
step is one sample of the run's trace, with the same located events, observers and output as any run.

The engine hands the controller the array as a :class:`Stepper`; the controller never sees the engine.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple, Protocol

import numpy as np

from fibrillar.physics.path import LoadPath, P, Phase

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


class ControlError(RuntimeError):
    """A controlled path cannot go on (an end it never reaches, a load no position holds): the engine stops the
    run with it as a :class:`fibrillar.engine.numerics.SimulationError` (exit status 1, the message as said)."""


class ArrayForce(NamedTuple):
    """The array's total force on the surface at a trial step's end, with the trace's signs
    (``summary.json``): ``normal_force`` > 0 compressive, ``shear_force`` > 0 along the drag."""

    normal_force: float  #: N
    shear_force: float  #: N
    events: int  #: events located in the step


class Stepper(Protocol):
    """The array as a controller drives it (the compiled engine implements it)."""

    #: the scene's ``numerics.step``: the path increment a displacement-controlled run samples, m
    step: float

    def mode_counts(self) -> NDArray[np.intp]:
        """How many fibres are in each mode (index: :class:`fibrillar.physics.modes.Mode`) at the end of the
        pending trial, or of the last committed step."""
        ...

    def trial(self, s: float, x: float, y: float, fibres: Any = None) -> ArrayForce:
        """The force with the surface origin moved straight from the committed position to world (x, y), m, at
        path position ``s`` (> the committed one: the distance travelled, m). Nothing is kept until commit.
        ``fibres``: the fibres as a backing that turns carries them in this trial (their roots and rest
        angles, the same fibres otherwise), kept with the step if it is committed; default as committed."""
        ...

    def commit(self, phase: int | None = None) -> None:
        """Keep the last trial: its events reach the observers, it is the trace's next sample (in ``phase``, a
        :class:`fibrillar.physics.path.Phase`), and later trials start from it."""
        ...

    def back(self) -> None:
        """Forget the last trial."""
        ...

    # Optional, and the compiled engine has them: a controller asks with getattr (or needs them only for an
    # option that says so, as a protocol's rotation = "free").
    #
    # scene: the scene being run (a controller keys what it keeps by it)
    # fibres: the fibres as the scene mounts them (a backing that turns starts from them)
    # def save(self) -> object | None: a copy of the committed state, or None if the engine cannot now
    # def restore(self, saved) -> None: the array as saved, as if it had committed those steps itself
    # def trial_knots(self) -> (s, before, after): the path positions of the pending trial's events that move a
    #     force, ascending, and the array's (normal_force, shear_force) just before (one more row: the trial's
    #     end) and just after each (the force is continuous between them: a sawtooth's tops are just before)
    # def tip_forces(self) -> NDArray: each fibre's tip (x, y) and force on the surface (f_x, f_y), world, at
    #     the end of the pending trial, or of the last committed step


class ControlledPath(LoadPath[P]):
    """A path that drives the array through trial steps (see the module docstring).

    Subclass it, give it ``name`` and ``Params`` as any load path, and implement :meth:`drive`,
    :meth:`start` (where the surface origin is before the first step, world m) and the properties
    :attr:`length` (the most it may travel, m: progress is reported against it) and
    :attr:`drag_direction`. It is built as any path (``for_array``), so it knows the fibres' nominal rest tip
    (``reference_x``, ``reference_y``).
    """

    #: the engine drives this path through trial steps rather than by its positions
    controlled: ClassVar[bool] = True

    @abstractmethod
    def start(self) -> tuple[float, float]:
        """(x, y): the surface origin before the first step, world m."""

    @abstractmethod
    def drive(self, array: Stepper, start: ArrayForce, progress: Callable[[float], None] | None = None) -> None:
        """Move the surface through trial steps until the path is done: ``array.trial`` then ``array.commit``
        (or ``array.back``) for each step it keeps. ``start`` is the force at the start (tips that touch there
        attached). Call ``progress(fraction)`` now and then, if given."""

    def summary_tables(self) -> dict[str, Any]:
        """Tables this path adds to the run's ``summary.json`` once it has driven the array (JSON values; keys
        that are not the summary's own). By default none."""
        return {}

    # A controlled path's positions are not known before it runs: it sits at its start until it moves.

    @property
    def breakpoints(self) -> NDArray[np.float64]:
        return np.array([0.0, self.length])

    def offset(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The start, for every s (the positions it reaches are the trace's ``surface_x``, ``surface_y``)."""
        x, y = self.start()
        shape = np.shape(s)
        return np.full(shape, float(x)), np.full(shape, float(y))

    def phase(self, s: ArrayLike) -> NDArray[np.int8]:
        """LOAD for every s: a controller gives each step's phase when it commits it."""
        return np.full(np.shape(s), Phase.LOAD, dtype=np.int8)
