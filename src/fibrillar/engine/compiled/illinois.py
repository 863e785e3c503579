"""Scalar Illinois root finding for the compiled engine: one problem at a time.

numba cannot pass closures, so a search is written at its call site as a loop
over three small functions that carry the bracket in a tuple::

    st = start(a, b, fa, fb)
    while not done(st, xtol, ftol):
        x = trial(st)
        st = update(st, x, f(x), ftol, either_side)
    lo, hi, f_lo, f_hi = st[0], st[1], st[2], st[3]

The Illinois variant of regula falsi (Dowell & Jarratt 1971): a trial point not strictly inside
the bracket is replaced by the midpoint. ``MAXITER`` bounds the loop.
"""

from __future__ import annotations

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
    """The bracket (lo, hi, f_lo, f_hi, w_lo, w_hi, last mover, sign of f_lo, iterations)."""
    return (a, b, fa, fb, fa, fb, 0.0, sign(fa), 0.0)


@_jit
def done(st, xtol, ftol):
    return abs(st[1] - st[0]) <= xtol or abs(st[3]) <= ftol or st[8] >= MAXITER


@_jit
def trial(st):
    lo, hi, w_lo, w_hi = st[0], st[1], st[4], st[5]
    x = hi - w_hi * (hi - lo) / (w_hi - w_lo)
    if not ((x - lo) * (x - hi) < 0):
        x = 0.5 * (lo + hi)
    return x


@_jit
def update(st, x, fx, ftol, either_side):
    lo, hi, f_lo, f_hi, w_lo, w_hi, last, lo_sign, it = st
    left = sign(fx) == lo_sign
    if either_side:  # within ftol of zero on a's side counts as the root too (taken as hi)
        left = left and abs(fx) > ftol
    if left:
        if last == -1.0:
            w_hi = 0.5 * w_hi
        w_lo = fx
        lo, f_lo = x, fx
        last = -1.0
    else:
        if last == 1.0:
            w_lo = 0.5 * w_lo
        w_hi = fx
        hi, f_hi = x, fx
        last = 1.0
    return (lo, hi, f_lo, f_hi, w_lo, w_hi, last, lo_sign, it + 1.0)
