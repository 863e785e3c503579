"""The compiled engine's step loop: every fibre through a run of steps, then each step's profile.

:func:`run_steps` is the compiled counterpart of ``Simulator.run``'s loop
body: for each step it advances every fibre (:func:`fibrillar.engine.compiled.rules.advance`),
orders the step's events by path position (then by the order they were found
in), computes the total force's peak and integral over the step from them
(:func:`step_profile`, the same algebra as :func:`fibrillar.engine.profile.step_profile`),
and counts the events by kind. It returns to Python after a chunk of steps,
or at once if a force is not finite, so that the driver can hand each step's
events to the observers and report progress.
"""

from __future__ import annotations

import numba
import numpy as np

from fibrillar.engine.compiled import rules as r  # BIND

_jit = numba.njit(cache=True, error_model="numpy")
#: the per-fibre loops allocate nothing, so they run without numba's reference counting of the arrays
#: (an atomic increment and decrement of every array argument at every call, else)
_plain = numba.njit(cache=True, error_model="numpy", _nrt=False)
_plain_inline = numba.njit(cache=True, error_model="numpy", _nrt=False, forceinline=True)  # as rules._inline

#: rows of room kept free in the step's event buffer before a fibre is advanced: the events one
#: fibre can raise in one step (a few per round, EVENT_BUDGET rounds) fit in it
ROOM_PER_FIBRE = 8 * 512 + 64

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
def _grow(a, rows):
    """``a`` with room for at least ``rows`` rows (doubling), the filled rows kept."""
    if a.shape[0] >= rows:
        return a
    b = np.empty((max(rows, 2 * a.shape[0]), a.shape[1]), dtype=a.dtype)
    for j in range(a.shape[0]):  # a loop: a slice assignment compiles numpy's broadcasting and its errors
        for c in range(a.shape[1]):
            b[j, c] = a[j, c]
    return b


@_jit
def _stable_order(keys):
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
def _order_by_position(keys, sa, sb):
    """``_stable_order(keys)`` for path positions in [sa, sb], in linear time: the events are put in
    ``keys.size`` buckets of equal width in order (a bucket's index never falls as the position grows),
    then each bucket is sorted by insertion, equal keys kept in their order. A crowded bucket (more than
    BUCKET_ROOM events, or a position outside [sa, sb]) falls back to the merge sort."""
    n = keys.size
    width = sb - sa
    if n < 2 or not width > 0:
        return _stable_order(keys)
    bucket = np.empty(n, dtype=np.int64)
    start = np.zeros(n + 1, dtype=np.int64)
    for j in range(n):
        q = (keys[j] - sa) / width
        if not (q >= 0.0 and q <= 1.0):
            return _stable_order(keys)
        b = min(int(q * n), n - 1)
        bucket[j] = b
        start[b + 1] += 1
    for b in range(n):
        if start[b + 1] > BUCKET_ROOM:
            return _stable_order(keys)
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
def _by_fibre(rank, fibre):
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
                return _stable_order(keys)
        order[m] = p
        m += 1
    return order


@_jit
def _slope(v1, v0, s1, s0):
    width = s1 - s0
    return (v1 - v0) / width if width > 0 else 0.0 * v1


@_jit
def step_profile(sa, sb, start, end, s, fibre, pre, post, drag_sign, order):
    """(peak, integral, largest resisting shear among the knots) of the total force over [sa, sb].

    ``start`` and ``end`` are every fibre's force (complex, f_x + 1j f_y) at the step's ends;
    ``s``, ``fibre``, ``pre`` and ``post`` the transitions inside it in event order: where, which
    fibre, its force just before and just after; ``order`` the transitions by fibre, each fibre's in
    event order (``np.argsort(fibre, kind="mergesort")``). Between its events a fibre's force is a
    straight line, so the total is piecewise linear with a jump at each event (docs/model.md, "Peaks
    and means").
    """
    total_a = start.sum()
    total_b = end.sum()
    width = sb - sa
    n_ev = s.size
    if n_ev == 0:
        peak = total_a if total_a.imag >= total_b.imag else total_b
        shear = max(-drag_sign * total_a.real, -drag_sign * total_b.real)
        return peak, 0.5 * (total_a + total_b) * width, shear
    change = np.empty(n_ev, dtype=np.complex128)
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
        slope_in = _slope(pre[e], prev_v, s[e], prev_s)  # the fibre's slope just before this event
        slope_out = _slope(next_v, post[e], next_s, s[e])  # and just after
        change[e] = slope_out - slope_in
        if first:
            slope0 += slope_in
    quiet_sum = 0.0 + 0.0j
    for f in range(start.size):
        if quiet[f]:
            quiet_sum += end[f] - start[f]
    slope = quiet_sum / width + slope0
    # walk the intervals: from the right side of one knot to the left side of the next
    peak = total_a
    shear = -drag_sign * total_a.real
    integral = 0.0 + 0.0j
    rise_sum = 0.0 + 0.0j
    jump_sum = 0.0 + 0.0j
    right = total_a
    prev = sa
    for j in range(n_ev + 1):
        nxt = s[j] if j < n_ev else sb
        gap = nxt - prev
        rise = slope * gap
        if j < n_ev:
            rise_sum += rise
            left = total_a + rise_sum + jump_sum  # just before event j
        else:
            left = total_b
        integral += 0.5 * (right + left) * gap
        if left.imag > peak.imag:
            peak = left
        shear = max(shear, -drag_sign * left.real)
        if j < n_ev:
            jump = post[j] - pre[j]
            jump_sum += jump
            right = left + jump
            if right.imag > peak.imag:
                peak = right
            shear = max(shear, -drag_sign * right.real)
            slope += change[j]
        prev = nxt
    return peak, integral, shear


