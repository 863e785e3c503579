"""Every pluggy hook that fibrillar calls, and nothing else.

A plugin is any module (or object) registered under the entry-point group
``fibrillar`` that implements some of these hooks with ``@fibrillar.hookimpl``.
Each hook lets every plugin contribute (no ``firstresult``): the registry
collects what they return and refuses duplicate names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pluggy

from fibrillar.plugins.kinds import PLUGGABLE

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from fibrillar.physics.fibre import Fibre
    from fibrillar.physics.laws import TipContactLaw
    from fibrillar.physics.path import LoadPath
    from fibrillar.physics.surface import Surface
    from fibrillar.result import Result
    from fibrillar.scene.models import Scene

PROJECT = "fibrillar"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def fibrillar_tip_laws() -> list[type[TipContactLaw]]:
    """Return the :class:`fibrillar.physics.laws.TipContactLaw` subclasses this plugin provides.

    Each class names itself with ``name`` (the value of ``[tip] law`` in a
    scene) and owns the pydantic model of its parameters, ``Params``.
    """


@hookspec
def fibrillar_surfaces() -> list[type[Surface]]:
    """Return the :class:`fibrillar.physics.surface.Surface` subclasses this plugin provides.

    Each is chosen in a scene by ``[surface] kind = name``.
    """


@hookspec
def fibrillar_load_paths() -> list[type[LoadPath[Any]]]:
    """Return the :class:`fibrillar.physics.path.LoadPath` subclasses this plugin provides.

    Each is chosen in a scene by ``[path] kind = name``.
    """


@hookspec
def fibrillar_effects() -> list[type]:
    """Return the :class:`fibrillar.physics.effect.Effect` subclasses this plugin provides.

    Each is selected in a scene by an ``[effects.<name>]`` table (its ``name``), validated by its
    ``Params``; a scene may select several, and they act in the registry's order of names.
    """


#: the hooks that contribute parts but are not kinds chosen by a tag (fibrillar.plugins.kinds)
PART_HOOKS = ("fibrillar_effects",)


# -- observers of a run (called by every engine, through fibrillar.engine.hooks) ---------------


@hookspec
def fibrillar_run_started(scene: Scene, fibres: Fibre) -> None:
    """A run of ``scene`` (validated :class:`fibrillar.scene.models.Scene`) on ``fibres`` begins."""


@hookspec
def fibrillar_events(step: int, events: NDArray[np.void]) -> None:
    """The events of one step, a numpy structured array of :data:`fibrillar.engine.events.EVENT_DTYPE`.

    Called once per step (also when there are none), rows ordered by path
    position and then by the ``order`` counter. Step 0 holds contacts present
    at the start. Use :func:`fibrillar.engine.events.iter_events` for Python objects.
    """


@hookspec
def fibrillar_array(step: int, path_position: float, array: NDArray[np.void]) -> None:
    """The state of every fibre at the end of step ``step`` (at ``path_position``, m).

    ``array`` is a read-only numpy structured array of :data:`fibrillar.engine.view.ARRAY_DTYPE`,
    one row per fibre: its mode, tip position (world, m), shaft angle (rad) and the force it exerts
    on the surface (N). Called once per step, step 0 included, only in runs with an observer that
    implements this hook: the others do not compute it.
    """


@hookspec
def fibrillar_run_finished(result: Result) -> None:
    """The run ended; ``result`` is the :class:`fibrillar.result.Result` (without the event log attached)."""


#: the hooks an observer of a run may implement: every spec above but those that contribute kinds
#: (fibrillar.plugins.kinds), derived so that a new observer hook cannot be left out of it
OBSERVER_HOOKS: tuple[str, ...] = tuple(
    name
    for name, obj in list(globals().items())
    if name.startswith("fibrillar_")
    and callable(obj)
    and name not in {kind.hook for kind in PLUGGABLE.values()} | set(PART_HOOKS)
)
