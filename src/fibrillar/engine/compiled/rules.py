"""The simulator's rules for one fibre, compiled with numba: the compiled engine's core.

These are the model's rules, written once, for one fibre at a time (``docs/model.md``
section 9 states every rule and why): the fibres of an array do not interact, so each is
advanced on its own. In the continuous scheme a fibre goes through a step from event to
event (:func:`advance`), each round handled by its mode's rule, every event located by
root finding (:mod:`fibrillar.engine.compiled.illinois`); in the paper's discrete scheme
(:func:`paper_advance`, 9.13) each mode's rule is applied once, at the step's end, on the
sampled surface.

Every function takes the same leading arguments, the *environment*::

    FP            fibre kernel: tip_state(FP, i, x, y) -> (f_x, f_y, theta, L), params (one row per fibre)
    LP                the tip law as fibre i sees it (fibre_law: the law kernel's params, S, i), which the
                      law kernels hold_margin, slide_floor, shear_limits take first
    SP        surface kernel: height, slope, params (the surface's own frame)
    S                 the array's state, one row per fibre (columns below)
    C                 the run's constants (indices below; the scene's effects' constants after them)
    seg               the step's path segment (s_a, x_a, y_a, v_x, v_y): surface origin x_a + v_x (s - s_a)
    frac              fractions of the shaft sampled for side contact (SideContact's)
    ev, cnt           the step's event rows and counters (see :func:`emit`)

Forces are ``-grad U`` of the fibre (eq. 2.3 corrected, in the fibre kernel);
the law frame, hysteresis and bounds are those of docs/model.md 9.2-9.12.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from fibrillar.engine.compiled import illinois as il
from fibrillar.engine.compiled.scratch import MEMO_BLOCK, memo, memo_layout
from fibrillar.engine.compiled.unbound import (  # BIND
    k_bounds,
    k_effects_transition,
    k_height,
    k_hold_margin,
    k_shear_limits,
    k_slide_floor,
    k_slope,
    k_surface_at,
    k_tip_state,
)
from fibrillar.physics.kernels import K_A, K_T, REST_ANGLE, REST_LENGTH, ROOT_X, ROOT_Y
from fibrillar.physics.modes import Cause, Mode

# the mode and cause codes as floats, as the state S and the event rows hold them: numba compiles a
# rule once for every integer constant it is called with (a literal type), never for a float
NONE, STABLE, SLIDING, DETACHING, SIDE = (float(m) for m in Mode)
(
    TIP_TOUCHED,
    FRICTION_LIMIT,
    ADHESION_LIMIT,
    SHAFT_TOUCHED,
    REENGAGED,
    SURFACE_LEFT,
    LIMIT_HOLDS,
    SWUNG_BACK,
    PEELING,
    BUCKLING_ONSET,
    BUCKLING_RELEASE,
    STEP_LIMIT,
) = (float(c) for c in Cause)

#: the rules allocate nothing, so they are compiled without numba's reference counting (NRT), which
#: would atomically increment and decrement every array argument at every call: that was about half of
#: a run's time (perf, fig5-jkr)
_jit = numba.njit(cache=True, error_model="numpy", _nrt=False)
#: small helpers, inlined into their callers by LLVM (forceinline), not by numba (inline="always"), which
#: types and lowers a helper again at every call site: the same machine code, in a third of the compile time
_inline = numba.njit(cache=True, error_model="numpy", _nrt=False, forceinline=True)
#: a function with one caller, inlined into it by numba: no code library of its own, whose machine code numba
#: would generate once for it and again in its caller's (docs/performance.md, "The rule set's machine code
#: generated fewer times"); numba types its body once either way
_once = numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")


# -- the state S: one row per fibre -------------------------------------------
#: columns of the state array: tip position u along the surface (modes 1, 2); shaft angle and contact
#: radius in side contact (mode 4); the side it turns away to; the slide direction (+-1); the mode;
#: flags (buckled, just stuck, embedded, passive); the rest tip
STATE_COLUMNS = (
    "u",
    "theta",
    "r_contact",
    "away",
    "slide_dir",
    "mode",
    "buckled",
    "just_stuck",
    "embedded",
    "passive",
    "rest_x",
    "rest_y",
    # the last held tip evaluated (tip_at): step start, u, s, then its state; a rule asks for the same
    # held tip several times in a step (the hold margin at the step's end, buckling, the shaft, the force)
    "memo_sa",
    "memo_u",
    "memo_s",
    "memo_x",
    "memo_y",
    "memo_fx",
    "memo_fy",
    "memo_n",
    "memo_t",
    "memo_peel",
    "memo_theta",
    "memo_length",
    # the surface under the last held tip evaluated: u, h(u), its angle atan h'(u) and the angle's cosine
    # and sine, which stay while the tip is held at u (tip_at)
    "surface_u",
    "surface_h",
    "surface_angle",
    "surface_cos",
    "surface_sin",
    # the factor by which this fibre's tip law is scaled in force (1: the scene's law), set by the scene's
    # effects after each transition (docs/model.md 9.19)
    "law_scale",
    # a proof kept from step to step (docs/model.md 9.3, "A proof carried over"): every sample of the straight
    # shaft whose first and last samples were at (x_a, y_a), (x_b, y_b) in the surface's frame clears the
    # surface by at least `clear_low` (0: no proof); the effects' own columns follow the last one
    "clear_low",
    "clear_xa",
    "clear_ya",
    "clear_xb",
    "clear_yb",
    # 1 (ON_THE_CURVE): a sliding tip that has slid through the corner of its region at the slide floor and slides on
    # below it, along the region's boundary (docs/model.md 9.6, "A slide through the corner of a region continuous at
    # its floor"); 2 (AT_THE_FLOOR): a held tip that walks along its slide floor at the jump of its region (sliding off,
    # or sliding on at a reverse corner where the region jumps outward) (9.6, "A held tip at the floor with more shear
    # than its law holds below it", "The same corners with sliding on"); 0 otherwise
    "walking",
)
U, THETA, RC, AWAY, SDIR, MODE, BUCKLED, STUCK, EMBED, PASSIVE, REST_X, REST_Y = range(12)
MEMO_SA, MEMO_U, MEMO_S, MEMO_X = 12, 13, 14, 15
SURFACE_U, SURFACE_H, SURFACE_ANGLE, SURFACE_COS, SURFACE_SIN = 24, 25, 26, 27, 28
LAW_SCALE = 29
CLEAR_LOW, CLEAR_XA, CLEAR_YA, CLEAR_XB, CLEAR_YB = 30, 31, 32, 33, 34
WALKING = 35
#: S[WALKING]'s values: a walk along the law's boundary below the floor, and one along the floor at a jump of the region
ON_THE_CURVE, AT_THE_FLOOR = 1.0, 2.0
#: the least law scale: a scale an effect wears below it is held there, so that no law call divides by a
#: scale that has underflowed to 0 ((1 - f)^k after some thousands of detachments). A tip at it has no
#: adhesion the engine can resolve: its forces are 1e-12 of the law's, below the force tolerance (docs/model.md 9.19)
LAW_SCALE_MIN = 1e-12

# -- the constants C ------------------------------------------------------------
CONSTANTS = (
    "lean",
    "s_tol",
    "u_tol",
    "sweep_spacing",
    "feature_length",  # 0: none
    "max_rest_length",
    "sliding",
    "buckling",
    "side_contact",
    "reattachment",
    "concave",
    "event_budget",
    "force_tol",
    "gap_tol",
    "stick_tol",
    "height_min",  # the surface kernel's bounds (fibrillar.SurfaceKernel; +-inf: none)
    "height_max",
    "slope_max",
    "slide_scan",
    "paper",  # 1: the paper's discrete scheme (paper_advance), 0: the continuous one (advance)
    # the first of the columns of S (scratch.memo_layout's size) in which each fibre keeps solve_angle's memo
    # (carry_memo; -1: none, side contact off)
    "side_memo",
    # the address of the effects' thunk, its bits held as a float (thunks.effects_address; 0: none): read only
    # where the effects are called through it (build.EFFECTS_THROUGH), never as a number
    "effects",
)
(
    LEAN,
    S_TOL,
    U_TOL,
    SWEEP,
    FEATURE,
    MAX_L0,
    SLIDING_ON,
    BUCKLING_ON,
    SIDE_ON,
    REATTACH_ON,
    CONCAVE,
    BUDGET,
    FORCE_TOL,
    GAP_TOL,
    STICK_TOL,
    HEIGHT_MIN,
    HEIGHT_MAX,
    SLOPE_MAX,
    SLIDE_SCAN,
    PAPER,
    SIDE_MEMO,
    EFFECTS,
) = range(len(CONSTANTS))

# -- the counters cnt -------------------------------------------------------------
#: events in ev, the run's event counter (the ``order`` column), budget hits, slides off, the fibre
#: (plus one) whose event found the buffer full (0: none; emit), and the paper's scheme's stopped slides
#: (paper_slide)
N_EV, ORDER, BUDGET_HITS, SLID_OFF, OVERFLOW, PAPER_OSCILLATIONS = range(6)
N_COUNTERS = 6

#: the most events one round of a rule (free, hold, slide or side, and what it calls: a detachment,
#: its swing-back, a re-engagement, buckling onset and release) can emit, and the most the end of a
#: fibre's step adds (the budget's STEP_LIMIT event, the shaft check): the room a fibre needs in the
#: event buffer before it is advanced is derived from them and the event budget (steps.room). They
#: are upper bounds with a margin; emit checks the buffer's end, so a wrong bound stops the run with
#: an error (OVERFLOW), never a write past the buffer
EVENTS_PER_ROUND = 8
EVENTS_AFTER_ROUNDS = 64

# -- event rows: ev[k] ---------------------------------------------------------------
EVENT_COLUMNS = (
    "step",
    "order",
    "fibre",
    "path_position",
    "before",
    "after",
    "cause",
    "tip_x",
    "tip_y",
    "force_x",
    "force_y",
    "post_x",
    "post_y",
)
E_STEP, E_ORDER, E_FIBRE, E_S, E_BEFORE, E_AFTER, E_CAUSE, E_TX, E_TY, E_FX, E_FY, E_PX, E_PY = range(
    len(EVENT_COLUMNS)
)

#: a positive stand-in for a margin of exactly zero at a bracket's start
TINY = 1e-300


@_inline
def emit(ev, cnt, i, s, before, after, cause, x, y, fx, fy, px, py):
    """Record one event; ``fx, fy`` is the force just before it and ``px, py`` just after (step profile).
    Into a full buffer nothing is written: the fibre is noted in cnt[OVERFLOW] and the run stops."""
    k = cnt[N_EV]
    if k >= ev.shape[0]:
        if cnt[OVERFLOW] == 0:
            cnt[OVERFLOW] = i + 1
        return
    ev[k, E_ORDER] = cnt[ORDER]
    ev[k, E_FIBRE] = i
    ev[k, E_S] = s
    ev[k, E_BEFORE] = before
    ev[k, E_AFTER] = after
    ev[k, E_CAUSE] = cause
    ev[k, E_TX] = x
    ev[k, E_TY] = y
    ev[k, E_FX] = fx
    ev[k, E_FY] = fy
    ev[k, E_PX] = px
    ev[k, E_PY] = py
    cnt[N_EV] = k + 1
    cnt[ORDER] += 1


@_inline
def transition(S, C, ev, cnt, i, s, after, cause, x, y, fx, fy, px, py):
    """Fibre i changes mode to ``after`` at path position s, for ``cause``: the one place a mode is written,
    and its event recorded (emit; the mode before is the state's). ``fx, fy`` is the force just before the
    change and ``px, py`` just after; ``x, y`` the tip (or contact point) where it happens."""
    before = S[i, MODE]
    S[i, MODE] = after
    emit(ev, cnt, i, s, before, after, cause, x, y, fx, fy, px, py)
    # the scene's effects (fibrillar.physics.effect): their on_transition hooks, then the fibre's law scale
    k_effects_transition(C, S, i, before, after, cause)


@_inline
def fibre_law(LP, S, i):
    """The tip law as fibre i sees it, what every rule passes the law kernels as ``LP``: the scene's law
    record with the fibre's state and index, so that a bound engine whose effects scale the law reads
    S[i, LAW_SCALE] at each call (build.SCALED; docs/model.md 9.19). A tuple of values, made once per fibre
    and step, never an allocation."""
    return (LP, S, i)


@_jit
def set_aside(S, C, ev, cnt, i, s):
    """Fibre i made free and passive at s, so that it changes nothing in the rest of a step: the driver's
    fault location replays a step with some fibres set aside (docs/model.md 9.12a). Its event (a free
    fibre's SURFACE_LEFT, or none if it is free already) goes into the replay's scratch buffer."""
    if S[i, MODE] != NONE:
        transition(S, C, ev, cnt, i, s, NONE, SURFACE_LEFT, np.nan, np.nan, 0.0, 0.0, 0.0, 0.0)
    S[i, PASSIVE] = 1.0


# -- geometry of the step ------------------------------------------------------------


@_inline
def offset(seg, s):
    """World position of the surface origin at s inside the step (the path's chord)."""
    d = s - seg[0]
    return seg[1] + seg[3] * d, seg[2] + seg[4] * d


@_inline
def height(SP, seg, x, s):
    """World height of the surface at world x, path position s."""
    ox, oy = offset(seg, s)
    return oy + k_height(SP, x - ox)


@_inline
def world_angle(SP, seg, x, s):
    ox, _ = offset(seg, s)
    return math.atan(k_slope(SP, x - ox))


@_once
def law_frame(lean, fx, fy, surface_angle, c, s, theta):
    """(normal, tangential, peel angle) as the law sees them (mirrored for fibres leaning the other way);
    c, s: the cosine and sine of the surface angle."""
    n = fx * s - fy * c
    t = fx * c + fy * s
    if lean > 0:
        return n, t, theta - surface_angle
    return n, -t, math.pi - theta + surface_angle


@_inline
def tip_at(FP, SP, S, C, seg, i, u, s):
    """Everything about a tip held at surface position u at path position s:
    (x, y, f_x, f_y, normal, tangential, peel angle, theta, L), remembered for the next ask."""
    if remembers(S, seg, i, u, s):
        m = S[i, MEMO_X : MEMO_X + 9]
        return m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]
    if S[i, SURFACE_U] != u:  # the surface at u: computed once while the tip is held there
        h, slope = k_surface_at(SP, u)
        angle = math.atan(slope)
        S[i, SURFACE_U], S[i, SURFACE_H], S[i, SURFACE_ANGLE] = u, h, angle
        S[i, SURFACE_COS], S[i, SURFACE_SIN] = math.cos(angle), math.sin(angle)
    ox, oy = offset(seg, s)
    x, y = ox + u, oy + S[i, SURFACE_H]  # the tip, pinned to the surface at u
    fx, fy, theta, length = k_tip_state(FP, i, x, y)
    n, t, peel = law_frame(C[LEAN], fx, fy, S[i, SURFACE_ANGLE], S[i, SURFACE_COS], S[i, SURFACE_SIN], theta)
    tip = (x, y, fx, fy, n, t, peel, theta, length)
    remember(S, seg, i, u, s, tip)
    return tip


@_inline
def remembers(S, seg, i, u, s):
    """True if the last tip evaluated (tip_at) is the one held at u at s."""
    return S[i, MEMO_U] == u and S[i, MEMO_S] == s and S[i, MEMO_SA] == seg[0]


@_inline
def remember(S, seg, i, u, s, tip):
    """Keep ``tip``, tip_at's tuple for the tip held at u at s, as the last one evaluated."""
    S[i, MEMO_SA], S[i, MEMO_U], S[i, MEMO_S] = seg[0], u, s
    m = S[i, MEMO_X : MEMO_X + 9]
    m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8] = tip


#: tip_at's tuple for no tip
NO_TIP = (np.nan,) * 9


@_inline
def held(FP, SP, S, C, seg, i, u, s):
    """(x, y, f_x, f_y, normal, tangential, peel angle) of a tip held at u at s."""
    x, y, fx, fy, n, t, peel, _, _ = tip_at(FP, SP, S, C, seg, i, u, s)
    return x, y, fx, fy, n, t, peel


@_inline
def effect_margin(LP, C, n, t, peel):
    """The margin the engine root-finds: the law's, or with sliding off max(margin, F_n - floor)."""
    m = k_hold_margin(LP, n, t, peel)
    if C[SLIDING_ON] == 0.0:
        m = max(m, n - k_slide_floor(LP, peel))
    return m


@_inline
def classify(LP, n, t, peel):
    """0 hold, 1 slide, 2 detach (TipContactLaw.classify)."""
    if k_hold_margin(LP, n, t, peel) >= 0:
        return 0
    if n < k_slide_floor(LP, peel):
        return 2
    return 1


# -- side contact geometry (effects.SideContact) ----------------------------------------

#: clearance's ``tip``: the tip sampled too, or the shaft only (floats: a bool would be a literal, and
#: numba would compile clearance once for each value)
WITH_TIP, SHAFT_ONLY = 1.0, 0.0


@_inline
def _shaft_gap(FP, SP, seg, i, c, sn, r, s):
    return (FP[i, ROOT_Y] - r * sn) - height(SP, seg, FP[i, ROOT_X] - r * c, s)


@_jit
def clearance(FP, SP, C, seg, frac, i, theta, length, s, tip, M):
    """(min clearance, r at the minimum) of a straight shaft sampled at ``frac`` of its length;
    the tip (r = L) only if ``tip`` (WITH_TIP or SHAFT_ONLY). SideContact.clearance: the lowest sample (numpy's argmin,
    NaN first), refined by the parabola through it and its neighbours. With the tip, the shaft's lowest sample,
    refined, is compared with the tip's gap, and the lower is the minimum (docs/model.md 9.7, "The tip against
    the shaft's minimum").

    Where the surface states a slope bound S, samples that cannot be the lowest are not evaluated (docs/model.md
    9.3, "Samples that cannot be the lowest"): the clearance changes along the shaft by at most
    ``|sin theta| + S |cos theta|`` per unit of r, so a sample whose distance from an evaluated one proves it
    higher than a sample already known (the tip's end) is skipped; S is the tighter of the global bound and the
    surface's over the shaft's stretch (9.3, "Local bounds"). ``M`` is a memo (scratch.memo). Where M[0] is not
    NaN, it holds what earlier scans of the same shaft (fibre, length, tip; at this s, or at an earlier step's,
    carried to this one by carry_memo) at other angles learnt: a lower bound on each sample's clearance (M[1 + j]),
    by blocks of MEMO_BLOCK samples, each block's at its own angle with its lowest, and the lowest sample at the last
    angle (where: scratch.memo_layout). A sample or a block those bounds, carried to this angle, prove higher is
    skipped too (docs/model.md 9.7, "Samples carried from angle to angle"), and M is brought up to date. The result
    is the same, bit for bit, as a scan that carries nothing (``fresh(M)``)."""
    c, sn = math.cos(theta), math.sin(theta)
    top = frac.size - 1 if tip != 0.0 else frac.size - 2
    best = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[0], s)
    g_top = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[top], s)
    # the rate bound, or inf where nothing may be skipped: no slope bound, or an end of the shaft off the
    # surface's domain (NaN), where a skipped sample could have been the first NaN (both ends in the
    # domain put every sample in it: a domain is an interval)
    steep = C[SLOPE_MAX]
    if steep < np.inf:  # the tighter of it and the surface's own over the shaft's stretch ("Local bounds")
        ox = offset(seg, s)[0]
        x_a, x_b = FP[i, ROOT_X] - length * frac[0] * c - ox, FP[i, ROOT_X] - length * frac[top] * c - ox
        steep = min(steep, k_bounds(SP, min(x_a, x_b), max(x_a, x_b))[2])
    rate = abs(sn) + steep * abs(c) if steep < np.inf and best == best and g_top == g_top else np.inf
    dr = length * (frac[1] - frac[0])
    slack = CLEAR_SLACK * length
    # with the tip, a skipped shaft sample must also be proven unable to dip below the tip by its parabola,
    # at most an eighth of a neighbour's difference, rate dr (docs/model.md 9.3)
    if tip != 0.0:
        slack += 0.125 * rate * dr
    # The memo's bounds, carried to this angle: a sample at r has moved by at most r |theta - theta_b| across and
    # up or down since the angle theta_b of its block's bounds, so its clearance has fallen by at most that times
    # 1 + S (S the global slope bound: the sample's path may leave the shaft's stretch). A block whose lowest
    # bound, so carried from its last (farthest) sample, is proven higher is skipped whole and keeps its angle
    valid = M[0] == M[0] and rate < np.inf
    at_angles, at_lows, at_lowest, _, _ = memo_layout(frac.size)
    grow = 1.0 + C[SLOPE_MAX]
    # and the sample lowest at the memo's last angle, evaluated first: the lowest sample is no higher than it,
    # so it bounds what may be skipped as min(g_0, g_top) does, and far better near that angle
    k_ref, g_ref = -1, np.inf
    if valid:
        k_ref = int(M[at_lowest])
        if 0 < k_ref < top:
            g_ref = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[k_ref], s)
    M[0] = np.nan  # holding nothing until the scan is done: a scan cut short leaves nothing to carry
    M[1] = best
    M[1 + top] = g_top
    last_block = top // MEMO_BLOCK  # holds the top sample: never skipped whole
    cb, cb_low = 0, best  # the block being written at this angle (-1: none), and its lowest entry
    carry = _carry(M[at_angles], theta, grow, valid)
    k = 0
    j = 1
    jump = 0  # samples below it are proven higher by the rate bound from sample e
    g, e = best, 0  # the last sample evaluated, and its index
    shaft_best, shaft_k = best, 0  # the lowest of the shaft's samples (the tip's excluded)
    while j <= top:
        if best != best:  # NaN: argmin stops at the first
            break
        b = j // MEMO_BLOCK
        if b != cb:  # j is the first sample of block b: the block before is written whole
            if cb >= 0:
                M[at_angles + cb], M[at_lows + cb] = theta, cb_low
            carry = _carry(M[at_angles + b], theta, grow, valid)
            end = (b + 1) * MEMO_BLOCK - 1
            if b < last_block:
                low = M[at_lows + b] - length * frac[end] * carry if carry < np.inf else -np.inf
                if end < jump or low > min(best, g_top, g_ref) + slack:  # none of it can be the lowest
                    if not carry < np.inf:
                        M[at_angles + b] = np.nan  # it holds nothing to carry
                    cb = -1
                    j = end + 1
                    continue
            cb, cb_low = b, np.inf
        if rate < np.inf and j < top and e == j - 1:
            # samples e + 1 .. e + n lie within n dr of the last one evaluated (e, clearance g), so theirs
            # exceeds g - n dr rate; while that is above min(best, g_top, g_ref), which the lowest sample cannot
            # exceed, none of them can be the lowest (after samples skipped by the memo, e, g and best are
            # those of the jump already taken: nothing to do)
            room = (g - min(best, g_top, g_ref) - slack) / (rate * dr)
            if room > 1.0:
                jump = min(e + 1 + int(room * (1.0 - 1e-9)), top)
        if j < jump:  # what the rate bound and the memo's say of them, kept to be carried, to the block's end
            stop = min(jump, (b + 1) * MEMO_BLOCK)
            for m in range(j, stop):
                low = g - (m - e) * rate * dr
                if carry < np.inf:
                    low = max(low, M[1 + m] - length * frac[m] * carry)
                M[1 + m] = low
                cb_low = min(cb_low, low)
            j = stop
            continue
        if j < top and carry < np.inf:
            low = M[1 + j] - length * frac[j] * carry
            if low > min(best, g_top, g_ref) + slack:  # proven higher than a sample known: not the lowest
                M[1 + j] = low
                cb_low = min(cb_low, low)
                j += 1
                continue
        if j == top:
            g = g_top
        elif j == k_ref:
            g = g_ref
        else:
            g = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[j], s)
        e = j
        M[1 + j] = g
        cb_low = min(cb_low, g)
        if g < best or g != g:
            best, k = g, j
            if j < top:
                shaft_best, shaft_k = g, j
        j += 1
    if cb >= 0:
        M[at_angles + cb], M[at_lows + cb] = theta, cb_low
    M[at_lowest] = k
    # bounds are kept only where they can be carried, and not where the scan stopped at a NaN (the samples after it
    # hold nothing)
    M[0] = theta if rate < np.inf and best == best else np.nan
    if k == top and tip != 0.0 and 0 < shaft_k < top - 1:
        # the tip is the lowest sample; the shaft's lowest, refined, may still lie below it where it is a
        # minimum between its neighbours (next to the tip it is not: the tip is lower; nor where the scan
        # skipped a lower neighbour, which the slope bound then proves higher than the tip, refined or not)
        gm = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[shaft_k - 1], s)
        gp = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[shaft_k + 1], s)
        if gm >= shaft_best and gp >= shaft_best:
            g_shaft, r_shaft = _refined(FP, SP, seg, i, c, sn, length, frac, s, top, shaft_k, shaft_best)
            if g_top == g_top and not g_top < g_shaft:
                return g_shaft, r_shaft
        return g_top, length * frac[top]
    return _refined(FP, SP, seg, i, c, sn, length, frac, s, top, k, best)


