"""The paper's own discrete scheme (section 5), kept to compare with the continuous one.

``[numerics] scheme = "paper"``. What differs from :mod:`fibrillar.simulator`:

* the surface is the profile sampled every ``surface_spacing`` (e), straight
  between samples, and a held tip sits on a sample point, index n;
* every rule is applied once per step of ``step`` (i), at the step's end: no
  event is located inside a step, and a step's events all carry its end
  position;
* a free tip touches when the sampled surface under it is above it (the first
  element of eq. 5.1's delta is negative) and is put on the nearest sample;
* a sliding tip moves one index at a time in the direction of its tangential
  force, ``n -> n + sgn(F_t)`` (section 5; the paper's ``n - sgn(F_x)`` is
  the same move in its sign convention), until the law says hold or detach.
  That can oscillate between two indices that are both outside the envelope
  (docs/model.md §9.13): after :data:`MAX_SLIDE_MOVES` moves, or when the tip comes
  back to an index it left in the same step, the slide stops there, and
  ``summary["diagnostics"]["paper_oscillations"]`` counts how often;
* swing-back (eq. 5.2) is sampled so that the tip moves about e between
  samples, and a re-engaged tip is put on the nearest sample.

Buckling, side contact and the effects switches are as in the continuous
scheme (side contact is tested against the sampled profile).
"""

from __future__ import annotations

import numpy as np

from .modes import NONE, SIDE, SLIDING, STABLE, Cause
from .simulator import Simulator

#: sliding moves one tip may make in one step before the paper's scheme gives up (bounded, reported)
MAX_SLIDE_MOVES = 20_000


