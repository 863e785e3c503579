"""The compiled engine's step loop: every fibre through a run of steps, then each step's record.

:func:`run_steps` is the compiled counterpart of ``Simulator.run``'s loop
body: for each step it advances every fibre (:func:`fibrillar.engine.compiled.rules.advance`),
then records the step (:func:`fibrillar.engine.compiled.record.finish_step`: its events
ordered, the total force's peak and integral, the counts). It returns to Python
after a chunk of steps, or at once if a force is not finite, so that the driver
can hand each step's events to the observers and report progress.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fibrillar.engine.compiled import native
from fibrillar.engine.compiled import record as rec
from fibrillar.engine.compiled import rules as r  # BIND

_jit = numba.njit(cache=True, error_model="numpy")
#: the per-fibre loops allocate nothing, so they run without numba's reference counting of the arrays
#: (an atomic increment and decrement of every array argument at every call, else)
_plain = numba.njit(cache=True, error_model="numpy", _nrt=False)
_plain_inline = numba.njit(cache=True, error_model="numpy", _nrt=False, forceinline=True)  # as rules._inline


@_plain_inline
def room(C):
    """Rows kept free in the step's event buffer before a fibre is advanced: the most events one fibre
    can raise in one step, its event budget's rounds and what ends the step (rules.EVENTS_PER_ROUND)."""
    return np.int64(r.EVENTS_PER_ROUND * (C[r.BUDGET] + 1) + r.EVENTS_AFTER_ROUNDS)


#: the margin, in radians, by which the angle between a free fibre's rest shaft and the surface under its rest tip
#: must lie inside (0, pi) for slope_band to call the shaft surely no side-contact candidate: far above the
#: rounding of atan and of the difference (1e-16 rad), so that the band never says what side_candidate would not
BAND_MARGIN = 1e-6


def slope_band(rest_angle: np.ndarray) -> np.ndarray:
    """Each fibre's band (low, high) of surface slopes m under its rest tip for which its rest shaft is surely no
    side-contact candidate on a concave surface: rules.side_candidate's sin(theta0 - atan m) > 0 holds when
    theta0 - atan m lies in [BAND_MARGIN, pi - BAND_MARGIN], i.e. (atan being monotone) when
    tan(theta0 - pi + 2 margin) < m < tan(theta0 - 2 margin), each end open (+-inf) where its angle passes
    +-pi/2; an empty band (inf, -inf) for a rest angle outside (2 margin, pi - 2 margin). _quiet tests the band
    first and computes the angle (an atan and a sin, a third of a free fibre's check) only outside it."""
    theta = np.asarray(rest_angle, dtype=float)
    d = 2.0 * BAND_MARGIN
    with np.errstate(all="ignore"):
        high = np.where(theta - d >= 0.5 * np.pi, np.inf, np.tan(theta - d))
        low = np.where(theta - np.pi + d <= -0.5 * np.pi, -np.inf, np.tan(theta - np.pi + d))
    valid = (theta > d) & (theta < np.pi - d)
    return np.ascontiguousarray(np.stack([np.where(valid, low, np.inf), np.where(valid, high, -np.inf)], axis=1))


@_plain_inline
def _quiet(FP, SP, S, C, seg, frac, i, sb, band):
    """True for a free fibre to which nothing can happen in this step, so that it need not be advanced:
    passive, or with its rest tip above the surface at the step's end and its rest shaft sure to clear
    it (side contact off; on a concave surface, no side-contact candidate, which the slope under the rest tip
    inside the fibre's ``band`` (slope_band) proves at once; or clear by the surface's bounds or by the proof
    kept from an earlier step, rules.shaft_clear). Never true where ``free`` would do anything (it would return
    at once, with no event and no change of state); every other fibre is advanced."""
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
    if C[r.CONCAVE] != 0.0:
        ox, _ = r.offset(seg, sb)
        slope = r.k_slope(SP, x0 - ox)  # as rules.world_angle takes it
        if band[i, 0] < slope < band[i, 1]:
            return True
        if not r.side_candidate(C, FP[i, r.REST_ANGLE], gap_end, math.atan(slope)):
            return True
    return r.shaft_clear(FP, SP, S, C, seg, frac, i, FP[i, r.REST_ANGLE], FP[i, r.REST_LENGTH], sb)


#: advance_fibres's call of the scheme's rule for one fibre through a step: the continuous scheme's
#: (rules.advance) here; build.engine_steps binds the paper's (rules.paper_advance, which takes the grid G) in
#: the copy of this file for the paper's scheme, so that numba compiles only the scheme a run uses (the paper's
#: would add a quarter to every first compilation). A direct call, not a wrapper compiled on its own: every
#: compiled function's machine code holds all it calls, so each level of calls above the rules costs a
#: compilation of the whole rule set (docs/performance.md, "Compilation")
ADVANCE = "r.advance(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sa, sb)  # SCHEME"
PAPER_ADVANCE = "r.paper_advance(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sa, sb)  # SCHEME (build)"