@_inline
def _carry(angle, theta, grow, valid):
    """How far, per unit of r, the clearance of a sample of a block of clearance's memo may have fallen since the
    block's ``angle``, at theta (grow: 1 + the slope bound); inf where the block holds nothing to carry (its angle
    NaN, or the memo not valid)."""
    return abs(theta - angle) * grow if valid and angle == angle else np.inf


@_inline
def _refined(FP, SP, seg, i, c, sn, length, frac, s, top, k, g0):
    """(clearance, r) at sample k (clearance g0) of clearance's scan, whose last sample is ``top``: refined by
    the parabola through it and its neighbours where it is not an end."""
    shift = 0.0
    best = g0
    if 0 < k < top:
        gm = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[k - 1], s)
        gp = _shaft_gap(FP, SP, seg, i, c, sn, length * frac[k + 1], s)
        curv = gm - 2 * g0 + gp
        if curv > 0:
            shift = 0.5 * (gm - gp) / curv
            best = g0 - 0.25 * (gm - gp) * shift
    if k == top:
        return best, length * frac[top]
    return best, length * frac[k] + shift * (length * frac[1] - length * frac[0])


@_inline
def fresh(M):
    """The memo M (scratch.memo) carrying nothing to clearance's next scan (its angle NaN)."""
    M[0] = np.nan
    return M


