"""The compiled kernels (fibrillar.physics.kernels) compute what the parts' scalar functions compute run as
Python, and what numpy's own forms of the same equations compute.

A law, a surface and the fibre model are each written once, on scalars (fibrillar.physics.scalar). Each kernel is
called at random points and compared with the Python scalar function of the same name (one source, two
executions; for a surface, fibrillar.testing.check_surface's whole contract), and with a numpy form of the same
equations written here as the reference (``np.interp`` for a sampled profile, the closed forms for the analytic
ones, the numpy shaft geometry for the fibre), to 1e-12 relative with a 1e-30 absolute floor. Where a kernel
differs from numpy only in ``atan2`` (numpy's ``arctan2`` and libm's, which
numba calls, may differ by an ulp: numpy uses its own SIMD code on some CPUs),
the tolerance is relative to the terms the result is made of, since a
difference of two such terms (a margin near the envelope) may cancel to
anything.
"""

from __future__ import annotations

import importlib
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fibrillar import FibreConfig, KindParams, TipContactLaw
from fibrillar.physics.fibre import PseudoRigidFibre
from fibrillar.physics.kernels import FIBRE_COLUMNS, K_A, ONSET, FibreKernel, LawKernel
from fibrillar.physics.laws import Boundary
from fibrillar.physics.surface import (
    Flat,
    FlatParams,
    SampledSurface,
    Sinusoid,
    SinusoidParams,
    Sphere,
    SphereParams,
    Surface,
    SurfaceDomainError,
)
from fibrillar.testing import check_surface
from fibrillar_jkr import JKR, JKRParams
from fibrillar_kendall import Kendall, KendallParams
from strategies import rest_angles, rest_lengths, self_affine_tables, tip_displacements

REPO = Path(__file__).resolve().parents[1]


def _import_flatpunch():
    """The example plugin from its source tree (tests/test_example_plugin.py installs it properly)."""
    sys.path.insert(0, str(REPO / "examples" / "plugins" / "fibrillar-flatpunch" / "src"))
    try:
        return importlib.import_module("fibrillar_flatpunch")
    finally:
        sys.path.pop(0)


flatpunch = _import_flatpunch()

REL, FLOOR = 1e-12, 1e-30  # N (or m, or rad): far below anything the model resolves
FIBRE = FibreConfig()


def assert_close(got: float, want: float, *terms: float) -> None:
    """|got - want| <= 1e-12 max(|want|, |terms|) + 1e-30."""
    scale = max([abs(want)] + [abs(t) for t in terms])
    assert abs(got - want) <= REL * scale + FLOOR, (got, want, terms)


def _flush(x: float, tiny: float = 1e-30) -> float:
    # keep the numpy side clear of the underflow that np.errstate(all="raise") reports
    return 0.0 if abs(x) < tiny else x


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(max(10.0**e, lo), hi))


#: a friction coefficient, 0 included
coefficients = st.one_of(st.just(0.0), log_uniform(1e-3, 10.0))
#: peel angles over more than a turn, rad
peel_angles = st.floats(-math.pi, 2 * math.pi, exclude_min=True, exclude_max=True).map(_flush)
#: relative nudges off a boundary point: on it, or just inside or outside
nudges = st.one_of(st.just(0.0), st.floats(-1e-6, 1e-6).map(lambda e: _flush(e, 1e-20)))


@st.composite
def forces(draw, law: TipContactLaw, peel_angle: float, scales: list[float]):
    """(normal, tangential), N: anywhere around the envelope (both signs of normal), or on or near its boundary."""
    kind = draw(st.sampled_from(["bulk", "boundary", "axis"]))
    scale = draw(st.sampled_from(scales))
    unit = st.floats(-3.0, 3.0).map(_flush)
    if kind == "bulk":
        return scale * draw(unit), scale * draw(unit)
    if kind == "axis":  # on a force axis: zero normal or zero shear
        return draw(st.sampled_from([(scale * draw(unit), 0.0), (0.0, scale * draw(unit))]))
    boundary: Boundary = law.boundary(peel_angle=peel_angle, points=200)
    k = draw(st.integers(0, len(boundary.normal) - 1))
    grow = 1.0 + draw(nudges)
    return _flush(boundary.normal[k] * grow, 1e-40), _flush(boundary.tangential[k] * grow, 1e-40)


