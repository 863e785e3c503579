"""Random and measured rough surfaces, built on :class:`~fibrillar.physics.surface.SampledSurface`
(docs/model.md 5.1 and 5.2).

* ``kind = "self_affine"``: a periodic line profile by Fourier synthesis of the 1-D spectrum
  C1(q) ~ q^-(1 + 2H) between the cut-offs, flat below the long one (:mod:`fibrillar.physics.roughness`);
  with ``dimensions = 2``, the line y = ``line_y`` of an isotropic 2-D map (a pad's rows take the others).
* ``kind = "measured"``: a profile read from a file (:mod:`fibrillar.scene.profiles`), detrended,
  scaled and resampled to even spacing; a path that runs past its ends is refused at validation.

Both are straight segments between their samples, written once on scalars (the sampled profile's functions
of :mod:`fibrillar.physics.surface`), so height and slope bounds come from the samples
(:meth:`SampledSurface.global_bounds` and ``sampled_bounds``, proven to rounding by
``fibrillar.testing.check_surface``), and side contact skips shafts that clear them.

They live with the scene, not in :mod:`fibrillar.physics`, because building them needs it: a measured
profile is read from a file relative to the scene's, and both are checked against the span the scene's
fibres and path sweep. The physics they rest on (the spectrum, the synthesis, the sampled profile) is in
:mod:`fibrillar.physics.roughness` and :mod:`fibrillar.physics.surface`.
"""

from __future__ import annotations

import functools
import json
import math
import os
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_validator

from fibrillar.physics import roughness
from fibrillar.physics import scalar as sc
from fibrillar.physics.scalar import scalar
from fibrillar.physics.surface import (
    SURFACE_CONTRACT,
    SampledConstants,
    SampledSurface,
    Surface,
    sample_x,
    sampled_bounds,
    sampled_height,
    sampled_slope,
)
from fibrillar.scene.models import KindParams, SceneConflict, conflict, scene_number

#: at most this many samples in a generated or resampled profile
MAX_SAMPLES = 20_000_000
#: at most this many Fourier modes in a 2-D map (each line costs one complex multiply-add per mode)
MAX_MODES_2D = 200_000_000
#: the steepest rms slope a self-affine profile may have (84 deg): beyond it, spikes, not a surface profile
MAX_RMS_SLOPE = 10.0
#: a tip reaches at most this factor of its rest length from its root (axial stretch under tension)
REACH = 1.05


# -- where the fibres go over the surface ------------------------------------------------


def frame_span(scene) -> tuple[float, float]:
    """(lo, hi): the x range of the surface's own frame that any fibre (root to tip) can be over along the
    scene's path, m. From the drawn fibres and the path's offsets; tips within REACH rest lengths of roots."""
    from fibrillar.physics.array import build_fibres
    from fibrillar.plugins.registry import get_registry

    fibres = build_fibres(scene.array, scene.fibre, np.random.default_rng(scene.seed), buckling=scene.effects.buckling)
    path = get_registry().path(scene.path.kind).for_array(scene.path, fibres, scene.array)
    s = np.unique(np.concatenate([np.linspace(0.0, path.length, 2001), path.breakpoints]))
    ox, _ = path.offset(np.clip(s, 0.0, path.length))
    reach = REACH * float(np.max(fibres.rest_length))
    return (
        float(np.min(fibres.root_x)) - reach - float(np.max(ox)),
        float(np.max(fibres.root_x)) + reach - float(np.min(ox)),
    )


def default_span(scene: dict[str, Any]) -> float | None:
    """A length that covers :func:`frame_span` on any seed, from the raw scene (KindParams.inherit): the
    array's span, twice its longest reach and the whole path's travel either side. None if a value is invalid."""
    count = scene_number(scene, "array", "count")
    pitch = scene_number(scene, "array", "pitch")
    length = scene_number(scene, "array", "length")
    spread = scene_number(scene, "array", "length_spread")
    if None in (count, pitch, length, spread):
        return None
    from fibrillar.physics.path import LoadDragPullParams

    raw = scene.get("path", {})
    raw = raw if isinstance(raw, dict) else {}
    travel = 0.0
    for key in ("load_distance", "drag_distance", "unload_distance"):
        value = raw.get(key, LoadDragPullParams.model_fields[key].default)
        if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value) or value < 0:
            return None
        travel += float(value)
    return (count - 1) * pitch + 2 * (REACH * (length + spread) + length) + 2 * travel


