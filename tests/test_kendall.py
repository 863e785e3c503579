"""The Kendall peel law (section 4.2): the stable F(alpha), its envelope, and the readings of alpha."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.physics.laws import Contact
from fibrillar.scene.models import FibreConfig
from fibrillar_kendall import Kendall, KendallParams, kendall_peel_force, kendall_peel_force_printed
from strategies import angles, forces, peel_angles
from strategies.approx import approx

W, B, D, E = 0.03, 200e-9, 10e-9, 1e9
LAW = Kendall(KendallParams(youngs_modulus=E), FibreConfig())
F_MAX = math.sqrt(2 * W * B**2 * D * E)


def peel(alpha):
    return kendall_peel_force(alpha, W, B, D, E)


def test_f_max():
    assert float(peel(0.0)) == approx(F_MAX, rel=1e-12)
    assert LAW.f_max == approx(F_MAX, rel=1e-12)
    assert F_MAX == approx(154.9e-9, rel=1e-3)


@pytest.mark.parametrize(("deg", "nN"), [(30, 41.6), (45, 20.1), (90, 5.99), (180, 3.00)])
def test_values_of_model_notes(deg, nN):
    assert float(peel(math.radians(deg))) * 1e9 == approx(nN, rel=2e-3)


def test_largest_normal_component():
    info = LAW.describe()
    assert info["largest normal component max F sin(alpha), at alpha = 16.9 deg"] == approx(26.5e-9, rel=2e-3)
    alpha = np.linspace(0, math.pi / 2, 100_001)
    normal = peel(alpha) * np.sin(alpha)
    assert math.degrees(alpha[np.argmax(normal)]) == approx(16.9, abs=0.05)


@given(angles)
def test_positive_and_finite(alpha):
    f = float(peel(alpha))
    assert math.isfinite(f) and f > 0


@given(peel_angles, peel_angles)
def test_decreasing_on_zero_to_pi(a, b):
    lo, hi = min(a, b), max(a, b)
    assert float(peel(lo)) >= float(peel(hi))


@given(peel_angles)
def test_equals_printed_formula_where_that_is_accurate(alpha):
    """Eq. 4.3 as printed subtracts (1 - cos a) from sqrt(...): its relative error is about
    eps * sqrt(c^2 + s) / (sqrt(c^2 + s) - c). Within that bound the two must agree."""
    c = 1 - math.cos(alpha)
    s = 2 * W / (D * E)
    root = math.sqrt(c * c + s)
    condition = (root + c + 1) / (root - c)
    stable, printed = float(peel(alpha)), float(kendall_peel_force_printed(alpha, W, B, D, E))
    assert abs(stable - printed) <= 16 * np.finfo(float).eps * condition * stable


def test_printed_formula_loses_digits_near_180_deg_where_stable_does_not():
    """The reason for the rationalised form: with a stiff strip (2W/dE tiny) eq. 4.3 cancels."""
    stiff = (W, B, D, 1e15)
    alpha = math.pi
    exact = 2 * W * B / (2 + math.sqrt(4 + 2 * W / (D * 1e15)))  # c = 2 exactly at pi
    assert float(kendall_peel_force(alpha, *stiff)) == approx(exact, rel=1e-14)
    assert abs(float(kendall_peel_force_printed(alpha, *stiff)) - exact) > 1e-8 * exact


def test_strip_modulus_defaults_to_the_fibre():
    fibre = FibreConfig(youngs_modulus=2e9)
    params = KendallParams.model_validate(KendallParams.inherit({}, {"fibre": fibre.model_dump()}))
    assert params.youngs_modulus == 2e9
    assert Kendall(KendallParams(), fibre).f_max == approx(math.sqrt(2 * W * B**2 * D * 2e9), rel=1e-12)


@pytest.mark.parametrize("alpha_deg", [150.0, 170.0, 179.0, 180.0])
def test_stable_form_exact_at_the_edge_of_the_valid_range(alpha_deg):
    """The stiffest, thickest, least adhesive strip a scene allows: 2W/(dE) = 2e-16.

    Eq. 4.3 as printed cancels to nothing here; the rationalised form stays
    exact. Reference: the same expression in exact rational arithmetic.
    """
    from fractions import Fraction

    w, b, d, e = 1e-6, 200e-9, 1e-3, 1e13
    alpha = math.radians(alpha_deg)
    c = Fraction(2) * Fraction(math.sin(alpha / 2)) ** 2
    s = Fraction(2) * Fraction(w) / (Fraction(d) * Fraction(e))
    root = Fraction(math.sqrt(float(c * c + s)))
    for _ in range(3):
        root = (root + (c * c + s) / root) / 2
    exact = float(2 * Fraction(w) * Fraction(b) / (c + root))
    assert float(kendall_peel_force(alpha, w, b, d, e)) == approx(exact, rel=1e-14)
    if alpha_deg >= 170:
        assert float(kendall_peel_force_printed(alpha, w, b, d, e)) != approx(exact, rel=1e-3)


class TestForceReading:
    """alpha from the direction of the force: the closed curve of Fig. 3."""

    def test_stretched_fibre_peels_at_its_shaft_angle(self):
        """Force along the shaft: the force angle is the shaft angle, both readings agree."""
        shaft = Kendall(KendallParams(youngs_modulus=E, peel_angle="shaft"), FibreConfig())
        for alpha in np.linspace(0.05, math.pi - 0.05, 9):
            magnitude = float(peel(alpha))
            for scale in (0.999, 1.001):
                n, t = -scale * magnitude * math.sin(alpha), scale * magnitude * math.cos(alpha)
                assert LAW.classify(n, t, alpha) == shaft.classify(n, t, alpha)

    def test_envelope_is_continuous(self):
        b = LAW.boundary(max_compression=100e-9, points=4000)
        real = b.real[:-1] & b.real[1:]
        gaps = np.hypot(np.diff(b.normal), np.diff(b.tangential))[real]
        assert gaps.max() < 1e-9  # 1 nN between neighbours on a 155 nN curve: no jump

    @given(forces)
    def test_margin_itself_is_continuous_across_zero_normal(self, tangential):
        """Not only its sign: a secant or Brent solver sees no step at F_n = 0."""
        above = float(LAW.hold_margin(1e-18, tangential, 0.0))
        below = float(LAW.hold_margin(-1e-18, tangential, 0.0))
        assert above == approx(below, rel=1e-9, abs=1e-17)

    @given(forces, forces)
    def test_margin_without_an_angle_is_the_atan2_form(self, normal, tangential):
        """hold_margin takes 1 - cos(alpha) from the force itself (docs/model.md §4, Kendall); it is the margin of
        alpha = atan2(-F_n, F_t), c = 2 sin^2(alpha / 2), to a few units in the last place of the forces."""
        if not normal < 0:  # compression: the shear limits only, no peel angle
            return
        alpha = math.atan2(-normal, tangential)
        size = math.hypot(normal, tangential)
        lower, upper = LAW.shear_limits(normal, 0.0)
        by_angle = min(float(peel(alpha)) - size, upper - tangential, tangential - lower)
        margin = float(LAW.hold_margin(normal, tangential, 0.0))
        assert abs(margin - by_angle) <= 8 * np.finfo(float).eps * (F_MAX + size)

    @pytest.mark.parametrize("alpha_deg", [0.0, 1e-6, 0.5, 30.0, 89.9, 90.0, 90.1, 150.0, 179.9, 180.0])
    def test_one_minus_cos_without_an_angle(self, alpha_deg):
        """The no-angle 1 - cos(alpha) against 2 sin^2(alpha / 2) on the circle of unit force, both sides of
        alpha = 90 deg (where the form changes) and near 0 and 180 deg (where 1 - cos would cancel)."""
        from fibrillar_kendall import one_minus_cos_of_force

        alpha = math.radians(alpha_deg)
        n, t = -math.sin(alpha), math.cos(alpha)
        expected = 2.0 * math.sin(0.5 * alpha) ** 2
        assert one_minus_cos_of_force(n, t, math.hypot(n, t)) == approx(expected, rel=2e-15, abs=1e-300)

    def test_f_max_is_the_peel_force_at_zero_to_the_bit(self):
        assert LAW.f_max == float(LAW.peel_force(0.0))
        assert LAW.classify(-1e-30, LAW.f_max, 0.0) == LAW.classify(1e-30, LAW.f_max, 0.0) == Contact.HOLD

    def test_margin_continuous_across_zero_normal(self):
        for t in np.linspace(-2 * F_MAX, 2 * F_MAX, 41) + 0.37e-9:  # off the corners themselves
            above = LAW.classify(1e-15, t, 0.0)
            below = LAW.classify(-1e-15, t, 0.0)
            assert (above == Contact.HOLD) == (below == Contact.HOLD)

    @given(forces, forces)
    def test_compression_slides_tension_peels(self, normal, tangential):
        kind = LAW.classify(normal, tangential, 1.0)
        if kind != Contact.HOLD:
            assert kind == (Contact.SLIDE if normal >= 0 else Contact.DETACH)


class TestShaftReading:
    """alpha = theta_current - theta_local, the paper's words: the envelope jumps at F_n = 0."""

    LAW = Kendall(KendallParams(youngs_modulus=E, peel_angle="shaft"), FibreConfig())

    def test_documented_jump(self):
        alpha = math.radians(51)
        f_shaft = float(peel(alpha))
        t = 100e-9  # a bent, compressed fibre carrying 100 nN of shear (docs/model.md §4, Kendall)
        assert self.LAW.classify(+1e-12, t, alpha) == Contact.HOLD
        assert self.LAW.classify(-1e-12, t, alpha) == Contact.DETACH
        b = self.LAW.boundary(peel_angle=alpha, max_compression=100e-9, points=4000)
        on_axis = ~b.real & (b.normal == 0) & (b.tangential > 0)  # the jump: a bound, but no zero of the margin
        assert b.tangential[on_axis].max() - b.tangential[on_axis].min() == approx(F_MAX - f_shaft, rel=1e-9)

    def test_jump_is_no_limit_for_small_tips_either(self):
        """The arc's end on F_n = 0 is a real limit only where the envelope does not jump there, whatever the
        size of the forces (found by fibrillar.testing.check_law: numpy's default absolute tolerance of
        1e-8 N called every limit of a tip of ~1e-8 N or less equal, and flagged the jump as a limit)."""
        law = Kendall(KendallParams(width=2e-9, youngs_modulus=E, peel_angle="shaft"), FibreConfig())
        b = law.boundary(peel_angle=1.0)
        real_on_axis = b.real & (b.normal == 0) & (b.tangential > law.shear_limits(0.0, 1.0)[1] * 0.5)
        assert law.f_max < 2e-9 and not real_on_axis.any()
        margin = law.hold_margin(b.normal[b.real], b.tangential[b.real], 1.0)
        assert np.all(np.abs(margin) <= 1e-12 * law.f_max)

    def test_tension_limit_is_a_circle(self):
        alpha = 1.0
        r = float(peel(alpha))
        for phi in np.linspace(0.01, math.pi - 0.01, 11):
            n, t = -math.sin(phi), math.cos(phi)
            assert self.LAW.classify(0.999 * r * n, 0.999 * r * t, alpha) == Contact.HOLD
            assert self.LAW.classify(1.001 * r * n, 1.001 * r * t, alpha) == Contact.DETACH


