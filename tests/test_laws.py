"""Properties every registered tip law must have, and the local-frame convention."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.physics.laws import Contact, local_components
from fibrillar.plugins.registry import get_registry
from strategies import angles, forces, peel_angles
from strategies.approx import approx

EPS = 1e-6


#: the non-default readings of the Kendall law are laws in their own right
KENDALL_MODES = [
    {"peel_angle": "shaft"},
    {"compression_shear": "max"},
    {"peel_angle": "shaft", "compression_shear": "max"},
    {"compression_friction_coefficient": 0.3},
]


def _all_laws():
    registry = get_registry()
    cases = [(name, {}) for name in sorted(registry.laws)]
    if "kendall" in registry.laws:
        cases += [("kendall", mode) for mode in KENDALL_MODES]
    return cases


@pytest.fixture(scope="module", params=_all_laws(), ids=lambda case: "-".join([case[0], *map(str, case[1].values())]))
def law(request, laws):
    name, mode = request.param
    if not mode:
        return laws[name]
    cls = get_registry().law(name)
    default = laws[name]
    return cls(cls.Params.model_validate({**default.params.model_dump(), **mode}), default.fibre)


def test_bundled_laws_are_registered(registry):
    assert {"jkr", "kendall"} <= set(registry.laws)


class TestEveryLaw:
    @given(forces, forces, angles)
    def test_outputs_finite(self, law, normal, tangential, peel):
        assert np.isfinite(law.hold_margin(normal, tangential, peel))
        lower, upper = law.shear_limits(normal, peel)
        assert np.isfinite(lower) and np.isfinite(upper) and lower <= upper
        assert np.isfinite(law.slide_floor(peel))
        assert law.classify(normal, tangential, peel) in (Contact.HOLD, Contact.SLIDE, Contact.DETACH)

    def test_origin_holds(self, law):
        for peel in np.linspace(0, math.pi, 7):
            assert law.classify(0.0, 0.0, peel) == Contact.HOLD

    @pytest.mark.parametrize("peel", [0.3, math.radians(51), 1.5, 2.8])
    def test_classification_agrees_with_boundary_on_both_sides(self, law, peel):
        """Just inside each real boundary point: HOLD. Just outside: SLIDE or DETACH, as the floor says.

        "Inside" and "outside" are along the ray from the origin, so this holds
        for envelopes star-shaped about the origin, as every bundled one is.
        """
        b = law.boundary(peel_angle=peel, max_compression=80e-9, points=800)
        n, t = b.normal[b.real], b.tangential[b.real]
        star = np.hypot(n, t) > 1e-15  # points at the origin have no inside/outside along the ray
        star &= np.abs(n) > 1e-15 * 1e-7 if _jumps_at_zero_normal(law) else star  # see test_kendall for the jump
        n, t = n[star], t[star]
        inner = law.classify(n * (1 - EPS), t * (1 - EPS), peel)
        outer = law.classify(n * (1 + EPS), t * (1 + EPS), peel)
        assert np.all(inner == Contact.HOLD)
        assert np.all(outer != Contact.HOLD)
        expected = np.where(n * (1 + EPS) < law.slide_floor(peel), Contact.DETACH, Contact.SLIDE)
        assert np.array_equal(outer, expected)

    @pytest.mark.parametrize("peel", [0.3, math.radians(51), 2.8])
    def test_margin_vanishes_on_the_boundary(self, law, peel):
        b = law.boundary(peel_angle=peel, max_compression=80e-9, points=800)
        margin = law.hold_margin(b.normal[b.real], b.tangential[b.real], peel)
        assert np.all(np.abs(margin) <= 1e-14 * 200e-9)

    @given(st.floats(min_value=1e-6, max_value=1.0), peel_angles)  # off the slide floor's corner
    def test_shear_limits_lie_on_the_boundary(self, law, fraction, peel):
        floor = float(law.slide_floor(peel))
        normal = floor + fraction * (500e-9 - floor)  # anywhere from the slide floor up
        lower, upper = law.shear_limits(normal, peel)
        for limit, inward in ((upper, -1.0), (lower, 1.0)):
            span = max(abs(float(limit)), 1e-9)
            assert law.hold_margin(normal, limit + inward * EPS * span, peel) > 0
            assert law.classify(normal, limit - inward * EPS * span, peel) == Contact.SLIDE

    @given(forces, forces, peel_angles)
    def test_outside_below_floor_detaches(self, law, normal, tangential, peel):
        kind = law.classify(normal, tangential, peel)
        if kind != Contact.HOLD:
            assert (kind == Contact.DETACH) == (normal < law.slide_floor(peel))


def _jumps_at_zero_normal(law) -> bool:
    """Whether the tensile and compressive limits differ at F_n = 0 (a documented jump)."""
    lower, upper = law.shear_limits(0.0, 0.9)
    return bool(
        law.hold_margin(-1e-18, float(upper) * (1 - 1e-9), 0.9) < 0
        or law.hold_margin(-1e-18, float(lower) * (1 - 1e-9), 0.9) < 0
    )


class TestLocalFrame:
    def test_flat_surface(self):
        normal, tangential = local_components(2.0, -3.0, 0.0)
        assert (normal, tangential) == (3.0, 2.0)  # pushing down is compressive

    @given(forces, forces, angles)
    def test_rotation_preserves_magnitude(self, fx, fy, angle):
        normal, tangential = local_components(fx, fy, angle)
        assert math.hypot(normal, tangential) == approx(math.hypot(fx, fy), rel=1e-12, abs=1e-30)

    def test_force_along_surface_normal(self):
        angle = 0.3
        outward = (-math.sin(angle), math.cos(angle))
        normal, tangential = local_components(outward[0], outward[1], angle)
        assert normal == approx(-1.0) and tangential == approx(0.0, abs=1e-15)