def check_law(law: TipContactLaw, normal: float, tangential: float, peel_angle: float, margin_terms=()) -> None:
    """The law's compiled kernel (numba, its constants packed in a record) computes what its scalar functions
    compute run as Python (CPython's math, the constants as the NamedTuple): one source, two executions."""
    kernel = law.kernel()
    assert isinstance(kernel, LawKernel)
    p, c, py = kernel.params, law.constants(), type(law).scalar_functions
    assert p.dtype.names == type(c)._fields and tuple(p) == tuple(c)
    assert_close(
        kernel.hold_margin(p, normal, tangential, peel_angle),
        py["hold_margin"](c, normal, tangential, peel_angle),
        *margin_terms,
    )
    assert_close(kernel.slide_floor(p, peel_angle), py["slide_floor"](c, peel_angle))
    lower, upper = kernel.shear_limits(p, normal, peel_angle)
    want_lower, want_upper = py["shear_limits"](c, normal, peel_angle)
    assert_close(lower, want_lower)
    assert_close(upper, want_upper)
    # the array form (law.hold_margin on arrays) is the compiled function, element by element
    assert float(law.hold_margin(normal, tangential, peel_angle)) == kernel.hold_margin(
        p, normal, tangential, peel_angle
    )


# -- laws ------------------------------------------------------------------------------


@st.composite
def jkr_laws(draw):
    params = JKRParams(
        work_of_adhesion=draw(log_uniform(1e-6, 10.0)),
        tip_radius=draw(log_uniform(1e-9, 1e-3)),
        friction_coefficient=draw(coefficients),
    )
    return draw(st.sampled_from([JKR.with_defaults(), JKR(params, FIBRE)]))


@settings(deadline=None)
@given(law=jkr_laws(), peel_angle=peel_angles, data=st.data())
def test_jkr_kernel(law, peel_angle, data):
    normal, tangential = data.draw(forces(law, peel_angle, [law.pull_off, law.adhesive_offset]))
    check_law(law, normal, tangential, peel_angle)


@st.composite
def kendall_laws(draw):
    params = KendallParams(
        work_of_adhesion=draw(log_uniform(1e-6, 10.0)),
        width=draw(log_uniform(1e-10, 1e-3)),
        thickness=draw(log_uniform(1e-10, 1e-3)),
        youngs_modulus=draw(log_uniform(1e3, 1e13)),
        peel_angle=draw(st.sampled_from(["force", "shaft"])),
        compression_shear=draw(st.sampled_from(["peel", "max"])),
        compression_friction_coefficient=draw(coefficients),
    )
    return draw(
        st.sampled_from([Kendall(params, FIBRE), Kendall(params.model_copy(update={"youngs_modulus": None}), FIBRE)])
    )


@settings(deadline=None)
@given(law=kendall_laws(), peel_angle=peel_angles, data=st.data())
def test_kendall_kernel(law, peel_angle, data):
    normal, tangential = data.draw(forces(law, peel_angle, [law.f_max, law.f_reverse]))
    alpha = math.atan2(-normal, tangential) if law.params.peel_angle == "force" else peel_angle
    lower, upper = law.shear_limits(normal, peel_angle)
    # the margin is a difference of these (the peel force, |F|, the shear limits and F_t)
    terms = (float(law.peel_force(alpha)), math.hypot(normal, tangential), float(lower), float(upper), tangential)
    check_law(law, normal, tangential, peel_angle, terms)


def test_kendall_kernel_covers_every_option():
    """Each option combination gives its own params (the flags and the reverse limit differ)."""
    seen = set()
    for peel in ("force", "shaft"):
        for shear in ("peel", "max"):
            for mu_c in (0.0, 0.5):
                params = KendallParams(peel_angle=peel, compression_shear=shear, compression_friction_coefficient=mu_c)
                seen.add(tuple(Kendall(params, FIBRE).kernel().params))
    assert len(seen) == 8


@st.composite
def flatpunch_laws(draw):
    params = flatpunch.FlatPunchParams(
        work_of_adhesion=draw(log_uniform(1e-6, 10.0)),
        punch_radius=draw(log_uniform(1e-9, 1e-3)),
        youngs_modulus=draw(st.one_of(st.none(), log_uniform(1e3, 1e13))),
        poisson_ratio=draw(st.floats(0.0, 0.499)),
        friction_coefficient=draw(coefficients),
    )
    return draw(st.sampled_from([flatpunch.FlatPunch.with_defaults(), flatpunch.FlatPunch(params, FIBRE)]))


