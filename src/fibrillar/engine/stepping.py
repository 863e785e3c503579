"""Trial steps: the interface a force-controlled path is built on (the Simulator provides it; a
:class:`fibrillar.physics.control.ControlledPath` drives the compiled one through it).

A displacement-controlled run (:meth:`run`) knows every surface position in advance. A force-controlled
one does not: it must find the surface position at which the array carries a target force, which
means asking for the force at a trial position, then keeping that step or trying another. So each
engine can also be driven one step at a time::

    engine.start()                       # the array at rest at the path's first position
    force = engine.trial(s, x, y)        # the surface origin moved straight to (x, y), path position s
    engine.back()                        # forget the trial: the committed state is untouched
    force = engine.trial(s, x2, y2)      # try elsewhere
    engine.commit()                      # keep it: its events reach the observers, it becomes the start

A trial runs the same rules as :meth:`run` from the committed state over the straight segment from
the committed surface position to ``(x, y)`` (the step's chord, ``docs/model.md`` 9.2), so stepping
through a path's own positions with trial and commit gives the run's forces exactly
(``tests/test_stepping.py``). ``s`` must exceed the committed path position; it places the step's events
and sets the root-finding tolerance, as in a run.
"""

from __future__ import annotations

from fibrillar.physics.control import ArrayForce

__all__ = ["ArrayForce", "array_force"]


def array_force(total: complex, drag_direction: float, events: int) -> ArrayForce:
    """From the sum of the fibres' forces on the surface (world axes, f_x + 1j f_y) to the trace's signs."""
    return ArrayForce(0.0 - total.imag, 0.0 - drag_direction * total.real, int(events))