class TestCompressionRules:
    def test_peel_rule_limits(self):
        lower, upper = LAW.shear_limits(50e-9, 0.0)
        assert upper == approx(F_MAX, rel=1e-12)
        assert lower == approx(-float(peel(math.pi)), rel=1e-12)

    def test_max_rule_is_symmetric(self):
        law = Kendall(KendallParams(youngs_modulus=E, compression_shear="max"), FibreConfig())
        lower, upper = law.shear_limits(50e-9, 0.0)
        assert upper == approx(F_MAX, rel=1e-12)
        assert lower == approx(-F_MAX, rel=1e-12)

    def test_coulomb_term(self):
        law = Kendall(KendallParams(youngs_modulus=E, compression_friction_coefficient=0.3), FibreConfig())
        lower, upper = law.shear_limits(100e-9, 0.0)
        assert upper == approx(F_MAX + 30e-9, rel=1e-12)
        assert lower == approx(-(float(peel(math.pi)) + 30e-9), rel=1e-12)
        # tension is untouched by the Coulomb term
        assert law.shear_limits(-1e-9, 0.0)[1] == approx(F_MAX, rel=1e-12)


@given(
    st.floats(1e-3, 1.0),  # W, J/m^2
    st.floats(1e7, 1e11),  # E, Pa
    st.floats(1e-9, 1e-7),  # d, m
)
def test_the_peel_curve_near_its_reverse_corner_is_the_expansion_of_model_md_9_6(work, modulus, thickness):
    """docs/model.md 9.6, "A slide through the corner": with beta = pi - alpha and eps^2 = 2W/(dE),
    F(alpha) = F(pi)(1 + beta^2 / (2 sqrt(4 + eps^2))) + O(beta^4), so the curve (F_n, F_t) = F(alpha)(-sin alpha,
    cos alpha) is F_t = -F(pi) + (1 - 1/sqrt(4 + eps^2)) F_n^2 / (2 F(pi)) + O(F_n^4): both remainders have no
    beta^2 term, and the curve meets the reverse limit F_t = -F(pi) with no kink. Each remainder at beta = 0.08, 0.04
    and 0.02, fitted exactly by P beta^2 + A beta^4 + C beta^6: P is nil to round-off, where a wrong coefficient of
    beta^2 leaves it (a ratio of two remainders is no test: where A crosses zero, the sixth order sets it)."""
    eps2 = 2 * work / (thickness * modulus)
    f_pi = float(kendall_peel_force(math.pi, work, B, thickness, modulus))

    def remainders(beta):
        f = float(kendall_peel_force(math.pi - beta, work, B, thickness, modulus))
        normal, tangential = -f * math.sin(math.pi - beta), f * math.cos(math.pi - beta)
        of_force = f - f_pi * (1 + beta**2 / (2 * math.sqrt(4 + eps2)))
        of_curve = tangential - (-f_pi + (1 - 1 / math.sqrt(4 + eps2)) * normal**2 / (2 * f_pi))
        return of_force / f_pi, of_curve / f_pi

    betas = np.array([0.08, 0.04, 0.02])
    powers = np.stack([betas**2, betas**4, betas**6], axis=1)
    for remainder in np.array([remainders(beta) for beta in betas]).T:
        p2, _, _ = np.linalg.solve(powers, remainder)
        assert abs(p2) < 1e-6, (p2, remainder)  # the beta^2 term's coefficient is 1 / (2 sqrt(4 + eps^2)) > 0.02
        assert abs(remainder[0]) < 0.08**2 * 1e-2  # far below the beta^2 term (1.6e-4 and more here)
