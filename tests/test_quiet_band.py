"""The free fibres' slope band (steps.slope_band): inside it, the rest shaft is surely no side-contact candidate.

_quiet skips a free fibre whose surface slope under the rest tip lies in its band without computing the angle;
that is only sound if rules.side_candidate would have said "no candidate" there too, which these check on the
band's edges and inside it, for any rest angle (the runs' own bit-for-bit agreement is docs/performance.md's).
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.engine.compiled import rules, steps

#: a concave surface (side_candidate asks the angle only there)
CONCAVE = np.zeros(len(rules.CONSTANTS))
CONCAVE[rules.CONCAVE] = 1.0


def _no_candidate(theta0: float, slope: float) -> bool:
    """rules.side_candidate's verdict for a rest tip above the surface (gap > 0), as _quiet asks it."""
    return not rules.side_candidate.py_func(CONCAVE, theta0, 1e-9, math.atan(slope))


@given(
    theta0=st.floats(-4.0, 7.0, allow_nan=False),
    where=st.floats(0.0, 1.0),
)
def test_a_slope_inside_the_band_is_never_a_candidate(theta0, where):
    low, high = (float(v) for v in steps.slope_band(np.array([theta0]))[0])
    if not low < high:  # an empty band: _quiet asks side_candidate itself
        return
    # a slope inside the band, from its low end to its high end (an open end: a large finite slope)
    lo = max(low, -1e12)
    hi = min(high, 1e12)
    slope = lo + where * (hi - lo)
    for m in (slope, math.nextafter(lo, math.inf), math.nextafter(hi, -math.inf)):
        if low < m < high:
            assert _no_candidate(theta0, float(m)), (theta0, m, low, high)


def test_the_band_covers_the_slopes_of_a_leaning_fibre():
    """For the paper's 51 degrees the band is every slope below tan(51 deg), less the margin (the angle
    theta0 - atan m cannot reach pi from below pi / 2): every slope a 2 cm sphere shows under the array
    (|m| < 0.03) is inside it; for 129 degrees, every slope above tan(129 - 180 deg)."""
    low, high = steps.slope_band(np.array([math.radians(51.0)]))[0]
    assert math.isclose(high, math.tan(math.radians(51.0)), rel_tol=1e-5)
    assert low == -math.inf
    low, high = steps.slope_band(np.array([math.radians(129.0)]))[0]
    assert math.isclose(low, math.tan(math.radians(129.0 - 180.0)), rel_tol=1e-5)
    assert high == math.inf


def test_a_rest_angle_outside_the_open_half_turn_has_an_empty_band():
    for theta0 in (0.0, math.pi, -0.5, 3.5, float("nan")):
        low, high = steps.slope_band(np.array([theta0]))[0]
        assert not low < high
