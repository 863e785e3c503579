"""The one-dimensional searches force control is built on (fibrillar.physics.equilibrium, docs/model.md 9.16)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.physics.equilibrium import golden_max, illinois


def counted(g):
    calls = []

    def wrapped(t):
        calls.append(t)
        return g(t)

    return wrapped, calls


@given(st.floats(0.5, 3.0), st.floats(0.02, 0.98))
def test_illinois_converges_superlinearly_on_a_smooth_residual(curvature, where):
    """A smooth, curved residual (its slope varying 20-fold over the bracket) with its root anywhere in it is
    solved to 1e-12 in at most 16 trials, where bisection takes 40: a point near an end is how regula falsi
    converges, and is not refused (a 1 % margin that bisected instead took 9-10 trials per step of a JKR pull,
    docs/performance.md)."""

    def g(t):
        return math.exp(curvature * t) - math.exp(curvature * where)

    wrapped, calls = counted(g)
    root = illinois(wrapped, 0.0, g(0.0), 1.0, g(1.0), 1e-12, 1e-15)
    assert not root.jump and abs(root.r) <= 1e-12 and root.t == pytest.approx(where, abs=1e-11)
    assert root.trials == len(calls) <= 16  # 13 at most on a 60 x 97 grid of the two; the old margin took 41


@given(st.floats(0.01, 0.99))
def test_illinois_closes_on_a_jump_across_zero_and_says_so(at):
    """A residual that jumps across zero (an event inside the chord) has no root: the bracket closes on the jump
    to t_tol, the answer is its upper end (the nearest position that reaches the target), flagged a jump."""

    def g(t):
        return -1.0 + 0.1 * t if t < at else 0.5 + 0.1 * t

    root = illinois(g, 0.0, g(0.0), 1.0, g(1.0), 1e-9, 1e-10)
    assert root.jump and at <= root.t <= at + 1e-10 and root.r >= 0.5
    assert root.trials <= 80  # bisection's 34, with Illinois steps between


def test_golden_max_finds_an_interior_maximum_and_keeps_a_better_known_one():
    f, calls = counted(lambda t: -((t - 0.3) ** 2))
    peak = golden_max(f, 0.0, 1.0, 1e-9, (0.0, f(0.0)))
    assert peak.t == pytest.approx(0.3, abs=1e-8) and peak.trials == len(calls) - 1
    kept = golden_max(lambda t: math.sin(t), 0.0, 1.0, 1e-6, (5.0, 2.0))
    assert kept.t == 5.0 and kept.value == 2.0
