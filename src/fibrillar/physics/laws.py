"""The tip contact law: the adhesion envelope of section 4 and what happens outside it.

Conventions (``docs/model.md`` section "Tip laws"):

* ``normal`` is the force the fibre applies to the surface through its tip,
  along the inward surface normal: **> 0 compressive** (pushing into the
  surface), < 0 tensile. This is the sign of eq. 4.2's ``F_o + F_n``.
* ``tangential`` is the same force along the local tangent
  ``t = (cos theta_local, sin theta_local)``, i.e. towards +x on a flat.
* ``peel_angle`` is the shaft angle ``theta_current - theta_local`` in
  radians (section 4.2); a law may ignore it.

A law describes the hold region by a *margin*: positive strictly inside, zero
on the boundary, negative outside. Only its sign and its zero set matter; its
size is a force scale, not a distance. A tip whose force leaves the hold
region slides if the normal force is at or above :meth:`slide_floor`, and
detaches (pulls off or peels) below it.

A law is written once, on scalars (:mod:`fibrillar.physics.scalar`): ``hold_margin``, ``slide_floor``
and ``shear_limits`` are plain functions of a record of the law's constants and floats, marked
``@scalar``; the class derives their array forms and the compiled kernel the engine runs. A law written
the older way (numpy methods, and optionally a hand-written ``kernel()``) still works as it did.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from enum import IntEnum
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np

from fibrillar.physics import scalar as sc
from fibrillar.physics.params import FibreConfig, KindParams
from fibrillar.physics.scalar import ScalarMethod  # noqa: F401  (re-exported: where the law methods lived)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fibrillar.physics.kernels import LawKernel


class Contact(IntEnum):
    """What a tip in contact does with a given force."""

    HOLD = 0
    SLIDE = 1
    DETACH = 2


class Boundary(NamedTuple):
    """A closed polygon around the hold region, for plots and tests.

    The compressive side of most envelopes is unbounded; it is cut at a chosen
    compression, and ``real`` is False on that cut (it is not a limit). The
    corners where the cut meets a real edge are real.
    """

    normal: NDArray[np.float64]
    tangential: NDArray[np.float64]
    real: NDArray[np.bool_]


def local_components(
    fx: ArrayLike, fy: ArrayLike, surface_angle: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Resolve a force on the surface, in world axes, into (normal, tangential).

    ``surface_angle`` is the local surface angle ``theta_local`` (radians,
    ``atan`` of the slope). ``normal`` > 0 is compressive: the force points
    into the surface, against its outward normal ``(-sin, cos)``.
    """
    c, s = np.cos(surface_angle), np.sin(surface_angle)
    fx, fy = np.asarray(fx, dtype=float), np.asarray(fy, dtype=float)
    return fx * s - fy * c, fx * c + fy * s


#: the envelope's functions a law may write on scalars: name -> (arguments after the constants, outputs)
SCALAR_CONTRACT = {"hold_margin": (3, 1), "slide_floor": (1, 1), "shear_limits": (2, 2)}


