""":func:`simulate`, the Python API of ``fibrillar run``: a scene assembled and run by the :class:`Simulator`.

There is one set of rules (:mod:`fibrillar.engine.compiled.rules`) and one driver
(:class:`fibrillar.engine.compiled.driver.Simulator`). ``[numerics] engine`` says only how the rules
run: ``"compiled"`` (numba; every part must compile), ``"python"`` (the same rules uncompiled, to debug or
profile a part), or ``"auto"`` (the default: compiled wherever every part compiles, else Python, with a
warning saying why). Both of the paper's schemes (``[numerics] scheme``) run on it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

from fibrillar.engine.compiled.driver import MissingKernel, Simulator
from fibrillar.engine.observers import default_observers
from fibrillar.scene.assembly import assemble

if TYPE_CHECKING:
    from fibrillar.result import Result
    from fibrillar.scene.models import Scene

__all__ = ["MissingKernel", "Simulator", "simulate"]


def simulate(scene: Scene, observers: Iterable[object] = (), progress: Callable[[float], None] | None = None) -> Result:
    """Assemble ``scene`` and run it: the Python API of ``fibrillar run``."""
    if (scene.array.rows or 1) > 1:
        raise ValueError(
            f"a pad of {scene.array.rows} rows runs row by row: fibrillar.studies.pad.run_pad (fibrillar pad)"
        )
    parts = assemble(scene)
    builtin = default_observers(scene)
    return Simulator(parts, observers=[*builtin, *observers]).run(progress)