@settings(deadline=None)
@given(law=flatpunch_laws(), peel_angle=peel_angles, data=st.data())
def test_flatpunch_kernel(law, peel_angle, data):
    normal, tangential = data.draw(forces(law, peel_angle, [law.pull_off]))
    check_law(law, normal, tangential, peel_angle)


class _NoKernel(TipContactLaw):
    """The least a law must implement; it says nothing about kernels."""

    name = "nokernel"
    Params = KindParams

    def hold_margin(self, normal, tangential, peel_angle):
        return -np.abs(np.asarray(tangential, dtype=float))

    def slide_floor(self, peel_angle):
        return np.zeros(np.shape(peel_angle))

    def shear_limits(self, normal, peel_angle):
        zero = np.zeros(np.broadcast_shapes(np.shape(normal), np.shape(peel_angle)))
        return zero, zero.copy()

    def boundary(self, peel_angle=0.0, max_compression=None, points=400):
        return Boundary(np.zeros(2), np.zeros(2), np.zeros(2, bool))


class _NoKernelSurface(Surface):
    name = "nokernel"
    Params = KindParams

    def height(self, x):
        return np.zeros(np.shape(x))

    def slope(self, x):
        return np.zeros(np.shape(x))


def test_parts_without_a_kernel_return_none():
    assert _NoKernel(KindParams(), FIBRE).kernel() is None
    assert _NoKernelSurface(KindParams()).kernel() is None


# -- surfaces ----------------------------------------------------------------------------


def numpy_reference(surface: Surface, x: float) -> tuple[float, float]:
    """(h, dh/dx) at x by numpy's own forms of the kind's equations (what the numpy methods were before the kinds
    were written on scalars); a sampled profile by np.interp and its segments' slopes."""
    from fibrillar.scene.rough import Measured, PeriodicSampled

    x = np.asarray(x, dtype=float)
    if isinstance(surface, Sphere):
        radius = surface.radius
        root = np.sqrt((radius - x) * (radius + x))
        return float(-(x**2) / (radius + root)), float(-x / root)
    if isinstance(surface, Sinusoid):
        turns = x / surface.wavelength + surface._phase_turns
        angle = 2 * math.pi * (turns - np.rint(turns))
        amplitude = surface.half_amplitude
        return float(amplitude * np.sin(angle)), float(amplitude * (2 * math.pi / surface.wavelength) * np.cos(angle))
    if isinstance(surface, Flat):
        return 0.0, 0.0
    if isinstance(surface, PeriodicSampled):
        u = x - surface.period * np.floor((x - surface.x0) / surface.period)
        return numpy_reference(surface.line, float(np.clip(u, surface.line.x[0], surface.line.x[-1])))
    if isinstance(surface, Measured):
        return numpy_reference(surface.line, float(x))
    assert isinstance(surface, SampledSurface)
    k = np.clip(np.searchsorted(surface.x, x, side="right") - 1, 0, len(surface.x) - 2)
    slope = (surface.y[k + 1] - surface.y[k]) / (surface.x[k + 1] - surface.x[k])
    return float(np.interp(x, surface.x, surface.y)), float(slope)


def check_against_numpy(surface: Surface, x: float) -> None:
    """The compiled kernel against numpy's forms of the same equations inside the domain; NaN outside."""
    kernel = surface.kernel()
    p = kernel.params
    if surface.contains(x):
        h, slope = numpy_reference(surface, x)
        assert_close(kernel.height(p, x), h)
        assert_close(kernel.slope(p, x), slope)
    else:
        assert math.isnan(kernel.height(p, x)) and math.isnan(kernel.slope(p, x))
        with pytest.raises(SurfaceDomainError):
            surface.height(x)
        with pytest.raises(SurfaceDomainError):
            surface.slope(x)


#: the contract's own draws are many per surface: a few surfaces, each at several points
CONTRACT = settings(max_examples=40, deadline=None)


@settings(deadline=None)
@given(x=st.floats(-1.0, 1.0).map(_flush))
def test_flat_kernel(x):
    check_against_numpy(Flat(FlatParams()), x)


@st.composite
def sphere_points(draw):
    radius = draw(st.one_of(st.just(0.02), log_uniform(1e-6, 10.0)))
    where = draw(st.sampled_from(["inside", "edge", "outside"]))
    if where == "inside":
        u = draw(st.floats(-1.0, 1.0, exclude_min=True, exclude_max=True).map(_flush))
    elif where == "edge":  # just inside the rim, or on it
        u = draw(st.sampled_from([-1.0, 1.0])) * (1.0 - draw(st.one_of(st.just(0.0), log_uniform(1e-16, 1e-3))))
    else:
        u = draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(1.0, 10.0))
    return Sphere(SphereParams(radius=radius)), radius * u


