"""The total force between samples, from the located events (peaks and means of the trace, docs/model.md 9.9)."""

from typing import NamedTuple

import numpy as np
from hypothesis import example, given
from hypothesis import strategies as st

from fibrillar.engine.compiled import record
from strategies.approx import approx


class Profile(NamedTuple):
    peak: complex
    integral: complex
    shear: float


def step_profile(sa, sb, start, end, s, fibre, pre, post, drag_sign=-1.0):
    """The step profile the engine computes (engine/compiled/record.py), transitions given in event order."""
    order = np.argsort(fibre, kind="mergesort")
    return Profile(*record.step_profile(sa, sb, start, end, s, fibre, pre, post, drag_sign, order))


def _brute(sa, sb, start, end, s, fibre, pre, post, points=20001):
    """Each fibre's force piecewise linear between its own knots, summed on a fine grid."""
    grid = np.linspace(sa, sb, points)
    total = np.zeros(points, dtype=complex)
    for j in range(len(start)):
        mine = np.flatnonzero(fibre == j)
        knots = [(sa, start[j])]
        for k in mine:
            knots += [(s[k], pre[k]), (s[k], post[k])]
        knots.append((sb, end[j]))
        # segments run from one knot's right side to the next knot's left side
        vals = np.zeros(points, dtype=complex)
        for (x0, v0), (x1, v1) in zip(knots[0::2], knots[1::2], strict=True):
            inside = (grid >= x0) & (grid <= x1)
            w = (grid[inside] - x0) / (x1 - x0) if x1 > x0 else 0.0
            vals[inside] = v0 + w * (v1 - v0)
        total += vals
    integral = complex(np.trapezoid(total.real, grid) + 1j * np.trapezoid(total.imag, grid))
    return total, integral


# forces on a 1e-4 grid: no subnormals (every test runs with numpy underflow raised)
part = st.integers(-(10**6), 10**6).map(lambda k: k * 1e-4)
forces = st.builds(complex, part, part)


@given(
    st.integers(1, 4).flatmap(
        lambda n: st.tuples(
            st.lists(forces, min_size=n, max_size=n),
            st.lists(forces, min_size=n, max_size=n),
            st.lists(st.tuples(st.integers(0, n - 1), st.floats(0.01, 0.99), forces, forces), max_size=6),
        )
    )
)
@example(  # found by hypothesis in CI: a fibre's force changing by 1e-4 N over 2e-18 of the step
    ([0.0001 + 0j], [0j], [(0, 0.5, 0j, 0j), (0, 0.010000000000000002, 0.0001 + 0j, 0j), (0, 0.01, 0j, 0j)])
)
def test_integral_and_peak_match_a_fine_sum(data):
    start, end, events = data
    start, end = np.array(start, dtype=complex), np.array(end, dtype=complex)
    events = sorted(events, key=lambda e: e[1])
    fibre = np.array([e[0] for e in events], dtype=np.int64)
    s = np.array([e[1] for e in events])
    pre = np.array([e[2] for e in events], dtype=complex)
    post = np.array([e[3] for e in events], dtype=complex)
    # as in a run: a fibre's events at one position chain (a peel and its re-engagement)
    for k in range(1, len(events)):
        same = np.flatnonzero((fibre[:k] == fibre[k]) & (s[:k] == s[k]))
        if same.size:
            pre[k] = post[same[-1]]
    profile = step_profile(0.0, 1.0, start, end, s, fibre, pre, post)
    total, integral = _brute(0.0, 1.0, start, end, s, fibre, pre, post)
    # the fine sum smears each jump over one grid cell (1/20000 of the step)
    smear = (np.abs(post - pre).sum() + np.abs(start).sum() + np.abs(end).sum()) / 20000
    assert profile.integral == approx(integral, abs=2 * smear + 1e-12)
    # the peak is at a knot, so it is at least as tensile as anything on the grid
    assert profile.peak.imag >= total.imag.max() - 1e-9


