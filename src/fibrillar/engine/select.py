"""Which engine runs a scene, and :func:`simulate`, the Python API of ``fibrillar run``.

``[numerics] engine``: ``"compiled"`` runs :class:`fibrillar.engine.compiled.CompiledEngine`,
``"numpy"`` runs :class:`fibrillar.simulator.Simulator`, and ``"auto"`` (the
default) the compiled one wherever the scene's fibres, tip law and surface all
have kernels (:mod:`fibrillar.kernels`), else numpy. The paper's scheme
(``scheme = "paper"``) runs on numpy.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

from ..assembly import SceneParts, assemble
from .compiled import CompiledEngine, MissingKernel, kernels_of

if TYPE_CHECKING:
    from ..config import Scene
    from ..result import Result


def engine_for(parts: SceneParts):
    """The engine class for a scene's parts (see the module docstring)."""
    from ..paper_scheme import PaperScheme
    from ..simulator import Simulator

    numerics = parts.scene.numerics
    if numerics.scheme == "paper":
        return PaperScheme
    if numerics.engine == "numpy":
        return Simulator
    try:
        kernels_of(parts)
    except MissingKernel:
        if numerics.engine == "compiled":
            raise
        return Simulator
    return CompiledEngine


def simulate(scene: Scene, observers: Iterable[object] = (), progress: Callable[[float], None] | None = None) -> Result:
    """Assemble ``scene`` and run it on its engine: the Python API of ``fibrillar run``."""
    from ..observers import default_observers

    parts = assemble(scene)
    builtin = default_observers(scene)
    return engine_for(parts)(parts, observers=[*builtin, *observers]).run(progress)
