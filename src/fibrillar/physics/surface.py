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
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numba import njit
from pydantic import Field

from fibrillar.physics.kernels import SurfaceKernel, as_params
from fibrillar.physics.params import KindParams, SceneConflict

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
        """h(x), m."""

    @abstractmethod
    def slope(self, x: ArrayLike) -> NDArray[np.float64]:
        """dh/dx (dimensionless)."""

    def curvature(self, x: ArrayLike) -> NDArray[np.float64]:
        """d^2h/dx^2, 1/m: for Newton steps along the surface. Zero unless a kind says otherwise."""
        return np.zeros(np.shape(x))

    def kernel(self) -> SurfaceKernel | None:
        """This profile as compiled scalar functions, or None (the default): the rules then run as Python with it.

        The functions of a :class:`fibrillar.physics.kernels.SurfaceKernel` must compute
        what :meth:`height` and :meth:`slope` compute, and return NaN where
        those raise :class:`SurfaceDomainError`. See :mod:`fibrillar.physics.kernels`.
        """
        return None

    def python_kernel(self) -> SurfaceKernel:
        """This profile as the engine's rules call it when they run as Python (``[numerics] engine =
        "python"``): its kernel's functions uncompiled, or, without a kernel, its methods on scalars."""
        from fibrillar.physics import kernels as k

        kernel = self.kernel()
        if kernel is not None:
            return k.uncompiled(kernel)
        return SurfaceKernel(k.method_height, k.method_slope, self)  # type: ignore[arg-type]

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

    def height(self, x: ArrayLike) -> NDArray[np.float64]:
        x = self.require(x)
        return np.interp(x, self.x, self.y)

    def slope(self, x: ArrayLike) -> NDArray[np.float64]:
        x = self.require(x)
        k = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, len(self.x) - 2)
        return (self.y[k + 1] - self.y[k]) / (self.x[k + 1] - self.x[k])

    def kernel(self) -> SurfaceKernel:
        """params: x0, spacing, n, the n samples y_k, the n sample positions x_k, then the block table
        (:func:`sampled_blocks`).

        The positions are kept (not rebuilt as x0 + k spacing) so that the
        kernel brackets x between the very same numbers as :meth:`height`.
        """
        n = len(self.x)
        steepness = np.abs(np.diff(self.y) / np.diff(self.x))
        params = np.concatenate([[self.x[0], self.spacing, n], self.y, self.x, sampled_blocks(self.y, steepness)])
        # straight segments: the heights lie between the samples' and the steepest segment bounds the slope
        steepest = float(np.max(steepness))
        return SurfaceKernel(
            _sampled_height,
            _sampled_slope,
            as_params(*params),
            float(self.y.min()),
            float(self.y.max()),
            steepest,
            _sampled_bounds,
        )


# The sampled profile's params: [x0, spacing, n, y_0 .. y_(n-1), x_0 .. x_(n-1), nb, lo_0 .. lo_(nb-1),
# hi_0 .. hi_(nb-1), steep_0 .. steep_(nb-1)] (the block table, sampled_blocks).
_SAMPLED_Y = 3
#: segments per block of the block table: a shaft's stretch of a rough profile (~12 um, 200 segments at
#: 62.5 nm) spans about a dozen blocks, and the table adds 3/16 of a value per sample
BLOCK = 16


def sampled_blocks(y: NDArray, steepness: NDArray) -> NDArray:
    """The block table of a sampled profile with heights ``y`` and segment steepnesses ``|slope|``: nb, then
    per block of BLOCK segments (block m holds segments m BLOCK .. m BLOCK + BLOCK - 1, and so samples
    m BLOCK .. m BLOCK + BLOCK) its lowest and highest sample and its steepest segment (docs/model.md 9.3,
    "Local bounds"). A straight segment lies between its samples, so these bound the profile over the block."""
    starts = np.arange(0, len(y) - 1, BLOCK)
    lo = np.minimum.reduceat(np.minimum(y[:-1], y[1:]), starts)
    hi = np.maximum.reduceat(np.maximum(y[:-1], y[1:]), starts)
    steep = np.maximum.reduceat(steepness, starts)
    return np.concatenate([[len(starts)], lo, hi, steep])


@njit(cache=True)
def _sampled_block_end(p: NDArray[np.float64]) -> int:
    """The index just past the sampled params' block table (where a kind may append its own)."""
    n = int(p[2])
    return _SAMPLED_Y + 2 * n + 1 + 3 * int(p[_SAMPLED_Y + 2 * n])


