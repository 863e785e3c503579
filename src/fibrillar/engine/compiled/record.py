"""A step of the compiled engine recorded: its events ordered, the total force profiled, counted and kept.

:func:`finish_step` is what :func:`fibrillar.engine.compiled.steps.run_steps` does at each step's end: it
orders the step's events by path position (then by the order they were found in), computes the
total force's peak and integral over the step from them (:func:`step_profile`, ``docs/model.md`` 9.9),
counts the events by kind and keeps them. None of it
calls a scene's kernels, so this module is compiled once (and cached beside it) for every bound
engine, not once per combination of kernels (:mod:`fibrillar.engine.compiled.build`).
"""

from __future__ import annotations

import numba
import numpy as np

from fibrillar.engine.compiled import rules as r  # the constants only (the columns and codes of every bound copy)

_jit = numba.njit(cache=True, error_model="numpy")

# columns of a step's outputs (out[k]): the total force at the step's end, the peak (the total
# where it is most tensile) and the integral over the step, each as (x, y); the largest resisting
# shear among the knots; the step's event count
(
    O_TOTAL_X,
    O_TOTAL_Y,
    O_PEAK_X,
    O_PEAK_Y,
    O_INT_X,
    O_INT_Y,
    O_MAX_SHEAR,
    O_EVENTS,
) = range(8)
OUT_COLUMNS = 8


@_jit
def grow(a, rows):
    """``a`` with room for at least ``rows`` rows (doubling), the filled rows kept."""
    if a.shape[0] >= rows:
        return a
    b = np.empty((max(rows, 2 * a.shape[0]), a.shape[1]), dtype=a.dtype)
    for j in range(a.shape[0]):  # a loop: a slice assignment compiles numpy's broadcasting and its errors
        for c in range(a.shape[1]):
            b[j, c] = a[j, c]
    return b


@_jit
def stable_order(keys):
    """The indices that sort ``keys`` (no NaN), equal keys in their order: ``np.argsort(keys, kind="mergesort")``.

    A bottom-up merge sort; numba's own mergesort takes seconds to compile."""
    n = keys.size
    a = np.empty(n, dtype=np.int64)
    b = np.empty(n, dtype=np.int64)
    for j in range(n):
        a[j] = j
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            p, q = lo, mid
            for k in range(lo, hi):
                if p < mid and (q >= hi or keys[a[p]] <= keys[a[q]]):  # a tie takes the left one: stable
                    b[k] = a[p]
                    p += 1
                else:
                    b[k] = a[q]
                    q += 1
        a, b = b, a
        width *= 2
    return a


#: the most events in one bucket that _order_by_position sorts by insertion (more: a merge sort)
BUCKET_ROOM = 32


@_jit
def order_by_position(keys, sa, sb):
    """``stable_order(keys)`` for path positions in [sa, sb], in linear time: the events are put in
    ``keys.size`` buckets of equal width in order (a bucket's index never falls as the position grows),
    then each bucket is sorted by insertion, equal keys kept in their order. A crowded bucket (more than
    BUCKET_ROOM events, or a position outside [sa, sb]) falls back to the merge sort."""
    n = keys.size
    width = sb - sa
    if n < 2 or not width > 0:
        return stable_order(keys)
    bucket = np.empty(n, dtype=np.int64)
    start = np.zeros(n + 1, dtype=np.int64)
    for j in range(n):
        q = (keys[j] - sa) / width
        if not (q >= 0.0 and q <= 1.0):
            return stable_order(keys)
        b = min(int(q * n), n - 1)
        bucket[j] = b
        start[b + 1] += 1
    for b in range(n):
        if start[b + 1] > BUCKET_ROOM:
            return stable_order(keys)
        start[b + 1] += start[b]
    out = np.empty(n, dtype=np.int64)
    fill = np.empty(n, dtype=np.int64)
    for b in range(n):
        fill[b] = start[b]
    for j in range(n):  # in order: each bucket keeps its events' order
        out[fill[bucket[j]]] = j
        fill[bucket[j]] += 1
    for b in range(n):
        for p in range(start[b] + 1, start[b + 1]):
            v = out[p]
            q = p
            while q > start[b] and keys[out[q - 1]] > keys[v]:  # strictly: equal keys keep their order
                out[q] = out[q - 1]
                q -= 1
            out[q] = v
    return out


