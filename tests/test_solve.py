"""The vectorised bracketed root finder that locates every event inside a step."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.engine.solve import bracketed_root, expand_bracket


def _cubic(roots):
    # f(x) = (x - r) (1 + (x - r)^2): one real root per problem, steep and curved
    def f(x, sel):
        d = x - roots[sel]
        return d * (1 + d * d)

    return f


@given(st.lists(st.integers(-900, 900).map(lambda k: k / 1000), min_size=1, max_size=20))
def test_finds_every_root_to_tolerance(roots):
    roots = np.array(roots)
    f = _cubic(roots)
    a, b = np.full(roots.size, -1.0), np.full(roots.size, 1.0)
    lo, hi, f_lo, f_hi = bracketed_root(f, a, b, f(a, np.arange(roots.size)), f(b, np.arange(roots.size)), 1e-12)
    # converged: a bracket 1e-12 wide, or the root itself hit exactly
    assert np.all((np.abs(hi - lo) <= 1e-12) | (f_hi == 0))
    # the root lies between the two ends, lo on a's side and hi on b's (or at the root)
    assert np.all((lo - roots) * (hi - roots) <= 0)
    assert np.all(f_lo < 0) and np.all(f_hi >= 0)


def test_reversed_bracket_and_function_tolerance():
    roots = np.array([0.3, -0.2])
    f = _cubic(roots)
    a, b = np.array([1.0, 1.0]), np.array([-1.0, -1.0])  # a > b
    lo, hi, _, f_hi = bracketed_root(f, a, b, f(a, np.arange(2)), f(b, np.arange(2)), xtol=0.0, ftol=1e-9)
    assert np.all(np.abs(f_hi) <= 1e-9)
    assert np.all(lo > roots) and np.all(hi <= roots)


def test_converges_fast_on_nearly_linear_functions():
    """Events are zeros of functions that are nearly linear over a step: a few evaluations each."""
    calls = []
    roots = np.linspace(0.1, 0.9, 50)

    def f(x, sel):
        calls.append(sel.size)
        return (x - roots[sel]) * (1 + 1e-3 * x)

    a, b = np.zeros(50), np.ones(50)
    bracketed_root(f, a, b, f(a, np.arange(50)), f(b, np.arange(50)), 1e-14)
    assert len(calls) - 2 <= 8


def test_refuses_a_bracket_without_a_sign_change():
    f = _cubic(np.array([5.0]))
    with pytest.raises(ValueError, match="other sign"):
        bracketed_root(f, np.array([0.0]), np.array([1.0]), np.array([-5.0]), np.array([-4.0]), 1e-12)


def test_expand_bracket_walks_until_the_sign_changes():
    roots = np.array([3.0, -7.0, 100.0])
    f = _cubic(roots)
    a = np.zeros(3)
    b, fb, found = expand_bracket(f, a, f(a, np.arange(3)), np.array([1.0, -1.0, 1.0]), np.full(3, 0.1), limit=10.0)
    assert found.tolist() == [True, True, False]
    assert b[0] > 3.0 and b[1] < -7.0 and b[2] == 10.0
    assert np.all(np.sign(fb[:2]) != np.sign(f(a, np.arange(3))[:2]))