@_plain
def advance_fibres(FP, LP, SP, S, C, seg, frac, G, band, ev, cnt, sa, sb, i0, i1):
    """Fibres i0, i0 + 1, ..., i1 - 1 through the step [sa, sb] while the event buffer has room for one more
    fibre's events, by the continuous scheme or (C[PAPER]; G: the grid) the paper's; returns the first
    fibre not advanced (all: i1). ``band``: the free fibres' slope bands (slope_band)."""
    for i in range(i0, i1):
        if _quiet(FP, SP, S, C, seg, frac, i, sb, band):
            continue
        if ev.shape[0] - cnt[r.N_EV] < room(C):
            return i
        r.advance(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sa, sb)  # SCHEME
        if cnt[r.OVERFLOW]:
            return i1
    return i1


@_plain
def attach_touching(FP, LP, SP, S, C, seg, frac, ev, cnt, sa):
    """Every fibre whose rest tip already touches the surface at sa attached there (the start, step 0).
    Compiled without reference counting, as the rules are: rules.fibre_law's tuple holds arrays, and a
    function compiled with it (run_steps) would count a reference the rules never took."""
    for i in range(S.shape[0]):
        if S[i, r.REST_Y] - r.height(SP, seg, S[i, r.REST_X], sa) <= 0:
            r.attach(FP, r.fibre_law(LP, S, i), SP, S, C, seg, frac, ev, cnt, i, sa, r.TIP_TOUCHED)


@_plain
def forces(FP, SP, S, C, seg, s, out, lo, hi):
    """Fibres lo .. hi - 1's forces at s into ``out`` (complex); returns the first whose force is not finite (-1:
    none)."""
    for i in range(lo, hi):
        fx, fy = r.force(FP, SP, S, C, seg, i, s)
        out[i] = fx + 1j * fy
    for i in range(lo, hi):
        if not (np.isfinite(out[i].real) and np.isfinite(out[i].imag)):
            return i
    return -1


@_jit
def advance_range(FP, LP, SP, S, C, seg, frac, G, band, ev, cnt, sa, sb, lo, hi, advance_at):
    """Fibres lo .. hi - 1 through the step [sa, sb] (advance_fibres, called by its address), the event buffer
    grown before each call to room for one more fibre's events; returns the buffer."""
    i = lo
    while i < hi:
        ev = rec.grow(ev, cnt[r.N_EV] + room(C))
        i = native.call_i64(advance_at, (FP, LP, SP, S, C, seg, frac, G, band, ev, cnt, sa, sb, i, hi))
    return ev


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
    """The path between samples ka and kb as its chord (docs/model.md 9.2)."""
    sa, sb = positions[ka], positions[kb]
    width = sb - sa if sb > sa else 1.0
    return (sa, ox[ka], oy[ka], (ox[kb] - ox[ka]) / width, (oy[kb] - oy[ka]) / width)


@_jit
def run_steps(FP, LP, SP, S, C, frac, G, band, positions, ox, oy, k0, k1, f_prev,
              ev, cnt, counts, keep, kept, out, modes, drag_sign, advance_at):  # fmt: skip
    """Steps k0 .. k1 - 1 (step 0 is the start: initial contact). Returns (status, k, fibre, ev, kept, n_kept):
    status 0 done, 1 a non-finite force of ``fibre`` at step k (nothing of step k is kept), 2 ``fibre``'s
    events overflowed the event buffer at step k (rules.EVENTS_PER_ROUND is wrong: a bug). G: the paper's
    scheme's grid (any array of two or more floats for the continuous scheme); ``band``: slope_band of FP's
    rest angles; ``advance_at``: advance_fibres's address for these arguments' types (native.address), called
    through it so that this function's machine code holds none of the rules (native.py)."""
    n_fibres = S.shape[0]
    f_new = np.empty(n_fibres, dtype=np.complex128)
    mode_of = np.empty(n_fibres)  # the fibres' modes at a step's end (finish_step)
    n_kept = np.int64(0)  # not the literal 0: numba would compile finish_step for it as well
    for k in range(k0, k1):
        seg = step_segment(positions, ox, oy, k)
        if k == 0:
            sa = sb = positions[0]
            ev = rec.grow(ev, cnt[r.N_EV] + n_fibres + 1)
            attach_touching(FP, LP, SP, S, C, seg, frac, ev, cnt, sa)
        else:
            sa, sb = positions[k - 1], positions[k]
            ev = advance_range(FP, LP, SP, S, C, seg, frac, G, band, ev, cnt, sa, sb, np.int64(0),
                               np.int64(n_fibres), advance_at)  # fmt: skip
            if cnt[r.OVERFLOW]:
                return 2, k, cnt[r.OVERFLOW] - 1, ev, kept, n_kept
        bad = forces(FP, SP, S, C, seg, sb, f_new, np.int64(0), np.int64(n_fibres))
        if bad >= 0:
            return 1, k, bad, ev, kept, n_kept
        for i in range(n_fibres):
            mode_of[i] = S[i, r.MODE]
        kept, n_kept = rec.finish_step(k, ev, cnt, sa, sb, f_prev, f_new, drag_sign, counts, keep, kept, n_kept,
                                    out, modes, mode_of, C[r.PAPER] == 0.0)  # fmt: skip
        for i in range(n_fibres):  # a loop, not a slice assignment (see record.grow)
            f_prev[i] = f_new[i]
    return 0, k1, -1, ev, kept, n_kept


