"""The scalar Illinois search (engine/compiled/illinois.py) that locates every event inside a step."""

from hypothesis import given
from hypothesis import strategies as st

from fibrillar.engine.compiled import illinois as il


def _cubic(root):
    # f(x) = (x - r) (1 + (x - r)^2): one real root, steep and curved
    def f(x):
        d = x - root
        return d * (1 + d * d)

    return f


def search(f, a, b, xtol, ftol=0.0, either_side=False):
    """The loop the rules write at each call site (the module's docstring); returns (lo, hi, f_lo, f_hi, calls)."""
    st_ = il.start(a, b, f(a), f(b))
    calls = 2
    while not il.done(st_, xtol, ftol):
        x = il.trial(st_)
        st_ = il.update(st_, x, f(x), ftol, either_side)
        calls += 1
    return st_[0], st_[1], st_[2], st_[3], calls


@given(st.integers(-900, 900).map(lambda k: k / 1000))
def test_finds_the_root_to_tolerance(root):
    f = _cubic(root)
    lo, hi, f_lo, f_hi, _ = search(f, -1.0, 1.0, 1e-12)
    # converged: a bracket 1e-12 wide, or the root itself hit exactly
    assert abs(hi - lo) <= 1e-12 or f_hi == 0
    # the root lies between the two ends, lo on a's side and hi on b's (or at the root)
    assert (lo - root) * (hi - root) <= 0
    assert f_lo < 0 and f_hi >= 0


def test_reversed_bracket_and_function_tolerance():
    for root in (0.3, -0.2):
        lo, hi, _, f_hi, _ = search(_cubic(root), 1.0, -1.0, 0.0, ftol=1e-9)  # a > b
        assert abs(f_hi) <= 1e-9
        assert lo > root and hi <= root


def test_converges_fast_on_nearly_linear_functions():
    """Events are zeros of functions that are nearly linear over a step: a few evaluations each."""
    for k in range(1, 10):
        root = k / 10
        *_, calls = search(lambda x, r=root: (x - r) * (1 + 1e-3 * x), 0.0, 1.0, 1e-14)
        assert calls - 2 <= 8


def test_the_search_is_bounded():
    """A function with no root in the bracket, and no tolerance: the search ends within MAXITER trials (the
    bracket collapses onto one end), never loops for ever."""
    for f in (lambda x: 1.0, lambda x: x * x + 1e-300):
        lo, hi, _, _, calls = search(f, 0.0, 1.0, 0.0)
        assert calls - 2 <= il.MAXITER
        assert hi - lo < 1e-12
