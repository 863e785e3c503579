"""Which engine runs a scene, and :func:`simulate`, the Python API of ``fibrillar run``.

``[numerics] engine``: ``"compiled"`` runs :class:`fibrillar.engine.compiled.driver.CompiledEngine`,
``"numpy"`` runs :class:`fibrillar.engine.numpy_engine.Simulator`, and ``"auto"`` (the
default) the compiled one wherever the scene's fibres, tip law and surface all
have kernels (:mod:`fibrillar.physics.kernels`), else numpy. The paper's scheme
(``scheme = "paper"``) runs on numpy.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

from fibrillar.engine.compiled.driver import CompiledEngine, MissingKernel, kernels_of
from fibrillar.engine.numpy_engine import Simulator
from fibrillar.engine.observers import default_observers
from fibrillar.scene.assembly import SceneParts, assemble

if TYPE_CHECKING:
    from fibrillar.result import Result
    from fibrillar.scene.models import Scene

logger = logging.getLogger("fibrillar")


def engine_for(parts: SceneParts):
    """The engine class for a scene's parts (see the module docstring)."""
    numerics = parts.scene.numerics
    if parts.effects:  # an effect written as a part is bound into the compiled rules (fibrillar.physics.effect)
        if numerics.scheme == "paper" or numerics.engine == "numpy":
            names = ", ".join(repr(e.name) for e in parts.effects)
            raise MissingKernel(f"the effect {names} runs on the compiled engine, with the continuous scheme, only")
        kernels_of(parts)
        return CompiledEngine
    if getattr(parts.path, "controlled", False):  # a controller drives the compiled engine's trial steps
        if numerics.scheme == "paper" or numerics.engine == "numpy":
            raise MissingKernel(
                f"the load path {parts.path.name!r} is a controlled path: it runs on the compiled engine, "
                "with the continuous scheme, only"
            )
        kernels_of(parts)
        return CompiledEngine
    if numerics.scheme == "paper" or numerics.engine == "numpy":  # the paper's scheme: numpy engine
        return Simulator
    try:
        kernels_of(parts)
    except MissingKernel as exc:
        if numerics.engine == "compiled":
            raise
        law = parts.law
        if not law.on_scalars and law.kernel() is None:  # a law of numpy methods: say how to port it
            logger.warning(
                "%s: it runs on the numpy engine, 10-100 times slower; write its envelope on scalars "
                "(@fibrillar.scalar functions, docs/extending.md section 2) for the compiled engine",
                exc,
            )
        return Simulator
    return CompiledEngine


def simulate(scene: Scene, observers: Iterable[object] = (), progress: Callable[[float], None] | None = None) -> Result:
    """Assemble ``scene`` and run it on its engine: the Python API of ``fibrillar run``."""
    if (scene.array.rows or 1) > 1:
        raise ValueError(
            f"a pad of {scene.array.rows} rows runs row by row: fibrillar.studies.pad.run_pad (fibrillar pad)"
        )
    parts = assemble(scene)
    builtin = default_observers(scene)
    return engine_for(parts)(parts, observers=[*builtin, *observers]).run(progress)