#: the margin by which surely_clear's bound must exceed zero, in shaft lengths: it covers the rounding
#: of the sampled clearances (~1e-16 of the coordinates), nothing else
CLEAR_SLACK = 1e-9


@_inline
def clear_bound(FP, SP, C, seg, frac, i, theta, length, s, tip):
    """(b, m): a lower bound b on the clearance of every sample ``clearance`` (same arguments) would take, from
    the surface's height and slope bounds (-inf where they prove nothing), and the margin m it must exceed for
    the refined clearance to be > 0 (docs/model.md 9.3, "Shafts that cannot touch", "Local bounds"): one
    height evaluation, at the shaft's lowest sample, and where the surface states its bounds over a stretch,
    those under the shaft and then under each piece of it."""
    low, high, steep = C[HEIGHT_MIN], C[HEIGHT_MAX], C[SLOPE_MAX]
    if not (high - low < np.inf or steep < np.inf):
        return -np.inf, np.inf
    c, sn = math.cos(theta), math.sin(theta)
    top = frac.size - 1 if tip != 0.0 else frac.size - 2
    r0, r_top = length * frac[0], length * frac[top]
    g_top = _shaft_gap(FP, SP, seg, i, c, sn, r_top, s)
    if not g_top == g_top:  # NaN (off the surface's domain): sample it
        return -np.inf, np.inf
    # the surface's bounds over the stretch under the shaft, where it states them (SurfaceKernel.bounds):
    # every sample's x lies between its ends' (computed as _shaft_gap does: each operation is monotone in r)
    ox, oy = offset(seg, s)
    x_a, x_b = FP[i, ROOT_X] - r0 * c - ox, FP[i, ROOT_X] - r_top * c - ox
    local_low, local_high, local_steep = k_bounds(SP, min(x_a, x_b), max(x_a, x_b))
    low, high, steep = max(low, local_low), min(high, local_high), min(steep, local_steep)
    # every sample lies above the surface's highest point by at least ...
    lowest = min(FP[i, ROOT_Y] - r0 * sn, FP[i, ROOT_Y] - r_top * sn) - (oy + high)
    if steep < np.inf:
        # ... and has a clearance of at least g_top + (r_top - r) (sin theta - S |cos theta|) (slope bound S)
        lowest = max(lowest, g_top + (r_top - r0) * min(sn - steep * abs(c), 0.0))
    # the parabola through the lowest sample and its neighbours dips at most an eighth of the largest
    # difference between neighbouring samples below it
    dr = length * frac[1] - length * frac[0]
    step = dr * abs(sn) + min(steep * dr * abs(c) if steep < np.inf else np.inf, high - low)
    margin = CLEAR_SLACK * length + 0.125 * step
    if lowest > margin or not local_high < np.inf:
        return lowest, margin
    # ... and, piece by piece of the shaft from its last sample towards the root, the larger of two bounds
    # (docs/model.md 9.3, "Local bounds"): above the surface's highest point under the piece, and above
    # g_top + d (sin theta - S |cos theta|), d = r_top - r, S the steepest segment from the last sample's x out
    # to the piece's far end (the slope bound, from the sample nearest the tip, with the slope that lies
    # between). Pieces of about two feature lengths of x
    width, span = dr * abs(c), 2.0 * C[FEATURE]
    per = max(int(span / width), 1) if span > 0 and width * top > span else top
    pieces = np.inf
    steep_out = 0.0
    j1 = top
    while j1 > 0:
        j0 = max(j1 - per, 0)
        ra, rb = length * frac[j0], length * frac[j1]
        x_a, x_b = FP[i, ROOT_X] - ra * c - ox, FP[i, ROOT_X] - rb * c - ox
        _, piece_high, piece_steep = k_bounds(SP, min(x_a, x_b), max(x_a, x_b))
        bound = min(FP[i, ROOT_Y] - ra * sn, FP[i, ROOT_Y] - rb * sn) - (oy + piece_high)
        steep_out = max(steep_out, piece_steep)
        if steep_out < np.inf:
            rise = sn - steep_out * abs(c)  # per unit of d; the bound is least at the piece's near end or far end
            bound = max(bound, g_top + min((r_top - rb) * rise, (r_top - ra) * rise))
        pieces = min(pieces, bound)
        if not pieces > margin:  # not proven: the bound over the whole shaft, below the margin
            return lowest, margin
        # the samples left (r_0 .. r_j0) lie above the highest point under the whole shaft by at least
        rest = min(FP[i, ROOT_Y] - r0 * sn, FP[i, ROOT_Y] - ra * sn) - (oy + high)
        if rest > margin:
            return max(lowest, min(pieces, rest)), margin
        j1 = j0
    return max(lowest, pieces), margin


@_once
def surely_clear(FP, SP, C, seg, frac, i, theta, length, s, tip):
    """True if the surface's height and slope bounds prove that ``clearance`` (same arguments) is > 0, so that
    it need not be sampled (clear_bound). False where the bounds prove nothing."""
    b, m = clear_bound(FP, SP, C, seg, frac, i, theta, length, s, tip)
    return b > m


@_inline
def _sample_ends(FP, seg, frac, i, c, sn, length, s):
    """The first and last shaft-only samples' positions in the surface's frame, as _shaft_gap computes them."""
    ox, oy = offset(seg, s)
    top = frac.size - 2
    r0, r_top = length * frac[0], length * frac[top]
    return (FP[i, ROOT_X] - r0 * c - ox, FP[i, ROOT_Y] - r0 * sn - oy,
            FP[i, ROOT_X] - r_top * c - ox, FP[i, ROOT_Y] - r_top * sn - oy)  # fmt: skip


@_inline
def keep_clear(FP, S, seg, frac, i, theta, length, s, lowest):
    """Keep, for fibre i, the proof that every shaft-only sample of this shaft clears the surface by ``lowest``
    (> 0 and finite; a bound from clear_bound, or the clearance ``clearance`` found: docs/model.md 9.3,
    "A proof carried over")."""
    if not (lowest > 0 and lowest < np.inf):
        return
    xa, ya, xb, yb = _sample_ends(FP, seg, frac, i, math.cos(theta), math.sin(theta), length, s)
    S[i, CLEAR_LOW], S[i, CLEAR_XA], S[i, CLEAR_YA], S[i, CLEAR_XB], S[i, CLEAR_YB] = lowest, xa, ya, xb, yb


@_once
def kept_clear(FP, S, C, seg, frac, i, theta, length, s):
    """True if fibre i's kept proof shows this shaft's shaft-only samples clear (docs/model.md 9.3, "A proof
    carried over"): sample j of a shaft lies at the same fraction between its first and last samples on every
    shaft, so it has moved by no more than the larger of the ends' moves, dx across and dy up or down, and its
    clearance has fallen by at most dy + S dx (S the surface's global slope bound); the refined clearance is
    then > 0 where what is left exceeds the margin of "Shafts that cannot touch" with the global bounds."""
    low = S[i, CLEAR_LOW]
    if not low > 0:
        return False
    c, sn = math.cos(theta), math.sin(theta)
    xa, ya, xb, yb = _sample_ends(FP, seg, frac, i, c, sn, length, s)
    dx = max(abs(xa - S[i, CLEAR_XA]), abs(xb - S[i, CLEAR_XB]))
    dy = max(abs(ya - S[i, CLEAR_YA]), abs(yb - S[i, CLEAR_YB]))
    steep = C[SLOPE_MAX]
    if steep < np.inf:
        fall = dy + steep * dx
    elif dx == 0.0:
        fall = dy
    else:
        return False
    dr = length * frac[1] - length * frac[0]
    step = dr * abs(sn) + min(steep * dr * abs(c) if steep < np.inf else np.inf, C[HEIGHT_MAX] - C[HEIGHT_MIN])
    return low - fall > CLEAR_SLACK * length + 0.125 * step


@_inline
def shaft_clear(FP, SP, S, C, seg, frac, i, theta, length, s):
    """surely_clear for a shaft-only check, with fibre i's kept proof asked first and a new proof kept: the same
    answer where the bounds prove the shaft clear, and True also where the proof carried over does."""
    if kept_clear(FP, S, C, seg, frac, i, theta, length, s):
        return True
    b, m = clear_bound(FP, SP, C, seg, frac, i, theta, length, s, SHAFT_ONLY)
    if b > m:
        keep_clear(FP, S, seg, frac, i, theta, length, s, b)
        return True
    return False


@_inline
def side_candidate(C, theta, tip_gap, surface_angle_at_tip):
    """A shaft that may touch: any on a non-concave surface; on a concave one, one not above the tangent."""
    if C[CONCAVE] == 0.0:
        return True
    above = math.sin(theta - surface_angle_at_tip) > 0
    return not (above and tip_gap >= 0)


@_inline
def side_force(FP, SP, S, seg, i, s):
    """Force on the surface of a shaft in side contact: K_t |theta - theta0| / r_c along the inward normal."""
    th, r_c = S[i, THETA], S[i, RC]
    x = FP[i, ROOT_X] - r_c * math.cos(th)
    a = world_angle(SP, seg, x, s)
    f = FP[i, K_T] * abs(th - FP[i, REST_ANGLE]) / r_c
    return f * math.sin(a), -f * math.cos(a)


@_inline
def touches_at(FP, SP, seg, frac, i, theta, length, s, r):
    """True if the sample of the shaft at theta nearest r lies below the surface: then clearance (tip or not)
    is < 0 or NaN, never >= 0, since the lowest sample refined is no higher than the lowest sample (9.7)."""
    j = int(round((r / length - frac[0]) / (frac[1] - frac[0])))
    j = min(max(j, 0), frac.size - 1)
    return _shaft_gap(FP, SP, seg, i, math.cos(theta), math.sin(theta), length * frac[j], s) < 0


@_inline
def carry_memo(FP, C, seg, frac, i, s, M):
    """M, fibre i's memo of solve_angle's scans (columns of its row of S from C[SIDE_MEMO]), its bounds
    carried to the step at s (docs/model.md 9.7, "... and from step to step"). Its entries are lower bounds on
    the clearance of the L0 shaft's samples, with the tip, with the root at (px, py) from the surface's origin
    (scratch.memo_layout's ``root``). A sample at a given angle lies at a fixed offset from the root; where the
    root has moved by (dx, dy) relative to the surface, the sample has too, and its clearance has fallen by at
    most |dy| + S |dx| (S the surface's slope bound): every entry is lowered by that. Without a slope bound it
    holds nothing. Which samples it lets clearance skip changes; what clearance returns does not (bit for bit)."""
    _, lows, lowest, root, _ = memo_layout(frac.size)
    ox, oy = offset(seg, s)
    px, py = FP[i, ROOT_X] - ox, FP[i, ROOT_Y] - oy
    if M[0] == M[0] and not (px == M[root] and py == M[root + 1]):
        steep = C[SLOPE_MAX]
        if steep < np.inf:
            fall = abs(py - M[root + 1]) + steep * abs(px - M[root])
            for j in range(1, frac.size + 1):
                M[j] -= fall
            for b in range(lows, lowest):  # each block's lowest bound
                M[b] -= fall
        else:
            M[0] = np.nan
    M[root], M[root + 1] = px, py


