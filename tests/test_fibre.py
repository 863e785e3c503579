"""The pseudo-rigid-body fibre: Table 1 numbers, energy, force = -grad U, buckling."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.physics.fibre import (
    PseudoRigidFibre,
    axial_stiffness,
    euler_buckling_load,
    second_moment_of_area,
    torsional_stiffness,
)
from fibrillar.scene.models import FibreConfig
from strategies import rest_angles, rest_lengths, tip_displacements
from strategies.approx import approx

TABLE1 = FibreConfig()
L0 = 18.5e-6


def one_fibre(length=L0, angle_deg=51.0, buckling=True, fibre=TABLE1):
    return PseudoRigidFibre([0.0], [0.0], [length], [math.radians(angle_deg)], fibre, buckling=buckling)


class TestTable1Constants:
    """Model-notes section 1, recomputed independently with math and compared at 1e-12."""

    def test_second_moment(self):
        assert second_moment_of_area(300e-9) == approx(math.pi * (300e-9) ** 4 / 4, rel=1e-12)
        assert second_moment_of_area(300e-9) == approx(6.362e-27, rel=1e-3)

    def test_torsional_stiffness(self):
        expected = math.pi * 0.82 * 1e9 * (math.pi * 3e-7**4 / 4) / 18.5e-6
        assert torsional_stiffness(TABLE1, L0) == approx(expected, rel=1e-12)
        assert expected == approx(8.859e-13, rel=1e-3)

    def test_axial_stiffness(self):
        expected = math.pi * 3e-7**2 * 1e9 / 18.5e-6
        assert axial_stiffness(TABLE1, L0) == approx(expected, rel=1e-12)
        assert expected == approx(15.28, rel=1e-3)

    def test_euler_limit(self):
        expected = math.pi**2 * 1e9 * (math.pi * 3e-7**4 / 4) / (0.69 * 18.5e-6) ** 2
        assert euler_buckling_load(TABLE1, L0) == approx(expected, rel=1e-12)
        assert expected == approx(385e-9, rel=2e-3)

    def test_torsional_force_per_radian(self):
        assert torsional_stiffness(TABLE1, L0) / L0 == approx(48e-9, rel=0.01)


class TestGeometry:
    def test_rest_tip_is_eq_5_2(self):
        f = one_fibre(angle_deg=51.0)
        x, y = f.rest_tips()
        assert x[0] == approx(-L0 * math.cos(math.radians(51)), rel=1e-15)
        assert y[0] == approx(-L0 * math.sin(math.radians(51)), rel=1e-15)

    def test_rest_state_is_unloaded(self):
        f = one_fibre()
        x, y = f.rest_tips()
        fx, fy = f.tip_force(x, y)
        assert abs(fx[0]) < 1e-20 and abs(fy[0]) < 1e-20
        assert f.energy(x, y)[0] < 1e-30

    @pytest.mark.parametrize("angle_deg", [30.0, 89.9, 90.0, 90.1, 120.0, 175.0])
    def test_angle_uses_atan2_past_vertical(self, angle_deg):
        f = one_fibre(angle_deg=51.0)
        theta = math.radians(angle_deg)
        length = 17e-6
        angle = f.angle([-length * math.cos(theta)], [-length * math.sin(theta)])
        assert angle[0] == approx(theta, abs=1e-12)
        assert f.length([-length * math.cos(theta)], [-length * math.sin(theta)])[0] == approx(length, rel=1e-14)

    def test_tip_at_is_eq_5_2(self):
        f = one_fibre(angle_deg=51.0)
        for a, b in zip(f.tip_at(f.rest_angle), f.rest_tips(), strict=True):
            assert a[0] == approx(b[0], rel=1e-15)
        theta = math.radians(40.0)
        x, y = f.tip_at([theta], [15e-6])
        assert f.angle(x, y)[0] == approx(theta, rel=1e-14)
        assert f.length(x, y)[0] == approx(15e-6, rel=1e-14)

    def test_tip_at_root_is_an_error_not_nan(self):
        with pytest.raises(ValueError, match="coincides with the root"):
            one_fibre().tip_force([0.0], [0.0])


class TestForceIsMinusGradEnergy:
    @given(rest_lengths, rest_angles, tip_displacements(), st.booleans())
    def test_central_differences(self, length, angle, displacement, buckling):
        f = one_fibre(length, math.degrees(angle), buckling=buckling)
        x0, y0 = f.rest_tips()
        x, y = x0 + displacement[0], y0 + displacement[1]
        fx, fy = f.tip_force(x, y)
        h = 1e-12
        gx = (f.energy(x + h, y) - f.energy(x - h, y)) / (2 * h)
        gy = (f.energy(x, y + h) - f.energy(x, y - h)) / (2 * h)
        scale = max(abs(fx[0]), abs(fy[0]), 1e-12)
        # truncation O(h^2 U''') and rounding O(eps U / h); the kink of the buckling cap is C1
        assert abs(fx[0] + gx[0]) <= 2e-5 * scale + 1e-13
        assert abs(fy[0] + gy[0]) <= 2e-5 * scale + 1e-13

    def test_torsional_sign_presses_back(self):
        """A fibre bent flatter than its rest angle by a surface pushing up presses back down (docs/model.md §2)."""
        f = one_fibre(buckling=False)
        theta = math.radians(45.0)  # flatter than 51 deg, at rest length: pure torsion
        fx, fy = f.tip_force([-L0 * math.cos(theta)], [-L0 * math.sin(theta)])
        assert fy[0] < 0
        f_tor = torsional_stiffness(TABLE1, L0) * (theta - math.radians(51.0)) / L0
        assert fx[0] == approx(-f_tor * math.sin(theta), rel=1e-9)
        assert fy[0] == approx(f_tor * math.cos(theta), rel=1e-9)

    def test_stretched_fibre_pulls_tip_towards_root(self):
        f = one_fibre(buckling=False)
        theta = math.radians(51.0)
        length = L0 * 1.01
        fx, fy = f.tip_force([-length * math.cos(theta)], [-length * math.sin(theta)])
        f_a = axial_stiffness(TABLE1, L0) * (length - L0)
        assert fx[0] == approx(f_a * math.cos(theta), rel=1e-12)
        assert fy[0] == approx(f_a * math.sin(theta), rel=1e-12)


@given(rest_lengths, rest_angles, tip_displacements(), st.booleans())
def test_stiffness_is_minus_gradient_of_force(length, angle, displacement, buckling):
    f = one_fibre(length, math.degrees(angle), buckling=buckling)
    x0, y0 = f.rest_tips()
    x, y = x0 + displacement[0], y0 + displacement[1]
    k_xx, k_xy, k_yy = f.tip_stiffness(x, y)
    h = 1e-13
    dfx_dx = (f.tip_force(x + h, y)[0] - f.tip_force(x - h, y)[0]) / (2 * h)
    dfy_dx = (f.tip_force(x + h, y)[1] - f.tip_force(x - h, y)[1]) / (2 * h)
    dfx_dy = (f.tip_force(x, y + h)[0] - f.tip_force(x, y - h)[0]) / (2 * h)
    dfy_dy = (f.tip_force(x, y + h)[1] - f.tip_force(x, y - h)[1]) / (2 * h)
    scale = max(abs(k_xx[0]), abs(k_yy[0]), abs(k_xy[0]))
    onset = f.euler_load[0] / f.axial_stiffness[0]
    if buckling and abs(f.length(x, y)[0] - (length - onset)) < 1e-11:
        return  # the stiffness jumps at the buckling onset; no difference quotient straddles it fairly
    for analytic, numeric in ((k_xx, -dfx_dx), (k_xy, -dfy_dx), (k_xy, -dfx_dy), (k_yy, -dfy_dy)):
        assert abs(analytic[0] - numeric[0]) <= 1e-5 * scale


def test_stiffness_at_rest_is_the_springs():
    """At rest along theta0: K_a along the shaft, K_t / L0^2 across it."""
    f = one_fibre(buckling=False)
    k_xx, k_xy, k_yy = f.tip_stiffness(*f.rest_tips())
    c, s = math.cos(math.radians(51)), math.sin(math.radians(51))
    k_a, k_t = axial_stiffness(TABLE1, L0), torsional_stiffness(TABLE1, L0)
    along = k_xx[0] * c * c + 2 * k_xy[0] * c * s + k_yy[0] * s * s
    across = k_xx[0] * s * s - 2 * k_xy[0] * c * s + k_yy[0] * c * c
    assert along == approx(k_a, rel=1e-12)
    assert across == approx(k_t / L0**2, rel=1e-9)


class TestBuckling:
    def _compressed(self, f, strain):
        theta = math.radians(51.0)
        length = L0 * (1 - strain)
        return [-length * math.cos(theta)], [-length * math.sin(theta)]

    def test_axial_force_is_capped_at_euler(self):
        f = one_fibre()
        x, y = self._compressed(f, 0.05)  # 0.05 * K_a L0 = 14 uN >> 385 nN
        assert f.axial_force(x, y)[0] == approx(-euler_buckling_load(TABLE1, L0), rel=1e-12)
        assert f.buckled(x, y)[0]

    def test_below_onset_hookean(self):
        f = one_fibre()
        x, y = self._compressed(f, 1e-3)  # 0.28 uN... just below F_E = 0.385 uN
        assert not f.buckled(x, y)[0]
        assert f.axial_force(x, y)[0] == approx(-axial_stiffness(TABLE1, L0) * L0 * 1e-3, rel=1e-9)

    def test_buckling_off_is_plain_hooke(self):
        f = one_fibre(buckling=False)
        x, y = self._compressed(f, 0.05)
        assert f.axial_force(x, y)[0] == approx(-axial_stiffness(TABLE1, L0) * L0 * 0.05, rel=1e-9)
        assert not f.buckled(x, y)[0]

    def test_energy_continuous_at_onset(self):
        f = one_fibre()
        onset = euler_buckling_load(TABLE1, L0) / axial_stiffness(TABLE1, L0)
        below = f.axial.energy(np.array([L0 - onset * (1 - 1e-9)]))
        above = f.axial.energy(np.array([L0 - onset * (1 + 1e-9)]))
        assert below[0] == approx(above[0], rel=1e-8)


def test_vectorised_equals_one_by_one():
    rng = np.random.default_rng(3)
    n = 17
    lengths, angles = rng.uniform(15e-6, 20e-6, n), rng.uniform(0.7, 2.4, n)
    roots = np.arange(n) * 3e-6
    f = PseudoRigidFibre(roots, np.zeros(n), lengths, angles, TABLE1)
    x0, y0 = f.rest_tips()
    x, y = x0 + rng.normal(0, 1e-6, n), y0 + rng.normal(0, 1e-6, n)
    fx, fy = f.tip_force(x, y)
    for i in range(n):
        g = PseudoRigidFibre(roots[i], 0.0, lengths[i], angles[i], TABLE1)
        gx, gy = g.tip_force(x[i], y[i])
        assert (gx, gy) == (fx[i], fy[i])
        sx, sy = f.tip_force(x[i : i + 1], y[i : i + 1], idx=slice(i, i + 1))
        assert (sx[0], sy[0]) == (fx[i], fy[i])
