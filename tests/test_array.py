"""The fibre array: pitch, seeded spreads, reproducibility."""

import math

import numpy as np

from fibrillar.physics.array import build_fibres, draw_rest_shape, root_positions
from fibrillar.scene.models import ArrayConfig, FibreConfig
from strategies.approx import approx


def test_roots_at_pitch_centred():
    x = root_positions(ArrayConfig(count=4, pitch=3e-6))
    assert np.allclose(x, [-4.5e-6, -1.5e-6, 1.5e-6, 4.5e-6], rtol=0, atol=1e-20)


def test_spreads_are_uniform_within_bounds():
    array = ArrayConfig(count=20000)
    lengths, angles = draw_rest_shape(array, np.random.default_rng(5))
    assert lengths.min() >= 17e-6 and lengths.max() <= 20e-6
    assert np.degrees(angles).min() >= 46 and np.degrees(angles).max() <= 56
    assert lengths.mean() == approx(18.5e-6, rel=2e-3)
    # uniform: the variance of U(-a, a) is a^2/3
    assert lengths.std() == approx(1.5e-6 / math.sqrt(3), rel=0.02)


def test_same_seed_same_array_different_seed_different():
    a = build_fibres(ArrayConfig(), FibreConfig(), np.random.default_rng(7))
    b = build_fibres(ArrayConfig(), FibreConfig(), np.random.default_rng(7))
    c = build_fibres(ArrayConfig(), FibreConfig(), np.random.default_rng(8))
    assert np.array_equal(a.rest_length, b.rest_length) and np.array_equal(a.rest_angle, b.rest_angle)
    assert not np.array_equal(a.rest_length, c.rest_length)


def test_seed_fixes_the_array_on_every_machine():
    """PCG64 streams are platform-independent: pin the first draws."""
    lengths, angles = draw_rest_shape(ArrayConfig(count=3), np.random.default_rng(1))
    expected = 18.5e-6 + 1.5e-6 * (2 * np.random.Generator(np.random.PCG64(1)).random(3) - 1)
    assert np.allclose(lengths, expected, rtol=1e-15)
    assert lengths[0] == approx(1.853546487410077e-05, rel=1e-14)


def test_no_spread_gives_identical_fibres():
    array = ArrayConfig(count=10, length_spread=0.0, angle_spread_deg=0.0)
    f = build_fibres(array, FibreConfig(), np.random.default_rng(1))
    assert np.all(f.rest_length == 18.5e-6)
    assert np.all(f.rest_angle == math.radians(51.0))
    assert np.all(f.axial_stiffness == f.axial_stiffness[0])