# -- a chunk of steps on several threads (the driver's Simulator._launch, _advanced, _record) ----------------
# Under a path that moves every root (not force control) the fibres do not act on one another within a step:
# each fibre's state row, memo and events are its own (docs/model.md 9.12a). So each thread takes the fibres
# lo .. hi - 1 through a chunk of steps (advance_steps, without the GIL), keeping each step's events, end
# forces and modes, and one pass then merges each step's events in the fibres' order, numbered on as one
# loop numbers them, and records the step (finish_steps): the rows finish_step sees are the one loop's, row
# for row, so the results are those of one thread, bit for bit, on any number of threads. A step's record
# needs nothing of the steps after it, and the threads' next chunk nothing of the record, so the driver's
# thread records a chunk (finish_steps, without the GIL too) while the threads take the next one.

_nogil = numba.njit(cache=True, error_model="numpy", nogil=True)


@_nogil
def advance_steps(FP, LP, SP, S, C, frac, G, band, positions, ox, oy, k0, k1, lo, hi, ev, cnt, ends, f_all, m_all,
                  advance_at):  # fmt: skip
    """Fibres lo .. hi - 1 through steps k0 .. k1 - 1 (k0 >= 1), their events into ``ev`` (cnt: this thread's
    counters, zero at the start), ends[j] the events after step k0 + j, f_all[j, i] fibre i's force at that step's
    end and m_all[j, i] its mode. Returns (status, k, fibre, ev) as run_steps does: status 1 where a fibre's
    force is not finite at step k (the first such fibre of the range), 2 where its events overflowed."""
    for k in range(k0, k1):
        j = k - k0
        seg = step_segment(positions, ox, oy, k)
        sa, sb = positions[k - 1], positions[k]
        ev = advance_range(FP, LP, SP, S, C, seg, frac, G, band, ev, cnt, sa, sb, lo, hi, advance_at)
        if cnt[r.OVERFLOW]:
            return 2, k, cnt[r.OVERFLOW] - 1, ev
        ends[j] = cnt[r.N_EV]
        bad = forces(FP, SP, S, C, seg, sb, f_all[j], lo, hi)
        if bad >= 0:
            return 1, k, bad, ev
        for i in range(lo, hi):
            m_all[j, i] = S[i, r.MODE]
    return 0, k1, -1, ev


@_nogil
def finish_steps(k0, n_steps, positions, evs, ends, ev, cnt, f_prev, f_all, m_all, drag_sign, counts, keep, kept,
                 out, modes, located):  # fmt: skip
    """Steps k0 .. k0 + n_steps - 1 recorded (record.finish_step) from the threads' events: thread t's rows of
    step k0 + j are evs[t, ends[t, j - 1] : ends[t, j]] (ends[t, -1] read as 0), appended in the threads' order
    (the fibres' order) and numbered on from cnt[ORDER]. Returns (ev, kept, n_kept). Without the GIL, so that
    the threads take the next chunk meanwhile (the driver's Simulator._record)."""
    n_kept = np.int64(0)
    for j in range(n_steps):
        k = k0 + j
        total = cnt[r.N_EV]
        for t in range(evs.shape[0]):
            total += ends[t, j] - (ends[t, j - 1] if j > 0 else 0)
        ev = rec.grow(ev, total + 1)
        for t in range(evs.shape[0]):
            for row in range(ends[t, j - 1] if j > 0 else 0, ends[t, j]):
                n = cnt[r.N_EV]
                for c in range(ev.shape[1]):
                    ev[n, c] = evs[t, row, c]
                ev[n, r.E_ORDER] = cnt[r.ORDER]
                cnt[r.N_EV] = n + 1
                cnt[r.ORDER] += 1
        f_new = f_all[j]
        kept, n_kept = rec.finish_step(k, ev, cnt, positions[k - 1], positions[k], f_prev, f_new, drag_sign, counts,
                                       keep, kept, n_kept, out, modes, m_all[j], located)  # fmt: skip
        for i in range(f_prev.shape[0]):
            f_prev[i] = f_new[i]
    return ev, kept, n_kept