def test_a_single_pull_off_peak_between_samples_is_kept():
    """One fibre loads linearly to 21 nN of tension and lets go mid-step: the peak is 21 nN, not the samples'."""
    f_jkr = 21.2e-9
    start = np.array([1j * 0.8 * f_jkr])
    end = np.array([0j])
    profile = step_profile(
        0.0, 1e-8, start, end, np.array([0.4e-8]), np.array([0]), np.array([1j * f_jkr]), np.array([0j])
    )
    assert profile.peak.imag == approx(f_jkr, rel=1e-12)
    # mean over the step: (0.8 + 1)/2 * F over 40 % of it, 0 after
    assert profile.integral.imag == approx(0.9 * f_jkr * 0.4e-8, rel=1e-12)


def test_quiet_step_is_the_trapezoid():
    start, end = np.array([1 + 2j, 3 - 1j]), np.array([2 + 0j, 0 + 0j])
    profile = step_profile(
        0.0,
        2.0,
        start,
        end,
        np.empty(0),
        np.empty(0, dtype=np.int64),
        np.empty(0, dtype=complex),
        np.empty(0, dtype=complex),
    )
    assert profile.integral == approx((4 + 1j + 2) / 2 * 2.0)
    assert profile.peak == approx(4 + 1j)


@given(st.lists(st.sampled_from([0.0, 1.0, 1.5, 2.0, -3.0, 1e-9]), max_size=300))
def test_the_compiled_stable_order_is_numpys_mergesort(keys):
    """The compiled engine orders a step's events (and its knots by fibre) with its own stable merge sort."""
    from fibrillar.engine.compiled.record import stable_order as _stable_order

    a = np.array(keys, dtype=float)
    assert np.array_equal(_stable_order(a), np.argsort(a, kind="mergesort"))


@given(
    st.lists(st.sampled_from([0.0, 0.25, 0.5, 1.0]) | st.floats(0.0, 1.0), max_size=300),
    st.sampled_from([(0.0, 1.0), (0.25, 0.75), (0.0, 0.0)]),
)
def test_the_compiled_order_by_position_is_numpys_mergesort(keys, span):
    """The step's events by position (buckets, then insertion; a merge sort where a bucket is crowded or a
    position lies outside the step), ties in the order they were found."""
    from fibrillar.engine.compiled.record import order_by_position as _order_by_position

    a = np.array(keys, dtype=float)
    assert np.array_equal(_order_by_position(a, *span), np.argsort(a, kind="mergesort"))


@given(st.lists(st.tuples(st.integers(0, 5), st.floats(0.0, 1.0), st.booleans()), max_size=60), st.booleans())
def test_the_compiled_order_by_fibre_is_numpys_mergesort(found, shuffle):
    """The transitions by fibre, from the order they were found in (fibre by fibre, or not)."""
    from fibrillar.engine.compiled.record import by_fibre as _by_fibre
    from fibrillar.engine.compiled.record import order_by_position as _order_by_position

    if not shuffle:
        found = sorted(found, key=lambda e: (e[0], e[1]))  # as the engine finds them
    s = np.array([e[1] for e in found], dtype=float)
    by_position = _order_by_position(s, 0.0, 1.0)
    rank = np.full(len(found), -1, dtype=np.int64)
    fibre = []
    for e in by_position:
        if found[e][2]:  # a transition (else a marker: buckling, step limit)
            rank[e] = len(fibre)
            fibre.append(found[e][0])
    fibre = np.array(fibre, dtype=np.int64)
    assert np.array_equal(_by_fibre(rank, fibre), np.argsort(fibre, kind="mergesort"))