@njit(cache=True)
def _sampled_bounds(p: NDArray[np.float64], a: float, b: float) -> tuple[float, float, float]:
    """SurfaceKernel.bounds of a sampled profile: the block table's lowest and highest sample and steepest
    segment over the blocks holding the segments of a <= x <= b within the samples (docs/model.md 9.3,
    "Local bounds"): O(blocks spanned). (-inf, inf, inf) for an empty or NaN stretch."""
    n = int(p[2])
    xs = _SAMPLED_Y + n
    a, b = max(a, p[xs]), min(b, p[xs + n - 1])
    if not a <= b:
        return -math.inf, math.inf, math.inf
    table = _SAMPLED_Y + 2 * n
    nb = int(p[table])
    first = min(_sampled_bracket(p, a), n - 2) // BLOCK
    last = min(_sampled_bracket(p, b), n - 2) // BLOCK
    lo, hi, steep = math.inf, -math.inf, 0.0
    for m in range(first, last + 1):
        lo = min(lo, p[table + 1 + m])
        hi = max(hi, p[table + 1 + nb + m])
        steep = max(steep, p[table + 1 + 2 * nb + m])
    return lo, hi, steep


@njit(cache=True)
def _sampled_bracket(p: NDArray[np.float64], x: float) -> int:
    """searchsorted(x_k, x, side="right") - 1 for x in [x_0, x_(n-1)]: the k with x_k <= x < x_(k+1)."""
    n = int(p[2])
    xs = _SAMPLED_Y + n
    # even spacing gives the segment to within rounding; the comparisons then make it exact
    k = min(max(int(math.floor((x - p[0]) / p[1])), 0), n - 1)
    while k < n - 1 and p[xs + k + 1] <= x:
        k += 1
    while k > 0 and p[xs + k] > x:
        k -= 1
    return k


@njit(cache=True)
def _sampled_height(p: NDArray[np.float64], x: float) -> float:
    """np.interp(x, x_k, y_k), step for step as numpy computes it (section 3: straight segments); NaN outside."""
    n = int(p[2])
    ys, xs = _SAMPLED_Y, _SAMPLED_Y + n
    if not (x >= p[xs] and x <= p[xs + n - 1]):
        return math.nan
    j = _sampled_bracket(p, x)
    if j == n - 1 or p[xs + j] == x:
        return p[ys + j]
    slope = (p[ys + j + 1] - p[ys + j]) / (p[xs + j + 1] - p[xs + j])
    h = slope * (x - p[xs + j]) + p[ys + j]
    if math.isnan(h):  # numpy's fallbacks for a non-finite slope
        h = slope * (x - p[xs + j + 1]) + p[ys + j + 1]
        if math.isnan(h) and p[ys + j] == p[ys + j + 1]:
            h = p[ys + j]
    return h


@njit(cache=True)
def _sampled_slope(p: NDArray[np.float64], x: float) -> float:
    """The slope of the segment holding x, the last one at x_(n-1) (section 3's discrete local angle); NaN outside."""
    n = int(p[2])
    ys, xs = _SAMPLED_Y, _SAMPLED_Y + n
    if not (x >= p[xs] and x <= p[xs + n - 1]):
        return math.nan
    k = min(_sampled_bracket(p, x), n - 2)
    return (p[ys + k + 1] - p[ys + k]) / (p[xs + k + 1] - p[xs + k])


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
    def domain(self) -> tuple[float, float]:
        return (-self.radius, self.radius)

    def _root(self, x: ArrayLike) -> NDArray[np.float64]:
        x = np.asarray(x, dtype=float)
        q = (self.radius - x) * (self.radius + x)
        if q.size and not q.min() > 0:  # outside the domain (or NaN): refuse, as require() does
            self.require(x)
        return np.sqrt(q)

    def height(self, x: ArrayLike) -> NDArray[np.float64]:
        x = np.asarray(x, dtype=float)
        return -(x**2) / (self.radius + self._root(x))

    def slope(self, x: ArrayLike) -> NDArray[np.float64]:
        return -np.asarray(x, dtype=float) / self._root(x)

    def curvature(self, x: ArrayLike) -> NDArray[np.float64]:
        return -(self.radius**2) / self._root(x) ** 3

    def kernel(self) -> SurfaceKernel:
        """params: R. -R <= h <= 0 (the apex); the slope has no bound (it grows without limit at |x| -> R)."""
        return SurfaceKernel(_sphere_height, _sphere_slope, as_params(self.radius), -self.radius, 0.0)

    @property
    def concave(self) -> bool:
        return True


