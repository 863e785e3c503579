"""One-dimensional searches on trial steps: the backing position at which the array holds a target force,
and the largest force it holds along a line (``docs/model.md`` 9.16).

Each function takes ``g(t)``, the array's residual (force minus target, or the force itself) with the
backing moved a distance ``t`` from the committed position along a fixed direction; each call is one
trial step (:class:`fibrillar.physics.control.Stepper`), taken from the committed state, so ``g`` is a
function of ``t`` alone. The searches are the textbook ones, written for a function that may jump
(an event inside the chord: a tip that attaches or lets go):

- :func:`illinois`: the Illinois variant of regula falsi (Dowell & Jarratt 1971, BIT 11: 168), which keeps
  a bracket and halves the stale end's residual when the same end is kept twice, so it converges
  superlinearly on a smooth residual and never leaves the bracket on a jump;
- :func:`golden_max`: golden-section search for the largest value (Kiefer 1953), which needs only that the
  force rise then fall on the interval (a sawtooth whose tooth ends at a detachment is such a function).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

#: golden-section ratio, (sqrt(5) - 1) / 2
_INVPHI = (math.sqrt(5.0) - 1.0) / 2.0


class Root(NamedTuple):
    """Where a residual crosses zero: ``t``, its residual ``r`` there, and whether the crossing is a jump
    (the bracket shrank to ``t_tol`` with ``|r|`` still above ``r_tol``: no position holds the target, the
    force jumps past it there). ``trials``: calls of g."""

    t: float
    r: float
    jump: bool
    trials: int


def illinois(g: Callable[[float], float], t_lo: float, r_lo: float, t_hi: float, r_hi: float,
             r_tol: float, t_tol: float, max_trials: int = 200) -> Root:  # fmt: skip
    """The zero of ``g`` between ``t_lo`` (residual ``r_lo`` < 0) and ``t_hi`` (``r_hi`` >= 0).

    Ends when ``|g(t)| <= r_tol`` (converged), or when the bracket is no wider than ``t_tol`` (then the
    answer is ``t_hi``, the nearest position at which the target is reached, and ``jump`` says whether
    the residual there is still above ``r_tol``)."""
    if not (r_lo < 0.0 <= r_hi):
        raise ValueError(f"illinois needs r_lo < 0 <= r_hi, got {r_lo!r}, {r_hi!r}")
    if r_hi <= r_tol:
        return Root(t_hi, r_hi, False, 0)
    side, kept, trials = 0, 0, 0
    f_lo, f_hi = r_lo, r_hi  # the residuals regula falsi uses (halved on a stale end)
    while abs(t_hi - t_lo) > t_tol and trials < max_trials:
        t = (t_lo * f_hi - t_hi * f_lo) / (f_hi - f_lo)
        # bisect where regula falsi leaves the bracket, or has kept one end three times running (a jump, which
        # Illinois's halving alone approaches only geometrically); a point near an end is what convergence
        # looks like on a smooth residual, so it is not refused for that (a margin of 1 % of the bracket made
        # each step after the first a bisection: 9-10 trials per step of a JKR pull, where 3-4 do)
        lo, hi = min(t_lo, t_hi), max(t_lo, t_hi)
        if not (lo < t < hi) or kept >= 3:
            t = 0.5 * (t_lo + t_hi)
        r = g(t)
        trials += 1
        if abs(r) <= r_tol:
            return Root(t, r, False, trials)
        if r >= 0.0:
            t_hi, r_hi, f_hi = t, r, r
            if side == 1:
                f_lo *= 0.5
            kept = kept + 1 if side == 1 else 1
            side = 1
        else:
            t_lo, r_lo, f_lo = t, r, r
            if side == -1:
                f_hi *= 0.5
            kept = kept + 1 if side == -1 else 1
            side = -1
    return Root(t_hi, r_hi, r_hi > r_tol, trials)


class Peak(NamedTuple):
    """The largest value found: at ``t``, ``value``; ``trials``: calls of f."""

    t: float
    value: float
    trials: int


def golden_max(f: Callable[[float], float], a: float, b: float, t_tol: float, best: tuple[float, float]) -> Peak:
    """The largest value of ``f`` on [a, b], by golden-section search to a bracket of ``t_tol``; ``best`` is
    a (t, f(t)) already known (kept if nothing beats it). The answer is a position f was evaluated at."""
    t_best, v_best = best
    trials = 0
    c, d = b - _INVPHI * (b - a), a + _INVPHI * (b - a)
    fc, fd = f(c), f(d)
    trials += 2
    for t, v in ((c, fc), (d, fd)):
        if v > v_best:
            t_best, v_best = t, v
    while abs(b - a) > t_tol and trials < 200:
        if fc >= fd:  # the largest value lies in [a, d]
            b, d, fd = d, c, fc
            c = b - _INVPHI * (b - a)
            fc = f(c)
            t, v = c, fc
        else:
            a, c, fc = c, d, fd
            d = a + _INVPHI * (b - a)
            fd = f(d)
            t, v = d, fd
        trials += 1
        if v > v_best:
            t_best, v_best = t, v
    return Peak(t_best, v_best, trials)
