"""Counter-surfaces (section 3): height, slope and local angle at any x.

A surface is described in its own frame, ``y = h(x)``, with y pointing from the
surface towards the fibre backing; the load path places that frame in the
world. Analytic surfaces give exact height and slope at any continuous x; the
paper's discrete scheme samples them at spacing e (:meth:`Surface.sampled`).
New kinds are added the way tip laws are: subclass, give ``name`` and
``Params``, return the class from a ``fibrillar_surfaces`` hook.

A surface is written once, on scalars (:mod:`fibrillar.physics.scalar`): ``height`` and ``slope`` (and,
optionally, ``bounds`` over a stretch) are plain functions of a NamedTuple of the surface's named constants and
floats, marked ``@scalar``, NaN outside the domain; the class derives the compiled kernel the engine runs
(:meth:`Surface.kernel`) and the array methods plots and tests call, which raise :class:`SurfaceDomainError`
outside it (docs/extending.md, section 8). A surface written the older way, with numpy methods, still runs,
with the engine's rules as Python.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np
from pydantic import Field

from fibrillar.physics import scalar as sc
from fibrillar.physics.kernels import SurfaceKernel
from fibrillar.physics.params import KindParams, SceneConflict
from fibrillar.physics.scalar import scalar

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


class SurfaceDomainError(ValueError):
    """A point was asked for where the surface does not exist."""


#: the functions a surface writes on scalars, after its constants: name -> (arguments, outputs); height and
#: slope it must, bounds over a stretch and curvature it may
SURFACE_CONTRACT = {
    "height": sc.Contract("f", 1),
    "slope": sc.Contract("f", 1),
    "bounds": sc.Contract("ff", 3),
    "curvature": sc.Contract("f", 1),
}
#: the functions of x whose array forms refuse a point outside the domain
_OF_X = ("height", "slope", "curvature")


class Surface(sc.ScalarPart, ABC):
    """A rigid profile ``y = h(x)`` (m).

    Subclass this, give it a ``name`` (the scene's ``[surface] kind``) and a ``Params`` model, write ``height``
    and ``slope`` once as ``@scalar`` functions of its ``Constants`` and a float x (NaN outside the domain), and
    return the constants from :meth:`constants`; optionally state its bounds (:meth:`global_bounds`, and
    ``bounds`` over a stretch, a ``@scalar`` function too). On an instance ``height`` and ``slope`` take and
    return numpy arrays, and raise :class:`SurfaceDomainError` outside :attr:`domain`.
    """

    name: ClassVar[str]
    Params: ClassVar[type[KindParams]]
    CONTRACT = SURFACE_CONTRACT
    REQUIRED = ("height", "slope")
    PART = "surface"
    SECTION = "section 8"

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

    def require(self, x: ArrayLike) -> NDArray[np.float64]:
        """``x`` as an array, or :class:`SurfaceDomainError` if any point lies outside :attr:`domain`."""
        x = np.asarray(x, dtype=float)
        lo, hi = self.domain
        if x.size and not (x.min() > lo and x.max() < hi):
            lo, hi = self.domain
            raise SurfaceDomainError(f"x outside the {self.name} surface's domain ({lo:g}, {hi:g}) m")
        return x

    @abstractmethod
    def height(self, x: ArrayLike) -> NDArray[np.float64]:
        """h(x), m. Written on scalars: ``height(c, x)``, NaN outside the domain."""

    @abstractmethod
    def slope(self, x: ArrayLike) -> NDArray[np.float64]:
        """dh/dx (dimensionless). Written on scalars: ``slope(c, x)``, NaN outside the domain."""

    def global_bounds(self) -> tuple[float, float, float]:
        """(height_min, height_max, slope_max): ``height_min <= h(x) <= height_max`` and ``|h(a) - h(b)| <=
        slope_max |a - b|`` for every x, a, b in the domain, as computed (rounding included), by which the engine
        skips sampling a shaft that provably clears the surface (docs/model.md 9.3). Infinite (the default)
        unless they are proven: a bound that is wrong is a missed side contact."""
        return (-math.inf, math.inf, math.inf)

    def _broadcast(self, name: str, *args: Any) -> Any:
        # the array forms of height and slope refuse a point outside the domain, where the scalar ones give NaN
        if name in _OF_X:
            args = (self.require(args[0]),)
        return super()._broadcast(name, *args)

    def curvature(self, x: ArrayLike) -> NDArray[np.float64]:
        """d^2h/dx^2, 1/m: for Newton steps along the surface. Zero unless a kind says otherwise."""
        return np.zeros(np.shape(x))

    def kernel(self) -> SurfaceKernel | None:
        """This profile as compiled scalar functions, or None: the rules then run as Python with it
        (:meth:`python_kernel`).

        A surface written on scalars gets its kernel from them (compiled by numba; None, with a warning saying
        why, if numba cannot compile them), with its :meth:`global_bounds`. A surface of numpy methods may
        return a hand-written :class:`fibrillar.physics.kernels.SurfaceKernel` here; the default is None.
        """
        found = self._compiled_kernel()
        if found is None:
            return None
        compiled, params = found
        return SurfaceKernel(
            compiled["height"], compiled["slope"], params, *self.global_bounds(), compiled.get("bounds")
        )

    def python_kernel(self) -> SurfaceKernel:
        """This profile as the engine's rules call it when they run as Python (``[numerics] engine =
        "python"``): the scalar functions as written, with the constants as the NamedTuple; a hand-written
        kernel's functions uncompiled; or, without either, its methods on scalars."""
        from fibrillar.physics import kernels as k

        if self.on_scalars:
            fn = self.scalar_functions
            constants = self._scalar_state[0]
            return SurfaceKernel(fn["height"], fn["slope"], constants, *self.global_bounds(), fn.get("bounds"))
        kernel = self.kernel()
        if kernel is not None:
            return k.uncompiled(kernel)
        return SurfaceKernel(k.method_height, k.method_slope, self)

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

    def local_angle(self, x: ArrayLike) -> NDArray[np.float64]:
        """theta_local = atan(dh/dx), rad (section 4.2)."""
        return np.arctan(self.slope(x))

    def sampled(self, x_min: float, x_max: float, spacing: float) -> SampledSurface:
        """The profile sampled every ``spacing`` from ``x_min`` to at least ``x_max`` (section 3)."""
        if not (spacing > 0 and x_max > x_min):
            raise ValueError(f"need spacing > 0 and x_max > x_min, got {spacing=}, {x_min=}, {x_max=}")
        count = math.ceil((x_max - x_min) / spacing) + 1
        x = x_min + spacing * np.arange(count)
        return SampledSurface(x, self.height(x))