class PaperScheme(Simulator):
    """Section 5 as printed: tips on the e-spaced grid, one index per sliding move, fixed steps."""

    located = False

    def __init__(self, parts, observers=()) -> None:
        super().__init__(parts, observers)
        self.exact_surface = self.surface
        self.surface = self._sample(parts)
        self.grid = self.surface  # a SampledSurface
        self.oscillations = 0

    def _sample(self, parts):
        """The surface sampled over every surface-frame x a fibre can reach along the path."""
        f = self.fibres
        reach = float(np.max(f.rest_length)) * 1.5
        s = self.path.positions(self.step)
        ox, _ = self.path.offset(s)
        lo = float(np.min(f.root_x)) - reach - float(np.max(ox))
        hi = float(np.max(f.root_x)) + reach - float(np.min(ox))
        d_lo, d_hi = self.exact_surface.domain
        spacing = self.scene.numerics.surface_spacing
        lo, hi = max(lo, d_lo + spacing), min(hi, d_hi - spacing)
        return self.exact_surface.sampled(lo, hi, spacing)

    def _reset(self) -> None:
        super()._reset()
        self.index = np.zeros(self.count, dtype=np.int64)
        self.oscillations = 0

    def _diagnostics(self) -> dict[str, int]:
        out = super()._diagnostics()
        out["paper_oscillations"] = self.oscillations
        return out

    def _snap(self, sel, u) -> None:
        """Put tips on the nearest sample point."""
        n = self.grid.index_of(u)
        self.index[sel] = n
        self.state.u[sel] = self.grid.x[n]

    # -- one step: every rule once, at the step's end ------------------------

    def _advance(self, sa: float, sb: float) -> None:
        s = np.full(self.count, sb)
        free = np.flatnonzero((self.state.mode == NONE) & ~self.state.passive)
        if free.size:
            self._touch(free, sb)
        held = np.flatnonzero(self.state.mode == STABLE)
        if held.size:
            self._judge(held, sb)
        sliding = np.flatnonzero(self.state.mode == SLIDING)
        if sliding.size:
            self._slide_by_index(sliding, sb)
        side = np.flatnonzero(self.state.mode == SIDE)
        if side.size:
            t = s.copy()
            self._side(side, t, sb)
        contact = np.flatnonzero((self.state.mode == STABLE) | (self.state.mode == SLIDING))
        if contact.size:
            self._shaft_check(contact, sb)
            u = self.state.u[contact]
            self._buckling(contact, np.full(contact.size, sa), s[contact], u, u)

    def _touch(self, sel, sb) -> None:
        x0, y0 = self.rest_x[sel], self.rest_y[sel]
        gap = y0 - self.frame.height(x0, sb)
        embedded = self.state.embedded[sel]
        self.state.embedded[sel[embedded & (gap > 0)]] = False
        tip = sel[~embedded & (gap < 0)]
        if tip.size:
            ox, _ = self.frame.offset(sb)
            self._snap(tip, self.rest_x[tip] - ox)
            x, y, fx, fy, *_ = self.held(self.state.u[tip], sb, tip)
            self._transition(tip, sb, STABLE, Cause.TIP_TOUCHED, x, y, 0.0, 0.0, fx, fy)
        rest = sel[~np.isin(sel, tip)]
        if rest.size and self.effects.side.enabled:
            t = np.full(self.count, self.path.length)
            t[rest] = sb
            s_side = self._free_side(rest, t, sb)
            side = rest[np.isfinite(s_side)]
            if side.size:
                self._enter_side(side, np.full(side.size, sb), self.fibres.rest_angle[side], None)

    def _judge(self, sel, sb) -> None:
        x, y, fx, fy, n, t, peel = self.held(self.state.u[sel], sb, sel)
        verdict = self._verdict(n, t, peel)
        slide = verdict == 1
        if slide.any():
            i = sel[slide]
            f_x, f_y = fx[slide], fy[slide]
            self._transition(i, sb, SLIDING, Cause.FRICTION_LIMIT, x[slide], y[slide], f_x, f_y, f_x, f_y)
            self._slide_by_index(i, sb)
        detach = verdict == 2
        if detach.any():
            i = sel[detach]
            self._detach(i, np.full(i.size, sb), x[detach], y[detach], fx[detach], fy[detach])

    def _verdict(self, n, t, peel):
        verdict = self.law.classify(n, t, peel)
        if not self.effects.sliding.sliding:
            verdict = np.where(self.effects.sliding.margin(n, t, peel) >= 0, 0, 2)
        return verdict

    def _slide_by_index(self, sel, sb) -> None:
        """One index at a time along the tangential force until hold or detach (bounded)."""
        active = sel.copy()
        visited_from = np.full(self.count, -1, dtype=np.int64)  # the index each tip last left
        last_step = np.zeros(self.count, dtype=np.int64)
        for _ in range(MAX_SLIDE_MOVES):
            if active.size == 0:
                return
            x, y, fx, fy, n, t, peel = self.held(self.state.u[active], sb, active)
            verdict = self._verdict(n, t, peel)
            hold = verdict == 0
            if hold.any():
                i = active[hold]
                f_x, f_y = fx[hold], fy[hold]
                self._transition(i, sb, STABLE, Cause.LIMIT_HOLDS, x[hold], y[hold], f_x, f_y, f_x, f_y)
            detach = verdict == 2
            if detach.any():
                i = active[detach]
                self._detach(i, np.full(i.size, sb), x[detach], y[detach], fx[detach], fy[detach])
            go = verdict == 1
            i = active[go]
            # the tangential force in world terms points the way the tip is pulled
            move = np.where(t[go] * self.lean > 0, 1, -1).astype(np.int64)
            back = (last_step[i] == -move) & (visited_from[i] == self.index[i] + move)
            if back.any():  # two indices both outside the envelope: stop, count it
                self.oscillations += int(back.sum())
            i, move = i[~back], move[~back]
            visited_from[i] = self.index[i]
            last_step[i] = move
            new = np.clip(self.index[i] + move, 0, len(self.grid.x) - 1)
            self.index[i] = new
            self.state.u[i] = self.grid.x[new]
            active = i
        self.oscillations += int(active.size)

    def _swing(self, sel, s, theta_c) -> None:
        """Swing-back sampled every e of tip travel; a re-engaged tip goes to the nearest sample."""
        if not self.effects.reattachment:
            self.state.passive[sel] = True
            self._swung_back(sel, s)
            return
        f = self.fibres
        theta0, length = f.rest_angle[sel], f.rest_length[sel]
        travel = np.max(np.abs(theta0 - theta_c) * length)
        m = int(np.clip(np.ceil(travel / self.grid.spacing), 1, 20_000))
        frac = np.linspace(0.0, 1.0, m + 1)
        th = theta_c[:, None] + (theta0 - theta_c)[:, None] * frac[None, :]
        tx = f.root_x[sel][:, None] - length[:, None] * np.cos(th)
        ty = f.root_y[sel][:, None] - length[:, None] * np.sin(th)
        gap = ty - self.frame.height(tx, s[:, None])
        enters = (gap[:, 1:] < 0) & (gap[:, :-1] >= 0)
        k_tip = np.where(enters.any(axis=1), np.argmax(enters, axis=1) + 1, m + 1)
        k_side = self._sweep_side(sel, s, th, np.full(sel.size, m))
        side_first = k_side < k_tip
        tip = np.flatnonzero(~side_first & (k_tip <= m))
        if tip.size:
            ox, _ = self.frame.offset(s[tip])
            self._snap_reengage(sel[tip], s[tip], tx[tip, k_tip[tip]] - ox)
        side = np.flatnonzero(side_first)
        if side.size:
            self._enter_side(sel[side], s[side], th[side, np.minimum(k_side[side], m)], None)
        rest = np.flatnonzero(~side_first & (k_tip > m))
        if rest.size:
            self.state.embedded[sel[rest]] = gap[rest, -1] <= 0
            self._swung_back(sel[rest], s[rest])

    def _snap_reengage(self, sel, s, u) -> None:
        n = self.grid.index_of(u)
        self.index[sel] = n
        ox, _ = self.frame.offset(s)
        self._reengage(sel, s, self.grid.x[n] + ox)
        self.index[sel] = self.grid.index_of(self.state.u[sel])