class TipContactLaw(sc.ScalarPart, ABC):
    """An adhesion envelope in the local surface frame (Fig. 3 of the paper).

    Subclass this, give it a ``name`` (the scene's ``[tip] law``) and a
    ``Params`` model (a :class:`fibrillar.KindParams` subclass holding
    its parameters with their units and ranges), write ``hold_margin``, ``slide_floor`` and
    ``shear_limits`` once as ``@scalar`` functions of its ``Constants`` and floats (or, the older way, as
    numpy methods), give it a ``boundary``, and return the class from a ``fibrillar_tip_laws`` hook
    implementation: see ``docs/extending.md``. On an instance every method takes and returns numpy
    arrays (broadcast together) and never returns NaN or inf.
    """

    name: ClassVar[str]
    Params: ClassVar[type[KindParams]]
    #: the envelope's functions, all written on scalars or none (fibrillar.physics.scalar.ScalarPart)
    CONTRACT = {name: sc.Contract("f" * args, outputs) for name, (args, outputs) in SCALAR_CONTRACT.items()}
    REQUIRED = tuple(SCALAR_CONTRACT)
    PART = "tip law"
    SECTION = "section 2"

    def __init__(self, params: KindParams, fibre: FibreConfig) -> None:
        if not isinstance(params, self.Params):
            raise TypeError(f"{type(self).__name__} takes {self.Params.__name__}, got {type(params).__name__}")
        self.params = params
        self.fibre = fibre

    @classmethod
    def with_defaults(cls, fibre: FibreConfig | None = None) -> TipContactLaw:
        """This law with every parameter at its default (Table 1), for ``fibre``."""
        fibre = fibre or FibreConfig()
        return cls(cls.Params.model_validate(cls.Params.inherit({}, {"fibre": fibre.model_dump()})), fibre)

    # -- the envelope -------------------------------------------------------

    @abstractmethod
    def hold_margin(self, normal: ArrayLike, tangential: ArrayLike, peel_angle: ArrayLike) -> NDArray[np.float64]:
        """> 0 strictly inside the hold region, 0 on its boundary, < 0 outside (N).

        Its zero set is the envelope, and it changes sign only there, so the
        simulator can locate, by root finding along a path, where a pinned
        tip's force first leaves the envelope.
        """

    @abstractmethod
    def slide_floor(self, peel_angle: ArrayLike) -> NDArray[np.float64]:
        """The most tensile normal force (N, < 0 tensile) at which a tip can still slide.

        A tip whose force leaves the hold region at a normal force below this
        detaches; at or above it, it slides.
        """

    @abstractmethod
    def shear_limits(self, normal: ArrayLike, peel_angle: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(lower, upper) tangential force (N) of the hold region at this normal force.

        Valid for ``normal >= slide_floor``, where the tip slides when its
        tangential force reaches a limit: the simulator places a sliding tip
        where its tangential force equals the limit it pushes against. Below
        the floor the limits at the floor are returned.
        """

    @abstractmethod
    def boundary(self, peel_angle: float = 0.0, max_compression: float | None = None, points: int = 400) -> Boundary:
        """The hold region's boundary at ``peel_angle``, cut at ``max_compression`` (N)."""

    # -- derived ------------------------------------------------------------

    def classify(self, normal: ArrayLike, tangential: ArrayLike, peel_angle: ArrayLike) -> NDArray[np.int8]:
        """HOLD inside (or on) the envelope; outside, SLIDE at or above the slide floor, else DETACH."""
        normal = np.asarray(normal, dtype=float)
        inside = self.hold_margin(normal, tangential, peel_angle) >= 0
        detach = normal < self.slide_floor(peel_angle)
        return np.where(inside, Contact.HOLD, np.where(detach, Contact.DETACH, Contact.SLIDE)).astype(np.int8)

    def kernel(self) -> LawKernel | None:
        """This envelope as compiled scalar functions, or None: the rules then run as Python (:meth:`python_kernel`).

        A law written on scalars gets its kernel from them (compiled by numba; None, with a warning saying
        why, if numba cannot compile them). A law of numpy methods may return a hand-written
        :class:`fibrillar.physics.kernels.LawKernel` here (see :mod:`fibrillar.physics.kernels`); the
        default is None.
        """
        from fibrillar.physics.kernels import LawKernel

        found = self._compiled_kernel()
        if found is None:
            return None
        compiled, params = found
        return LawKernel(compiled["hold_margin"], compiled["slide_floor"], compiled["shear_limits"], params)

    def python_kernel(self) -> LawKernel:
        """This envelope as the engine's rules call it when they run as Python (``[numerics] engine =
        "python"``, or a law numba cannot compile): the scalar functions as written, with the constants as
        the NamedTuple; a law of numpy methods through its methods, on scalars."""
        from fibrillar.physics import kernels as k

        if self.on_scalars:
            constants = self._scalar_state[0]
            fn = self.scalar_functions
            return k.LawKernel(fn["hold_margin"], fn["slide_floor"], fn["shear_limits"], constants)
        kernel = self.kernel()  # a hand-written kernel: its functions uncompiled
        if kernel is not None:
            return k.uncompiled(kernel)
        return k.LawKernel(k.method_hold_margin, k.method_slide_floor, k.method_shear_limits, self)

    def describe(self) -> dict[str, float]:
        """Named characteristic forces (N) for reports."""
        return {}

    def landmarks(self) -> list[tuple[str, float, float]]:
        """Points worth marking on an envelope plot: (label, normal, tangential), N."""
        return []


def compile_problem(cls: type[TipContactLaw], record: np.void) -> str:
    """Why numba cannot compile the law ``cls``'s scalar functions for this record ('' if it can)."""
    return sc.compiled_problem(cls, cls.scalar_functions, cls.CONTRACT, record)