@_jit
def solve_angle(FP, SP, S, C, seg, frac, i, theta_from, away, s):
    """The angle nearest theta_from at which the L0 shaft, tip included, just clears the surface.

    Returns (theta, r_contact, free); see SideContact.solve_angle.
    """
    theta0, length = FP[i, REST_ANGLE], FP[i, REST_LENGTH]
    # what each clearance learns of the shaft's samples, carried to the next angle and kept by the fibre for its
    # next step (docs/model.md 9.7)
    at = int(C[SIDE_MEMO])
    M = S[i, at : at + memo_layout(frac.size)[4]]
    carry_memo(FP, C, seg, frac, i, s, M)
    # phi = (theta - theta0) * away >= 0, the turn away from theta0
    phi_from = max((theta_from - theta0) * away, 0.0)
    if phi_from > 0:
        g_from, r_from = clearance(FP, SP, C, seg, frac, i, theta0 + away * phi_from, length, s, WITH_TIP, M)
        if not touches_at(FP, SP, seg, frac, i, theta0, length, s, r_from):
            at_rest = clearance(FP, SP, C, seg, frac, i, theta0, length, s, WITH_TIP, fresh(memo()))[0]
            if at_rest >= 0:
                return theta0, length, True
    else:
        at_rest = clearance(FP, SP, C, seg, frac, i, theta0, length, s, WITH_TIP, M)[0]
        if at_rest >= 0:
            return theta0, length, True
        g_from = at_rest
    # The clearance need not grow with phi (a crest under the shaft), so the root wanted is the one nearest
    # phi_from: walk from phi_from in steps doubling from 1e-3 rad, outwards while the shaft touches there,
    # else inwards, to the first point on the other side, and bracket between the last two points
    outward = g_from < 0
    phi_max = max(1.4, phi_from)  # a shaft turned by up to ~80 deg
    prev, g_prev = phi_from, g_from
    nxt, g_nxt = phi_from, g_from
    walking = g_from != 0
    step = 1e-3
    while walking:
        p = phi_from + step if outward else phi_from - step
        p = min(max(p, 0.0), phi_max)
        g = clearance(FP, SP, C, seg, frac, i, theta0 + away * p, length, s, WITH_TIP, M)[0]
        prev, g_prev = nxt, g_nxt
        nxt, g_nxt = p, g
        crossed = g >= 0 if outward else g <= 0
        stuck = p >= phi_max if outward else p <= 0.0
        walking = not (crossed or stuck)
        step *= 2.0
    # bracket [touching, clear]; a point exactly on the surface (gap 0) is the root itself
    a, b = (prev, nxt) if outward else (nxt, prev)
    fa, fb = (g_prev, g_nxt) if outward else (g_nxt, g_prev)
    phi = a if fa == 0 else b
    if fa != 0 and fb != 0:
        st = il.start(a, b, fa, fb)
        while not il.done(st, 1e-12, 0.0):
            x = il.trial(st)
            st = il.update(st, x, clearance(FP, SP, C, seg, frac, i, theta0 + away * x, length, s, WITH_TIP, M)[0], 0.0,
                           False)  # fmt: skip
        phi = st[1]
    theta = theta0 + away * phi
    r_c = clearance(FP, SP, C, seg, frac, i, theta, length, s, WITH_TIP, M)[1]
    return theta, r_c, False


# -- modes 0 and 1: touching and holding ------------------------------------------------


@_jit
def attach(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, cause):
    """The rest tip touches the surface: held there (mode 1)."""
    ox, _ = offset(seg, s)
    S[i, U] = S[i, REST_X] - ox
    x, y, fx, fy, _, _, _ = held(FP, SP, S, C, seg, i, S[i, U], s)
    transition(S, C, ev, cnt, i, s, STABLE, cause, x, y, 0.0, 0.0, fx, fy)


@_inline
def hold_margin(FP, LP, SP, S, C, seg, i, u, s, banded):
    """The margin a held tip is judged by: the law's, plus the stick tolerance where ``banded`` (just stuck) and
    the force is in the law's slide region (Simulator.hold_margin)."""
    _, _, _, _, n, t, peel = held(FP, SP, S, C, seg, i, u, s)
    return banded_margin(LP, C, n, t, peel, banded)


@_inline
def banded_margin(LP, C, n, t, peel, banded):
    """hold_margin of a tip with force (n, t) and peel angle ``peel``."""
    m = effect_margin(LP, C, n, t, peel)
    if banded and n >= k_slide_floor(LP, peel):
        m = m + C[STICK_TOL]
    return m


@_jit
def buckling(FP, SP, S, C, seg, ev, cnt, i, s0, s1, u0, u1):
    """A buckling onset or release event if the tip crossed the Euler load on [s0, s1] (placed by
    linear interpolation of the axial excess, docs/model.md 9.8)."""
    if C[BUCKLING_ON] == 0.0:
        return
    onset = FP[i, 6]
    e1 = tip_at(FP, SP, S, C, seg, i, u1, s1)[8] - FP[i, REST_LENGTH] - onset
    now = e1 < 0
    if now == (S[i, BUCKLED] != 0.0):
        return
    e0 = tip_at(FP, SP, S, C, seg, i, u0, s0)[8] - FP[i, REST_LENGTH] - onset
    w = min(max(e0 / (e0 - e1 if e0 != e1 else 1.0), 0.0), 1.0)
    s = s0 + w * (s1 - s0)
    u = u0 + w * (u1 - u0)
    x, y, fx, fy, _, _, _, _, _ = tip_at(FP, SP, S, C, seg, i, u, s)
    m = S[i, MODE]
    emit(ev, cnt, i, s, m, m, BUCKLING_ONSET if now else BUCKLING_RELEASE, x, y, fx, fy, fx, fy)
    S[i, BUCKLED] = 1.0 if now else 0.0


@_once
def free(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb):
    """Mode 0: a free fibre until its rest tip or its shaft meets the surface. Returns (again, t)."""
    if S[i, PASSIVE] != 0.0:
        return False, t
    x0, y0 = S[i, REST_X], S[i, REST_Y]
    gap_end = y0 - height(SP, seg, x0, sb)
    embedded = S[i, EMBED] != 0.0
    if embedded and gap_end > 0:
        S[i, EMBED] = 0.0  # the rest tip has come out of the surface
    s_touch = np.inf
    if not embedded and gap_end <= 0:
        g0 = y0 - height(SP, seg, x0, t)
        st = il.start(t, sb, max(g0, TINY), gap_end)
        while not il.done(st, C[S_TOL], C[GAP_TOL]):
            s = il.trial(st)
            st = il.update(st, s, y0 - height(SP, seg, x0, s), C[GAP_TOL], False)
        s_touch = st[1]
    s_side = free_side(FP, SP, S, C, seg, frac, i, t, sb)
    if np.isfinite(s_touch) and s_touch <= s_side:
        attach(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s_touch, TIP_TOUCHED)
        return True, s_touch
    if np.isfinite(s_side):
        enter_side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s_side, FP[i, REST_ANGLE],
                   np.nan, 0.0, 0.0, 0.0)  # fmt: skip
        return True, s_side
    return False, t


@_inline
def free_side(FP, SP, S, C, seg, frac, i, t, sb):
    """Path position where the rest shaft of free fibre i first touches the surface (inf: not this step)."""
    if C[SIDE_ON] == 0.0:
        return np.inf
    theta0, length = FP[i, REST_ANGLE], FP[i, REST_LENGTH]
    x0 = S[i, REST_X]
    tip_gap = S[i, REST_Y] - height(SP, seg, x0, sb)
    if not (side_candidate(C, theta0, tip_gap, world_angle(SP, seg, x0, sb)) and S[i, EMBED] == 0.0):
        return np.inf
    if shaft_clear(FP, SP, S, C, seg, frac, i, theta0, length, sb):
        return np.inf
    M = memo()  # scratch for clearance (nothing carried: each call's shaft is another)
    gap_end = clearance(FP, SP, C, seg, frac, i, theta0, length, sb, SHAFT_ONLY, fresh(M))[0]
    if not gap_end <= 0:
        keep_clear(FP, S, seg, frac, i, theta0, length, sb, gap_end)  # no sample is lower (9.3)
        return np.inf
    g0 = clearance(FP, SP, C, seg, frac, i, theta0, length, t, SHAFT_ONLY, fresh(M))[0]
    if g0 <= 0:
        return t
    st = il.start(t, sb, max(g0, TINY), gap_end)
    while not il.done(st, C[S_TOL], 0.0):
        s = il.trial(st)
        st = il.update(
            st, s, clearance(FP, SP, C, seg, frac, i, theta0, length, s, SHAFT_ONLY, fresh(M))[0], 0.0, False
        )
    return st[1]


@_once
def hold(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb):
    """Mode 1: a held tip until its force leaves the hold region; the first boundary crossed decides."""
    t0, u = t, S[i, U]
    banded = S[i, STUCK] != 0.0
    mid = 0.5 * (t0 + sb)
    # the tip at t0 costs nothing where it was the last one evaluated (a tip that has just re-engaged)
    tip_0 = tip_at(FP, SP, S, C, seg, i, u, t0) if remembers(S, seg, i, u, t0) else NO_TIP
    tip_mid = tip_at(FP, SP, S, C, seg, i, u, mid)
    m_mid = banded_margin(LP, C, tip_mid[4], tip_mid[5], tip_mid[6], banded)
    first_half = m_mid < 0
    # the end is needed only where the middle is still inside (a crossing in the first half decides)
    tip_end, m_end = NO_TIP, -1.0
    if not first_half:
        tip_end = tip_at(FP, SP, S, C, seg, i, u, sb)
        m_end = banded_margin(LP, C, tip_end[4], tip_end[5], tip_end[6], banded)
    if not (first_half or m_end < 0):
        buckling(FP, SP, S, C, seg, ev, cnt, i, t0, sb, u, u)
        return False, t
    # a held tip starts inside or on the envelope: the margin at t0 is >= 0 up to rounding (it is
    # needed only when the crossing is in the first half)
    if first_half:
        if tip_0[0] != tip_0[0]:
            tip_0 = tip_at(FP, SP, S, C, seg, i, u, t0)
        a, fa, tip_a = t0, max(banded_margin(LP, C, tip_0[4], tip_0[5], tip_0[6], banded), TINY), tip_0
        b, fb, tip_b = mid, m_mid, tip_mid
    else:
        a, fa, tip_a = mid, max(m_mid, TINY), tip_mid
        b, fb, tip_b = sb, m_end, tip_end
    st = il.start(a, b, fa, fb)
    while not il.done(st, C[S_TOL], C[FORCE_TOL]):
        s = il.trial(st)
        tip = tip_at(FP, SP, S, C, seg, i, u, s)
        st = il.update(st, s, banded_margin(LP, C, tip[4], tip[5], tip[6], banded), C[FORCE_TOL], False)
        if st[6] > 0:  # the bracket's end that moved (il.update's last mover): keep the tip there
            tip_b = tip
        else:
            tip_a = tip
    lo, hi = st[0], st[1]
    S[i, STUCK] = 0.0
    remember(S, seg, i, u, lo, tip_a)  # what buckling asks for, evaluated already
    buckling(FP, SP, S, C, seg, ev, cnt, i, t0, lo, u, u)
    # the state just past the crossing: within the force tolerance of the boundary, or the path tolerance of the last
    # state found inside (il.done), which may lie up to half the step before it (a margin that jumps)
    remember(S, seg, i, u, hi, tip_b)
    x, y, fx, fy, n, tt, peel = held(FP, SP, S, C, seg, i, u, hi)
    # through the floor: the tip was on its slide side (F_n >= floor) at the last state found inside (reengage)
    through = 1.0 if not (tip_a[4] < k_slide_floor(LP, tip_a[6])) else 0.0
    if C[SLIDING_ON] != 0.0 and not (n < k_slide_floor(LP, peel)):
        lower, upper = k_shear_limits(LP, n, peel)
        law_dir = 1.0 if tt > 0.5 * (lower + upper) else -1.0
        S[i, SDIR] = law_dir * C[LEAN]
        S[i, WALKING] = 0.0
        transition(S, C, ev, cnt, i, hi, SLIDING, FRICTION_LIMIT, x, y, fx, fy, fx, fy)
    elif walks_from_the_corner(FP, LP, SP, S, C, seg, i, u, hi, through):
        # past its peel curve against its lean where its fibre would press it back: it walks along the curve, as a tip
        # slid through that corner does (slide, S[WALKING])
        S[i, SDIR] = -C[LEAN]
        S[i, WALKING] = ON_THE_CURVE
        transition(S, C, ev, cnt, i, hi, SLIDING, PEELING, x, y, fx, fy, fx, fy)
    elif walks_along_the_floor(FP, LP, SP, S, C, seg, i, u, hi, through):
        # through its floor at the jump of its region, where its release would leave it pressed back with a shear its
        # law holds: it walks along the floor, its contact moving as its peels and re-adhesions would move it
        S[i, SDIR] = floor_walk_direction(FP, LP, SP, S, C, seg, i, u, hi)
        S[i, WALKING] = AT_THE_FLOOR
        transition(S, C, ev, cnt, i, hi, SLIDING, PEELING, x, y, fx, fy, fx, fy)
    else:
        detach(FP, LP, SP, S, C, seg, frac, ev, cnt, i, hi, x, y, fx, fy, through)
    return True, hi


# -- mode 2: sliding ------------------------------------------------------------------------


@_inline
def slide_state(FP, LP, SP, S, C, seg, i, u, s, law_dir):
    """(shear excess past the limit slid against, normal force above the slide floor) of a tip held at u.

    A tip that has slid through the corner of its region at the floor (S[WALKING], set by slide) slides on below the
    floor along the region's boundary: its excess is the law's margin, negated (on either side of the floor, so that a
    search along u that crosses the floor sees no jump; at the limit slid against the two agree), and it leaves the
    surface only where its fibre, at its rest length, would no longer press it back on: (-margin, max(F_n, pressed_back)
    - floor) (docs/model.md 9.6, "A slide through the corner of a region continuous at its floor")."""
    _, _, _, _, n, t, peel, theta, _ = tip_at(FP, SP, S, C, seg, i, u, s)
    floor = k_slide_floor(LP, peel)
    if S[i, WALKING] == AT_THE_FLOOR:  # the effect's margin, negated: at the jump, F_n - floor (9.6, at the floor)
        n_rest, t_rest = rest_force(FP, S, C, i, theta)
        on = max(n - floor, n_rest - floor)  # pressed_back's normal force, as on the curve
        return -effect_margin(LP, C, n, t, peel), min(on, floor_release(LP, C, n, t, n_rest, t_rest))
    if S[i, WALKING] != 0.0:  # the margin above the floor too, so that the excess is continuous across it
        if C[SLIDING_ON] != 0.0 and n > floor - C[FORCE_TOL] and held_at_the_corner(LP, C, floor, peel):
            # where the region jumps outward at the corner the law's margin is not continuous there: the curve's, just
            # below the floor, continued above it, so that the walk's slide stops on its branch and not at the floor's
            # jump (docs/model.md 9.6, "The same corners with sliding on")
            margin = margin_below_floor(LP, C, floor, t, peel)
        else:
            margin = k_hold_margin(LP, n, t, peel)
        return -margin, max(n - floor, pressed_back(FP, S, C, i, theta) - floor)
    lower, upper = k_shear_limits(LP, n, peel)
    return (t - upper if law_dir > 0 else lower - t), n - floor


