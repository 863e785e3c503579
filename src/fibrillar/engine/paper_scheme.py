"""The paper's own discrete scheme (section 5), kept to compare with the continuous one.

``[numerics] scheme = "paper"``. A scheme is the set of rules the numpy engine
(:class:`fibrillar.engine.numpy_engine.Simulator`) applies in a step; this one
is composed with it, using the engine's state, frame and mode changes, and
differs from the continuous scheme (:class:`~fibrillar.engine.numpy_engine.ContinuousScheme`) so:

* the surface is the profile sampled every ``surface_spacing`` (e), straight
  between samples, and a held tip sits on a sample point, index n;
* every rule is applied once per step of ``step`` (i), at the step's end: no
  event is located inside a step, and a step's events all carry its end
  position;
* a free tip touches when the sampled surface under it is above it (the first
  element of eq. 5.1's delta is negative) and is put on the nearest sample;
* a sliding tip moves one index at a time in the direction of its tangential
  force, ``n -> n + sgn(F_t)`` (section 5; the paper's ``n - sgn(F_x)`` is
  the same move in its sign convention on a flat and on gentle slopes, not on
  flanks steeper than the force's angle: docs/model.md §9.13), until the law
  says hold or detach.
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

from fibrillar.physics.modes import NONE, SIDE, SLIDING, STABLE, Cause

#: sliding moves one tip may make in one step before the paper's scheme gives up (bounded, reported)
MAX_SLIDE_MOVES = 20_000


class PaperScheme:
    """Section 5 as printed: tips on the e-spaced grid, one index per sliding move, fixed steps."""

    name = "paper"
    #: events carry their step's end position and do not enter the step profile
    located = False

    def __init__(self, sim) -> None:
        self.sim = sim
        self.exact_surface = sim.parts.surface
        self.surface = self._sample()  # what the engine's rules see: the profile sampled every e
        self.grid = self.surface  # a SampledSurface
        self.reset()

    def _sample(self):
        """The surface sampled over every surface-frame x a fibre can reach along the path."""
        sim = self.sim
        f = sim.fibres
        reach = float(np.max(f.rest_length)) * 1.5
        s = sim.path.positions(sim.step)
        ox, _ = sim.path.offset(s)
        lo = float(np.min(f.root_x)) - reach - float(np.max(ox))
        hi = float(np.max(f.root_x)) + reach - float(np.min(ox))
        d_lo, d_hi = self.exact_surface.domain
        spacing = sim.scene.numerics.surface_spacing
        lo, hi = max(lo, d_lo + spacing), min(hi, d_hi - spacing)
        return self.exact_surface.sampled(lo, hi, spacing)

    def reset(self) -> None:
        self.index = np.zeros(self.sim.count, dtype=np.int64)
        self.oscillations = 0

    def snapshot(self):
        return self.index.copy(), self.oscillations

    def restore(self, snapshot) -> None:
        index, self.oscillations = snapshot
        self.index = index.copy()

    def diagnostics(self) -> dict[str, int]:
        return {"paper_oscillations": self.oscillations}

    def _snap(self, sel, u) -> None:
        """Put tips on the nearest sample point."""
        sim = self.sim
        n = self.grid.index_of(u)
        self.index[sel] = n
        sim.state.u[sel] = self.grid.x[n]

    # -- one step: every rule once, at the step's end ------------------------

    def advance(self, sa: float, sb: float) -> None:
        sim = self.sim
        s = np.full(sim.count, sb)
        free = np.flatnonzero((sim.state.mode == NONE) & ~sim.state.passive)
        if free.size:
            self._touch(free, sb)
        held = np.flatnonzero(sim.state.mode == STABLE)
        if held.size:
            self._judge(held, sb)
        sliding = np.flatnonzero(sim.state.mode == SLIDING)
        if sliding.size:
            self._slide_by_index(sliding, sb)
        side = np.flatnonzero(sim.state.mode == SIDE)
        if side.size:
            t = s.copy()
            sim._side(side, t, sb)
        contact = np.flatnonzero((sim.state.mode == STABLE) | (sim.state.mode == SLIDING))
        if contact.size:
            sim._shaft_check(contact, sb)
            u = sim.state.u[contact]
            sim._buckling(contact, np.full(contact.size, sa), s[contact], u, u)

    def _touch(self, sel, sb) -> None:
        sim = self.sim
        x0, y0 = sim.rest_x[sel], sim.rest_y[sel]
        gap = y0 - sim.frame.height(x0, sb)
        embedded = sim.state.embedded[sel]
        sim.state.embedded[sel[embedded & (gap > 0)]] = False
        tip = sel[~embedded & (gap < 0)]
        if tip.size:
            ox, _ = sim.frame.offset(sb)
            self._snap(tip, sim.rest_x[tip] - ox)
            x, y, fx, fy, *_ = sim.held(sim.state.u[tip], sb, tip)
            sim._transition(tip, sb, STABLE, Cause.TIP_TOUCHED, x, y, 0.0, 0.0, fx, fy)
        rest = sel[~np.isin(sel, tip)]
        if rest.size and sim.effects.side.enabled:
            t = np.full(sim.count, sim.path.length)
            t[rest] = sb
            s_side = sim._free_side(rest, t, sb)
            side = rest[np.isfinite(s_side)]
            if side.size:
                sim._enter_side(side, np.full(side.size, sb), sim.fibres.rest_angle[side], None)

    def _judge(self, sel, sb) -> None:
        sim = self.sim
        x, y, fx, fy, n, t, peel = sim.held(sim.state.u[sel], sb, sel)
        verdict = self._verdict(n, t, peel)
        slide = verdict == 1
        if slide.any():
            i = sel[slide]
            f_x, f_y = fx[slide], fy[slide]
            sim._transition(i, sb, SLIDING, Cause.FRICTION_LIMIT, x[slide], y[slide], f_x, f_y, f_x, f_y)
            self._slide_by_index(i, sb)
        detach = verdict == 2
        if detach.any():
            i = sel[detach]
            sim._detach(i, np.full(i.size, sb), x[detach], y[detach], fx[detach], fy[detach])

    def _verdict(self, n, t, peel):
        sim = self.sim
        verdict = sim.law.classify(n, t, peel)
        if not sim.effects.sliding.sliding:
            verdict = np.where(sim.effects.sliding.margin(n, t, peel) >= 0, 0, 2)
        return verdict

    def _slide_by_index(self, sel, sb) -> None:
        """One index at a time along the tangential force until hold or detach (bounded)."""
        sim = self.sim
        active = sel.copy()
        visited_from = np.full(sim.count, -1, dtype=np.int64)  # the index each tip last left
        last_step = np.zeros(sim.count, dtype=np.int64)
        for _ in range(MAX_SLIDE_MOVES):
            if active.size == 0:
                return
            x, y, fx, fy, n, t, peel = sim.held(sim.state.u[active], sb, active)
            verdict = self._verdict(n, t, peel)
            hold = verdict == 0
            if hold.any():
                i = active[hold]
                f_x, f_y = fx[hold], fy[hold]
                sim._transition(i, sb, STABLE, Cause.LIMIT_HOLDS, x[hold], y[hold], f_x, f_y, f_x, f_y)
            detach = verdict == 2
            if detach.any():
                i = active[detach]
                sim._detach(i, np.full(i.size, sb), x[detach], y[detach], fx[detach], fy[detach])
            go = verdict == 1
            i = active[go]
            # the tangential force in world terms points the way the tip is pulled
            move = np.where(t[go] * sim.lean > 0, 1, -1).astype(np.int64)
            back = (last_step[i] == -move) & (visited_from[i] == self.index[i] + move)
            if back.any():  # two indices both outside the envelope: stop, count it
                self.oscillations += int(back.sum())
            i, move = i[~back], move[~back]
            visited_from[i] = self.index[i]
            last_step[i] = move
            new = np.clip(self.index[i] + move, 0, len(self.grid.x) - 1)
            self.index[i] = new
            sim.state.u[i] = self.grid.x[new]
            active = i
        self.oscillations += int(active.size)

    def swing(self, sel, s, theta_c) -> None:
        """Swing-back sampled every e of tip travel; a re-engaged tip goes to the nearest sample."""
        sim = self.sim
        if not sim.effects.reattachment:
            sim.state.passive[sel] = True
            sim._swung_back(sel, s)
            return
        f = sim.fibres
        theta0, length = f.rest_angle[sel], f.rest_length[sel]
        travel = np.max(np.abs(theta0 - theta_c) * length)
        m = int(np.clip(np.ceil(travel / self.grid.spacing), 1, 20_000))
        frac = np.linspace(0.0, 1.0, m + 1)
        th = theta_c[:, None] + (theta0 - theta_c)[:, None] * frac[None, :]
        tx = f.root_x[sel][:, None] - length[:, None] * np.cos(th)
        ty = f.root_y[sel][:, None] - length[:, None] * np.sin(th)
        gap = ty - sim.frame.height(tx, s[:, None])
        enters = (gap[:, 1:] < 0) & (gap[:, :-1] >= 0)
        k_tip = np.where(enters.any(axis=1), np.argmax(enters, axis=1) + 1, m + 1)
        k_side = sim._sweep_side(sel, s, th, np.full(sel.size, m))
        side_first = k_side < k_tip
        tip = np.flatnonzero(~side_first & (k_tip <= m))
        if tip.size:
            ox, _ = sim.frame.offset(s[tip])
            self._snap_reengage(sel[tip], s[tip], tx[tip, k_tip[tip]] - ox)
        side = np.flatnonzero(side_first)
        if side.size:
            sim._enter_side(sel[side], s[side], th[side, np.minimum(k_side[side], m)], None)
        rest = np.flatnonzero(~side_first & (k_tip > m))
        if rest.size:
            sim.state.embedded[sel[rest]] = gap[rest, -1] <= 0
            sim._swung_back(sel[rest], s[rest])

    def _snap_reengage(self, sel, s, u) -> None:
        sim = self.sim
        n = self.grid.index_of(u)
        self.index[sel] = n
        ox, _ = sim.frame.offset(s)
        sim._reengage(sel, s, self.grid.x[n] + ox)
        self.index[sel] = self.grid.index_of(sim.state.u[sel])
