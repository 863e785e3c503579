"""Scalar bracketed root finding for the compiled engine: one problem at a time.

numba cannot pass closures, so a search is written at its call site as a loop
over three small functions that carry the bracket in a tuple::

    st = start(a, b, fa, fb)
    while not done(st, xtol, ftol):
        x = trial(st, xtol)
        st = update(st, x, f(x), ftol, either_side)
    lo, hi, f_lo, f_hi = st[0], st[1], st[2], st[3]

The bracket is shrunk by the Illinois variant of regula falsi (Dowell & Jarratt 1971, BIT 11: 168) with,
where it is safe, an inverse quadratic step through the bracket's ends and the end it last dropped
(Chandrupatla 1997, Advances in Engineering Software 28: 145, whose test accepts the step only where the
inverse quadratic is monotone over the bracket). A trial is kept at least half of ``xtol`` inside either end,
so that a step that lands next to the root brackets it within ``xtol`` (the search converging on one side
only, as regula falsi does, would not); a trial not strictly inside the bracket is its midpoint.
``MAXITER`` bounds the loop. docs/model.md 9.2 states the method and its tolerances.
"""

from __future__ import annotations

import math

import numba

MAXITER = 200

_jit = numba.njit(cache=True, error_model="numpy")


@_jit
def sign(x):
    """numpy's sign: 0 at 0, NaN for NaN."""
    if x > 0:
        return 1.0
    if x < 0:
        return -1.0
    return x


@_jit
def start(a, b, fa, fb):
    """The bracket (lo, hi, f_lo, f_hi, w_lo, w_hi, last mover, sign of f_lo, iterations, the end last
    dropped and its value: NaN before the first update)."""
    return (a, b, fa, fb, fa, fb, 0.0, sign(fa), 0.0, math.nan, math.nan)


@_jit
def done(st, xtol, ftol):
    return abs(st[1] - st[0]) <= xtol or abs(st[3]) <= ftol or st[8] >= MAXITER


@_jit
def quadratic(st):
    """The inverse quadratic step through the bracket's ends and the end last dropped, where Chandrupatla's
    test finds the inverse quadratic monotone over the bracket; NaN where it does not (or there is no third
    point yet). The newest end is ``a``, the other ``b``, the dropped one ``c`` (beyond ``a``, same sign)."""
    c, f_c = st[9], st[10]
    if st[6] == 0.0 or not f_c == f_c:
        return math.nan
    if st[6] > 0:
        a, fa, b, fb = st[1], st[3], st[0], st[2]
    else:
        a, fa, b, fb = st[0], st[2], st[1], st[3]
    if not (fb != fa and f_c != fb and f_c != fa and c != b and b != a):  # no division by zero (Python too)
        return math.nan
    xi = (a - b) / (c - b)
    phi = (fa - fb) / (f_c - fb)
    if not (phi * phi < xi and (1.0 - phi) * (1.0 - phi) < 1.0 - xi):
        return math.nan
    t = fa / (fb - fa) * f_c / (fb - f_c) + (c - a) / (b - a) * fa / (f_c - fa) * fb / (f_c - fb)
    return a + t * (b - a)


@_jit
def trial(st, xtol):
    """The next point to evaluate: the inverse quadratic step where it is safe, else Illinois's; at least
    ``xtol / 2`` inside either end of the bracket where it is wider than ``xtol`` (a step onto the end it came
    from, a root found from one side, is taken across it), else the bracket's midpoint."""
    lo, hi, w_lo, w_hi = st[0], st[1], st[4], st[5]
    x = quadratic(st)
    if not x == x:
        x = hi - w_hi * (hi - lo) / (w_hi - w_lo)
    room = 0.5 * xtol
    left, right = min(lo, hi), max(lo, hi)
    if x == x and right - left > 2.0 * room:
        x = min(max(x, left + room), right - room)
    if not ((x - lo) * (x - hi) < 0):
        x = 0.5 * (lo + hi)
    return x


@_jit
def update(st, x, fx, ftol, either_side):
    lo, hi, f_lo, f_hi, w_lo, w_hi, last, lo_sign, it, _, _ = st
    left = sign(fx) == lo_sign
    if either_side:  # within ftol of zero on a's side counts as the root too (taken as hi)
        left = left and abs(fx) > ftol
    if left:
        if last == -1.0:
            w_hi = 0.5 * w_hi
        w_lo = fx
        c, f_c = lo, f_lo
        lo, f_lo = x, fx
        last = -1.0
    else:
        if last == 1.0:
            w_lo = 0.5 * w_lo
        w_hi = fx
        c, f_c = hi, f_hi
        hi, f_hi = x, fx
        last = 1.0
    return (lo, hi, f_lo, f_hi, w_lo, w_hi, last, lo_sign, it + 1.0, c, f_c)