@_inline
def slides_through_the_corner(FP, LP, SP, S, C, seg, i, u, s, law_dir):
    """True for a sliding tip held at u at s, just past its slide floor on its lower limit (against the lean: F_t =
    -F(pi) for Kendall's default), that slides on below the floor rather than detaching: that limit meets its region's
    boundary at the floor (walks_on), and its fibre, its axial load released, would press it back onto the surface
    (pressed_back above the floor), where it would re-engage (re-attachment on) (docs/model.md 9.6, "A slide through
    the corner of a region continuous at its floor")."""
    if C[REATTACH_ON] == 0.0 or law_dir > 0:  # the lower limit only, against the lean (9.6: why)
        return False
    _, _, _, _, _, _, peel, theta, _ = tip_at(FP, SP, S, C, seg, i, u, s)
    return walks_on(LP, C, peel, law_dir) and pressed_back(FP, S, C, i, theta) > k_slide_floor(LP, peel)


@_once
def walks_from_the_corner(FP, LP, SP, S, C, seg, i, u, s, through):
    """True for a held tip at u at s, just past its region's boundary, that walks along that boundary rather than
    detaching (docs/model.md 9.6, "A held tip at the reverse corner"): it left through its law's boundary below the
    slide floor (there the effect's margin is the law's: not through the floor, 9.6's jump), against the lean
    (F_t < 0), where the lower limit meets that boundary at the floor and the region goes on below it (walks_on), and
    its fibre at its rest length would press it back onto the surface (pressed_back above the floor), where it would
    re-engage (re-attachment on): slides_through_the_corner's conditions, for a tip that friction holds. Where its
    walk, back at the floor, is one friction holds there (held_at_the_corner: sliding off, or a region that jumps
    outward at that corner, as with compression_shear = "max"), the lower limit need not meet that boundary: the region
    goes on below the floor and the release removes at most F(pi/2) (floor_release). With sliding on, where the region
    jumps outward at the corner, a tip on its slide side at the last state found inside (``through``) with a shear its
    law does not hold just below the floor left through the floor, not through its curve."""
    _, _, _, _, n, t, peel, theta, _ = tip_at(FP, SP, S, C, seg, i, u, s)
    floor = k_slide_floor(LP, peel)
    if not (n < floor and t < 0.0 and k_hold_margin(LP, n, t, peel) >= n - floor):
        return False
    # with sliding on, where the region jumps outward at the corner (held_at_the_corner), the law's margin jumps at
    # the floor, so the test above cannot tell the floor from the curve near the corner: a tip on its slide side at
    # the last state found inside (through) whose shear its law does not hold just below the floor (to twice the
    # force tolerance) left through the floor (docs/model.md 9.6, "Held at the corner and off through the floor")
    if C[SLIDING_ON] != 0.0 and through != 0.0 and held_at_the_corner(LP, C, floor, peel):
        if not margin_below_floor(LP, C, floor, t, peel) > 2.0 * C[FORCE_TOL]:
            return False
    if slides_through_the_corner(FP, LP, SP, S, C, seg, i, u, s, -1.0):  # the same tip again: tip_at's memo
        return True
    # where friction holds the tip at the corner above the floor (sliding off: every shear holds there, 9.11; sliding
    # on: the lower limit at the floor lies beyond the region just below it), the compressive limits play no part in
    # the walk: what is asked of the region is that it goes on below the floor, and of the release that it removes no
    # more than F(pi/2), the largest force of this part of the peel curve with the defaults (floor_release)
    # (docs/model.md 9.6, "A held tip at the reverse corner", and "The same corners with sliding on")
    if C[REATTACH_ON] == 0.0 or not goes_on_below(LP, C, floor, peel) or not held_at_the_corner(LP, C, floor, peel):
        return False
    n_rest, t_rest = rest_force(FP, S, C, i, theta)
    return n_rest > floor and floor_release(LP, C, n, t, n_rest, t_rest) >= 0.0


@_inline
def walks_on(LP, C, peel, law_dir):
    """True where the shear limit a tip slides against (law_dir: +1 the upper, -1 the lower) lies, at the slide floor,
    on the boundary of its region just below the floor (the law's margin there within twice the force tolerance of
    zero), and the region goes on below the floor (its margin at zero shear above twice the force tolerance): the
    region is continuous at that corner, as Kendall's default envelope is at F_t = -F(pi) and F_t = F_max
    (docs/model.md 9.6, "A slide through the corner of a region continuous at its floor")."""
    floor = k_slide_floor(LP, peel)
    if not goes_on_below(LP, C, floor, peel):
        return False
    lower, upper = k_shear_limits(LP, floor, peel)
    return abs(margin_below_floor(LP, C, floor, upper if law_dir > 0 else lower, peel)) <= 2.0 * C[FORCE_TOL]


@_inline
def held_at_the_corner(LP, C, floor, peel):
    """True where friction holds, just above the slide floor, a tip that its walk along the boundary below the floor
    brings back to the floor against its lean: with sliding off (every shear holds above the floor, 9.11), or where
    the lower limit at the floor lies outside the region just below it (not_held_below), so that the region jumps
    outward at that corner and the shear at which the boundary below arrives is inside the limits above
    (compression_shear = "max": -F_max above, -F(pi) below). Not where the lower limit meets that boundary (walks_on:
    the defaults), where the walk slides on along it (docs/model.md 9.6, "The same corners with sliding on")."""
    if C[SLIDING_ON] == 0.0:
        return True
    lower, _ = k_shear_limits(LP, floor, peel)
    return not_held_below(LP, C, floor, lower, peel)


@_once
def back_at_the_corner(FP, LP, SP, S, C, seg, i, u, s):
    """True for a walking tip whose slide ends at u at s on or above its floor where held_at_the_corner's derivation
    has it: at the corner, its normal force at the floor (within the stick tolerance: the walk's branch reaches the
    floor continuously, located to the path tolerance), its shear against the lean where the peel curve just below
    ends (the law's margin there within the stick tolerance) and inside its region above (docs/model.md 9.6, "The same
    corners with sliding on")."""
    _, _, _, _, n, t, peel, _, _ = tip_at(FP, SP, S, C, seg, i, u, s)
    floor = k_slide_floor(LP, peel)
    return (
        n - floor <= C[STICK_TOL]
        and t < 0.0
        and abs(margin_below_floor(LP, C, floor, t, peel)) <= C[STICK_TOL]
        and k_hold_margin(LP, n, t, peel) >= -C[STICK_TOL]
    )


@_inline
def margin_below_floor(LP, C, floor, t, peel):
    """The law's margin at shear t just below its slide floor, at F_n = floor - force_tol: where the rules ask what
    the region is below the floor (docs/model.md 9.6; sliding off changes nothing there)."""
    return k_hold_margin(LP, floor - C[FORCE_TOL], t, peel)


@_inline
def goes_on_below(LP, C, floor, peel):
    """True where the region goes on below the floor: it holds no shear just below it by more than twice the force
    tolerance (not JKR, whose region ends at its floor)."""
    return margin_below_floor(LP, C, floor, 0.0, peel) > 2.0 * C[FORCE_TOL]


@_inline
def not_held_below(LP, C, floor, t, peel):
    """True where the region goes on below the floor but not at shear t (outside by more than twice the force
    tolerance there): a tip with that shear leaves its region as soon as its normal force falls past the floor."""
    return margin_below_floor(LP, C, floor, t, peel) < -2.0 * C[FORCE_TOL] and goes_on_below(LP, C, floor, peel)


@_inline
def pressed_back(FP, S, C, i, theta):
    """The normal force on the surface of fibre i at its rest length along its angle theta, where its swing-back
    starts (9.6), resolved at the surface under the last tip evaluated (tip_at): > 0 where the fibre, its axial load
    released, pushes its tip into the surface, so that its swing-back meets the surface at once."""
    return rest_force(FP, S, C, i, theta)[0]


@_inline
def rest_force(FP, S, C, i, theta):
    """(normal, tangential) in the law's frame (law_frame) of fibre i at its rest length along its angle theta, where
    its swing-back starts (9.6), at the surface under the last tip evaluated (tip_at): what its release leaves on a tip
    it puts back on the surface at once (pressed_back's force, its shear too)."""
    length = FP[i, REST_LENGTH]
    x, y = FP[i, ROOT_X] - length * math.cos(theta), FP[i, ROOT_Y] - length * math.sin(theta)
    fx, fy, _, _ = k_tip_state(FP, i, x, y)
    c, sn = S[i, SURFACE_COS], S[i, SURFACE_SIN]
    t = fx * c + fy * sn
    return fx * sn - fy * c, (t if C[LEAN] > 0 else -t)


@_once
def walks_along_the_floor(FP, LP, SP, S, C, seg, i, u, s, through):
    """True for a held tip at u at s, just past its slide floor, that walks along its floor rather than detaching
    (docs/model.md 9.6, "A held tip at the floor with more shear than its law holds below it"): it left through the
    floor (``through``: on its slide side just before) at a jump of its region, where the law's margin is below
    F_n - floor (with sliding off: the effect's margin is F_n - floor, not the law's), and its shear is one its law does
    not hold just below the floor, where the region goes on (the law's margins at F_n = floor - force_tol, as in
    peels_again_at_the_floor); with sliding on, where the jump is the law's own, only against the lean at a corner where
    the region jumps outward (held_at_the_corner; 9.6, "The same corners with sliding on"); and its fibre at its rest
    length along its current angle would press it back onto the surface with a shear its law holds there (rest_force;
    a release that keeps the shear is 9.6's re-engagement rule's), with re-attachment on."""
    if C[REATTACH_ON] == 0.0 or through == 0.0:
        return False
    _, _, _, _, n, t, peel, theta, _ = tip_at(FP, SP, S, C, seg, i, u, s)
    floor = k_slide_floor(LP, peel)
    if not (n < floor and k_hold_margin(LP, n, t, peel) < n - floor):
        return False
    if not not_held_below(LP, C, floor, t, peel):
        return False
    # with sliding on the jump is the law's own: taken at the reverse corner only, where the region jumps outward
    # against the lean (held_at_the_corner; docs/model.md 9.6, "The same corners with sliding on")
    if C[SLIDING_ON] != 0.0 and not (t < 0.0 and held_at_the_corner(LP, C, floor, peel)):
        return False
    n_rest, t_rest = rest_force(FP, S, C, i, theta)
    if not (n_rest > floor and margin_below_floor(LP, C, floor, t_rest, peel) >= -2.0 * C[FORCE_TOL]):
        return False
    return floor_release(LP, C, n, t, n_rest, t_rest) >= 0.0


#: the peel angle at which normal_pull asks the law: a pull normal to the surface
RIGHT_ANGLE = 0.5 * math.pi


@_inline
def normal_pull(LP, C):
    """The largest pull normal to the surface, with no shear, that the law holds below its floor at a peel angle of
    pi/2: F(pi/2) for Kendall, whatever its compressive options. Along F_t = 0 below the floor the law's margin is
    F(pi/2) - |F_n| where the peel curve binds, and no more than a compressive limit where that binds (F(pi) with the
    defaults), so a few steps x <- x + margin(floor - x) from the floor reach it (two with Kendall's options)."""
    floor = k_slide_floor(LP, RIGHT_ANGLE)
    x = C[FORCE_TOL]
    for _ in range(8):
        m = k_hold_margin(LP, floor - x, 0.0, RIGHT_ANGLE)
        if not m > C[FORCE_TOL]:
            break
        x = x + m
    return x


@_inline
def floor_release(LP, C, n, t, n_rest, t_rest):
    """How far the force a release of a held tip would remove, its force (n, t) less its fibre's at its rest length
    (n_rest, t_rest), is below the law's pull normal to the surface (normal_pull: F(pi/2), about 2 F(pi)): >= 0 where
    a walk stands for its peels and re-adhesions, < 0 where the release is the ordinary stick-peel the model resolves
    (docs/model.md 9.6, "A held tip at the floor")."""
    return normal_pull(LP, C) - math.hypot(n - n_rest, t - t_rest)


#: the step along u over which a floor walk's direction is judged, m (floor_walk_direction)
FLOOR_WALK_PROBE = 1e-12


