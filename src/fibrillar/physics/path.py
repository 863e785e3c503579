"""Load paths: where the surface is at each path position (section 3).

The array is fixed and the surface moves. A path maps the path position s
(the distance travelled, m) to the world position of the surface frame's
origin, ``(offset_x, offset_y)``, so the surface occupies
``y = offset_y + h(x - offset_x)``, and to the phase (load, drag, unload).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from enum import IntEnum
from typing import TYPE_CHECKING, Any, ClassVar, Generic, Literal, TypeVar

import numpy as np
from pydantic import Field, model_validator

from fibrillar.physics.params import ArrayConfig, KindParams, SceneConflict, conflict

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fibrillar.physics.fibre import Fibre


class Phase(IntEnum):
    LOAD = 0
    DRAG = 1
    UNLOAD = 2

    def __str__(self) -> str:
        return self.name.lower()


#: a path's parameter model (its ``Params``)
P = TypeVar("P", bound=KindParams)


class LoadPath(ABC, Generic[P]):
    """A displacement-controlled surface path, parametrised by distance travelled.

    Generic in its parameter model, so that ``self.params`` has its type: ``class Mine(LoadPath[MineParams])``.
    """

    name: ClassVar[str]
    Params: ClassVar[type[KindParams]]

    def __init__(self, params: P, reference_x: float, reference_y: float) -> None:
        self.params = params
        self.reference_x = float(reference_x)
        self.reference_y = float(reference_y)

    @classmethod
    def for_array(cls, params: P, fibres: Fibre, array: ArrayConfig) -> LoadPath[P]:
        """The path for these fibres; the reference point is :meth:`reference`."""
        return cls(params, *cls.reference(params, fibres, array))

    @classmethod
    def reference(cls, params: P, fibres: Fibre, array: ArrayConfig) -> tuple[float, float]:
        """(x, y) the path is anchored to; by default the nominal rest tip, m."""
        return nominal_tip(fibres, array)

    @property
    @abstractmethod
    def length(self) -> float:
        """Total path length, m."""

    @property
    @abstractmethod
    def drag_direction(self) -> float:
        """+1 or -1: the sign of the surface's x-motion while dragging. A shear force resists the drag when opposite."""

    @property
    @abstractmethod
    def breakpoints(self) -> NDArray[np.float64]:
        """Path positions where the phase changes, with 0 and :attr:`length`, m."""

    @abstractmethod
    def offset(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """World position of the surface origin at path position s, m."""

    @abstractmethod
    def phase(self, s: ArrayLike) -> NDArray[np.int8]:
        """:class:`Phase` at path position s (a breakpoint belongs to the phase it ends)."""

    def positions(self, step: float) -> NDArray[np.float64]:
        """Sample positions every ``step`` from 0 to the end, with every breakpoint added.

        A grid point within a billionth of a step of a breakpoint is the
        breakpoint itself (rounding), so a step that divides the phases gives
        exactly ``length / step + 1`` samples.
        """
        if not step > 0:
            raise ValueError(f"step must be positive, got {step!r}")
        count = math.floor(self.length / step * (1 + 1e-12))
        grid = step * np.arange(count + 1)
        breaks = self.breakpoints
        k = np.searchsorted(breaks, grid)
        gap = np.minimum(
            np.abs(grid - breaks[np.maximum(k - 1, 0)]), np.abs(grid - breaks[np.minimum(k, len(breaks) - 1)])
        )
        near = gap <= 1e-9 * step
        return np.unique(np.concatenate([grid[~near & (grid < self.length)], breaks]))


def nominal_tip(fibres: Fibre, array: ArrayConfig) -> tuple[float, float]:
    """Rest tip of a fibre with the nominal length and angle at the array's centre, m."""
    theta = math.radians(array.angle_deg)
    return (
        float(np.mean(fibres.root_x)) - array.length * math.cos(theta),
        float(np.mean(fibres.root_y)) - array.length * math.sin(theta),
    )


#: a scene's path is sampled at most this many times (the trace has a row per step)
MAX_STEPS = 10_000_000
#: the paper's scheme samples the swept surface at most this many times
MAX_SURFACE_SAMPLES = 20_000_000


class LoadDragPullParams(KindParams):
    """The load-drag-pull path of section 3 (Fig. 2); defaults are the paper's."""

    indentation: float = Field(
        2e-6,
        ge=0,
        le=1e-3,
        description="Delta: penetration of the surface past the reference tip height at the end of loading, m",
    )
    indentation_reference: Literal["nominal", "lowest", "mean"] = Field(
        "nominal",
        description="reference tip height for Delta: the nominal fibre's rest tip, the lowest or the mean rest tip",
    )
    approach_angle_deg: float = Field(45.0, gt=0, le=90, description="angle of the loading path to the surface, deg")
    unload_angle_deg: float = Field(45.0, gt=0, le=90, description="angle of the unloading path to the surface, deg")
    load_distance: float = Field(25e-6, gt=0, le=1e-2, description="length of the loading path, m")
    drag_distance: float = Field(10e-6, ge=0, le=1e-2, description="length of the drag, m; 0 for load-pull")
    unload_distance: float = Field(25e-6, gt=0, le=1e-2, description="length of the unloading path, m")
    apex_at: Literal["drag_middle", "drag_start", "drag_end"] = Field(
        "drag_middle",
        description="where on the path the surface origin (a sphere's apex) passes under the array's "
        "nominal tip centre",
    )
    direction: Literal["with_grain", "against_grain"] = Field(
        "with_grain",
        description="with_grain drags attached tips away from under their roots (fibres flatten); "
        "against_grain the reverse",
    )

    @model_validator(mode="after")
    def _starts_clear(self) -> LoadDragPullParams:
        rise = self.load_distance * math.sin(math.radians(self.approach_angle_deg))
        if rise <= self.indentation:
            raise conflict(
                self,
                ("indentation", "load_distance", "approach_angle_deg"),
                f"the loading path rises {rise:g} m, not more than the indentation {self.indentation:g} m: "
                "the surface would start inside the array",
            )
        return self

    def check_scene(self, scene: Any) -> None:
        array, numerics = scene.array, scene.numerics
        depth = array.length * math.sin(math.radians(array.angle_deg))
        if self.indentation >= depth:
            raise SceneConflict(
                "indentation",
                f"indentation {self.indentation:g} m reaches the backing: "
                f"the nominal rest tip is only {depth:g} m below it",
            )
        travel = self.load_distance + self.drag_distance + self.unload_distance
        if travel / numerics.step > MAX_STEPS:
            raise SceneConflict(
                "step",
                f"a {travel:g} m path at this step is {travel / numerics.step:.3g} steps; at most {MAX_STEPS:.0e}",
                table="numerics",
            )
        swept = (array.count - 1) * array.pitch + 2 * (array.length + array.length_spread) + 2 * travel
        if swept / numerics.surface_spacing > MAX_SURFACE_SAMPLES:
            raise SceneConflict(
                "surface_spacing",
                f"sampling the {swept:g} m the tips sweep at this spacing takes "
                f"{swept / numerics.surface_spacing:.3g} points; at most {MAX_SURFACE_SAMPLES:.0e}",
                table="numerics",
            )


class LoadDragPull(LoadPath[LoadDragPullParams]):
    """Approach at an angle, drag parallel to the backing, pull off at an angle (section 3).

    The surface origin (a sphere's apex) reaches height ``reference_y + Delta``
    at the end of loading and passes under ``reference_x`` at the middle of the
    drag (``apex_at``: or at its start or end; docs/model.md §6). The x-motion
    is in the drag direction throughout, as in an LDP test rig (Autumn et al.
    2006): in the y-up world the surface rises towards the backing while
    loading, moves parallel to it while dragging, and falls away while unloading.
    """

    name = "ldp"
    Params = LoadDragPullParams

    def __init__(self, params: LoadDragPullParams, reference_x: float, reference_y: float, lean_cos: float) -> None:
        super().__init__(params, reference_x, reference_y)
        p = params
        # with the grain = towards the side the tips lean to (docs/model.md §6)
        with_grain = -1.0 if lean_cos >= 0 else 1.0
        self.drag_sign = with_grain if p.direction == "with_grain" else -with_grain
        a, b = math.radians(p.approach_angle_deg), math.radians(p.unload_angle_deg)
        self._approach = np.array([self.drag_sign * math.cos(a), math.sin(a)])
        self._drag = np.array([self.drag_sign, 0.0])
        self._unload = np.array([self.drag_sign * math.cos(b), -math.sin(b)])
        before = {"drag_start": 0.0, "drag_middle": 0.5, "drag_end": 1.0}[p.apex_at] * p.drag_distance
        self._loaded = np.array([reference_x - self.drag_sign * before, reference_y + p.indentation])
        self._dragged = self._loaded + p.drag_distance * self._drag
        self._start = self._loaded - p.load_distance * self._approach
        self._ends = np.cumsum([p.load_distance, p.drag_distance, p.unload_distance])

    @classmethod
    def for_array(cls, params: LoadDragPullParams, fibres: Fibre, array: ArrayConfig) -> LoadDragPull:
        return cls(params, *cls.reference(params, fibres, array), lean_cos=math.cos(math.radians(array.angle_deg)))

    @classmethod
    def reference(cls, params: LoadDragPullParams, fibres: Fibre, array: ArrayConfig) -> tuple[float, float]:
        x, y = nominal_tip(fibres, array)
        if params.indentation_reference == "nominal":
            return x, y
        _, tip_y = fibres.rest_tips()
        return x, float(tip_y.min() if params.indentation_reference == "lowest" else tip_y.mean())

    @property
    def length(self) -> float:
        return float(self._ends[-1])

    @property
    def drag_direction(self) -> float:
        return self.drag_sign

    @property
    def breakpoints(self) -> NDArray[np.float64]:
        return np.unique(np.concatenate([[0.0], self._ends]))

    def offset(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        s = np.asarray(s, dtype=float)
        if np.any(s < 0) or np.any(s > self.length * (1 + 1e-12)):
            raise ValueError(f"path position outside [0, {self.length:g}] m")
        load_end, drag_end = self._ends[0], self._ends[1]
        load = self._start[:, None] + np.minimum(s, load_end).ravel() * self._approach[:, None]
        drag = self._loaded[:, None] + np.clip(s - load_end, 0, None).ravel() * self._drag[:, None]
        unload = self._dragged[:, None] + np.clip(s - drag_end, 0, None).ravel() * self._unload[:, None]
        phase = self.phase(s).ravel()
        out = np.where(phase == Phase.LOAD, load, np.where(phase == Phase.DRAG, drag, unload))
        return out[0].reshape(s.shape), out[1].reshape(s.shape)

    def phase(self, s: ArrayLike) -> NDArray[np.int8]:
        s = np.asarray(s, dtype=float)
        return np.searchsorted(self._ends[:2], s, side="left").astype(np.int8)