@_jit
def by_fibre(rank, fibre):
    """The transitions by fibre, each fibre's by position: ``np.argsort(fibre, kind="mergesort")`` for
    ``fibre`` in position order. ``rank`` gives each event, in the order it was found, its place by
    position (-1: not a transition). The events are found fibre by fibre, each fibre's in step order,
    so that order is the answer; where it is not (checked), the merge sort is."""
    order = np.empty(fibre.size, dtype=np.int64)
    m = 0
    for e in range(rank.size):
        p = rank[e]
        if p < 0:
            continue
        if m > 0:
            q = order[m - 1]
            if fibre[p] < fibre[q] or (fibre[p] == fibre[q] and p < q):
                keys = np.empty(fibre.size)  # found out of order: sort
                for j in range(fibre.size):
                    keys[j] = fibre[j]
                return stable_order(keys)
        order[m] = p
        m += 1
    return order


#: a segment shorter than this fraction of the step joins the
#: jump at its end
TINY_SEGMENT = 1e-9


@_jit
def _slope(v1, v0, s1, s0, tiny):
    width = s1 - s0
    return (v1 - v0) / width if width >= tiny else 0.0 * v1


@_jit
def profile_knots(sa, sb, start, end, s, fibre, pre, post, order, left, right):
    """The total force over [sa, sb] at its knots: ``left[j]`` just before transition j and ``right[j]`` just
    after it (j < n), ``left[n]`` at sb (complex, f_x + 1j f_y).

    ``start`` and ``end`` are every fibre's force at the step's ends; ``s``, ``fibre``, ``pre`` and ``post``
    the transitions inside it in event order: where, which fibre, its force just before and just after;
    ``order`` the transitions by fibre, each fibre's in event order (``np.argsort(fibre, kind="mergesort")``).
    Between its events a fibre's force is a straight line, so the total is piecewise linear with a jump at
    each event (docs/model.md, "Peaks and means")."""
    total_a = start.sum()
    width = sb - sa
    n_ev = s.size
    change = np.empty(n_ev, dtype=np.complex128)
    into = np.empty(n_ev, dtype=np.complex128)  # a tiny segment's change of force, joining the jump it ends at
    tiny = TINY_SEGMENT * width
    quiet = np.ones(start.size, dtype=np.bool_)
    slope0 = 0.0 + 0.0j
    for j in range(n_ev):
        e = order[j]
        f = fibre[e]
        quiet[f] = False
        first = j == 0 or fibre[order[j - 1]] != f
        last = j == n_ev - 1 or fibre[order[j + 1]] != f
        prev_s = sa if first else s[order[j - 1]]
        prev_v = start[f] if first else post[order[j - 1]]
        next_s = sb if last else s[order[j + 1]]
        next_v = end[f] if last else pre[order[j + 1]]
        slope_in = _slope(pre[e], prev_v, s[e], prev_s, tiny)  # the fibre's slope just before this event
        slope_out = _slope(next_v, post[e], next_s, s[e], tiny)  # and just after
        change[e] = slope_out - slope_in
        into[e] = pre[e] - prev_v if s[e] - prev_s < tiny else 0.0 * prev_v
        if first:
            slope0 += slope_in
    quiet_sum = 0.0 + 0.0j
    for f in range(start.size):
        if quiet[f]:
            quiet_sum += end[f] - start[f]
    slope = quiet_sum / width + slope0
    # walk the intervals: from the right side of one knot to the left side of the next
    rise_sum = 0.0 + 0.0j
    jump_sum = 0.0 + 0.0j
    prev = sa
    for j in range(n_ev):
        rise_sum += slope * (s[j] - prev)
        left[j] = total_a + rise_sum + jump_sum
        jump = post[j] - pre[j] + into[j]
        jump_sum += jump
        right[j] = left[j] + jump
        slope += change[j]
        prev = s[j]
    left[n_ev] = end.sum()


@_jit
def step_profile(sa, sb, start, end, s, fibre, pre, post, drag_sign, order):
    """(peak, integral, largest resisting shear among the knots) of the total force over [sa, sb], from its
    knots (:func:`profile_knots`, whose arguments these are): the peak is where it is most tensile."""
    total_a = start.sum()
    total_b = end.sum()
    width = sb - sa
    n_ev = s.size
    if n_ev == 0:
        peak = total_a if total_a.imag >= total_b.imag else total_b
        shear = max(-drag_sign * total_a.real, -drag_sign * total_b.real)
        return peak, 0.5 * (total_a + total_b) * width, shear
    left = np.empty(n_ev + 1, dtype=np.complex128)
    right = np.empty(n_ev, dtype=np.complex128)
    profile_knots(sa, sb, start, end, s, fibre, pre, post, order, left, right)
    peak = total_a
    shear = -drag_sign * total_a.real
    integral = 0.0 + 0.0j
    after = total_a
    prev = sa
    for j in range(n_ev + 1):
        nxt = s[j] if j < n_ev else sb
        integral += 0.5 * (after + left[j]) * (nxt - prev)
        if left[j].imag > peak.imag:
            peak = left[j]
        shear = max(shear, -drag_sign * left[j].real)
        if j < n_ev:
            after = right[j]
            if after.imag > peak.imag:
                peak = after
            shear = max(shear, -drag_sign * after.real)
        prev = nxt
    return peak, integral, shear