@settings(deadline=None)
@given(case=sphere_points())
def test_sphere_kernel(case):
    check_against_numpy(*case)


def test_sphere_kernel_is_nan_outside_and_on_the_rim():
    kernel = Sphere(SphereParams(radius=0.02)).kernel()
    for x in (-0.02, 0.02, 0.5, -1.0, math.nan):
        assert math.isnan(kernel.height(kernel.params, x)) and math.isnan(kernel.slope(kernel.params, x))


@st.composite
def sinusoid_points(draw):
    params = SinusoidParams(
        amplitude=draw(st.one_of(st.just(0.0), log_uniform(1e-9, 1e-3))),
        wavelength=draw(log_uniform(1e-9, 1.0)),
        phase_deg=draw(st.floats(-360.0, 360.0).map(_flush)),
    )
    surface = Sinusoid(params)
    x = draw(
        st.one_of(
            st.floats(-1e4, 1e4).map(lambda t: _flush(t) * params.wavelength),  # within 10^4 wavelengths
            st.floats(-1.0, 1.0).map(_flush),  # anywhere a scene reaches, m
        )
    )
    return surface, x


@settings(deadline=None)
@given(case=sinusoid_points())
def test_sinusoid_kernel(case):
    check_against_numpy(*case)


@st.composite
def sampled_points(draw):
    how = draw(st.sampled_from(["sphere", "sinusoid", "random", "linspace"]))
    spacing = draw(log_uniform(1e-9, 1e-5))
    n = draw(st.integers(2, 60))
    # neither end at 0: SampledSurface.domain takes nextafter of the ends, which underflows there
    # under the suite's np.errstate(all="raise")
    x0 = draw(st.floats(-1e-4, 1e-4).filter(lambda v: abs(v) > 1e-20 and abs(v + (n - 1) * spacing) > 1e-20))
    if how == "sphere":
        surface = Sphere(SphereParams(radius=0.02)).sampled(x0, x0 + (n - 1) * spacing, spacing)
    elif how == "sinusoid":
        wave = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=draw(log_uniform(1e-7, 1e-4))))
        surface = wave.sampled(x0, x0 + (n - 1) * spacing, spacing)
    else:
        y = draw(st.lists(st.floats(-1e-5, 1e-5).map(lambda v: _flush(v, 1e-20)), min_size=n, max_size=n))
        x = np.linspace(x0, x0 + (n - 1) * spacing, n) if how == "linspace" else x0 + spacing * np.arange(n)
        surface = SampledSurface(x, y)
    xs = surface.x
    where = draw(st.sampled_from(["between", "sample", "outside"]))
    if where == "between":
        x = xs[0] + draw(st.floats(0.0, 1.0).map(_flush)) * (xs[-1] - xs[0])
    elif where == "sample":  # on a sample, or an ulp either side of it
        x = float(xs[draw(st.integers(0, len(xs) - 1))])
        with np.errstate(under="ignore"):  # a sample may be 0
            x = draw(st.sampled_from([x, float(np.nextafter(x, -np.inf)), float(np.nextafter(x, np.inf))]))
    else:  # an ulp or up to ten samples beyond either end
        beyond = draw(st.sampled_from([0.0, spacing])) * draw(st.floats(0.01, 10.0))
        x = draw(
            st.sampled_from(
                [float(np.nextafter(xs[0], -np.inf)) - beyond, float(np.nextafter(xs[-1], np.inf)) + beyond]
            )
        )
    return surface, x


@settings(deadline=None)
@given(case=sampled_points())
def test_sampled_kernel(case):
    check_against_numpy(*case)


@st.composite
def self_affine_points(draw):
    """A random self-affine profile (periodic: any x), at a point in or beyond its first period, on a
    sample, or an ulp from its wrap."""
    from fibrillar.scene.rough import SelfAffine, SelfAffineParams

    table = draw(self_affine_tables(length=draw(st.sampled_from([20e-6, 60e-6]))))
    table.pop("kind")
    surface = SelfAffine(SelfAffineParams(**table))
    xs = surface.line.x
    where = draw(st.sampled_from(["between", "sample", "wrap", "far"]))
    if where == "between":
        x = xs[0] + draw(st.floats(0.0, 1.0).map(_flush)) * (xs[-1] - xs[0])
    elif where == "sample":
        x = float(xs[draw(st.integers(0, len(xs) - 1))])
    elif where == "wrap":
        x = float(xs[draw(st.sampled_from([0, -1]))])
        x = draw(st.sampled_from([x, float(np.nextafter(x, -np.inf)), float(np.nextafter(x, np.inf))]))
    else:
        x = draw(st.floats(-1e-3, 1e-3).map(_flush))
    return surface, x