@_once
def floor_walk_direction(FP, LP, SP, S, C, seg, i, u, s):
    """The direction along u (+-1) in which a tip at u at s, just past its floor at the jump (walks_along_the_floor), is
    back at the floor soonest: that in which its normal force rises, judged FLOOR_WALK_PROBE either side (the side its
    peels' landings lie on, 9.6)."""
    n_plus = tip_at(FP, SP, S, C, seg, i, u + FLOOR_WALK_PROBE, s)[4]
    n_minus = tip_at(FP, SP, S, C, seg, i, u - FLOOR_WALK_PROBE, s)[4]
    return 1.0 if n_plus >= n_minus else -1.0


@_inline
def slide_excess(FP, LP, SP, S, C, seg, i, u, s, law_dir):
    """How far a tip held at u is past the shear limit it slides against (> 0: past)."""
    return slide_state(FP, LP, SP, S, C, seg, i, u, s, law_dir)[0]


@_inline
def _slides_on(e, m, watch):
    """> 0 while a sliding tip slides on (and, watched, stays above the floor)."""
    return min(e, m) if watch else e


@_jit
def slide_end(FP, LP, SP, S, C, seg, i, u0, s):
    """Where a tip sliding from u0 stops at s, and how (Simulator.slide_end).

    The slide goes along u in the direction of the shear excess until the first of: its force back on
    the limit it pushes against (a hold), or its normal force down to the slide floor (a detachment on
    the way); the floor is watched only where the slide starts above it. Returns (u, v, found):
    v = (F_n - floor) - max(excess, 0) at u, >= 0 where the slide ends held, < 0 where it ends at the
    floor; ``found`` is False where neither comes within a fibre length (u = u0).
    """
    direction = S[i, SDIR]
    law_dir = direction * C[LEAN]
    e0, m0 = slide_state(FP, LP, SP, S, C, seg, i, u0, s, law_dir)
    if not e0 > 0:
        return u0, m0 - max(e0, 0.0), True
    watch = m0 > 0
    # a secant from a first trial step of e0 / K_a predicts the root; bracket it from there
    trial = e0 / FP[i, K_A]
    u1 = u0 + direction * trial
    e1, m1 = slide_state(FP, LP, SP, S, C, seg, i, u1, s, law_dir)
    h1 = _slides_on(e1, m1, watch)
    a, fa, b, fb = u0, _slides_on(e0, m0, watch), u1, h1
    found = h1 <= 0
    if not found:
        drop = (e0 - e1) / trial  # excess lost per metre of slide
        guess = 1.2 * e1 / drop if drop > 0 else 4 * trial
        a, fa = u1, h1
        # expand_bracket: walk on in growing steps until the function changes sign
        limit = C[MAX_L0]
        step = min(max(guess, 1e-300), limit)
        while True:
            x = u1 + direction * step
            ex, mx = slide_state(FP, LP, SP, S, C, seg, i, x, s, law_dir)
            fx = _slides_on(ex, mx, watch)
            b, fb = x, fx
            if il.sign(fx) != il.sign(h1):
                found = True
                break
            if not step < limit:
                break
            step = min(step * 4.0, limit)
    if not found:
        # growing steps can step over the stretch where the tip is back on its limit (a crest): a second
        # look at uniform steps over a fibre length, from u0, for the first change of sign (Simulator.slide_end)
        n_scan = int(C[SLIDE_SCAN])
        h = C[MAX_L0] / n_scan
        a, fa = u0, _slides_on(e0, m0, watch)
        for j in range(1, n_scan + 1):
            x = u0 + direction * (h * j)
            ex, mx = slide_state(FP, LP, SP, S, C, seg, i, x, s, law_dir)
            fx = _slides_on(ex, mx, watch)
            if il.sign(fx) != il.sign(fa):
                b, fb = x, fx
                found = True
                break
            a, fa = x, fx
    if not found:  # no hold within a fibre length: the tip stays, and the caller releases it
        return u0, -max(e0, TINY), False
    st = il.start(a, b, fa, fb)
    while not il.done(st, C[U_TOL], C[FORCE_TOL]):
        x = il.trial(st)
        ex, mx = slide_state(FP, LP, SP, S, C, seg, i, x, s, law_dir)
        st = il.update(st, x, _slides_on(ex, mx, watch), C[FORCE_TOL], True)
    u = st[1]
    e, m = slide_state(FP, LP, SP, S, C, seg, i, u, s, law_dir)
    return u, m - max(e, 0.0), True


@_once
def follows_its_branch(FP, LP, SP, S, C, seg, i, t0, target, u0, u_end):
    """True where the slide of a tip walking along its floor (walks_along_the_floor) from u0 at t0 to u_end at target
    ends where the same slide taken in two halves does (to the stick tolerance in force, both found): from u0 to the
    round's middle, and from there to target. A slide that stays on the walk's branch u*(s) does; one whose growing
    steps (9.5) went past the branch to another root does not (docs/model.md 9.6, "A held tip at the floor")."""
    middle = 0.5 * (t0 + target)
    u_mid, _, found_mid = slide_end(FP, LP, SP, S, C, seg, i, u0, middle)
    if not found_mid:
        return False
    u_two, _, found_two = slide_end(FP, LP, SP, S, C, seg, i, u_mid, target)
    if not found_two:
        return False
    fx_one, fy_one = tip_at(FP, SP, S, C, seg, i, u_end, target)[2:4]
    fx_two, fy_two = tip_at(FP, SP, S, C, seg, i, u_two, target)[2:4]
    return math.hypot(fx_two - fx_one, fy_two - fy_one) <= C[STICK_TOL]


@_once
def slide(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb):
    """Mode 2: the tip is kept on the envelope boundary until it detaches or its force is back inside
    (to the step's end if the held tip would pass its limit at the middle and at
    the end of the rest of the step, else to the middle; hysteresis of the stick tolerance)."""
    t0, u0 = t, S[i, U]
    mid = 0.5 * (t0 + sb)
    law_dir = S[i, SDIR] * C[LEAN]
    past_mid = slide_excess(FP, LP, SP, S, C, seg, i, u0, mid, law_dir) > -C[STICK_TOL]
    if not past_mid:
        x, y, fx, fy, _, _, _ = held(FP, SP, S, C, seg, i, u0, t0)
        px, py = fx, fy
        if slide_excess(FP, LP, SP, S, C, seg, i, u0, t0, law_dir) > C[FORCE_TOL]:
            # a tip that has only just crossed its limit (outside it at the start: the edge of the
            # hysteresis band) is slid back onto it before it holds, so that it holds inside
            u_back, _, _ = slide_end(FP, LP, SP, S, C, seg, i, u0, t0)
            buckling(FP, SP, S, C, seg, ev, cnt, i, t0, t0, u0, u_back)
            S[i, U] = u_back
            x, y, px, py, _, _, _ = held(FP, SP, S, C, seg, i, u_back, t0)
        S[i, STUCK] = 1.0
        S[i, WALKING] = 0.0
        transition(S, C, ev, cnt, i, t0, STABLE, LIMIT_HOLDS, x, y, fx, fy, px, py)
        return True, t
    past_end = slide_excess(FP, LP, SP, S, C, seg, i, u0, sb, law_dir) > -C[STICK_TOL]
    target = sb if past_end else mid
    u_end, v_end, found = slide_end(FP, LP, SP, S, C, seg, i, u0, target)
    while S[i, WALKING] != 0.0 and found and v_end < 0 and target - t0 > C[S_TOL]:
        e_from = slide_excess(FP, LP, SP, S, C, seg, i, u0, target, law_dir)
        if not slide_excess(FP, LP, SP, S, C, seg, i, u_end, target, law_dir) > e_from + C[FORCE_TOL]:
            break
        # a walk whose round's slide reaches the floor further outside its region than where it set out has left its
        # branch (its growing steps went past where the tip is back on it): the round is halved until its slide stays
        # on the branch (docs/model.md 9.6, "A held tip at the reverse corner")
        target = 0.5 * (t0 + target)
        past_end = False
        u_end, v_end, found = slide_end(FP, LP, SP, S, C, seg, i, u0, target)
    while S[i, WALKING] == AT_THE_FLOOR and found and target - t0 > C[S_TOL]:
        if follows_its_branch(FP, LP, SP, S, C, seg, i, t0, target, u0, u_end):
            break
        # a walk along the floor whose round's slide ends elsewhere than the same slide taken in two halves has jumped
        # to another branch (its growing steps went past a window a few nanometres wide where the tip is back at the
        # floor): the round is halved until the two agree (docs/model.md 9.6, "A held tip at the floor")
        target = 0.5 * (t0 + target)
        past_end = False
        u_end, v_end, found = slide_end(FP, LP, SP, S, C, seg, i, u0, target)
    if not found and S[i, WALKING] != 0.0:
        # a tip sliding below its floor along its region's boundary (slides_through_the_corner) whose boundary is no
        # longer within reach along u at the round's end: that branch has ended (folded) within the round, and the
        # tip peels where it ends, the last path position at which the slide from u0 still finds its boundary
        # (bisection; docs/model.md 9.6, "A slide through the corner of a region continuous at its floor")
        lo, hi, u_lo = t0, target, u0
        while hi - lo > C[S_TOL]:
            s = 0.5 * (lo + hi)
            u_s, v_s, found_s = slide_end(FP, LP, SP, S, C, seg, i, u0, s)
            if found_s and not (v_s < 0):
                lo, u_lo = s, u_s
            else:
                hi = s
        return peels_after_its_slide(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t0, u0, lo, u_lo)
    if not found:
        # neither a hold nor the floor within a fibre length (a steep flank): it slides off,
        # released where the slide began (counted in diagnostics.slid_off)
        x0, y0, fx0, fy0, _, _, _ = held(FP, SP, S, C, seg, i, u0, t0)
        cnt[SLID_OFF] += 1
        detach(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t0, x0, y0, fx0, fy0, 0.0)
        return True, t
    if not (v_end < 0):
        if S[i, WALKING] == ON_THE_CURVE:
            _, _, _, _, n_end, _, peel_end = held(FP, SP, S, C, seg, i, u_end, target)
            floor_end = k_slide_floor(LP, peel_end)
            if not n_end < floor_end and held_at_the_corner(LP, C, floor_end, peel_end):
                # back above the floor, where friction holds it
                return held_again_at_the_floor(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t0, target, u0, u_end)
        buckling(FP, SP, S, C, seg, ev, cnt, i, t0, target, u0, u_end)
        S[i, U] = u_end
        if S[i, WALKING] == ON_THE_CURVE:
            _, _, _, _, n_end, _, peel_end = held(FP, SP, S, C, seg, i, u_end, target)
            if not n_end < k_slide_floor(LP, peel_end):
                S[i, WALKING] = 0.0  # back above the floor: a slide on its shear limit again
        if not past_end:  # the rest of the step in another round
            return True, target
        return False, t
    # the slide ended at the floor, not at a hold: it detached on the way; locate where in s
    g0 = max(slide_state(FP, LP, SP, S, C, seg, i, u0, t0, law_dir)[1], TINY)
    st = il.start(t0, target, g0, v_end)
    while not il.done(st, C[S_TOL], C[FORCE_TOL]):
        s = il.trial(st)
        st = il.update(st, s, slide_end(FP, LP, SP, S, C, seg, i, u0, s)[1], C[FORCE_TOL], False)
    hi = st[1]
    if st[3] < -C[FORCE_TOL]:
        # the floor was found off the limit, on states the tip passes only in a snap: slid again from
        # where the tip is at lo, on its limit, over the bracket's width
        u_lo = slide_end(FP, LP, SP, S, C, seg, i, u0, st[0])[0]
        u_hi, v_hi, _ = slide_end(FP, LP, SP, S, C, seg, i, u_lo, hi)
        if v_hi >= C[FORCE_TOL]:  # the floor lay on states the tip never passes: it slides on from hi
            buckling(FP, SP, S, C, seg, ev, cnt, i, t0, hi, u0, u_hi)
            S[i, U] = u_hi
            return True, hi
    else:
        u_hi = slide_end(FP, LP, SP, S, C, seg, i, u0, hi)[0]  # just past the floor, as for a held tip
        if S[i, WALKING] == 0.0 and slides_through_the_corner(FP, LP, SP, S, C, seg, i, u_hi, hi, law_dir):
            # on its limit at the floor, where the region goes on below it: it slides on, along its boundary
            buckling(FP, SP, S, C, seg, ev, cnt, i, t0, hi, u0, u_hi)
            S[i, U] = u_hi
            S[i, WALKING] = ON_THE_CURVE
            return True, hi
    return peels_after_its_slide(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t0, u0, hi, u_hi)  # it reached the floor


@_inline
def peels_after_its_slide(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t0, u0, s, u):
    """A tip slid from u0 at t0 to u at s that peels there (2 -> 3): its buckling along the slide, the tip left at u,
    its detachment (docs/model.md 9.5, 9.6). Returns advance's (again, t)."""
    x, y, fx, fy, _, _, _ = held(FP, SP, S, C, seg, i, u, s)
    buckling(FP, SP, S, C, seg, ev, cnt, i, t0, s, u0, u)
    S[i, U] = u
    detach(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, x, y, fx, fy, 1.0)
    return True, s


