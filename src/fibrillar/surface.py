"""Counter-surfaces (section 3): height, slope and local angle at any x.

A surface is described in its own frame, ``y = h(x)``, with y pointing from the
surface towards the fibre backing; the load path places that frame in the
world. Analytic surfaces give exact height and slope at any continuous x; the
paper's discrete scheme samples them at spacing e (:meth:`Surface.sampled`).
New kinds are added the way tip laws are: subclass, give ``name`` and
``Params``, return the class from a ``fibrillar_surfaces`` hook.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from pydantic import Field

from .config import KindParams, SceneConflict

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


class SurfaceDomainError(ValueError):
    """A point was asked for where the surface does not exist."""


class Surface(ABC):
    """A rigid profile ``y = h(x)`` (m)."""

    name: ClassVar[str]
    Params: ClassVar[type[KindParams]]

    def __init__(self, params: KindParams) -> None:
        if not isinstance(params, self.Params):
            raise TypeError(f"{type(self).__name__} takes {self.Params.__name__}, got {type(params).__name__}")
        self.params = params

    @property
    def domain(self) -> tuple[float, float]:
        """(x_min, x_max) where the surface exists, m; outside it there is no surface."""
        return (-math.inf, math.inf)

    def contains(self, x: ArrayLike) -> NDArray[np.bool_]:
        """True where the surface exists (strictly inside :attr:`domain`)."""
        lo, hi = self.domain
        x = np.asarray(x, dtype=float)
        return (x > lo) & (x < hi)

    def require(self, x: ArrayLike) -> NDArray:
        """``x`` as an array, or :class:`SurfaceDomainError` if any point lies outside :attr:`domain`."""
        x = np.asarray(x, dtype=float)
        lo, hi = self.domain
        if x.size and not (x.min() > lo and x.max() < hi):
            lo, hi = self.domain
            raise SurfaceDomainError(f"x outside the {self.name} surface's domain ({lo:g}, {hi:g}) m")
        return x

    @abstractmethod
    def height(self, x: ArrayLike) -> NDArray:
        """h(x), m."""

    @abstractmethod
    def slope(self, x: ArrayLike) -> NDArray:
        """dh/dx (dimensionless)."""

    def curvature(self, x: ArrayLike) -> NDArray:
        """d^2h/dx^2, 1/m: for Newton steps along the surface. Zero unless a kind says otherwise."""
        return np.zeros(np.shape(x))

    @property
    def concave(self) -> bool:
        """True if h'' <= 0 everywhere: a straight shaft above the tangent at its tip then clears it (side contact)."""
        return False

    @property
    def feature_length(self) -> float | None:
        """Shortest length over which the profile changes shape (m), or None if smooth at the fibre scale.

        Side-contact checks sample a shaft at a fraction of this.
        """
        return None

    def local_angle(self, x: ArrayLike) -> NDArray:
        """theta_local = atan(dh/dx), rad (section 4.2)."""
        return np.arctan(self.slope(x))

    def sampled(self, x_min: float, x_max: float, spacing: float) -> SampledSurface:
        """The profile sampled every ``spacing`` from ``x_min`` to at least ``x_max`` (section 3)."""
        if not (spacing > 0 and x_max > x_min):
            raise ValueError(f"need spacing > 0 and x_max > x_min, got {spacing=}, {x_min=}, {x_max=}")
        count = math.ceil((x_max - x_min) / spacing) + 1
        x = x_min + spacing * np.arange(count)
        return SampledSurface(x, self.height(x))


class SampledSurface(Surface):
    """A profile known only at points ``x_k`` (increasing, evenly spaced), as in the paper.

    Between points it is the straight segment, so its height is continuous and
    its slope is that of the segment, the paper's discrete local angle.
    """

    name = "sampled"
    Params = KindParams

    def __init__(self, x: ArrayLike, y: ArrayLike) -> None:
        super().__init__(KindParams())
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        if self.x.ndim != 1 or self.x.shape != self.y.shape or len(self.x) < 2:
            raise ValueError("x and y must be 1-D arrays of the same length, at least 2")
        self.spacing = float(self.x[1] - self.x[0])
        if not self.spacing > 0 or not np.allclose(np.diff(self.x), self.spacing, rtol=1e-9, atol=0):
            raise ValueError("x must increase in even steps")

    @property
    def domain(self):
        # closed at the sample ends: nudge outwards so that contains() admits them
        return (float(np.nextafter(self.x[0], -np.inf)), float(np.nextafter(self.x[-1], np.inf)))

    @property
    def feature_length(self):
        return self.spacing

    def index_of(self, x: ArrayLike) -> NDArray[np.intp]:
        """Index of the nearest sample."""
        x = self.require(x)
        return np.clip(np.rint((x - self.x[0]) / self.spacing).astype(np.intp), 0, len(self.x) - 1)

    def height(self, x):
        x = self.require(x)
        return np.interp(x, self.x, self.y)

    def slope(self, x):
        x = self.require(x)
        k = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, len(self.x) - 2)
        return (self.y[k + 1] - self.y[k]) / (self.x[k + 1] - self.x[k])


class SphereParams(KindParams):
    radius: float = Field(0.02, ge=1e-6, le=10, description="sphere radius R, m (section 3: 2 cm)")

    def check_scene(self, scene) -> None:
        # every tip must stay over the sphere for the whole path
        array = scene.array
        span = (array.count - 1) / 2 * array.pitch + array.length + array.length_spread
        travel = sum(getattr(scene.path, k, 0.0) for k in ("load_distance", "drag_distance", "unload_distance"))
        if self.radius <= span + travel:
            raise SceneConflict(
                "radius",
                f"a sphere of radius {self.radius:g} m does not reach under the whole "
                f"array (half-span {span:g} m) along the path ({travel:g} m)",
            )


class Sphere(Surface):
    """Spherical probe, apex at the origin: ``h = sqrt(R^2 - x^2) - R``.

    Written as ``-x^2 / (R + sqrt(R^2 - x^2))``, which is exact where the
    difference form would lose about half the digits (x << R).
    """

    name = "sphere"
    Params = SphereParams

    def __init__(self, params: SphereParams) -> None:
        super().__init__(params)
        self.radius = params.radius

    @property
    def domain(self):
        return (-self.radius, self.radius)

    def _root(self, x) -> NDArray:
        x = np.asarray(x, dtype=float)
        q = (self.radius - x) * (self.radius + x)
        if q.size and not q.min() > 0:  # outside the domain (or NaN): refuse, as require() does
            self.require(x)
        return np.sqrt(q)

    def height(self, x):
        x = np.asarray(x, dtype=float)
        return -(x**2) / (self.radius + self._root(x))

    def slope(self, x):
        return -np.asarray(x, dtype=float) / self._root(x)

    def curvature(self, x):
        return -(self.radius**2) / self._root(x) ** 3

    @property
    def concave(self):
        return True


class SinusoidParams(KindParams):
    amplitude: float = Field(
        1e-6,
        ge=0,
        le=1e-3,
        description="peak-to-peak amplitude A, m: h = (A/2) sin(2 pi x / lambda + phase) (section 7)",
    )
    wavelength: float = Field(10e-6, ge=1e-9, le=1.0, description="wavelength lambda, m")
    phase_deg: float = Field(0.0, ge=-360, le=360, description="phase, deg")

    def check_scene(self, scene) -> None:
        # Delta is measured to the mean line, so the crests go A/2 further (against the
        # nominal tip depth: conservative for indentation_reference = "lowest")
        indentation = getattr(scene.path, "indentation", None)
        depth = scene.array.length * math.sin(math.radians(scene.array.angle_deg))
        if indentation is not None and indentation + self.amplitude / 2 >= depth:
            raise SceneConflict(
                "amplitude",
                f"with indentation {indentation:g} m the crests (A/2 = {self.amplitude / 2:g} m above the mean line) "
                f"reach the backing, {depth:g} m above the nominal rest tip",
            )


class Sinusoid(Surface):
    """``h = (A/2) sin(2 pi x / lambda + phase)``, A peak to peak (section 7; model-notes 3.8)."""

    name = "sinusoid"
    Params = SinusoidParams

    def __init__(self, params: SinusoidParams) -> None:
        super().__init__(params)
        self.half_amplitude = params.amplitude / 2
        self.wavelength = params.wavelength
        self._phase_turns = params.phase_deg / 360.0

    def _angle(self, x) -> NDArray:
        # reduce to one turn before multiplying by 2 pi: large x keeps its digits
        turns = np.asarray(x, dtype=float) / self.wavelength + self._phase_turns
        return 2 * math.pi * (turns - np.rint(turns))

    def height(self, x):
        return self.half_amplitude * np.sin(self._angle(x))

    def slope(self, x):
        return self.half_amplitude * (2 * math.pi / self.wavelength) * np.cos(self._angle(x))

    def curvature(self, x):
        return -self.half_amplitude * (2 * math.pi / self.wavelength) ** 2 * np.sin(self._angle(x))

    @property
    def concave(self):
        return self.half_amplitude == 0

    @property
    def feature_length(self):
        return None if self.half_amplitude == 0 else self.wavelength


class FlatParams(KindParams):
    pass


class Flat(Surface):
    """The plane ``h = 0``: the analytic limit every rough surface should approach."""

    name = "flat"
    Params = FlatParams

    def height(self, x):
        return np.zeros(np.shape(x))

    def slope(self, x):
        return np.zeros(np.shape(x))

    @property
    def concave(self):
        return True