@_jit
def chord_knots(kept, sa, sb, start, end):
    """A step's total force at its knots (:func:`profile_knots`) from its kept events (in position order, as
    :func:`finish_step` keeps them) and every fibre's force at its ends: (s, left, right), left[n] at sb. For
    a controller that looks for the force's largest values inside a trial (docs/model.md 9.16)."""
    m = 0
    for j in range(kept.shape[0]):
        if kept[j, r.E_CAUSE] < r.BUCKLING_ONSET:
            m += 1
    s = np.empty(m)
    fib = np.empty(m, dtype=np.int64)
    keys = np.empty(m)
    pre = np.empty(m, dtype=np.complex128)
    post = np.empty(m, dtype=np.complex128)
    m = 0
    for j in range(kept.shape[0]):
        if kept[j, r.E_CAUSE] < r.BUCKLING_ONSET:
            s[m] = kept[j, r.E_S]
            fib[m] = int(kept[j, r.E_FIBRE])
            keys[m] = kept[j, r.E_FIBRE]
            pre[m] = kept[j, r.E_FX] + 1j * kept[j, r.E_FY]
            post[m] = kept[j, r.E_PX] + 1j * kept[j, r.E_PY]
            m += 1
    left = np.empty(m + 1, dtype=np.complex128)
    right = np.empty(m, dtype=np.complex128)
    if m == 0:
        left[0] = end.sum()
    else:
        profile_knots(sa, sb, start, end, s, fib, pre, post, stable_order(keys), left, right)
    return s, left, right


@_jit
def finish_step(k, ev, cnt, sa, sb, f_start, f_end, drag_sign, counts, keep, kept, n_kept, out, modes, mode_of,
                located):  # fmt: skip
    """Order the step's events, profile the step, count and keep them; returns (kept, n_kept). ``mode_of``: each
    fibre's mode at the step's end (a vector, as the state's mode column holds them). ``located``:
    the events were located inside the step and enter its profile (the paper's scheme: they do not, its
    forces are summed at the step's end only, docs/model.md 9.13)."""
    n = cnt[r.N_EV]
    where = np.empty(n)
    for j in range(n):
        where[j] = ev[j, r.E_S]
    ids = order_by_position(where, sa, sb)  # by position, then the order they were found in
    moves = 0
    for j in range(n):
        if located and ev[ids[j], r.E_CAUSE] < r.BUCKLING_ONSET:
            moves += 1
    s = np.empty(moves)
    fib = np.empty(moves, dtype=np.int64)
    pre = np.empty(moves, dtype=np.complex128)
    post = np.empty(moves, dtype=np.complex128)
    rank = np.empty(n, dtype=np.int64)  # an event's place among the transitions by position (-1: none)
    for j in range(n):
        rank[j] = -1
    m = 0
    for j in range(n):
        e = ids[j]  # rows indexed in place: a row view would be reference counted per event
        ev[e, r.E_STEP] = k
        counts[int(ev[e, r.E_BEFORE]), int(ev[e, r.E_AFTER]), int(ev[e, r.E_CAUSE])] += 1
        if located and ev[e, r.E_CAUSE] < r.BUCKLING_ONSET:
            s[m] = ev[e, r.E_S]
            fib[m] = int(ev[e, r.E_FIBRE])
            pre[m] = ev[e, r.E_FX] + 1j * ev[e, r.E_FY]
            post[m] = ev[e, r.E_PX] + 1j * ev[e, r.E_PY]
            rank[e] = m
            m += 1
    if k == 0:  # the start: no step, no profile
        total = f_end.sum()
        peak, integral, shear = total, 0.0 + 0.0j, -drag_sign * total.real
    else:
        order = by_fibre(rank, fib)
        peak, integral, shear = step_profile(sa, sb, f_start, f_end, s, fib, pre, post, drag_sign, order)
    total = f_end.sum()
    out[k, O_TOTAL_X], out[k, O_TOTAL_Y] = total.real, total.imag
    out[k, O_PEAK_X], out[k, O_PEAK_Y] = peak.real, peak.imag
    out[k, O_INT_X], out[k, O_INT_Y] = integral.real, integral.imag
    out[k, O_MAX_SHEAR] = shear
    out[k, O_EVENTS] = n
    for i in range(mode_of.shape[0]):
        modes[k, int(mode_of[i])] += 1
    if keep:
        kept = grow(kept, n_kept + n)
        for j in range(n):
            for c in range(ev.shape[1]):
                kept[n_kept + j, c] = ev[ids[j], c]
        n_kept += n
    cnt[r.N_EV] = 0
    return kept, n_kept