@_once
def held_again_at_the_floor(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t0, target, u0, u_end):
    """A tip walking below its floor (walks_from_the_corner) whose round from (u0, t0) ends above the floor, at u_end at
    target, where friction holds it there (held_at_the_corner: sliding off, or a region that jumps outward at that
    corner): its walk came back to the floor within the round, so it is held (mode 1) where it got there, the first
    path position at which its slide from u0 ends on or above the floor (bisection to the path tolerance of 9.2), not
    slid on along its compressive limit; with sliding on, only where it is back at the corner there
    (back_at_the_corner), else it peels where its slide last followed its branch (docs/model.md 9.6, "A held tip at the
    reverse corner", "The same corners with sliding on", conditions 3). Returns advance's (again, t)."""
    lo, hi, u_hi = t0, target, u_end
    while hi - lo > C[S_TOL]:
        s = 0.5 * (lo + hi)
        u_s, _, found_s = slide_end(FP, LP, SP, S, C, seg, i, u0, s)
        _, _, _, _, n_s, _, peel_s = held(FP, SP, S, C, seg, i, u_s, s)
        if found_s and not n_s < k_slide_floor(LP, peel_s):
            hi, u_hi = s, u_s
        else:
            lo = s
    if C[SLIDING_ON] != 0.0 and not back_at_the_corner(FP, LP, SP, S, C, seg, i, u_hi, hi):
        # with sliding on, a round whose slide ends above the floor but not at the corner has left its branch (on a
        # steep crest it found a root a micron along, in compression or with tens of uN of shear): the branch ended
        # within the round, and the tip peels where its slide last followed it below the floor (held there, and where
        # the same slide in two halves ends, as follows_its_branch asks of the floor's walk), as at a fold
        # (docs/model.md 9.6, "The same corners with sliding on": where the walk does not come back to the corner)
        lo, u_lo = t0, u0
        while hi - lo > C[S_TOL]:
            s = 0.5 * (lo + hi)
            u_s, v_s, found_s = slide_end(FP, LP, SP, S, C, seg, i, u0, s)
            _, _, _, _, n_s, _, peel_s = held(FP, SP, S, C, seg, i, u_s, s)
            if (
                found_s
                and v_s >= 0.0
                and n_s < k_slide_floor(LP, peel_s)
                and follows_its_branch(FP, LP, SP, S, C, seg, i, t0, s, u0, u_s)
            ):
                lo, u_lo = s, u_s
            else:
                hi = s
        return peels_after_its_slide(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t0, u0, lo, u_lo)
    x, y, fx, fy, _, _, _ = held(FP, SP, S, C, seg, i, u_hi, hi)
    buckling(FP, SP, S, C, seg, ev, cnt, i, t0, hi, u0, u_hi)
    S[i, U] = u_hi
    S[i, STUCK] = 1.0
    S[i, WALKING] = 0.0
    transition(S, C, ev, cnt, i, hi, STABLE, LIMIT_HOLDS, x, y, fx, fy, fx, fy)
    return True, hi


# -- mode 3: detaching and swinging back -------------------------------------------------------


@_jit
def detach(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, x, y, fx, fy, through):
    """The tip pulls off or peels at s: it retracts to L0 along its current angle and swings back. ``through``
    is 1.0 where it left through its slide floor (on the slide side just before), else 0.0 (reengage)."""
    S[i, WALKING] = 0.0
    transition(S, C, ev, cnt, i, s, DETACHING, ADHESION_LIMIT, x, y, fx, fy, 0.0, 0.0)
    # the shaft's angle: that of the last tip evaluated (tip_at) where that is this one (it is a
    # function of the tip's position only)
    if S[i, MEMO_X] == x and S[i, MEMO_X + 1] == y:
        theta_c = S[i, MEMO_X + 7]
    else:
        theta_c = k_tip_state(FP, i, x, y)[2]
    swing(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, theta_c, through)


@_jit
def swung_back(S, C, ev, cnt, i, s):
    transition(S, C, ev, cnt, i, s, NONE, SWUNG_BACK, S[i, REST_X], S[i, REST_Y], 0.0, 0.0, 0.0, 0.0)


@_inline
def passive_swing(S, C, ev, cnt, i, s):
    """With re-attachment off, a swinging fibre goes back to rest passive (both schemes' swing-back): True if so."""
    if C[REATTACH_ON] == 0.0:
        S[i, PASSIVE] = 1.0
        swung_back(S, C, ev, cnt, i, s)
        return True
    return False


@_inline
def swing_travel(FP, i, theta_c):
    """theta0, L0 and the tip's travel along its arc from theta_c back to theta0 at L0 (eq. 5.2)."""
    theta0, length = FP[i, REST_ANGLE], FP[i, REST_LENGTH]
    return theta0, length, abs(theta0 - theta_c) * length


@_inline
def _swing_tip_gap(FP, SP, seg, i, angle, s):
    length = FP[i, REST_LENGTH]
    return (FP[i, ROOT_Y] - length * math.sin(angle)) - height(SP, seg, FP[i, ROOT_X] - length * math.cos(angle), s)


@_once
def swing(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, theta_c, through):
    """Swing-back from theta_c towards theta0 at L0 (eq. 5.2), sampled every SWEEP of tip travel;
    the tip re-engages where it first meets the surface, unless the shaft touches first (``through``: detach's)."""
    if passive_swing(S, C, ev, cnt, i, s):
        return
    theta0, length, sweep = swing_travel(FP, i, theta_c)
    m = int(min(max(math.ceil(sweep / C[SWEEP]), 2), 4096))
    step = 1.0 / m
    k_tip = m
    g_prev = _swing_tip_gap(FP, SP, seg, i, theta_c + (theta0 - theta_c) * 0.0, s)
    g_last = g_prev
    g_k, g_k1 = 0.0, 0.0
    for j in range(1, m + 1):
        fr = 1.0 if j == m else j * step
        g = _swing_tip_gap(FP, SP, seg, i, theta_c + (theta0 - theta_c) * fr, s)
        g_last = g
        if g <= 0 and g_prev > 0:
            k_tip = j - 1
            g_k, g_k1 = g_prev, g
            break
        g_prev = g
    k_side = sweep_side(FP, SP, C, seg, frac, i, s, theta_c, theta0, m, k_tip)
    if k_side < k_tip:
        fr = 1.0 if k_side == m else k_side * step
        enter_side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s,
                   theta_c + (theta0 - theta_c) * fr, np.nan, 0.0, 0.0, 0.0)  # fmt: skip
        return
    if k_tip < m:
        # re-engagement: refine the angle where the tip meets the surface
        a = theta_c + (theta0 - theta_c) * (k_tip * step)
        b = theta_c + (theta0 - theta_c) * (1.0 if k_tip + 1 == m else (k_tip + 1) * step)
        st = il.start(a, b, g_k, g_k1)
        while not il.done(st, 1e-13, C[GAP_TOL]):
            x = il.trial(st)
            st = il.update(st, x, _swing_tip_gap(FP, SP, seg, i, x, s), C[GAP_TOL], True)
        th_hit = st[1]
        reengage(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s,
                 FP[i, ROOT_X] - length * math.cos(th_hit), through)  # fmt: skip
        return
    S[i, EMBED] = 1.0 if g_last <= 0 else 0.0
    swung_back(S, C, ev, cnt, i, s)


@_jit
def sweep_side(FP, SP, C, seg, frac, i, s, theta_c, theta0, m, k_tip):
    """Index along a swing-back sweep where the shaft first touches the surface before the tip does at
    index ``k_tip`` (m + 1 if it does not).

    On a concave surface a shaft swinging down meets it with its tip first. Otherwise the
    sweep is checked at angles a sixteenth of the surface's feature length of tip travel
    apart, at most 32 (only a touch before the
    tip's decides, so those from k_tip on are not checked)."""
    if C[SIDE_ON] == 0.0 or C[CONCAVE] != 0.0:
        return m + 1
    M = memo()  # scratch for clearance (nothing carried: each call's shaft is another)
    length = FP[i, REST_LENGTH]
    step = 1.0 / m
    travel = abs(theta0 - theta_c) * length
    feature = C[FEATURE] if C[FEATURE] > 0 else (travel if travel > 0 else 1.0)
    count = int(min(max(math.ceil(16 * travel / feature), 1), min(m, 32)))
    # np.unique(np.linspace(m, 1, count).round()): the linspace falls, so it is walked from its end
    # (ascending) and a repeat is one equal to the last; no array is made
    d = (1.0 - m) / (count - 1) if count > 1 else 0.0
    last = -1
    for j in range(count - 1, -1, -1):
        if count == 1:
            k = m
        else:
            k = int(np.rint(1.0 if j == count - 1 else m + j * d))
        if k == last:
            continue
        if k >= k_tip:
            break
        last = k
        fr = 1.0 if k == m else k * step
        theta = theta_c + (theta0 - theta_c) * fr
        if surely_clear(FP, SP, C, seg, frac, i, theta, length, s, SHAFT_ONLY):
            continue
        if clearance(FP, SP, C, seg, frac, i, theta, length, s, SHAFT_ONLY, fresh(M))[0] < 0:
            return k
    return m + 1


@_once
def peels_again_at_the_floor(LP, C, n, t, peel):
    """True for a tip on the slide side of its floor (F_n >= floor) whose shear t the law does not hold just below
    the floor, where the region goes on below its floor (it holds no shear there by more than twice the force
    tolerance) but not at this shear (outside by more than twice the force tolerance): the law's own margins at
    F_n = floor - force_tol (sliding off changes nothing below the floor). Such a tip peels as soon as its normal
    force is back at the floor (docs/model.md 9.6, "A re-engagement that would peel at once")."""
    floor = k_slide_floor(LP, peel)
    if n < floor:
        return False
    return not_held_below(LP, C, floor, t, peel)


@_jit
def reengage(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, x_hit, through):
    """The swinging tip meets the surface at x_hit: it holds (or slides) there unless the law would
    detach it at once, in which case it swings on to rest. A tip that left through its slide floor
    (``through`` 1.0) would also peel at once where it lands held on the slide side of the floor with a shear
    that the law does not hold just below the floor (peels_again_at_the_floor; one the law slides is left to
    the slide's rule, 9.5)."""
    ox, _ = offset(seg, s)
    u = x_hit - ox
    x, y, fx, fy, n, t, peel = held(FP, SP, S, C, seg, i, u, s)
    verdict = classify(LP, n, t, peel)
    if C[SLIDING_ON] == 0.0:
        verdict = 0 if effect_margin(LP, C, n, t, peel) >= 0 else 2
    if through != 0.0 and verdict == 0 and peels_again_at_the_floor(LP, C, n, t, peel):
        verdict = 2
    if verdict == 2:
        S[i, EMBED] = 1.0 if S[i, REST_Y] - height(SP, seg, S[i, REST_X], s) <= 0 else 0.0
        swung_back(S, C, ev, cnt, i, s)
        return
    S[i, U] = u
    transition(S, C, ev, cnt, i, s, STABLE, REENGAGED, x, y, 0.0, 0.0, fx, fy)
    if verdict == 1:
        lower, upper = k_shear_limits(LP, n, peel)
        law_dir = 1.0 if t > upper else -1.0
        S[i, SDIR] = law_dir * C[LEAN]
        S[i, WALKING] = 0.0
        transition(S, C, ev, cnt, i, s, SLIDING, FRICTION_LIMIT, x, y, fx, fy, fx, fy)


# -- mode 4: side contact ---------------------------------------------------------------------


@_jit
def enter_side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, theta_from, x, y, fx, fy):
    """The shaft touches the surface at s: side contact at the angle that just clears it, or tip
    contact if, turned clear, it rests on its tip. (x, y, fx, fy) is the state before; x NaN where
    there is none (a free or swinging shaft: then the contact point, with no force). A flag would be
    a literal argument, and numba would compile the rule once for each value."""
    theta, r_c, is_free = solve_angle(FP, SP, S, C, seg, frac, i, theta_from, S[i, AWAY], s)
    S[i, THETA], S[i, RC] = theta, r_c
    if r_c >= FP[i, REST_LENGTH] and not is_free:
        if side_to_tip(FP, LP, SP, S, C, seg, ev, cnt, i, s):
            return
        # it rests on its tip without adhering (side_to_tip: its law would let it go at once)
        r_c = FP[i, REST_LENGTH]
        S[i, RC] = r_c
    if x != x:
        x = FP[i, ROOT_X] - r_c * math.cos(theta)
        y = FP[i, ROOT_Y] - r_c * math.sin(theta)
        fx = fy = 0.0
    # the force after: that of the shaft at its contact angle (S[THETA], S[RC], set above)
    px, py = side_force(FP, SP, S, seg, i, s)
    transition(S, C, ev, cnt, i, s, SIDE, SHAFT_TOUCHED, x, y, fx, fy, px, py)