@_plain_inline
def _quiet(FP, SP, S, C, seg, frac, i, sb):
    """True for a free fibre to which nothing can happen in this step, so that it need not be advanced:
    passive, or with its rest tip above the surface at the step's end and its rest shaft sure to clear
    it (side contact off; on a concave surface, no side-contact candidate; or clear by the surface's
    bounds, rules.surely_clear). Exactly what ``free`` would find (it would return at once, with no
    event and no change of state); every other fibre is advanced."""
    if S[i, r.MODE] != r.NONE:
        return False
    if S[i, r.PASSIVE] != 0.0:
        return True
    if S[i, r.EMBED] != 0.0:
        return False
    x0 = S[i, r.REST_X]
    gap_end = S[i, r.REST_Y] - r.height(SP, seg, x0, sb)
    if not gap_end > 0:
        return False
    if C[r.SIDE_ON] == 0.0:
        return True
    if C[r.CONCAVE] != 0.0 and not r.side_candidate(C, FP[i, r.REST_ANGLE], gap_end, r.world_angle(SP, seg, x0, sb)):
        return True
    return r.surely_clear(FP, SP, C, seg, frac, i, FP[i, r.REST_ANGLE], FP[i, r.REST_LENGTH], sb, r.SHAFT_ONLY)


@_plain
def advance_fibres(FP, LP, SP, S, C, seg, frac, ev, cnt, sa, sb, i0):
    """Fibres i0, i0 + 1, ... through the step [sa, sb] while the event buffer has room for one more
    fibre's events; returns the first fibre not advanced (all: S.shape[0])."""
    for i in range(i0, S.shape[0]):
        if _quiet(FP, SP, S, C, seg, frac, i, sb):
            continue
        if ev.shape[0] - cnt[r.N_EV] < ROOM_PER_FIBRE:
            return i
        r.advance(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sa, sb)
    return S.shape[0]


@_plain
def forces(FP, SP, S, C, seg, s, out):
    """Every fibre's force at s into ``out`` (complex)."""
    for i in range(S.shape[0]):
        fx, fy = r.force(FP, SP, S, C, seg, i, s)
        out[i] = fx + 1j * fy


@_plain
def array_view(FP, SP, S, C, seg, s, out):
    """Each fibre's (mode, tip x, tip y, shaft angle, f_x, f_y) at s into ``out`` (fibrillar.engine.view)."""
    for i in range(S.shape[0]):
        mode = S[i, r.MODE]
        if mode == r.STABLE or mode == r.SLIDING:
            x, y, fx, fy, _, _, _, theta, _ = r.tip_at(FP, SP, S, C, seg, i, S[i, r.U], s)
        elif mode == r.SIDE:
            theta = S[i, r.THETA]
            x = FP[i, r.ROOT_X] - FP[i, r.REST_LENGTH] * np.cos(theta)
            y = FP[i, r.ROOT_Y] - FP[i, r.REST_LENGTH] * np.sin(theta)
            fx, fy = r.side_force(FP, SP, S, seg, i, s)
        else:
            x, y, theta, fx, fy = S[i, r.REST_X], S[i, r.REST_Y], FP[i, r.REST_ANGLE], 0.0, 0.0
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5] = mode, x, y, theta, fx, fy


