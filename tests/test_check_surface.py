"""fibrillar.testing.check_surface and surfaces written once, on scalars: a surface of plain Python on floats, with
no numba in it, compiles and runs on the compiled engine; check_surface passes the bundled kinds (and
tests/test_kernels.py) and fails each broken one here, naming the property it breaks."""

import logging
import math
from typing import NamedTuple

import numpy as np
import pytest
from hypothesis import Phase, settings
from pydantic import Field

from fibrillar import KindParams, Simulator, Surface, scalar, scene_from_dict
from fibrillar.physics.surface import (
    Flat,
    SampledSurface,
    Sinusoid,
    SinusoidParams,
    Sphere,
    SphereParams,
    sampled_bounds,
    sinusoid_angle,
)
from fibrillar.plugins.registry import Entry, build_registry
from fibrillar.scene.assembly import assemble
from fibrillar.testing import check_surface

#: what a failure needs to be found, not shrunk (check_surface's own failures shrink, for a surface's author)
FAST = settings(max_examples=60, phases=[Phase.explicit, Phase.generate], deadline=None, derandomize=True)


class RippleParams(KindParams):
    amplitude: float = Field(0.5e-6, ge=0, le=1e-4, description="a, m")
    wavelength: float = Field(5e-6, ge=1e-8, le=1e-2, description="lambda, m")
    width: float = Field(1e-3, ge=1e-6, le=1.0, description="the ridge's half-width w, m: no surface beyond it")


class RippleConstants(NamedTuple):
    amplitude: float
    wavenumber: float
    width: float


class Ripple(Surface):
    """A newcomer's surface, as docs/extending.md section 8 says to write one: h = a cos^2(k x / 2) on |x| < w,
    plain Python on floats, no numba."""

    name = "ripple"
    Params = RippleParams
    Constants = RippleConstants

    def constants(self):
        p = self.params
        return RippleConstants(p.amplitude, 2 * math.pi / p.wavelength, p.width)

    @property
    def domain(self):
        return (-self.params.width, self.params.width)

    @scalar
    def height(c, x):
        if not abs(x) < c.width:
            return math.nan
        return c.amplitude * math.cos(0.5 * c.wavenumber * x) ** 2

    @scalar
    def slope(c, x):
        if not abs(x) < c.width:
            return math.nan
        return -0.5 * c.amplitude * c.wavenumber * math.sin(c.wavenumber * x)

    def global_bounds(self):
        p = self.params
        return (0.0, p.amplitude, 0.5 * p.amplitude * 2 * math.pi / p.wavelength)


def test_a_surface_written_on_scalars_with_no_numba_compiles_and_keeps_the_contract():
    surface = Ripple(RippleParams())
    kernel = surface.kernel()
    assert kernel is not None and kernel.height.py_func is Ripple.height  # numba's compiled form of it
    assert kernel.params.dtype.names == RippleConstants._fields  # the constants as a record of the same names
    x = np.linspace(-2e-6, 2e-6, 5)
    assert np.array_equal(surface.height(x), [kernel.height(kernel.params, v) for v in x])
    assert surface.python_kernel().height is Ripple.height  # the rules as Python call it as written
    check_surface(Ripple, hypothesis_settings=FAST)


def test_the_analytic_kinds_keep_the_contract_over_their_parameter_ranges():
    for kind in (Sphere, Sinusoid):
        check_surface(kind, hypothesis_settings=FAST)


class SlopeOfTheWrongSign(Sinusoid):
    @scalar
    def slope(c, x):
        return -c.half_amplitude * (2 * math.pi / c.wavelength) * math.cos(sinusoid_angle(c, x))


class NoNaNOutside(Sphere):
    @scalar
    def height(c, x):
        q = (c.radius - x) * (c.radius + x)
        return -(x * x) / (c.radius + math.sqrt(q)) if q > 0 else -c.radius


class TooTightBounds(Sinusoid):
    def global_bounds(self):
        low, high, steep = super().global_bounds()
        return (0.5 * low, 0.5 * high, steep)


class TooGentleOverAStretch(SampledSurface):
    @scalar
    def bounds(c, a, b):
        low, high, steep = sampled_bounds(c, a, b)
        return low, high, 0.5 * steep