def test_a_near_vertical_segment_leaves_no_rounding_behind():
    """A fibre whose force changes by 1e-4 N between two events 2e-18 of the step apart (the example
    hypothesis found): the change joins the later event's jump, so the total after it, and the
    integral, keep their digits."""
    start, end = np.array([1e-4 + 0j]), np.array([0j])
    s = np.array([0.01, 0.010000000000000002, 0.5])
    fibre = np.array([0, 0, 0])
    pre = np.array([0j, 1e-4 + 0j, 0j])
    post = np.array([0j, 0j, 0j])
    profile = step_profile(0.0, 1.0, start, end, s, fibre, pre, post)
    # 1e-4 falling to 0 over [0, 0.01], then 0 (the sliver at 1e-4 has no area)
    assert profile.integral == approx(0.5e-4 * 0.01 + 0j, rel=1e-12, abs=1e-20)
    assert profile.peak == approx(1e-4 + 0j, rel=1e-12)
    assert profile.shear == approx(1e-4, rel=1e-12)  # the largest resisting shear, -drag_sign f_x


def _left_limit(x, sa, sb, start, end, s, fibre, pre, post):
    """The total force just before x (no event at x but the one being looked at): each fibre's force straight
    from one of its knots' right side to the next's left side."""
    total = 0j
    for j in range(len(start)):
        mine = [k for k in np.flatnonzero(fibre == j)]
        knots = [(sa, start[j])] + [p for k in mine for p in ((s[k], pre[k]), (s[k], post[k]))] + [(sb, end[j])]
        for (x0, v0), (x1, v1) in zip(knots[0::2], knots[1::2], strict=True):
            if x0 < x <= x1:
                total += v0 + (x - x0) / (x1 - x0) * (v1 - v0)
                break
    return total


@given(
    st.integers(1, 4).flatmap(
        lambda n: st.tuples(
            st.lists(forces, min_size=n, max_size=n),
            st.lists(forces, min_size=n, max_size=n),
            st.lists(st.tuples(st.integers(0, n - 1), forces, forces), max_size=6),
            st.lists(st.integers(1, 99), min_size=6, max_size=6, unique=True),
        )
    )
)
def test_the_knots_are_the_profile_just_before_and_after_each_event(data):
    """record.profile_knots (what step_profile walks, and what a force-controlled step reads through
    Simulator.trial_knots to find a sawtooth's tops, docs/model.md 9.16): the total just before each event is
    each fibre's force straight between its knots, summed; just after, that plus the event's jump; and
    chord_knots, given the same events as the engine keeps them (rows in position order), gives the same."""
    start, end, events, where = data
    start, end = np.array(start, dtype=complex), np.array(end, dtype=complex)
    s = np.array(sorted(where)[: len(events)]) / 100.0  # distinct positions inside the step
    fibre = np.array([e[0] for e in events], dtype=np.int64)
    pre = np.array([e[1] for e in events], dtype=complex)
    post = np.array([e[2] for e in events], dtype=complex)
    n = len(events)
    left, right = np.empty(n + 1, dtype=complex), np.empty(n, dtype=complex)
    record.profile_knots(0.0, 1.0, start, end, s, fibre, pre, post, np.argsort(fibre, kind="mergesort"), left, right)
    for j in range(n):
        expected = _left_limit(s[j], 0.0, 1.0, start, end, s, fibre, pre, post)
        assert left[j] == approx(expected, abs=1e-9)
        assert right[j] == approx(left[j] + post[j] - pre[j], abs=1e-9)
    assert left[n] == approx(end.sum(), abs=1e-12)  # numba sums in order, numpy pairwise
    from fibrillar.engine.compiled import rules as r

    kept = np.zeros((n, len(r.EVENT_COLUMNS)))
    kept[:, r.E_S], kept[:, r.E_FIBRE] = s, fibre
    kept[:, r.E_FX], kept[:, r.E_FY], kept[:, r.E_PX], kept[:, r.E_PY] = pre.real, pre.imag, post.real, post.imag
    kept[:, r.E_CAUSE] = r.BUCKLING_ONSET - 1  # a transition (buckling's causes move no force)
    at, chord_left, chord_right = record.chord_knots(kept, 0.0, 1.0, start, end)
    assert np.array_equal(at, s) and np.array_equal(chord_left, left) and np.array_equal(chord_right, right)