@_jit
def step_segment(positions, ox, oy, k):
    """The segment of step k (step 0: the start, on the first step's chord)."""
    if k == 0:
        return segment(positions, ox, oy, k, min(1, positions.size - 1))
    return segment(positions, ox, oy, k - 1, k)


@_jit
def segment(positions, ox, oy, ka, kb):
    """The path between samples ka and kb as its chord (the numpy engine's StepFrame.chord)."""
    sa, sb = positions[ka], positions[kb]
    width = sb - sa if sb > sa else 1.0
    return (sa, ox[ka], oy[ka], (ox[kb] - ox[ka]) / width, (oy[kb] - oy[ka]) / width)


@_jit
def _finish_step(k, ev, cnt, sa, sb, f_start, f_end, drag_sign, counts, keep, kept, n_kept, out, modes, S):
    """Order the step's events, profile the step, count and keep them; returns (kept, n_kept)."""
    n = cnt[r.N_EV]
    where = np.empty(n)
    for j in range(n):
        where[j] = ev[j, r.E_S]
    ids = _order_by_position(where, sa, sb)  # by position, then the order they were found in
    moves = 0
    for j in range(n):
        if ev[ids[j], r.E_CAUSE] < r.BUCKLING_ONSET:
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
        if ev[e, r.E_CAUSE] < r.BUCKLING_ONSET:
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
        order = _by_fibre(rank, fib)
        peak, integral, shear = step_profile(sa, sb, f_start, f_end, s, fib, pre, post, drag_sign, order)
    total = f_end.sum()
    out[k, O_TOTAL_X], out[k, O_TOTAL_Y] = total.real, total.imag
    out[k, O_PEAK_X], out[k, O_PEAK_Y] = peak.real, peak.imag
    out[k, O_INT_X], out[k, O_INT_Y] = integral.real, integral.imag
    out[k, O_MAX_SHEAR] = shear
    out[k, O_EVENTS] = n
    for i in range(S.shape[0]):
        modes[k, int(S[i, r.MODE])] += 1
    if keep:
        kept = _grow(kept, n_kept + n)
        for j in range(n):
            for c in range(ev.shape[1]):
                kept[n_kept + j, c] = ev[ids[j], c]
        n_kept += n
    cnt[r.N_EV] = 0
    return kept, n_kept


@_jit
def run_steps(FP, LP, SP, S, C, frac, positions, ox, oy, k0, k1, f_prev,
              ev, cnt, counts, keep, kept, out, modes, drag_sign):  # fmt: skip
    """Steps k0 .. k1 - 1 (step 0 is the start: initial contact). Returns (status, k, fibre, ev, kept, n_kept):
    status 0 done, 1 a non-finite force of ``fibre`` at step k (nothing of step k is kept)."""
    n_fibres = S.shape[0]
    f_new = np.empty(n_fibres, dtype=np.complex128)
    n_kept = np.int64(0)  # not the literal 0: numba would compile _finish_step for it as well
    for k in range(k0, k1):
        seg = step_segment(positions, ox, oy, k)
        if k == 0:
            sa = sb = positions[0]
            ev = _grow(ev, cnt[r.N_EV] + n_fibres + 1)
            for i in range(n_fibres):
                # rest tips that already touch the surface are in contact from s = 0
                if S[i, r.REST_Y] - r.height(SP, seg, S[i, r.REST_X], sa) <= 0:
                    r.attach(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sa, r.NONE,
                             r.TIP_TOUCHED)  # fmt: skip
        else:
            sa, sb = positions[k - 1], positions[k]
            i = np.int64(0)
            while i < n_fibres:
                ev = _grow(ev, cnt[r.N_EV] + ROOM_PER_FIBRE)
                i = advance_fibres(FP, LP, SP, S, C, seg, frac, ev, cnt, sa, sb, i)
        forces(FP, SP, S, C, seg, sb, f_new)
        for i in range(n_fibres):
            if not (np.isfinite(f_new[i].real) and np.isfinite(f_new[i].imag)):
                return 1, k, i, ev, kept, n_kept
        kept, n_kept = _finish_step(k, ev, cnt, sa, sb, f_prev, f_new, drag_sign, counts, keep, kept, n_kept,
                                    out, modes, S)  # fmt: skip
        for i in range(n_fibres):  # a loop, not a slice assignment (see _grow)
            f_prev[i] = f_new[i]
    return 0, k1, -1, ev, kept, n_kept