class Allocates(Sinusoid):
    """A list in the engine's inner loop: numba (without reference counting) will not compile it."""

    @scalar
    def height(c, x):
        terms = [c.half_amplitude, math.sin(x / c.wavelength)]
        return terms[0] * terms[1]


def _rough() -> SampledSurface:
    rng = np.random.default_rng(3)
    x = 1e-7 * (1 + np.arange(400))  # not from 0: its domain nudges the ends outwards, which underflows at 0
    return TooGentleOverAStretch(x, 1e-7 * np.cumsum(rng.normal(size=400)))


@pytest.mark.parametrize(
    "surface, message",
    [
        (SlopeOfTheWrongSign(SinusoidParams(amplitude=2e-6, wavelength=8e-6)), "the slope is the height's derivative"),
        (NoNaNOutside(SphereParams(radius=1e-3)), "finite inside the domain, NaN outside"),
        (TooTightBounds(SinusoidParams(amplitude=2e-6, wavelength=8e-6)), "the global bounds hold"),
        (_rough(), "the bounds over a stretch hold"),
        (Allocates(SinusoidParams()), "it compiles"),
    ],
    ids=["slope-sign", "no-nan-outside", "global-bounds", "local-bounds", "allocates"],
)
def test_a_broken_surface_fails_naming_the_property(surface, message, caplog):
    with pytest.raises(AssertionError, match=message):
        check_surface(surface, hypothesis_settings=FAST)


def test_a_surface_numba_cannot_compile_says_why_in_one_line(caplog):
    surface = Allocates(SinusoidParams(amplitude=1e-6, wavelength=3e-6))
    with caplog.at_level("WARNING", logger="fibrillar"):
        assert surface.kernel() is None
    assert surface.python_kernel().height is Allocates.height  # it runs, with the rules as Python
    assert float(surface.height(1e-6)) == Allocates.height(surface.constants(), 1e-6)  # its arrays, as Python


class NumpyMethods(Surface):
    """The older way: numpy methods, no kernel."""

    name = "numpy_methods"
    Params = KindParams

    def height(self, x):
        return 1e-6 * np.sin(np.asarray(x, dtype=float) / 1e-6)

    def slope(self, x):
        return np.cos(np.asarray(x, dtype=float) / 1e-6)


def test_a_surface_of_numpy_methods_has_no_kernel_and_still_keeps_the_contract():
    surface = NumpyMethods(KindParams())
    assert not NumpyMethods.on_scalars and surface.kernel() is None
    check_surface(surface, hypothesis_settings=FAST)


def test_check_surface_takes_only_surfaces():
    with pytest.raises(TypeError, match="Surface subclass"):
        check_surface(int)


class AllocatingFlat(Flat):
    """The plane, with a list in its height: numba (without reference counting) will not compile it."""

    name = "allocating_flat"

    @scalar
    def height(c, x):
        return [0.0, x][0]


def test_a_scene_on_a_surface_numba_cannot_compile_runs_its_rules_as_python_and_says_why_once(caplog):
    """The same rules, uncompiled, with the surface's scalar functions as written, and one warning saying why: the
    same result as the plane that compiles, run as Python too (``engine = "python"``: no compilation here)."""
    registry = build_registry()
    registry.surfaces["allocating_flat"] = Entry("allocating_flat", AllocatingFlat, "test", "tests 0")
    results = {}
    for kind in ("allocating_flat", "flat"):
        scene = scene_from_dict(
            {"array": {"count": 3}, "surface": {"kind": kind}, "path": {"drag_distance": 1e-6}}
            | ({} if kind == "allocating_flat" else {"numerics": {"engine": "python"}}),
            registry=registry,
        )
        with caplog.at_level(logging.WARNING, logger="fibrillar"):
            results[kind] = Simulator(assemble(scene, registry)).run()
    python, plane = results["allocating_flat"], results["flat"]
    assert python.summary["engine"] == plane.summary["engine"] == "python"  # the first as 'auto' decided
    for key in ("max_adhesion", "mean_normal_drag", "mean_shear_drag", "transitions"):
        assert python.summary[key] == pytest.approx(plane.summary[key], rel=1e-12), key
    [warning] = [r.getMessage() for r in caplog.records if "allocating_flat" in r.getMessage()]
    assert "numba cannot compile height" in warning and "rules run as Python" in warning and "\n" not in warning
