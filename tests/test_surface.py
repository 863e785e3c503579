"""Surfaces: exact height and slope of the analytic kinds, and the sampled profile."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.physics.surface import (
    Flat,
    FlatParams,
    Sinusoid,
    SinusoidParams,
    Sphere,
    SphereParams,
    SurfaceDomainError,
)
from strategies.approx import approx

SPHERE = Sphere(SphereParams())
x_on_sphere = st.floats(min_value=-1e-3, max_value=1e-3).map(lambda x: 0.0 if abs(x) < 1e-30 else x)


def sphere_height_exact(x: float, radius: float) -> float:
    """sqrt(R^2 - x^2) - R to ~30 digits, via exact rationals and Newton."""
    r, xx = Fraction(radius), Fraction(x)
    target = r * r - xx * xx
    root = Fraction(math.sqrt(float(target)))
    for _ in range(4):
        root = (root + target / root) / 2
    return float(root - r)


@given(x_on_sphere)
def test_sphere_height_exact(x):
    assert float(SPHERE.height(x)) == approx(sphere_height_exact(x, 0.02), rel=4e-16, abs=1e-300)


def test_sphere_sag_over_the_array():
    """The sag across a 750 um array is x^2/2R ~ 3.5 um (docs/model.md §6)."""
    assert float(SPHERE.height(375e-6)) == approx(-(375e-6**2) / 0.04, rel=1e-3)


def test_sphere_outside_its_radius_is_an_error():
    with pytest.raises(SurfaceDomainError):
        SPHERE.height(0.03)


@pytest.mark.parametrize(
    "surface",
    [SPHERE, Sinusoid(SinusoidParams(amplitude=3e-6, wavelength=7e-6, phase_deg=30)), Flat(FlatParams())],
    ids=["sphere", "sinusoid", "flat"],
)
def test_slope_and_curvature_are_derivatives(surface):
    x = np.linspace(-40e-6, 40e-6, 97)
    h = 1e-10
    dh = (surface.height(x + h) - surface.height(x - h)) / (2 * h)
    d2h = (surface.slope(x + h) - surface.slope(x - h)) / (2 * h)
    assert np.allclose(surface.slope(x), dh, rtol=1e-7, atol=1e-12)
    assert np.allclose(surface.curvature(x), d2h, rtol=1e-6, atol=1e-3)
    assert np.allclose(surface.local_angle(x), np.arctan(surface.slope(x)))


def test_sphere_curvature_at_the_apex():
    assert float(SPHERE.curvature(0.0)) == approx(-1 / 0.02, rel=1e-15)


def test_sinusoid_amplitude_is_peak_to_peak():
    s = Sinusoid(SinusoidParams(amplitude=4e-6, wavelength=10e-6))
    x = np.linspace(0, 10e-6, 100_001)
    y = s.height(x)
    assert y.max() - y.min() == approx(4e-6, rel=1e-9)
    assert float(s.height(2.5e-6)) == approx(2e-6, rel=1e-12)  # (A/2) sin(pi/2)


@given(x_on_sphere, st.integers(-50, 50))
def test_sinusoid_periodic(x, k):
    s = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=8e-6, phase_deg=17))
    shifted = x + k * 8e-6
    # shifting by whole wavelengths changes only the rounding of x itself: |h'| * a few ulps of x
    tol = 1e-6 * (2 * math.pi / 8e-6) * (abs(x) + abs(shifted)) * 4e-16 + 1e-21
    assert float(s.height(shifted)) == approx(float(s.height(x)), abs=tol)


def test_sinusoid_phase():
    a = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=8e-6, phase_deg=90))
    b = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=8e-6, phase_deg=0))
    assert float(a.height(0.0)) == approx(1e-6, rel=1e-15)
    assert float(a.height(1e-6)) == approx(float(b.height(3e-6)), rel=1e-12)


def test_sampled_profile_at_spacing_e():
    s = SPHERE.sampled(-10e-6, 10e-6, 5e-9)
    assert s.spacing == approx(5e-9)
    assert s.x[0] == -10e-6 and s.x[-1] >= 10e-6 - 1e-15
    k = 1234
    assert float(s.height(s.x[k])) == s.y[k] == float(SPHERE.height(s.x[k]))
    assert s.index_of(s.x[k] + 1e-9) == k
    mid = 0.5 * (s.x[k] + s.x[k + 1])
    assert float(s.slope(mid)) == approx((s.y[k + 1] - s.y[k]) / (s.x[k + 1] - s.x[k]))
    with pytest.raises(SurfaceDomainError):
        s.height(11e-6)


def test_sampled_index_is_the_nearest_sample_and_a_node_takes_the_right_hand_slope():
    s = SPHERE.sampled(-1e-6, 1e-6, 1e-8)
    k = 37
    assert s.index_of(s.x[k] + 0.6e-8) == k + 1
    assert s.index_of(s.x[k] + 0.4e-8) == k
    right = (s.y[k + 1] - s.y[k]) / (s.x[k + 1] - s.x[k])
    left = (s.y[k] - s.y[k - 1]) / (s.x[k] - s.x[k - 1])
    assert float(s.slope(s.x[k])) == right != left
    assert float(s.slope(s.x[-1])) == (s.y[-1] - s.y[-2]) / (s.x[-1] - s.x[-2])  # the last node: its left segment


def test_sampled_converges_to_analytic():
    errors = []
    for e in (40e-9, 20e-9, 10e-9):
        s = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=5e-6)).sampled(-5e-6, 5e-6, e)
        x = np.linspace(-4e-6, 4e-6, 1001)
        errors.append(np.abs(s.height(x) - Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=5e-6)).height(x)).max())
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 1.9)  # linear interpolation: second order


def test_domain():
    assert SPHERE.domain == (-0.02, 0.02)
    assert list(SPHERE.contains([-0.03, 0.0, 0.0199])) == [False, True, True]
    assert Flat(FlatParams()).contains(1e9)
    sampled = SPHERE.sampled(-1e-6, 1e-6, 1e-8)
    assert list(sampled.contains([sampled.x[0], sampled.x[-1], sampled.x[-1] + 1e-9])) == [True, True, False]


def test_sampled_surface_needs_even_spacing():
    from fibrillar.physics.surface import SampledSurface

    with pytest.raises(ValueError, match="even steps"):
        SampledSurface([0.0, 1.0, 3.0], [0.0, 0.0, 0.0])


def test_surface_refuses_another_kinds_params():
    with pytest.raises(TypeError, match="Sphere takes SphereParams"):
        Sphere(FlatParams())
