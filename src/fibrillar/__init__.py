"""fibrillar: quasi-static simulation of adhesive microfibre arrays on rough surfaces.

Built on the model of Gillies & Fearing (2014), J. R. Soc. Interface 11:20140021.

The names below are the public API, the one plugins import from; the subpackages are laid out as
the architecture is (``README.md``, "Layout"): ``physics`` (fibres, the array, tip
laws, surfaces, load paths, modes, kernels), ``scene`` (models, files, assembly), ``plugins`` (hooks,
kinds, registry, built-ins) and ``engine`` (the one set of rules, compiled by numba, both schemes, its
driver, events, observers).
"""

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the names as a type checker sees them; at run time, __getattr__ imports each
    from fibrillar.engine.events import EventArray
    from fibrillar.engine.numerics import SimulationError
    from fibrillar.engine.select import Simulator, simulate
    from fibrillar.physics.control import ArrayForce, ControlledPath, Stepper
    from fibrillar.physics.effect import Effect
    from fibrillar.physics.fibre import Fibre, PseudoRigidFibre
    from fibrillar.physics.kernels import FibreKernel, LawKernel, SurfaceKernel, as_params
    from fibrillar.physics.laws import Boundary, Contact, TipContactLaw
    from fibrillar.physics.modes import Cause, Mode
    from fibrillar.physics.path import LoadDragPull, LoadPath, Phase
    from fibrillar.physics.scalar import scalar
    from fibrillar.physics.surface import Flat, Sinusoid, Sphere, Surface
    from fibrillar.plugins.hookspecs import hookimpl
    from fibrillar.result import IncompleteRun, read_events, read_run
    from fibrillar.scene.files import dump_scene, load_scene, scene_from_dict
    from fibrillar.scene.models import (
        ArrayConfig,
        EffectsConfig,
        FibreConfig,
        KindParams,
        NumericsConfig,
        Scene,
        scene_number,
    )

#: where each public name lives: imported on first use (``fibrillar.simulate`` imports the engine, and numba
#: with it; ``fibrillar.figures`` and the command's other parts need none of it: docs/performance.md, "Start-up")
_WHERE = {
    "ArrayConfig": "fibrillar.scene.models",
    "ArrayForce": "fibrillar.physics.control",
    "as_params": "fibrillar.physics.kernels",
    "Boundary": "fibrillar.physics.laws",
    "Cause": "fibrillar.physics.modes",
    "Contact": "fibrillar.physics.laws",
    "ControlledPath": "fibrillar.physics.control",
    "dump_scene": "fibrillar.scene.files",
    "Effect": "fibrillar.physics.effect",
    "EffectsConfig": "fibrillar.scene.models",
    "EventArray": "fibrillar.engine.events",
    "Fibre": "fibrillar.physics.fibre",
    "FibreConfig": "fibrillar.scene.models",
    "FibreKernel": "fibrillar.physics.kernels",
    "Flat": "fibrillar.physics.surface",
    "hookimpl": "fibrillar.plugins.hookspecs",
    "IncompleteRun": "fibrillar.result",
    "KindParams": "fibrillar.scene.models",
    "LawKernel": "fibrillar.physics.kernels",
    "load_scene": "fibrillar.scene.files",
    "LoadDragPull": "fibrillar.physics.path",
    "LoadPath": "fibrillar.physics.path",
    "Mode": "fibrillar.physics.modes",
    "NumericsConfig": "fibrillar.scene.models",
    "Phase": "fibrillar.physics.path",
    "PseudoRigidFibre": "fibrillar.physics.fibre",
    "read_events": "fibrillar.result",
    "read_run": "fibrillar.result",
    "scalar": "fibrillar.physics.scalar",
    "Scene": "fibrillar.scene.models",
    "scene_from_dict": "fibrillar.scene.files",
    "scene_number": "fibrillar.scene.models",
    "simulate": "fibrillar.engine.select",
    "SimulationError": "fibrillar.engine.numerics",
    "Simulator": "fibrillar.engine.select",
    "Sinusoid": "fibrillar.physics.surface",
    "Sphere": "fibrillar.physics.surface",
    "Stepper": "fibrillar.physics.control",
    "Surface": "fibrillar.physics.surface",
    "SurfaceKernel": "fibrillar.physics.kernels",
    "TipContactLaw": "fibrillar.physics.laws",
}

__version__ = "0.1.0"

__all__ = [
    "ArrayConfig",
    "ArrayForce",
    "Boundary",
    "Cause",
    "Contact",
    "ControlledPath",
    "Effect",
    "EffectsConfig",
    "EventArray",
    "Fibre",
    "FibreConfig",
    "FibreKernel",
    "Flat",
    "IncompleteRun",
    "KindParams",
    "LawKernel",
    "LoadDragPull",
    "LoadPath",
    "Mode",
    "NumericsConfig",
    "Phase",
    "PseudoRigidFibre",
    "Scene",
    "SimulationError",
    "Simulator",
    "Sinusoid",
    "Sphere",
    "Stepper",
    "Surface",
    "SurfaceKernel",
    "TipContactLaw",
    "as_params",
    "dump_scene",
    "hookimpl",
    "load_scene",
    "read_events",
    "read_run",
    "scene_from_dict",
    "scalar",
    "scene_number",
    "simulate",
]


def __getattr__(name: str) -> object:
    """A public name, imported from its module on first use (PEP 562)."""
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'fibrillar' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])
