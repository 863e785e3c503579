"""fibrillar: quasi-static simulation of adhesive microfibre arrays on rough surfaces.

Built on the model of Gillies & Fearing (2014), J. R. Soc. Interface 11:20140021.

The names below are the public API, the one plugins import from; the subpackages are laid out as
the architecture is (``README.md``, "Layout"): ``physics`` (fibres, the array, tip
laws, surfaces, load paths, modes, kernels), ``scene`` (models, files, assembly), ``plugins`` (hooks,
kinds, registry, built-ins) and ``engine`` (the one set of rules, compiled by numba, both schemes, its
driver, events, observers).
"""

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