@_once
def lets_go_at_once(FP, LP, SP, S, C, seg, i, u, s):
    """True if a tip that comes to rest on the surface at u at s would leave it again at the same s: its law
    says detach there, or says slide and the slide from u at s reaches the slide floor (or finds no hold)
    (docs/model.md 9.7, "A shaft that rests on its tip"). Continuous scheme only."""
    _, _, _, _, n, t, peel = held(FP, SP, S, C, seg, i, u, s)
    if C[SLIDING_ON] == 0.0:
        return effect_margin(LP, C, n, t, peel) < 0
    verdict = classify(LP, n, t, peel)
    if verdict != 1:
        return verdict == 2
    lower, upper = k_shear_limits(LP, n, peel)
    S[i, SDIR] = (1.0 if t > upper else -1.0) * C[LEAN]  # the way it would slide (reengage's rule)
    S[i, WALKING] = 0.0
    _, v, found = slide_end(FP, LP, SP, S, C, seg, i, u, s)
    return not found or v < 0


@_jit
def side_to_tip(FP, LP, SP, S, C, seg, ev, cnt, i, s):
    """The shaft's lowest point against the surface is its tip: held there (mode 1), unless its law would let
    it go at once (lets_go_at_once; continuous scheme): then it rests on its tip without adhering, in side
    contact (docs/model.md 9.7, "A shaft that rests on its tip"). Returns True if it is held."""
    th = S[i, THETA]
    x = FP[i, ROOT_X] - FP[i, REST_LENGTH] * math.cos(th)
    ox, _ = offset(seg, s)
    u = x - ox
    if C[PAPER] == 0.0 and lets_go_at_once(FP, LP, SP, S, C, seg, i, u, s):
        return False
    fxs, fys = 0.0, 0.0
    if S[i, MODE] == SIDE:  # the force the shaft carried until now
        fxs, fys = side_force(FP, SP, S, seg, i, s)
    S[i, U] = u
    xx, yy, fx, fy, _, _, _ = held(FP, SP, S, C, seg, i, S[i, U], s)
    transition(S, C, ev, cnt, i, s, STABLE, TIP_TOUCHED, xx, yy, fxs, fys, fx, fy)
    return True


@_once
def side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb):
    """Mode 4: the shaft rests on the surface until it comes free or its tip touches (at step ends)."""
    theta, r_c, is_free = solve_angle(FP, SP, S, C, seg, frac, i, S[i, THETA], S[i, AWAY], sb)
    fx0, fy0 = side_force(FP, SP, S, seg, i, t)
    if is_free:
        S[i, THETA] = FP[i, REST_ANGLE]
        x = FP[i, ROOT_X] - S[i, RC] * math.cos(S[i, THETA])
        y = FP[i, ROOT_Y] - S[i, RC] * math.sin(S[i, THETA])
        transition(S, C, ev, cnt, i, sb, NONE, SURFACE_LEFT, x, y, fx0, fy0, 0.0, 0.0)
        S[i, EMBED] = 1.0 if S[i, REST_Y] - height(SP, seg, S[i, REST_X], sb) <= 0 else 0.0
        return False, sb
    S[i, THETA], S[i, RC] = theta, r_c
    if r_c >= FP[i, REST_LENGTH]:  # the point of contact has reached the tip: tip contact
        if side_to_tip(FP, LP, SP, S, C, seg, ev, cnt, i, sb):
            return True, sb
        S[i, RC] = FP[i, REST_LENGTH]  # resting on its tip, not adhering (side_to_tip)
    return False, t


@_once
def shaft_check(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sb):
    """A held or sliding tip whose shaft touches the surface by sb goes into side contact (at the step's end)."""
    if C[SIDE_ON] == 0.0:
        return
    x, y, fx, fy, _, _, _, theta, length = tip_at(FP, SP, S, C, seg, i, S[i, U], sb)
    if not side_candidate(C, theta, 0.0, world_angle(SP, seg, x, sb)):
        return
    if shaft_clear(FP, SP, S, C, seg, frac, i, theta, length, sb):
        return
    M = memo()  # scratch for clearance (nothing carried: each call's shaft is another)
    gap = clearance(FP, SP, C, seg, frac, i, theta, length, sb, SHAFT_ONLY, fresh(M))[0]
    if not gap < 0:
        keep_clear(FP, S, seg, frac, i, theta, length, sb, gap)  # no sample is lower (9.3)
        return
    enter_side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sb, theta, x, y, fx, fy)


# -- the paper's discrete scheme (docs/model.md 9.13) ----------------------------------------------
# The same modes and rules, applied once per step at the step's end (no event is located inside a step),
# to a surface sampled every e (the surface kernel is then that of the sampled profile) with every held tip
# on a sample point: G holds the sample positions (the surface frame's x), evenly spaced.

#: sliding moves one tip may make in one step before the paper's scheme stops it (counted, reported)
MAX_SLIDE_MOVES = 20_000


@_inline
def grid_index(G, u):
    """The index of the sample nearest u (SampledSurface.index_of)."""
    n = G.shape[0]
    return min(max(int(np.rint((u - G[0]) / (G[1] - G[0]))), 0), n - 1)


@_inline
def paper_verdict(LP, C, n, t, peel):
    """0 hold, 1 slide, 2 detach: the law's classification, or with sliding off hold or detach only."""
    if C[SLIDING_ON] == 0.0:
        return 0 if effect_margin(LP, C, n, t, peel) >= 0 else 2
    return classify(LP, n, t, peel)


@_jit
def paper_touch(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb):
    """Mode 0 at the step's end: a rest tip below the sampled surface is put on the nearest sample and held;
    else a rest shaft that crosses the surface enters side contact."""
    x0, y0 = S[i, REST_X], S[i, REST_Y]
    gap = y0 - height(SP, seg, x0, sb)
    embedded = S[i, EMBED] != 0.0
    if embedded and gap > 0:
        S[i, EMBED] = 0.0  # the rest tip has come out of the surface
    if not embedded and gap < 0:
        ox, _ = offset(seg, sb)
        S[i, U] = G[grid_index(G, x0 - ox)]
        x, y, fx, fy, _, _, _ = held(FP, SP, S, C, seg, i, S[i, U], sb)
        transition(S, C, ev, cnt, i, sb, STABLE, TIP_TOUCHED, x, y, 0.0, 0.0, fx, fy)
        return
    if np.isfinite(free_side(FP, SP, S, C, seg, frac, i, sb, sb)):
        enter_side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sb, FP[i, REST_ANGLE], np.nan, 0.0, 0.0, 0.0)


@_jit
def paper_judge(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb):
    """Mode 1 at the step's end: the held tip's force against the envelope; it holds, slides (one index at a
    time, paper_slide) or detaches."""
    x, y, fx, fy, n, t, peel = held(FP, SP, S, C, seg, i, S[i, U], sb)
    verdict = paper_verdict(LP, C, n, t, peel)
    if verdict == 1:
        transition(S, C, ev, cnt, i, sb, SLIDING, FRICTION_LIMIT, x, y, fx, fy, fx, fy)
        paper_slide(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb)
    elif verdict == 2:
        paper_detach(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb, x, y, fx, fy)


@_jit
def paper_slide(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb):
    """Mode 2 at the step's end: the tip moves one sample at a time the way its tangential force pulls it
    (n -> n + sgn F_t, docs/model.md 9.13) until the law says hold or detach. A tip that would move straight
    back to the sample it just left is between two samples both outside the envelope: it stops (still
    sliding), and so does one past MAX_SLIDE_MOVES moves; both are counted (cnt[PAPER_OSCILLATIONS])."""
    visited_from = -1  # the index the tip last left
    last_move = 0
    last = G.shape[0] - 1
    for _ in range(MAX_SLIDE_MOVES):
        x, y, fx, fy, n, t, peel = held(FP, SP, S, C, seg, i, S[i, U], sb)
        verdict = paper_verdict(LP, C, n, t, peel)
        if verdict == 0:
            transition(S, C, ev, cnt, i, sb, STABLE, LIMIT_HOLDS, x, y, fx, fy, fx, fy)
            return
        if verdict == 2:
            paper_detach(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb, x, y, fx, fy)
            return
        # the tangential force in world terms points the way the tip is pulled
        move = 1 if t * C[LEAN] > 0 else -1
        k = grid_index(G, S[i, U])
        if last_move == -move and visited_from == k + move:
            cnt[PAPER_OSCILLATIONS] += 1
            return
        visited_from, last_move = k, move
        S[i, U] = G[min(max(k + move, 0), last)]
    cnt[PAPER_OSCILLATIONS] += 1


@_jit
def paper_detach(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb, x, y, fx, fy):
    """The tip pulls off or peels at the step's end and swings back (paper_swing)."""
    transition(S, C, ev, cnt, i, sb, DETACHING, ADHESION_LIMIT, x, y, fx, fy, 0.0, 0.0)
    theta_c = k_tip_state(FP, i, x, y)[2]
    paper_swing(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb, theta_c)


@_jit
def paper_swing(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, s, theta_c):
    """Swing-back from theta_c towards theta0 at L0 (eq. 5.2) sampled so that the tip moves about e between
    samples; the tip re-engages at the first sample inside the surface, put on the nearest grid point,
    unless the shaft touches first. Each fibre's sweep is sampled at its own count."""
    if passive_swing(S, C, ev, cnt, i, s):
        return
    theta0, length, travel = swing_travel(FP, i, theta_c)
    m = int(min(max(math.ceil(travel / (G[1] - G[0])), 1), 20_000))
    step = 1.0 / m  # the sweep's fractions as numpy's linspace(0, 1, m + 1) computes them
    k_tip = m + 1  # the first sample inside the surface (m + 1: none)
    g_prev = _swing_tip_gap(FP, SP, seg, i, theta_c, s)
    g_last = g_prev
    for j in range(1, m + 1):
        g = _swing_tip_gap(FP, SP, seg, i, theta_c + (theta0 - theta_c) * (1.0 if j == m else j * step), s)
        g_last = g
        if g < 0 and g_prev >= 0:
            k_tip = j
            break
        g_prev = g
    k_side = sweep_side(FP, SP, C, seg, frac, i, s, theta_c, theta0, m, k_tip)
    if k_side < k_tip:
        enter_side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s,
                   theta_c + (theta0 - theta_c) * (1.0 if k_side >= m else k_side * step),
                   np.nan, 0.0, 0.0, 0.0)  # fmt: skip
        return
    if k_tip <= m:
        th = theta_c + (theta0 - theta_c) * (1.0 if k_tip == m else k_tip * step)
        ox, _ = offset(seg, s)
        u = G[grid_index(G, FP[i, ROOT_X] - length * math.cos(th) - ox)]
        reengage(FP, LP, SP, S, C, seg, frac, ev, cnt, i, s, u + ox, 0.0)
        return
    S[i, EMBED] = 1.0 if g_last <= 0 else 0.0
    swung_back(S, C, ev, cnt, i, s)


@_jit
def paper_advance(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sa, sb):
    """Fibre i through the step [sa, sb] by the paper's scheme: each mode's rule once, at sb, in the order
    touch, hold, slide, side contact; then the shaft of a tip in contact, and buckling over the step."""
    LP = fibre_law(LP, S, i)
    if S[i, MODE] == NONE and S[i, PASSIVE] == 0.0:
        paper_touch(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb)
    if S[i, MODE] == STABLE:
        paper_judge(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb)
    if S[i, MODE] == SLIDING:
        paper_slide(FP, LP, SP, S, C, seg, frac, G, ev, cnt, i, sb)
    if S[i, MODE] == SIDE:
        side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sb, sb)
    if S[i, MODE] == STABLE or S[i, MODE] == SLIDING:
        shaft_check(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sb)
    if S[i, MODE] == STABLE or S[i, MODE] == SLIDING:  # a tip still held: buckling over the step
        buckling(FP, SP, S, C, seg, ev, cnt, i, sa, sb, S[i, U], S[i, U])


# -- one fibre through one step -------------------------------------------------------------------


@_once
def advance(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sa, sb):
    """Fibre i from sa to sb, event to event: one rule per round, chosen by its mode, until no rule
    has an event left in the step or the event budget is spent (a STEP_LIMIT event)."""
    LP = fibre_law(LP, S, i)
    t = sa
    used = 0
    while True:
        mode = S[i, MODE]
        if mode == NONE:
            again, t = free(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb)
        elif mode == STABLE:
            again, t = hold(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb)
        elif mode == SLIDING:
            again, t = slide(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb)
        elif mode == SIDE:
            again, t = side(FP, LP, SP, S, C, seg, frac, ev, cnt, i, t, sb)
        else:
            again = False
        if not again:
            break
        used += 1
        if used >= C[BUDGET]:
            cnt[BUDGET_HITS] += 1
            m = S[i, MODE]
            emit(ev, cnt, i, t, m, m, STEP_LIMIT, np.nan, np.nan, 0.0, 0.0, 0.0, 0.0)
            break
    # side contact from a held tip is taken at the step's end
    if S[i, MODE] == STABLE or S[i, MODE] == SLIDING:
        shaft_check(FP, LP, SP, S, C, seg, frac, ev, cnt, i, sb)


@_inline
def force(FP, SP, S, C, seg, i, s):
    """Fibre i's force on the surface at s (f_x, f_y), N."""
    mode = S[i, MODE]
    if mode == STABLE or mode == SLIDING:
        _, _, fx, fy, _, _, _, _, _ = tip_at(FP, SP, S, C, seg, i, S[i, U], s)
        return fx, fy
    if mode == SIDE:
        return side_force(FP, SP, S, seg, i, s)
    return 0.0, 0.0