# -- self-affine --------------------------------------------------------------------------


class SelfAffineParams(KindParams):
    rms_height: float | None = Field(
        None, gt=0, le=1e-4, description="rms height h_rms, m (give this or rms_slope; 1 um if neither)"
    )
    rms_slope: float | None = Field(
        None,
        gt=0,
        le=MAX_RMS_SLOPE,
        description="rms slope of the profile's segments along x, dimensionless (give this or rms_height)",
    )
    hurst: float = Field(
        0.8, gt=0, lt=1, description="Hurst exponent H, dimensionless: C1(q) ~ q^-(1 + 2H) between the cut-offs"
    )
    short_cutoff: float = Field(0.5e-6, ge=1e-9, le=1e-2, description="shortest wavelength lambda_s, m")
    long_cutoff: float = Field(
        50e-6, ge=1e-9, le=1.0, description="roll-off wavelength lambda_r, m: the spectrum is flat at longer ones"
    )
    spacing: float | None = Field(
        None, ge=1e-11, le=1e-3, description="sample spacing, m (default lambda_s / 8; at most lambda_s / 4)"
    )
    length: float | None = Field(
        None,
        ge=1e-8,
        le=1.0,
        description="the periodic domain's length, m (default: the array's span and reach and the path's travel)",
    )
    seed: int | None = Field(None, ge=0, lt=2**63, description="the realisation's seed (default the scene's seed)")
    dimensions: Literal[1, 2] = Field(1, description="1: a line profile; 2: the line y = line_y of an isotropic map")
    width: float | None = Field(
        None, ge=1e-8, le=1.0, description="2-D: the map's periodic width in y, m (default length)"
    )
    line_y: float = Field(0.0, ge=0, le=1.0, description="2-D: the y of the line the fibres are dragged over, m")

    @classmethod
    def inherit(cls, table, scene):
        table = dict(table)
        if "rms_height" not in table and "rms_slope" not in table:
            table["rms_height"] = 1e-6
        seed = scene.get("seed", 1)
        if "seed" not in table and isinstance(seed, int) and not isinstance(seed, bool) and 0 <= seed < 2**63:
            table["seed"] = seed
        if "length" not in table:
            span = default_span(scene)
            if span is not None:
                table["length"] = float(f"{min(max(span, 1e-8), 1.0):.6g}")
        if "spacing" not in table and isinstance(table.get("short_cutoff", 0.5e-6), float):
            table["spacing"] = table.get("short_cutoff", 0.5e-6) / 8
        return table

    @model_validator(mode="after")
    def _consistent(self) -> SelfAffineParams:
        if self.rms_height is not None and self.rms_slope is not None:
            raise conflict(self, ("rms_slope", "rms_height"), "give rms_height or rms_slope, not both")
        if not self.long_cutoff > self.short_cutoff:
            raise conflict(
                self,
                ("long_cutoff", "short_cutoff"),
                f"long_cutoff ({self.long_cutoff:g} m) must exceed short_cutoff ({self.short_cutoff:g} m)",
            )
        spacing = self.resolved_spacing
        if spacing > self.short_cutoff / 4 * (1 + 1e-12):
            raise conflict(
                self,
                ("spacing", "short_cutoff"),
                f"spacing {spacing:g} m must be at most short_cutoff / 4 ({self.short_cutoff / 4:g} m): "
                "the shortest wavelength needs four straight segments",
            )
        if self.length is not None:
            count = self.length / spacing
            if count > MAX_SAMPLES:
                raise conflict(
                    self,
                    ("length", "spacing"),
                    f"{count:.3g} samples ({self.length:g} m / {spacing:g} m); at most {MAX_SAMPLES:.0e}",
                )
            if self.length < 2 * self.short_cutoff:
                raise conflict(
                    self, ("length",), f"length must be at least twice short_cutoff ({2 * self.short_cutoff:g} m)"
                )
        if self.dimensions == 2 and self.length is not None:
            width = self.width or self.length
            modes = 2 * (self.length / self.short_cutoff) * (width / self.short_cutoff)
            if modes > MAX_MODES_2D:
                raise conflict(
                    self,
                    ("width", "length", "short_cutoff"),
                    f"the map holds {modes:.3g} Fourier modes (2 length width / short_cutoff^2); "
                    f"at most {MAX_MODES_2D:.0e}",
                )
            if self.line_y >= width:
                raise conflict(self, ("line_y",), f"line_y must be less than the map's width ({width:g} m)")
        return self

    @property
    def resolved_spacing(self) -> float:
        return self.spacing if self.spacing is not None else self.short_cutoff / 8

    def check_scene(self, scene) -> None:
        if self.length is None or self.seed is None:
            raise SceneConflict("length", "give length (and seed): they could not be worked out from the scene")
        x, y = self_affine_line(self)
        slope = roughness.rms_slope(y[:-1], float(x[1] - x[0]), periodic=True)
        if self.rms_height is not None and slope > MAX_RMS_SLOPE:  # an asked rms_slope is bounded by its field
            raise SceneConflict(
                "rms_height",
                f"this spectrum makes an rms slope of {slope:.3g} ({math.degrees(math.atan(slope)):.3g} deg) "
                f"at rms height {self.rms_height:g} m; at most {MAX_RMS_SLOPE:g}: a wall of spikes, not a profile",
            )
        _check_crests(scene, y, "rms_height" if self.rms_height is not None else "rms_slope")