# -- a sampled profile (section 3): straight segments between evenly spaced samples ----------------------

#: segments per block of the block table: a shaft's stretch of a rough profile (~12 um, 200 segments at
#: 62.5 nm) spans about a dozen blocks, and the table adds 3/16 of a value per sample
BLOCK = 16


class SampledConstants(NamedTuple):
    """What a sampled profile's scalar functions read: its spacing, and its samples and block table in one array
    (``data``: the heights y_k, the positions x_k, then per block of BLOCK segments the lowest sample, the highest
    and the steepest segment; read through :func:`sample_y`, :func:`sample_x` and :func:`block_bounds`). One
    array, not five: the engine's rules pass the constants by value from function to function, and five arrays
    cost 1.6 times one in the local bounds (docs/performance.md). The positions are kept (not rebuilt as x0 + k
    spacing) so that the functions bracket x between the very same numbers as the samples."""

    x0: float  #: the first sample's x, m
    spacing: float  #: the even spacing, m
    n: int  #: the number of samples
    blocks: int  #: the number of blocks of the block table
    data: NDArray[np.float64]  #: y_0 .. y_(n-1), x_0 .. x_(n-1), low, high, steep (blocks each)


def sampled_blocks(
    y: NDArray[np.float64], steepness: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The block table of a sampled profile with heights ``y`` and segment steepnesses ``|slope|``: per block of
    BLOCK segments (block m holds segments m BLOCK .. m BLOCK + BLOCK - 1, and so samples m BLOCK .. m BLOCK +
    BLOCK) its lowest and highest sample and its steepest segment (docs/model.md 9.3, "Local bounds"). A
    straight segment lies between its samples, so these bound the profile over the block."""
    starts = np.arange(0, len(y) - 1, BLOCK)
    lo = np.minimum.reduceat(np.minimum(y[:-1], y[1:]), starts)
    hi = np.maximum.reduceat(np.maximum(y[:-1], y[1:]), starts)
    steep = np.maximum.reduceat(steepness, starts)
    return lo, hi, steep


@scalar
def sample_y(c: SampledConstants, k: int) -> float:
    """y_k, m."""
    return c.data[k]


@scalar
def sample_x(c: SampledConstants, k: int) -> float:
    """x_k, m."""
    return c.data[c.n + k]


@scalar
def block_bounds(c: SampledConstants, m: int) -> tuple[float, float, float]:
    """Block m's lowest sample, highest sample and steepest segment."""
    table = 2 * c.n + m
    return c.data[table], c.data[table + c.blocks], c.data[table + 2 * c.blocks]


@scalar
def sampled_bracket(c: SampledConstants, x: float) -> int:
    """searchsorted(x_k, x, side="right") - 1 for x in [x_0, x_(n-1)]: the k with x_k <= x < x_(k+1)."""
    n = c.n
    # even spacing gives the segment to within rounding; the comparisons then make it exact
    k = min(max(int(math.floor((x - c.x0) / c.spacing)), 0), n - 1)
    while k < n - 1 and sample_x(c, k + 1) <= x:
        k += 1
    while k > 0 and sample_x(c, k) > x:
        k -= 1
    return k


@scalar
def sampled_within(c: SampledConstants, x: float) -> bool:
    """x_0 <= x <= x_(n-1): the profile's domain (False for NaN)."""
    return x >= sample_x(c, 0) and x <= sample_x(c, c.n - 1)


@scalar
def sampled_height(c: SampledConstants, x: float) -> float:
    """np.interp(x, x_k, y_k), step for step as numpy computes it (section 3: straight segments); NaN outside."""
    if not sampled_within(c, x):
        return math.nan
    j = sampled_bracket(c, x)
    if j == c.n - 1 or sample_x(c, j) == x:
        return sample_y(c, j)
    y0, y1, x0, x1 = sample_y(c, j), sample_y(c, j + 1), sample_x(c, j), sample_x(c, j + 1)
    slope = (y1 - y0) / (x1 - x0)
    h = slope * (x - x0) + y0
    if math.isnan(h):  # numpy's fallbacks for a non-finite slope
        h = slope * (x - x1) + y1
        if math.isnan(h) and y0 == y1:
            h = y0
    return h


@scalar
def sampled_slope(c: SampledConstants, x: float) -> float:
    """The slope of the segment holding x, the last one at x_(n-1) (section 3's discrete local angle); NaN outside."""
    if not sampled_within(c, x):
        return math.nan
    k = min(sampled_bracket(c, x), c.n - 2)
    return (sample_y(c, k + 1) - sample_y(c, k)) / (sample_x(c, k + 1) - sample_x(c, k))


@scalar
def sampled_bounds(c: SampledConstants, a: float, b: float) -> tuple[float, float, float]:
    """The bounds of a sampled profile over a <= x <= b: the block table's lowest and highest sample and steepest
    segment over the blocks holding the segments of the stretch within the samples (docs/model.md 9.3, "Local
    bounds"): O(blocks spanned). (-inf, inf, inf) for an empty or NaN stretch."""
    n = c.n
    a, b = max(a, sample_x(c, 0)), min(b, sample_x(c, n - 1))
    if not a <= b:
        return -math.inf, math.inf, math.inf
    first = min(sampled_bracket(c, a), n - 2) // BLOCK
    last = min(sampled_bracket(c, b), n - 2) // BLOCK
    lo, hi, steep = math.inf, -math.inf, 0.0
    for m in range(first, last + 1):
        low, high, steepest = block_bounds(c, m)
        lo = min(lo, low)
        hi = max(hi, high)
        steep = max(steep, steepest)
    return lo, hi, steep


def sampled_constants(x: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[SampledConstants, float]:
    """(the constants of the profile of samples (x, y), its steepest segment)."""
    x, y = (np.asarray(v, dtype=np.float64) for v in (x, y))
    steepness = np.abs(np.diff(y) / np.diff(x))
    low, high, steep = sampled_blocks(y, steepness)
    data = np.ascontiguousarray(np.concatenate([y, x, low, high, steep]), dtype=np.float64)
    return SampledConstants(float(x[0]), float(x[1] - x[0]), len(x), len(low), data), float(np.max(steepness))


class SampledSurface(Surface):
    """A profile known only at points ``x_k`` (increasing, evenly spaced), as in the paper.

    Between points it is the straight segment, so its height is continuous and
    its slope is that of the segment, the paper's discrete local angle.
    """

    name = "sampled"
    Params = KindParams
    Constants = SampledConstants
    height = sampled_height
    slope = sampled_slope
    bounds = sampled_bounds

    def __init__(self, x: ArrayLike, y: ArrayLike) -> None:
        super().__init__(KindParams())
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        if self.x.ndim != 1 or self.x.shape != self.y.shape or len(self.x) < 2:
            raise ValueError("x and y must be 1-D arrays of the same length, at least 2")
        self.spacing = float(self.x[1] - self.x[0])
        if not self.spacing > 0 or not np.allclose(np.diff(self.x), self.spacing, rtol=1e-9, atol=0):
            raise ValueError("x must increase in even steps")

    def constants(self) -> SampledConstants:
        return self._sampled[0]

    @functools.cached_property
    def _sampled(self) -> tuple[SampledConstants, float]:
        """(the constants, the steepest segment), computed once."""
        return sampled_constants(self.x, self.y)

    def global_bounds(self) -> tuple[float, float, float]:
        """Straight segments: the heights lie between the samples', and the steepest segment bounds the slope."""
        return float(self.y.min()), float(self.y.max()), self._sampled[1]

    @property
    def domain(self) -> tuple[float, float]:
        # closed at the sample ends: nudge outwards so that contains() admits them
        return (float(np.nextafter(self.x[0], -np.inf)), float(np.nextafter(self.x[-1], np.inf)))

    @property
    def feature_length(self) -> float | None:
        return self.spacing

    def index_of(self, x: ArrayLike) -> NDArray[np.intp]:
        """Index of the nearest sample."""
        x = self.require(x)
        return np.clip(np.rint((x - self.x[0]) / self.spacing).astype(np.intp), 0, len(self.x) - 1)


class SphereParams(KindParams):
    radius: float = Field(0.02, ge=1e-6, le=10, description="sphere radius R, m (section 3: 2 cm)")

    def check_scene(self, scene: Any) -> None:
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


class SphereConstants(NamedTuple):
    radius: float  #: R, m


class Sphere(Surface):
    """Spherical probe, apex at the origin: ``h = sqrt(R^2 - x^2) - R``.

    Written as ``-x^2 / (R + sqrt(R^2 - x^2))``, which is exact where the
    difference form would lose about half the digits (x << R).
    """

    name = "sphere"
    Params = SphereParams
    Constants = SphereConstants

    def __init__(self, params: SphereParams) -> None:
        super().__init__(params)
        self.radius = params.radius

    def constants(self) -> SphereConstants:
        return SphereConstants(self.radius)

    @property
    def domain(self) -> tuple[float, float]:
        return (-self.radius, self.radius)

    @scalar
    def height(c: SphereConstants, x: float) -> float:
        """h = -x^2 / (R + sqrt((R - x)(R + x))), the exact form of sqrt(R^2 - x^2) - R (section 3); NaN for
        |x| >= R."""
        q = (c.radius - x) * (c.radius + x)
        if not q > 0:
            return math.nan
        return -(x * x) / (c.radius + math.sqrt(q))

    @scalar
    def slope(c: SphereConstants, x: float) -> float:
        """dh/dx = -x / sqrt((R - x)(R + x)) (section 3); NaN for |x| >= R."""
        q = (c.radius - x) * (c.radius + x)
        if not q > 0:
            return math.nan
        return -x / math.sqrt(q)

    def global_bounds(self) -> tuple[float, float, float]:
        """-R <= h <= 0 (the apex); the slope has no bound (it grows without limit at |x| -> R)."""
        return (-self.radius, 0.0, math.inf)

    @scalar
    def curvature(c: SphereConstants, x: float) -> float:
        """d^2h/dx^2 = -R^2 / ((R - x)(R + x))^(3/2); NaN for |x| >= R."""
        q = (c.radius - x) * (c.radius + x)
        if not q > 0:
            return math.nan
        return -(c.radius * c.radius) / math.sqrt(q) ** 3

    @property
    def concave(self) -> bool:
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

    def check_scene(self, scene: Any) -> None:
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


class SinusoidConstants(NamedTuple):
    half_amplitude: float  #: A/2, m
    wavelength: float  #: lambda, m
    phase_turns: float  #: the phase in turns, phase_deg / 360


@scalar
def sinusoid_angle(c: SinusoidConstants, x: float) -> float:
    """2 pi x / lambda + phase, reduced to one turn before multiplying by 2 pi: large x keeps its digits."""
    turns = x / c.wavelength + c.phase_turns
    return 2 * math.pi * (turns - np.rint(turns))


class Sinusoid(Surface):
    """``h = (A/2) sin(2 pi x / lambda + phase)``, A peak to peak (section 7; docs/model.md §5)."""

    name = "sinusoid"
    Params = SinusoidParams
    Constants = SinusoidConstants

    def __init__(self, params: SinusoidParams) -> None:
        super().__init__(params)
        self.half_amplitude = params.amplitude / 2
        self.wavelength = params.wavelength
        self._phase_turns = params.phase_deg / 360.0

    def constants(self) -> SinusoidConstants:
        return SinusoidConstants(self.half_amplitude, self.wavelength, self._phase_turns)

    @scalar
    def height(c: SinusoidConstants, x: float) -> float:
        """h = (A/2) sin(2 pi x / lambda + phase) (section 7)."""
        return c.half_amplitude * math.sin(sinusoid_angle(c, x))

    @scalar
    def slope(c: SinusoidConstants, x: float) -> float:
        """dh/dx = (A/2) (2 pi / lambda) cos(2 pi x / lambda + phase) (section 7)."""
        return c.half_amplitude * (2 * math.pi / c.wavelength) * math.cos(sinusoid_angle(c, x))

    def global_bounds(self) -> tuple[float, float, float]:
        """|h| <= A/2 and |h'| <= (A/2)(2 pi / lambda)."""
        return (-self.half_amplitude, self.half_amplitude, self.half_amplitude * (2 * math.pi / self.wavelength))

    @scalar
    def curvature(c: SinusoidConstants, x: float) -> float:
        """d^2h/dx^2 = -(A/2) (2 pi / lambda)^2 sin(2 pi x / lambda + phase)."""
        return -c.half_amplitude * (2 * math.pi / c.wavelength) ** 2 * math.sin(sinusoid_angle(c, x))

    @property
    def concave(self) -> bool:
        return self.half_amplitude == 0

    @property
    def feature_length(self) -> float | None:
        return None if self.half_amplitude == 0 else self.wavelength


class FlatParams(KindParams):
    pass


class FlatConstants(NamedTuple):
    """The plane has none."""


class Flat(Surface):
    """The plane ``h = 0``: the analytic limit every rough surface should approach."""

    name = "flat"
    Params = FlatParams
    Constants = FlatConstants

    def constants(self) -> FlatConstants:
        return FlatConstants()

    @scalar
    def height(c: FlatConstants, x: float) -> float:
        """h = 0 on the plane."""
        return 0.0

    @scalar
    def slope(c: FlatConstants, x: float) -> float:
        """dh/dx = 0 on the plane."""
        return 0.0

    def global_bounds(self) -> tuple[float, float, float]:
        return (0.0, 0.0, 0.0)

    @property
    def concave(self) -> bool:
        return True