@settings(deadline=None, max_examples=30)
@given(case=self_affine_points())
def test_self_affine_kernel(case):
    check_against_numpy(*case)


def _surfaces(points):
    """The surfaces of a (surface, x) strategy."""
    return points().map(lambda case: case[0])


def _sample_points(surface) -> st.SearchStrategy[float]:
    """A sampled profile's own places: on a sample, or an ulp either side of it (a periodic one's, and a period
    on)."""
    line = getattr(surface, "line", surface)
    xs, shift = line.x, getattr(surface, "period", 0.0)

    def near(args):
        k, side, periods = args
        x = float(xs[k]) + periods * shift
        with np.errstate(under="ignore"):  # a sample may be 0
            return float(np.nextafter(x, side * np.inf)) if side else x

    return st.tuples(st.integers(0, len(xs) - 1), st.sampled_from([-1, 0, 1]), st.integers(-2, 2)).map(near)


@pytest.mark.parametrize(
    "surfaces, points",
    [
        (st.just(Flat(FlatParams())), None),
        (_surfaces(sphere_points), None),
        (_surfaces(sinusoid_points), None),
        (_surfaces(sampled_points), _sample_points),
        (_surfaces(self_affine_points), _sample_points),
    ],
    ids=["flat", "sphere", "sinusoid", "sampled", "self_affine"],
)
def test_the_bundled_surfaces_keep_the_contract(surfaces, points):
    """fibrillar.testing.check_surface on each bundled kind: compiled = scalar = array form, NaN outside the
    domain, the bounds (global, and over a stretch where the kind states them) hold to rounding, and the slope is
    the height's derivative."""
    check_surface(surfaces, points=points, hypothesis_settings=CONTRACT)


def test_a_self_affine_profile_is_far_gentler_under_a_shaft_than_at_its_steepest():
    """The local bounds over a shaft's stretch (12 um) of the issue's profile are tighter than the global ones:
    the median steepest segment under a shaft is below 0.75 of the steepest anywhere."""
    from fibrillar.scene.rough import SelfAffine, SelfAffineParams

    surface = SelfAffine(SelfAffineParams(rms_height=1e-6, seed=1, length=400e-6, spacing=62.5e-9))
    kernel = surface.kernel()
    starts = np.linspace(-300e-6, 300e-6, 101)
    steep = np.array([kernel.bounds(kernel.params, x, x + 12e-6)[2] for x in starts])
    assert np.median(steep) < 0.75 * kernel.slope_max


def test_surface_kernel_bounds_are_stated():
    """The bundled surfaces state the bounds they have (docs/model.md 9.3); the sphere's slope has none."""
    wave = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=10e-6)).kernel()
    assert (wave.height_min, wave.height_max) == (-1e-6, 1e-6)
    assert wave.slope_max == pytest.approx(math.pi * 2e-6 / 10e-6, rel=1e-15)
    assert Flat(FlatParams()).kernel()[3:6] == (0.0, 0.0, 0.0)
    sphere = Sphere(SphereParams(radius=0.02)).kernel()
    assert (sphere.height_min, sphere.height_max, sphere.slope_max) == (-0.02, 0.0, math.inf)


# -- the fibre ---------------------------------------------------------------------------


@st.composite
def fibres(draw):
    count = draw(st.integers(1, 4))
    config = FibreConfig(
        youngs_modulus=draw(log_uniform(1e6, 1e10)),
        radius=draw(log_uniform(50e-9, 1e-6)),
        radius_factor=draw(st.floats(0.5, 1.0)),
        buckling_factor=draw(st.floats(0.5, 2.0)),
    )
    roots = st.lists(st.floats(-1e-4, 1e-4), min_size=count, max_size=count)
    fibre = PseudoRigidFibre(
        draw(roots),
        draw(st.lists(st.floats(10e-6, 50e-6), min_size=count, max_size=count)),
        draw(st.lists(rest_lengths, min_size=count, max_size=count)),
        draw(st.lists(rest_angles, min_size=count, max_size=count)),
        config,
        buckling=draw(st.booleans()),
    )
    return fibre