def _check_crests(scene, heights: np.ndarray, key: str) -> None:
    """The profile's highest point with the indentation must stay below the backing (as for a sinusoid)."""
    indentation = getattr(scene.path, "indentation", None)
    depth = scene.array.length * math.sin(math.radians(scene.array.angle_deg))
    top = float(np.max(heights)) - float(np.mean(heights))
    if indentation is not None and indentation + top >= depth:
        raise SceneConflict(
            key,
            f"with indentation {indentation:g} m the highest crest ({top:g} m above the mean line) "
            f"reaches the backing, {depth:g} m above the nominal rest tip",
        )


def _params_key(params: KindParams) -> str:
    """The parameters without the tag (the untagged model reads them back)."""
    return params.model_dump_json(exclude={"kind"})


@functools.lru_cache(maxsize=8)
def _self_affine_cached(key: str) -> tuple[np.ndarray, np.ndarray, float]:
    params = SelfAffineParams.model_validate_json(key)
    return _synthesise(params, np.array([params.line_y]))


def _synthesise(params: SelfAffineParams, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(x of one period's samples and its closing one, heights per line (rows, n + 1), prefactor)."""
    spacing = params.resolved_spacing
    count = max(4, 2 * math.ceil(params.length / spacing / 2))
    rng = np.random.default_rng(params.seed)
    args = (params.hurst, params.long_cutoff, params.short_cutoff, rng, params.rms_height, params.rms_slope)
    if params.dimensions == 1:
        y, prefactor = roughness.synthesise_line(count, spacing, *args)
        y = y[None, :]
    else:
        y, prefactor = roughness.synthesise_lines_2d(count, spacing, params.width or count * spacing, ys, *args)
    period = count * spacing
    x = -period / 2 + spacing * np.arange(count + 1)
    return x, np.concatenate([y, y[:, :1]], axis=1), prefactor


def self_affine_line(params: SelfAffineParams) -> tuple[np.ndarray, np.ndarray]:
    """(x, h) of the profile's samples over one period, the closing sample (= the first) included."""
    x, y, _ = _self_affine_cached(_params_key(params))
    return x, y[0]


def self_affine_lines(params: SelfAffineParams, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, heights (len(ys), n + 1)) of the lines y = ys of a 2-D self-affine map (a pad's rows)."""
    x, y, _ = _synthesise(params, np.asarray(ys, dtype=float))
    return x, y


class PeriodicConstants(NamedTuple):
    """What a periodic sampled profile's scalar functions read: its line's, and the period."""

    line: SampledConstants
    period: float  #: P, m


@scalar
def periodic_wrap(c: PeriodicConstants, x: float) -> float:
    """x0 + ((x - x0) mod P), kept within the line's samples (docs/model.md 5.1); NaN stays NaN."""
    x0 = sample_x(c.line, 0)
    u = x - c.period * math.floor((x - x0) / c.period)
    return min(max(u, x0), sample_x(c.line, c.line.n - 1))


@scalar
def periodic_height(c: PeriodicConstants, x: float) -> float:
    """The sampled line's height at x wrapped into its period (docs/model.md 5.1)."""
    return sampled_height(c.line, periodic_wrap(c, x))


@scalar
def periodic_slope(c: PeriodicConstants, x: float) -> float:
    """The sampled line's segment slope at x wrapped into its period (docs/model.md 5.1)."""
    return sampled_slope(c.line, periodic_wrap(c, x))


@scalar
def periodic_bounds(c: PeriodicConstants, a: float, b: float) -> tuple[float, float, float]:
    """The bounds of the periodic line over a <= x <= b (docs/model.md 9.3, "Local bounds"). The wrap subtracts a
    whole number of periods, the same for every x of one period (floor((x - x0) / P) does not fall as x grows),
    and within one it keeps their order: so a stretch within one period is the line's over [wrap(a), wrap(b)],
    one across a period's end the line's over [wrap(a), end] and [start, wrap(b)], and a longer one the whole
    line's."""
    x0, x_end, period = sample_x(c.line, 0), sample_x(c.line, c.line.n - 1), c.period
    if not (a <= b and b - a < period):  # NaN, or a period or more: the whole line
        return sampled_bounds(c.line, x0, x_end)
    turns = math.floor((b - x0) / period) - math.floor((a - x0) / period)
    if turns == 0:
        return sampled_bounds(c.line, periodic_wrap(c, a), periodic_wrap(c, b))
    if turns != 1:
        return sampled_bounds(c.line, x0, x_end)
    lo, hi, steep = sampled_bounds(c.line, periodic_wrap(c, a), x_end)
    lo2, hi2, steep2 = sampled_bounds(c.line, x0, periodic_wrap(c, b))
    return min(lo, lo2), max(hi, hi2), max(steep, steep2)


class PeriodicSampled(Surface):
    """A sampled profile repeated with its period: ``h(x) = line(x0 + ((x - x0) mod P))``."""

    name = "periodic_sampled"
    Params = KindParams
    Constants = PeriodicConstants
    #: and the wrap, on arrays for tests and plots
    CONTRACT = {**SURFACE_CONTRACT, "wrap": sc.Contract("f", 1)}
    height = periodic_height
    slope = periodic_slope
    bounds = periodic_bounds
    wrap = periodic_wrap

    def __init__(self, x: np.ndarray, y: np.ndarray, feature: float | None = None, params: KindParams | None = None):
        super().__init__(params if params is not None else KindParams())
        if not y[0] == y[-1]:
            raise ValueError("a periodic profile's closing sample must equal its first")
        self.line = SampledSurface(x, y)
        self.x0, self.period = float(x[0]), float(x[-1] - x[0])
        self._feature = feature

    def constants(self) -> PeriodicConstants:
        return PeriodicConstants(self.line.constants(), self.period)

    def global_bounds(self) -> tuple[float, float, float]:
        """The line's: its samples' extremes and its steepest segment, the wrap's included (the closing sample is
        the first)."""
        return self.line.global_bounds()

    @property
    def domain(self):
        return (-math.inf, math.inf)

    @property
    def feature_length(self):
        return self._feature if self._feature is not None else self.line.spacing


class SelfAffine(PeriodicSampled):
    """A self-affine random profile (docs/model.md 5.1): periodic, straight between its samples."""

    name = "self_affine"
    Params = SelfAffineParams

    def __init__(self, params: SelfAffineParams) -> None:
        x, y = self_affine_line(params)
        # the shortest wavelength sets where the profile changes shape, as a sinusoid's does
        super().__init__(x, y, feature=params.short_cutoff, params=params)


# -- measured -------------------------------------------------------------------------------


class MeasuredParams(KindParams):
    file: str = Field(description="the profile or map: .csv/.txt/.dat (x, height), .npy, or an instrument file")
    units: Literal["m", "mm", "um", "nm"] = Field(
        "m", description="units of a text or .npy file's x and heights (an instrument file says its own)"
    )
    detrend: Literal["none", "tilt", "curvature"] = Field(
        "none", description="removed before use: nothing, the least-squares line, or the least-squares parabola"
    )
    scale: float = Field(
        1.0, gt=0, le=1e6, description="heights are multiplied by this after detrending, dimensionless"
    )
    spacing: float | None = Field(
        None,
        ge=1e-11,
        le=1e-2,
        description="the even spacing the profile is resampled to, m (default: the file's mean)",
    )
    line_y: float = Field(0.0, ge=0, le=1.0, description="a 2-D map: the y of the line used, m from its first row")
    row_spacing: float | None = Field(
        None, gt=0, le=1e-2, description="a 2-D .npy map: its row spacing, m (units above)"
    )
    short_cutoff: float | None = Field(
        None,
        ge=1e-11,
        le=1e-2,
        description="the shortest wavelength the profile holds, if known, m: side contact samples shafts "
        "at a sixteenth of it (default: the spacing)",
    )

    @field_validator("file")
    @classmethod
    def _resolved(cls, value: str, info: ValidationInfo) -> str:
        """Relative to the scene file's folder (the validation context's ``base_dir``), made absolute, so
        the resolved scene runs from anywhere (a sweep's worker)."""
        base = (info.context or {}).get("base_dir") if info.context else None
        path = Path(os.path.expanduser(value))
        if not path.is_absolute():
            path = Path(base or ".") / path
        return str(path.resolve())

    @model_validator(mode="after")
    def _readable(self) -> MeasuredParams:
        from fibrillar.scene.profiles import ProfileError

        try:
            measured_line(self)
        except ProfileError as exc:
            raise conflict(self, ("file",), str(exc)) from None
        return self

    def check_scene(self, scene) -> None:
        x, y = measured_line(self)
        lo, hi = frame_span(scene)
        half = (x[-1] - x[0]) / 2
        if lo < -half or hi > half:
            raise SceneConflict(
                "file",
                f"the path needs {hi - lo:g} m of profile ({lo:g} to {hi:g} m about its centre); "
                f"the profile is {x[-1] - x[0]:g} m long ({-half:g} to {half:g} m)",
            )
        _check_crests(scene, y, "file")


@functools.lru_cache(maxsize=16)
def _measured_cached(key: str, stamp: tuple) -> tuple[np.ndarray, np.ndarray]:
    from fibrillar.scene.profiles import prepare_line

    return prepare_line(MeasuredParams.model_construct(**json.loads(key)))


def measured_line(params: MeasuredParams) -> tuple[np.ndarray, np.ndarray]:
    """(x centred on 0, evenly spaced; h) of a measured profile, detrended and scaled (docs/model.md 5.2)."""
    from fibrillar.scene.profiles import prepare_line

    try:
        st = os.stat(params.file)
    except OSError:
        return prepare_line(params)  # raises the reader's own error
    return _measured_cached(_params_key(params), (st.st_mtime_ns, st.st_size))


class Measured(Surface):
    """A measured profile (docs/model.md 5.2): straight between its evenly spaced samples; no surface
    beyond its ends (a scene whose path runs there is refused at validation)."""

    name = "measured"
    Params = MeasuredParams
    Constants = SampledConstants
    height = sampled_height
    slope = sampled_slope
    bounds = sampled_bounds

    def __init__(self, params: MeasuredParams) -> None:
        super().__init__(params)
        x, y = measured_line(params)
        self.line = SampledSurface(x, y)

    def constants(self) -> SampledConstants:
        return self.line.constants()

    def global_bounds(self) -> tuple[float, float, float]:
        return self.line.global_bounds()

    @property
    def domain(self):
        return self.line.domain

    @property
    def feature_length(self):
        return self.params.short_cutoff or self.line.spacing
