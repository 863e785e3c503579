"""fibrillar: quasi-static simulation of adhesive microfibre arrays on rough surfaces.

Built on the model of Gillies & Fearing (2014), J. R. Soc. Interface 11:20140021.
"""

from .config import ArrayConfig, EffectsConfig, FibreConfig, KindParams, NumericsConfig, Scene
from .fibre import Fibre, PseudoRigidFibre
from .hookspecs import hookimpl
from .laws import Contact, TipContactLaw
from .modes import Cause, Mode
from .path import LoadDragPull, LoadPath, Phase
from .simulator import SimulationError, Simulator, simulate
from .surface import Flat, Sinusoid, Sphere, Surface

__version__ = "0.1.0"

__all__ = [
    "ArrayConfig",
    "Cause",
    "Mode",
    "SimulationError",
    "Simulator",
    "simulate",
    "Contact",
    "EffectsConfig",
    "Fibre",
    "FibreConfig",
    "Flat",
    "KindParams",
    "LoadDragPull",
    "LoadPath",
    "NumericsConfig",
    "Phase",
    "PseudoRigidFibre",
    "Scene",
    "Sinusoid",
    "Sphere",
    "Surface",
    "TipContactLaw",
    "hookimpl",
]
