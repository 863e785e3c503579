"""The JKR tip law (section 4.1): Table 1 numbers and the shape of its envelope."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.physics.laws import Contact
from fibrillar.scene.models import FibreConfig
from fibrillar_jkr import JKR, JKRParams
from strategies import forces, peel_angles
from strategies.approx import approx

LAW = JKR(JKRParams(), FibreConfig())
R_T, W, MU = 150e-9, 0.03, 0.2


def test_table1_pull_off():
    assert LAW.pull_off == approx(1.5 * math.pi * R_T * W, rel=1e-12)
    assert LAW.pull_off == approx(21.2e-9, rel=2e-3)


def test_table1_adhesive_offset_is_three_pull_offs():
    assert LAW.adhesive_offset == approx(4.5 * math.pi * R_T * W, rel=1e-12)
    assert LAW.adhesive_offset == approx(3 * LAW.pull_off, rel=1e-12)
    assert LAW.adhesive_offset == approx(63.6e-9, rel=1e-3)


def test_adhesive_offset_is_where_the_zero_load_tangent_of_the_jkr_area_vanishes():
    # JKR (1971): a^3 = (R/K)(P + 3 pi W R + sqrt(6 pi W R P + (3 pi W R)^2)); the area pi a^2,
    # linearised about P = 0, is proportional to F_o + P. K only scales the area.
    def area(load, k=1e9):
        c = 3 * math.pi * W * R_T
        return math.pi * ((R_T / k) * (load + c + math.sqrt(2 * c * load + c * c))) ** (2 / 3)

    h = 1e-6 * LAW.pull_off
    slope = (area(h) - area(-h)) / (2 * h)
    assert area(0.0) / slope == approx(LAW.adhesive_offset, rel=1e-8)


def test_adhesive_offset_ratio_sets_f_o_and_the_compiled_params():
    for ratio in (1.0, 2.0, 3.0, 7.5):
        law = JKR(JKRParams(adhesive_offset_ratio=ratio), FibreConfig())
        assert law.adhesive_offset == approx(ratio * law.pull_off, rel=1e-12)
        assert law.kernel().params[1] == law.adhesive_offset
        assert law.shear_limits(-law.pull_off, 0.0)[1] == approx(MU * (ratio - 1) * law.pull_off, rel=1e-12, abs=0)


def test_friction_limits_of_model_notes():
    assert LAW.shear_limits(0.0, 0.0)[1] == approx(MU * 4.5 * math.pi * R_T * W, rel=1e-12)
    assert LAW.shear_limits(-LAW.pull_off, 0.0)[1] == approx(8.48e-9, rel=1e-3)
    assert LAW.shear_limits(0.0, 0.0)[1] == approx(12.7e-9, rel=2e-3)


def test_origin_strictly_inside():
    assert LAW.hold_margin(0.0, 0.0, 0.0) > 0


@st.composite
def held_forces(draw):
    """A (normal, tangential) pair inside the hold region, anywhere in it."""
    normal = draw(st.floats(min_value=-LAW.pull_off * (1 - 1e-9), max_value=300e-9))
    fraction = draw(st.floats(min_value=-(1 - 1e-9), max_value=1 - 1e-9))
    return normal, fraction * MU * (LAW.adhesive_offset + normal)


@given(held_forces(), held_forces(), st.floats(0.0, 1.0), peel_angles)
def test_hold_region_is_convex(a, b, w, peel):
    assert LAW.classify(*a, peel) == Contact.HOLD and LAW.classify(*b, peel) == Contact.HOLD
    n, t = w * a[0] + (1 - w) * b[0], w * a[1] + (1 - w) * b[1]
    assert LAW.hold_margin(n, t, peel) >= -1e-24


@given(forces, forces, peel_angles)
def test_classification_is_the_closed_form(normal, tangential, peel):
    """An independent statement of section 4.1 on arbitrary forces."""
    f_jkr, f_o = 1.5 * math.pi * R_T * W, 4.5 * math.pi * R_T * W
    if normal < -f_jkr:
        expected = Contact.DETACH
    elif abs(tangential) > MU * (f_o + normal):
        expected = Contact.SLIDE
    else:
        expected = Contact.HOLD
    margin = min(abs(normal + f_jkr), abs(MU * (f_o + normal) - abs(tangential)))
    if margin > 1e-20:  # not on the boundary itself, where rounding decides
        assert LAW.classify(normal, tangential, peel) == expected


def test_boundary_polygon_is_convex():
    b = LAW.boundary(max_compression=100e-9, points=400)
    x, y = b.normal, b.tangential
    dx, dy = np.roll(x, -1) - x, np.roll(y, -1) - y
    turn = dx * np.roll(dy, -1) - dy * np.roll(dx, -1)
    scale = 1e-7**2
    assert np.all(turn >= -1e-12 * scale) or np.all(turn <= 1e-12 * scale)


@given(forces, forces)
def test_ignores_peel_angle(normal, tangential):
    a = LAW.classify(normal, tangential, 0.1)
    b = LAW.classify(normal, tangential, 2.5)
    assert a == b


def test_pull_off_detaches_and_overload_slides():
    assert LAW.classify(-LAW.pull_off * 1.001, 0.0, 0.0) == Contact.DETACH
    assert LAW.classify(-LAW.pull_off * 0.999, 0.0, 0.0) == Contact.HOLD
    limit = LAW.shear_limits(10e-9, 0.0)[1]
    assert LAW.classify(10e-9, limit * 1.001, 0.0) == Contact.SLIDE
    assert LAW.classify(10e-9, -limit * 1.001, 0.0) == Contact.SLIDE


def test_frictionless_tip_holds_only_without_shear():
    law = JKR(JKRParams(friction_coefficient=0.0), FibreConfig())
    assert law.classify(0.0, 0.0, 0.0) == Contact.HOLD
    assert law.classify(1e-9, 1e-12, 0.0) == Contact.SLIDE
    assert np.isfinite(law.boundary().normal).all()