def numpy_tip_state(fibre: PseudoRigidFibre, tip_x: float, tip_y: float, i: int) -> tuple[float, ...]:
    """(f_x, f_y, theta, L) by numpy's form of eq. 2.3 (sign corrected, docs/model.md §2) with the axial spring's
    own force (eq. 2.2, capped at -F_E: section 5): the reference for the scalar tip_state."""
    dx, dy = fibre.root_x[i] - tip_x, fibre.root_y[i] - tip_y
    length = np.hypot(dx, dy)
    c, s = dx / length, dy / length
    c0, s0 = math.cos(fibre.rest_angle[i]), math.sin(fibre.rest_angle[i])
    turn = np.arctan2(s * c0 - c * s0, c * c0 + s * s0)
    f_axial = float(fibre.axial.force(np.array([length]), [i])[0])
    f_tor = fibre.torsional_stiffness[i] * turn / length
    return f_axial * c - f_tor * s, f_axial * s + f_tor * c, fibre.rest_angle[i] + turn, length


@settings(deadline=None)
@given(fibre=fibres(), data=st.data())
def test_fibre_kernel(fibre, data):
    """The compiled tip_state computes what the scalar one computes run as Python, what its array form gives, and
    what numpy's form of the same equations gives."""
    kernel = fibre.kernel()
    assert isinstance(kernel, FibreKernel)
    p = kernel.params
    assert p.dtype == np.float64 and p.shape == (fibre.count, len(FIBRE_COLUMNS) + 3) and p.flags.c_contiguous
    i = data.draw(st.integers(0, fibre.count - 1))
    dx, dy = data.draw(tip_displacements(scale=data.draw(st.sampled_from([3e-6, 0.3 * fibre.rest_length[i]]))))
    rest_x, rest_y = fibre.rest_tips([i])
    tip_x, tip_y = float(rest_x[0] + dx), float(rest_y[0] + dy)
    got = kernel.tip_state(p, i, tip_x, tip_y)
    # one source, two executions: the same operations (libm's atan2 and hypot and CPython's may differ in the
    # last bit)
    python = PseudoRigidFibre.tip_state(fibre.constants(), i, tip_x, tip_y)
    array = tuple(float(v[0]) for v in fibre.tip_state([tip_x], [tip_y], [i]))
    assert array == tuple(got)
    want_fx, want_fy, want_theta, want_length = numpy_tip_state(fibre, tip_x, tip_y, i)
    assert_close(got[3], want_length)
    assert_close(got[3], python[3])
    # theta and the force are sums of terms that hold the rotation, from atan2
    turn = want_theta - fibre.rest_angle[i]
    f_axial = float(fibre.axial_force([tip_x], [tip_y], [i])[0])
    f_tor = fibre.torsional_stiffness[i] * turn / want_length
    # and F_A = K_a (L - L0) is a difference of two terms K_a L, which an ulp of L (hypot's) moves
    stretch = fibre.axial_stiffness[i] * want_length
    for reference in (python, (want_fx, want_fy, want_theta)):
        assert_close(got[2], reference[2], fibre.rest_angle[i], turn)
        assert_close(got[0], reference[0], f_axial, f_tor, stretch)
        assert_close(got[1], reference[1], f_axial, f_tor, stretch)


def test_fibre_kernel_columns():
    """The leading columns are FIBRE_COLUMNS; the onset is -F_E / K_a, or -inf without buckling."""
    args = ([0.0, 1e-6], [20e-6, 20e-6], [20e-6, 22e-6], [0.9, 1.2], FIBRE)
    for buckling in (True, False):
        fibre = PseudoRigidFibre(*args, buckling=buckling)
        p = fibre.kernel().params
        expected = [fibre.root_x, fibre.root_y, fibre.rest_length, fibre.rest_angle, fibre.torsional_stiffness]
        np.testing.assert_array_equal(p[:, :5], np.column_stack(expected))
        np.testing.assert_array_equal(p[:, K_A], fibre.axial_stiffness)
        onset = -fibre.euler_load / fibre.axial_stiffness if buckling else np.full(2, -np.inf)
        np.testing.assert_array_equal(p[:, ONSET], onset)
        np.testing.assert_array_equal(
            p[:, ONSET + 1 :],
            np.column_stack(
                [
                    np.cos(fibre.rest_angle),
                    np.sin(fibre.rest_angle),
                    fibre.euler_load if buckling else np.full(2, np.inf),
                ]
            ),
        )