@njit(cache=True)
def _sphere_height(p: NDArray[np.float64], x: float) -> float:
    """h = -x^2 / (R + sqrt((R - x)(R + x))), the exact form of sqrt(R^2 - x^2) - R (section 3); NaN for |x| >= R."""
    radius = p[0]
    q = (radius - x) * (radius + x)
    if not q > 0:
        return math.nan
    return -(x * x) / (radius + math.sqrt(q))


@njit(cache=True)
def _sphere_slope(p: NDArray[np.float64], x: float) -> float:
    """dh/dx = -x / sqrt((R - x)(R + x)) (section 3); NaN for |x| >= R."""
    radius = p[0]
    q = (radius - x) * (radius + x)
    if not q > 0:
        return math.nan
    return -x / math.sqrt(q)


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


class Sinusoid(Surface):
    """``h = (A/2) sin(2 pi x / lambda + phase)``, A peak to peak (section 7; docs/model.md §5)."""

    name = "sinusoid"
    Params = SinusoidParams

    def __init__(self, params: SinusoidParams) -> None:
        super().__init__(params)
        self.half_amplitude = params.amplitude / 2
        self.wavelength = params.wavelength
        self._phase_turns = params.phase_deg / 360.0

    def _angle(self, x: ArrayLike) -> NDArray[np.float64]:
        # reduce to one turn before multiplying by 2 pi: large x keeps its digits
        turns = np.asarray(x, dtype=float) / self.wavelength + self._phase_turns
        return 2 * math.pi * (turns - np.rint(turns))

    def height(self, x: ArrayLike) -> NDArray[np.float64]:
        return self.half_amplitude * np.sin(self._angle(x))

    def slope(self, x: ArrayLike) -> NDArray[np.float64]:
        return self.half_amplitude * (2 * math.pi / self.wavelength) * np.cos(self._angle(x))

    def curvature(self, x: ArrayLike) -> NDArray[np.float64]:
        return -self.half_amplitude * (2 * math.pi / self.wavelength) ** 2 * np.sin(self._angle(x))

    def kernel(self) -> SurfaceKernel:
        """params: A/2, lambda, phase in turns (phase_deg / 360). |h| <= A/2 and |h'| <= (A/2)(2 pi / lambda)."""
        steepest = self.half_amplitude * (2 * math.pi / self.wavelength)
        params = as_params(self.half_amplitude, self.wavelength, self._phase_turns)
        return SurfaceKernel(
            _sinusoid_height, _sinusoid_slope, params, -self.half_amplitude, self.half_amplitude, steepest
        )

    @property
    def concave(self) -> bool:
        return self.half_amplitude == 0

    @property
    def feature_length(self) -> float | None:
        return None if self.half_amplitude == 0 else self.wavelength


@njit(cache=True)
def _sinusoid_angle(p: NDArray[np.float64], x: float) -> float:
    """2 pi x / lambda + phase, reduced to one turn first as :meth:`Sinusoid._angle` does."""
    turns = x / p[1] + p[2]
    return 2 * math.pi * (turns - np.rint(turns))


@njit(cache=True)
def _sinusoid_height(p: NDArray[np.float64], x: float) -> float:
    """h = (A/2) sin(2 pi x / lambda + phase) (section 7)."""
    return p[0] * math.sin(_sinusoid_angle(p, x))


@njit(cache=True)
def _sinusoid_slope(p: NDArray[np.float64], x: float) -> float:
    """dh/dx = (A/2) (2 pi / lambda) cos(2 pi x / lambda + phase) (section 7)."""
    return p[0] * (2 * math.pi / p[1]) * math.cos(_sinusoid_angle(p, x))


class FlatParams(KindParams):
    pass


class Flat(Surface):
    """The plane ``h = 0``: the analytic limit every rough surface should approach."""

    name = "flat"
    Params = FlatParams

    def height(self, x: ArrayLike) -> NDArray[np.float64]:
        return np.zeros(np.shape(x))

    def slope(self, x: ArrayLike) -> NDArray[np.float64]:
        return np.zeros(np.shape(x))

    def kernel(self) -> SurfaceKernel:
        """params: none."""
        return SurfaceKernel(_flat_zero, _flat_zero, as_params(), 0.0, 0.0, 0.0)

    @property
    def concave(self) -> bool:
        return True


@njit(cache=True)
def _flat_zero(p: NDArray[np.float64], x: float) -> float:
    """h = dh/dx = 0 on the plane."""
    return 0.0
