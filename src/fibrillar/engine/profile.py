"""The total force inside one step, between the samples, from the located events.

Between two of its events a fibre's force changes smoothly, and over a
fraction of a 10 nm step it is a straight line to second order. The total of
the array is then piecewise linear with a jump at every event, and its
extreme values and its integral over the step follow exactly from the
fibres' forces at the step's ends and just before and after each event
(``docs/model.md``, "Peaks and means"). That is what makes the trace's
``peak_tension_in_step`` and the phase means independent of where the
samples fall (docs/model.md §9.2).

Forces are complex numbers here, ``f_x + 1j f_y``: both components are
accumulated in one pass.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class StepProfile(NamedTuple):
    peak: complex  #: total force (f_x + 1j f_y) where f_y is largest (most tensile) in the step
    integral: complex  #: integral of the total force over path position across the step, N m
    knots: NDArray[np.complex128]  #: the total at every knot (step start, each event's two sides, step end)


#: a fibre's segment between two of its knots shorter than this fraction of the step is taken as part
#: of the jump at its end, not as a slope: a near-vertical slope (a change of force over a few ulps of
#: path) would enter the running sum of slopes and, leaving it, leave its rounding behind in every later
#: interval. Its area, at most its change of force times 1e-9 of the step, is dropped with it.
TINY_SEGMENT = 1e-9


def _slopes(v1: NDArray, v0: NDArray, s1: NDArray, s0: NDArray, tiny: float) -> NDArray:
    width = s1 - s0
    sloped = width >= tiny
    return np.where(sloped, (v1 - v0) / np.where(sloped, width, 1.0), 0.0)


def step_profile(
    sa: float,
    sb: float,
    start: NDArray[np.complex128],
    end: NDArray[np.complex128],
    s: NDArray,
    fibre: NDArray,
    pre: NDArray[np.complex128],
    post: NDArray[np.complex128],
) -> StepProfile:
    """The total force over ``[sa, sb]``.

    ``start`` and ``end`` are every fibre's force at the step's ends; ``s``,
    ``fibre``, ``pre`` and ``post`` describe the transitions inside the step,
    in event order (non-decreasing ``s``): where, which fibre, and its force
    just before and just after.
    """
    total_a, total_b = complex(start.sum()), complex(end.sum())
    width = sb - sa
    if len(s) == 0:
        knots = np.array([total_a, total_b])
        return StepProfile(knots[np.argmax(knots.imag)], 0.5 * (total_a + total_b) * width, knots)

    # each fibre's own knots, in time order: step start, its events, step end
    order = np.argsort(fibre, kind="stable")
    f_o, s_o, pre_o, post_o = fibre[order], s[order], pre[order], post[order]
    first = np.r_[True, f_o[1:] != f_o[:-1]]
    last = np.r_[f_o[1:] != f_o[:-1], True]
    prev_s = np.where(first, sa, np.roll(s_o, 1))
    prev_v = np.where(first, start[f_o], np.roll(post_o, 1))
    next_s = np.where(last, sb, np.roll(s_o, -1))
    next_v = np.where(last, end[f_o], np.roll(pre_o, -1))
    tiny = TINY_SEGMENT * width
    slope_in = _slopes(pre_o, prev_v, s_o, prev_s, tiny)  # the fibre's slope just before this event
    slope_out = _slopes(next_v, post_o, next_s, s_o, tiny)  # and just after
    change = np.empty_like(slope_in)
    change[order] = slope_out - slope_in
    # a tiny segment into an event: its change of force joins that event's jump
    into = np.empty_like(slope_in)
    into[order] = np.where(s_o - prev_s < tiny, pre_o - prev_v, 0.0)

    quiet = np.ones(len(start), dtype=bool)
    quiet[f_o] = False
    slope0 = (end[quiet] - start[quiet]).sum() / width + slope_in[first].sum()

    gaps = np.diff(np.r_[sa, s, sb])  # E + 1 intervals
    slope = slope0 + np.r_[0.0, np.cumsum(change)]  # slope of the total on each interval
    jump = post - pre + into
    rise = slope * gaps
    left = total_a + np.cumsum(rise[:-1]) + np.r_[0.0, np.cumsum(jump[:-1])]  # just before each event
    right = left + jump
    knots = np.concatenate([[total_a], np.column_stack([left, right]).ravel(), [total_b]])
    # each interval runs from the right side of one knot to the left side of the next
    starts = np.r_[total_a, right]
    ends = np.r_[left, total_b]
    integral = complex((0.5 * (starts + ends) * gaps).sum())
    return StepProfile(knots[np.argmax(knots.imag)], integral, knots)
