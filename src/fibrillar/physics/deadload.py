"""A dead load: a force-controlled pull whose force VECTOR is prescribed along the pull (``loading = "dead"``,
``docs/model.md`` 9.16), as a gripper carrying a hanging load applies it.

The backing is free to move in both directions of the drag plane: each committed step is the surface position
p at which the array's force has the target load T along the pull u and none across it,

    L(p) = -f(p) . u = T,     C(p) = -f(p) . n = 0,     n = u turned by +90 deg,

(f the fibres' total force on the surface, the trace's signs as in :func:`fibrillar.physics.protocol._load`).
The preload's force has a component across the pull: the release moves the backing across the pull, under
displacement control in steps of numerics.step, until that component is nought (the load along the pull is
then whatever the array carries there, a push or a pull: the first dead load held); where the array lets go or
slides that way, the release is undone and follows the array's stiffness towards the pull's line instead. Then
C stays zero and L grows until the array lets go. A dead load's max_travel bounds the tips' slide along the
surface, not the backing's travel (the fibres swing by microns as the load turns them).

How it is solved: two nested 1-D bracketed roots on trial steps (each a chord from the committed state, so
(L, C) is a function of p alone), as the guided load's search (Illinois, Dowell & Jarratt 1971): for a move a
along u, the move b(a) across it at which C = C_k (stiff in b); then the a at which L along that balanced curve
is T_k. Each move is at most MAX_CHORD_STEPS numerics.step from the committed position; a force that jumps
across its target at an event (a tip that peels, slides or sticks within the chord) is located by the bracket,
to 1e-7 numerics.step. A target no position in reach holds is halved (its increment), down to FOLD_RTOL
force_rtol of the force: the fold (the array's largest force along this branch; so is a ramp that has committed
STALL_STEPS steps without holding a larger load); from it the array jumps, and the surface moves on along u by
numerics.step (committed, with its events, as under a guided load) until the dead load is held again (a partial
cascade) or no tip touches: the failure, reported with the last equilibrium's force.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING

import numpy as np

from fibrillar.physics.control import ArrayForce, ControlError
from fibrillar.physics.equilibrium import illinois

if TYPE_CHECKING:
    from fibrillar.physics.protocol import ProtocolStep, Target, _Run

__all__ = ["dead_load"]

#: the longest move a trial makes from the committed position, in numerics.step
MAX_CHORD_STEPS = 4
#: the fold is the load past which no increment of this many force_rtol of the force is held
FOLD_RTOL = 10.0
#: how finely the engines locate each tip's force, N (their FORCE_TOL, docs/model.md 9.2; physics imports no engine,
#: tests/test_dead_load.py checks that the two agree)
TIP_FORCE_TOL = 1e-13
#: a ramp that has committed this many steps without holding a larger load along the pull is at its fold: a
#: sawtooth of located jumps, each holding less than its target and climbing back (measured on benchmarks/limit.py's
#: 250 Kendall fibres pulled at 160 deg: 328 jumps, 151 553 trials, 14.4 s of CPU, cut to 8.3 s; and, with a
#: cascade that searched for a re-hold less often (tried, not kept), at 150 deg 1674 jumps in 2159 steps, 186 s)
STALL_STEPS = 100
#: the backing's travel, beyond max_travel, a dead load may take, in the longest fibre's rest length (the fibres
#: swing about their roots as the load turns them; the tips' slide is what max_travel bounds)
SWING_LENGTHS = 4.0


def _components(force: ArrayForce, u, n, d: float) -> np.ndarray:
    """(L, C): the array's resistance along the pull and across it, N (docs/model.md 9.16)."""
    from fibrillar.physics.protocol import _load

    return np.array([_load(force, u, d), _load(force, n, d)])


class _Unbalanced(Exception):
    """No move across the pull within reach balances the cross force (at some move along it)."""


def _defined(g):
    """``g``, raising _Unbalanced where it is undefined (NaN: the array let go there) inside a bracket."""

    def checked(x: float) -> float:
        r = g(x)
        if not math.isfinite(r):
            raise _Unbalanced
        return r

    return checked


def _root(g, x0: float, r0: float, slope: float, tol: float, x_tol: float, reach: float, slopes: list, k: int):
    """(x, r, jump): a zero of ``g`` (|r| <= tol) with |x| <= reach, from x0 (residual r0): a secant step with
    ``slope``, bracketing by doubling (that way, then the other), then Illinois (Dowell & Jarratt 1971); jump:
    the bracket closed to ``x_tol`` with the residual still off (g jumps across zero there). ``slopes[k]`` is set
    to the secant slope of the first bracket found. None: no zero within reach (or g undefined on the way)."""
    if abs(r0) <= tol:
        return x0, r0, False
    first = abs(r0 / slope) if slope and math.isfinite(slope) else 1e-3 * reach
    ahead = -math.copysign(1.0, r0 * slope) if slope else 1.0
    for way in (ahead, -ahead):
        d = way * min(max(1.2 * first, 10 * x_tol), reach)
        prev, r_prev = x0, r0
        while True:
            x = max(-reach, min(reach, x0 + d))
            if x == prev:
                break
            r = g(x)
            if not math.isfinite(r):
                break
            if abs(r) <= tol:
                return x, r, False
            if (r >= 0) != (r_prev >= 0):  # a bracket
                if x != prev:
                    slopes[k] = (r - r_prev) / (x - prev)
                (t_lo, r_lo), (t_hi, r_hi) = sorted(((prev, r_prev), (x, r)), key=lambda p: p[1])
                root = illinois(_defined(g), t_lo, r_lo, t_hi, r_hi, tol, x_tol)
                return root.t, root.r, root.jump
            prev, r_prev, d = x, r, 2 * d
    return None


def end_load(step: ProtocolStep, until: Target, u, d: float) -> float:
    """The load along the pull at which the step ends: inf for "detached"; for a force component X, the
    magnitude T whose force T along the pull has that component (normal_force = T u_y, shear_force = T u_x d,
    with the trace's signs)."""
    if until.detached:
        return math.inf
    x = until.value
    if until.component == "load":
        return x
    scale = u[1] if until.component == "normal_force" else u[0] * d
    end = x / scale
    if end <= 0:
        raise ControlError(
            f"protocol step pull: under a dead load along it, {until.component} = {x:g} N is a force against the pull"
        )
    return end


class _Solve:
    """The dead-load search of one pull step (see the module docstring)."""

    def __init__(self, run: _Run, step: ProtocolStep, u, report: dict) -> None:
        self.run, self.step, self.report = run, step, report
        self.u = np.array(u, dtype=float)
        self.n = np.array([-u[1], u[0]], dtype=float)
        self.h = run.step
        self.window = MAX_CHORD_STEPS * run.step
        self.jacobian: np.ndarray | None = None  #: d(L, C) / d(a, b), p = committed + a u + b n, N/m
        #: the nested search's last slopes: dC/db, N/m; db/da along C = C_k; dL/da along it, N/m
        self.slopes: list[float] | None = None
        self.touched = run.touching_committed > 0
        self.tips0 = self.tips()  #: each tip's place on the surface at the pull's start (NaN: not touching)

    def tips(self) -> np.ndarray:
        """Each tip's place along the surface, x from the surface's origin, m, at the committed state (NaN for a
        tip that does not touch: no force on the surface)."""
        tips = self.run.array.tip_forces()  # type: ignore[attr-defined]  # the compiled engine's (9.12b)
        place = tips[:, 0] - self.run.x
        place[(tips[:, 2] == 0.0) & (tips[:, 3] == 0.0)] = np.nan
        return place

    def resolution(self) -> float:
        """The finest force the engine resolves for the array, N: each touching tip's force is located to
        FORCE_TOL (a sliding tip's place on its limit, docs/model.md 9.2, 9.5), so N touching tips sum to within
        N FORCE_TOL; a 2-D search asked for less wanders in that noise."""
        return self.run.touching_committed * TIP_FORCE_TOL

    def slide(self) -> float:
        """How far the pad has slid on the surface since the pull began: the mean, over the tips that touch
        now and touched then, of their change of place along the surface, m (0 while the fibres only swing)."""
        moved = self.tips() - self.tips0
        moved = moved[np.isfinite(moved)]
        return abs(float(moved.mean())) if moved.size else 0.0

    def lc(self, force: ArrayForce) -> np.ndarray:
        return _components(force, self.u, self.n, self.run.d)

    def point(self, ab) -> tuple[float, float]:
        if ab[0] == 0.0 and ab[1] == 0.0:  # (a trial moves: the nearest position to the committed one)
            ab = (0.0, self.run.t_tol)
        p = np.array([self.run.x, self.run.y]) + ab[0] * self.u + ab[1] * self.n
        return float(p[0]), float(p[1])

    def probe(self, present: np.ndarray, signs=(1.0, 1.0)) -> np.ndarray:
        """The stiffness at the committed state, one-sided into a quadrant: a trial of h along signs[0] u and
        one along signs[1] n (shortened by quarters while either lets a tip go)."""
        run, h = self.run, 1e-2 * self.h
        for _ in range(8):
            cols, kept = [], True
            for k, ab in enumerate(((signs[0] * h, 0.0), (0.0, signs[1] * h))):
                force = run.trial(*self.point(ab))
                kept = kept and run.touching() >= run.touching_committed
                cols.append((self.lc(force) - present) / (signs[k] * h))
            run.back()
            if kept:
                break
            h *= 0.25
        return np.column_stack(cols)

    def solve(self, present: np.ndarray, target: np.ndarray, tol: float):
        """(a, b, force, jump): the position from the committed one at which (L, C) = target within tol, pending;
        or, if the force jumps past the target there (at an event), the nearest position past the jump with jump
        True; or None (no position within MAX_CHORD_STEPS numerics.step holds it).

        Two nested 1-D bracketed roots (docs/model.md 9.16, "How it is solved"), as the guided load's and the
        free backing's searches: for a move a along u, the move b(a) across it at which C = C_k (the cross force
        is stiff in b: the fibres resist a move across the pull through their shafts); then the a at which L
        along that balanced curve is T_k. Along the balanced curve L changes slowly where the stiffness is
        nearly singular (its Schur complement, not its smallest singular value, is what the outer search
        sees), and a jump of either force at an event is located by the bracket, not stepped over."""
        run = self.run
        if self.jacobian is None:
            self.jacobian = self.probe(present)
        if self.slopes is None:
            self.predicted(target - present)  # the slopes, from the probed stiffness
        slopes = self.slopes
        assert slopes is not None  # (set by predicted)
        seen: dict[float, tuple[float, ArrayForce, bool]] = {}  # a -> (b(a), its force, C jumps there)
        last: list[tuple[float, float] | None] = [None]  # the last balanced (a, b)

        def balance(a: float) -> float:
            """L - T_k at (a, b(a)), b(a) the move across the pull at which C = C_k (or past its jump)."""
            if a in seen:
                b, force, _ = seen[a]
                run.trial(*self.point((a, b)))
                return float(self.lc(force)[0] - target[0])
            kcc, dbda, _ = slopes
            if last[0] is None:  # along the balanced curve of the present C, then across to C_k
                b0 = dbda * a + (float(target[1] - present[1]) / kcc if kcc else 0.0)
            else:
                b0 = last[0][1] + dbda * (a - last[0][0])
            b0 = max(-self.window, min(self.window, b0))

            def cross(b: float) -> float:
                force = run.trial(*self.point((a, b)))
                if self.touched and run.touching() == 0:  # the array let go there: no balance (C = 0 trivially)
                    return math.nan
                return float(self.lc(force)[1] - target[1])

            r0 = cross(b0)
            found = None if not math.isfinite(r0) else _root(cross, b0, r0, kcc, tol, run.t_tol, self.window, slopes, 0)
            if found is None:
                raise _Unbalanced
            b, _, jump = found
            force = run.trial(*self.point((a, b)))
            if last[0] is not None and a != last[0][0]:
                dbda = (b - last[0][1]) / (a - last[0][0])
                if math.isfinite(dbda):
                    slopes[1] = dbda
            last[0] = (a, b)
            seen[a] = (b, force, jump)
            return float(self.lc(force)[0] - target[0])

        _, dbda, s = slopes
        a0 = float((target[0] - present[0]) / s) if s else 0.0
        a0 = max(-self.window, min(self.window, a0))
        try:
            found = _root(balance, a0, balance(a0), s, tol, run.t_tol, self.window, slopes, 2)
        except _Unbalanced:  # at some a on the way no move across the pull within reach balances C
            return None
        if found is None:
            return None
        a, _, jump = found
        b, force, c_jump = seen[a]
        force = run.trial(*self.point((a, b)))
        if self.touched and run.touching() == 0:
            return None
        if c_jump and abs(self.lc(force)[1] - target[1]) > tol and not jump:
            jump = True  # the cross force jumps past its target there
        return np.array([a, b]), force, bool(jump)

    def run_step(self, end: float) -> None:
        """The release, the ramp, the fold and the cascade (see the module docstring)."""
        run, report = self.run, self.report
        rtol = run.path.params.force_rtol
        from fibrillar.physics.protocol import PHASES

        phase = PHASES[report["move"]]
        present = self.lc(run.force)
        df = float(self.step.force_step) if self.step.force_step is not None else 0.0
        if df == 0.0:
            k = self.probe(present)
            self.jacobian = k
            # the force one numerics.step makes along the pull, or in the stiffest direction if that is none (a
            # tip sliding along the pull)
            df = max(abs(k[0, 0]) * self.h, float(np.abs(k).max()) * self.h, 1e-15)
        best = None  # (L, the failure fields) of the largest load held along the pull
        self.max_slide = run.travel_limit(self.step)
        longest = float(np.max(run.array.fibres.rest_length))  # type: ignore[attr-defined]
        run.step_end = run.s + self.max_slide + SWING_LENGTHS * longest
        failure = self.release(phase)
        if failure is not None:
            report["failure"], report["ended"] = failure, "failed"
            return
        # the released state holds a dead load along the pull (its force has none across it): the first held
        released = float(self.lc(run.force)[0])
        best = (released, self.fields(released))
        stalled = 0  # committed steps of the ramp since the largest load held along the pull last rose
        while True:
            present = self.lc(run.force)
            df = max(df, 1e-9 * float(np.abs(present).max()), 1e-15)
            # an increment finer than this is the fold: it is located to FOLD_RTOL force_rtol of the force, or to
            # twice the engine's resolution (a finer increment is held within its tolerance by a smaller load, so
            # a ramp of such steps can fall as it "holds": measured, 20 dragged Kendall fibres at 150 deg, 3.09 nN
            # falling by 1e-4 nN a step for thousands of steps, the backing still)
            floor = max(FOLD_RTOL * rtol * float(np.abs(present).max()), 2 * self.resolution(), 1e-15)
            # the increment: the load up by df (to the end), the force across back to none; shortened so that the
            # predicted move is at most one numerics.step
            rise = np.array([min(df, end - present[0]), -present[1]])
            if self.jacobian is None:
                self.jacobian = self.probe(present)
            predicted = self.predicted(rise)
            if predicted > self.h:
                rise *= self.h / predicted if math.isfinite(predicted) else 0.5
            found = None
            while found is None and float(np.abs(rise).max()) >= floor and stalled < STALL_STEPS:
                target = present + rise
                tol = max(rtol * max(abs(target[0]), float(np.abs(rise).max())), self.resolution())
                if abs(target[1]) <= tol:
                    target[1] = 0.0
                found = self.solve(present, target, tol)
                if found is None:
                    rise *= 0.5
            if found is None:  # the fold: no target in reach, at force_rtol's resolution
                failure = self.cascade(present[0] + floor, phase)
                if failure is None:  # held again past a partial cascade: the ramp goes on from there
                    stalled = 0
                    continue
                failure["largest"] = best[1] if best is not None else None  # never held along the pull
                report["failure"], report["ended"] = failure, "failed"
                return
            ab, force, jump = found
            report["jumps"] += int(jump)
            x, y = self.point(ab)
            run.commit(x, y, force, phase)
            held = self.lc(force)
            # (a jump holds what it holds, not its target: recorded as held, as the fold's tip of a guided load is)
            run.held_steps.append((run.committed, "load", float(held[0] if jump else target[0]), float(held[0])))
            scale = tol / rtol  # the tolerance's scale (tol = force_rtol scale, or the engine's resolution)
            if not jump:
                report["largest_relative_cross_force_error"] = max(report["largest_relative_cross_force_error"],
                                                                   abs(held[1] - target[1]) / scale)  # fmt: skip
            along = target[1] == 0.0
            stalled += 1
            if along and not jump and (best is None or held[0] > best[0]):  # (a jump is off its target)
                best = (float(held[0]), self.fields(float(target[0])))
                stalled = 0
            if along and target[0] >= end:
                report["ended"] = "reached"
                return
            slid = self.slide()
            report["tip_slide"] = slid
            if slid >= self.max_slide or run.s >= run.step_end:  # it holds each target only by sliding on
                failure = self.failed("slid", float(target[0]), best[1] if best is not None else None)
                report["failure"], report["ended"] = failure, "failed"
                return
            if self.step.force_step is None:  # about one numerics.step per committed step
                moved = math.hypot(*ab)
                size = math.hypot(*rise)
                df = min(max(df * min(2.0, max(0.5, self.h / max(moved, 1e-3 * self.h))), size), 4 * size)

    def release(self, phase) -> dict | None:
        """The release (docs/model.md 9.16): the preload's force has a component across the pull, which the
        backing's moves bring to none before the dead load grows along the pull: first across the pull
        (:meth:`release_across`); if the array lets go or its tips slide max_travel that way, that is undone (the
        engine's committed state restored) and the release follows the array's stiffness instead
        (:meth:`release_along_stiffness`). None, or the second way's failure."""
        from fibrillar.physics.protocol import _NOT_STATE

        run, report = self.run, self.report
        saved = run.array.save() if hasattr(run.array, "save") and run.last is None else None
        if saved is not None:
            state = copy.deepcopy({k: v for k, v in vars(run).items() if k not in _NOT_STATE})
            before = copy.deepcopy(report)
        failure = self.release_across(phase)
        if failure is None:
            return None
        if saved is None:  # (the same scene gives the same result whatever it records, or says why it cannot)
            number, move = run.current
            raise ControlError(
                f"protocol step {number} ({move}): the dead load's release across the pull failed "
                f"({failure['how']}) and cannot be undone to follow the array's stiffness instead while the run "
                'keeps its events or watches the array (set [output] events = "none")'
            )
        run.array.restore(saved)  # type: ignore[attr-defined]  # the compiled engine's (an optional member)
        run.__dict__.update(state)
        report.clear()
        report.update(before)
        report["release_across_failed"] = failure["how"]
        self.jacobian = self.slopes = None
        return self.release_along_stiffness(phase)

    def release_begins(self) -> tuple[np.ndarray, float] | None:
        """Where either way of the release starts: (the force in the pull's frame, its scale), its report begun;
        None where the force across the pull is balanced already (the present load is then the release's)."""
        run, report = self.run, self.report
        present = self.lc(run.force)
        report["release"] = {"cross_force": float(present[1]), "travel": 0.0, "steps": 0}
        scale = max(float(np.abs(present).max()), 1e-15)
        if abs(present[1]) <= max(run.path.params.force_rtol * scale, self.resolution()):
            report["release"]["load"] = float(present[0])
            return None
        return present, scale

    def released(self, force: np.ndarray) -> None:
        """The release ends balanced at ``force`` (the pull's frame): its load and what is left across."""
        self.report["release"].update(
            {"load": float(force[0]), "cross_force_left": float(force[1]), "path_position": self.run.s}
        )
        self.jacobian = self.slopes = None

    def failed(self, how: str, load: float, largest: dict | None = None) -> dict:
        """A failure's fields: where (``how``: "slid" or "detached") and at what load the pull let go."""
        return {**self.fields(load), "how": how, "cascade_events": 0, "cascade_travel": 0.0, "largest": largest}

    def release_across(self, phase) -> dict | None:
        """The release's first way (docs/model.md 9.16): the backing moves across the pull, under displacement
        control in steps of numerics.step (each committed, its events located, as a drag's), the way that brings
        the force across towards none, until it crosses zero (placed within the last step by the root finder).
        None, or a failure's fields (the array let go, or its tips slid max_travel, on the way)."""
        run, report, n = self.run, self.report, self.n
        begun = self.release_begins()
        if begun is None:
            return None
        present, scale = begun
        self.jacobian = self.probe(present)
        c_b = float(self.jacobian[1, 1])
        way = -math.copysign(1.0, present[1]) * (math.copysign(1.0, c_b) if c_b != 0 else 1.0)
        flipped = False
        while True:
            if run.s >= run.step_end or self.slide() >= self.max_slide:
                return self.failed("slid", float(present[0]))
            w = (way * n[0], way * n[1])
            force = run.trial(run.x + self.h * w[0], run.y + self.h * w[1])
            c = float(self.lc(force)[1])
            if (
                not flipped
                and report["release"]["steps"] == 0
                and (c > 0) == (present[1] > 0)
                and abs(c) > abs(present[1])
            ):  # (a kink: the probe's one-sided stiffness had the wrong sign)
                run.back()
                way, flipped = -way, True
                continue
            if (c > 0) != (present[1] > 0) or c == 0.0:  # it crosses zero in this step
                sign = -math.copysign(1.0, way * present[1])
                x, y, force = run.reach(w, "load", 0.0, sign, self.h, sign * way * c, report)
            else:
                x, y = run.x + self.h * w[0], run.y + self.h * w[1]
            run.commit(x, y, force, phase)
            report["release"]["steps"] += 1
            report["release"]["travel"] += self.h
            now = self.lc(run.force)
            if self.touched and run.touching_committed == 0:
                return self.failed("detached", float(now[0]))
            if (now[1] > 0) != (present[1] > 0) or abs(now[1]) <= self.resolution() or now[1] == 0.0:
                self.released(now)
                return None

    def release_along_stiffness(self, phase) -> dict | None:
        """The release's second way (docs/model.md 9.16): the backing moves under displacement control, in steps
        of numerics.step (each committed, its events located, as a drag's), each in the direction in which the
        array's stiffness (probed, then updated by Broyden's formula (Broyden 1965) from each committed step)
        takes its force straight towards the pull's line at the present load (or zero force, if that load is a
        push), until the force across the pull crosses zero (placed within the last step by Illinois). None, or
        a failure's fields (the array let go, or its tips slid max_travel, on the way)."""
        run, report = self.run, self.report
        begun = self.release_begins()
        if begun is None:
            return None
        present, scale = begun
        goal = np.array([max(float(present[0]), 0.0), 0.0])
        side = math.copysign(1.0, present[1])  # the sign of the force across the pull until it crosses zero
        jac = self.probe(present)
        while True:
            if run.s >= run.step_end or self.slide() >= self.max_slide:
                return self.failed("slid", float(present[0]))
            now = self.lc(run.force)
            way = np.linalg.lstsq(jac, goal - now, rcond=None)[0]
            size = math.hypot(*way)
            if not (size > 0 and math.isfinite(size)):
                way, size = np.array([0.0, -side]), 1.0
            e = way / size

            def cross(t: float, e=e) -> float:
                force = run.trial(*self.point(t * e))
                return math.nan if self.touched and run.touching() == 0 else side * float(self.lc(force)[1])

            t = self.h
            force = run.trial(*self.point(t * e))
            while self.touched and run.touching() == 0 and t > 1e3 * run.t_tol:  # not past the array letting go
                t *= 0.25
                force = run.trial(*self.point(t * e))
            if side * float(self.lc(force)[1]) < 0.0:  # it crosses zero in this step: where, by Illinois
                try:
                    t = illinois(_defined(cross), t, cross(t), 0.0, side * float(now[1]),
                                 run.path.params.force_rtol * scale, run.t_tol).t  # fmt: skip
                except _Unbalanced:  # the array lets go within the step: the step's end, past zero (the ramp's
                    pass  # first increment brings the force across back to none)
                force = run.trial(*self.point(t * e))
            run.commit(*self.point(t * e), force, phase)
            after = self.lc(force)
            jac = jac + np.outer(after - now - jac @ (t * e), t * e) / (t * t)  # Broyden's update
            report["release"]["steps"] += 1
            report["release"]["travel"] += t
            if self.touched and run.touching_committed == 0:
                return self.failed("detached", float(after[0]))
            if side * after[1] <= self.resolution():
                self.released(after)
                return None

    def predicted(self, rise: np.ndarray) -> float:
        """The move a force increment ``rise`` = (dL, dC) takes, m, by the nested search's last slopes (or the
        probed stiffness's, before any): dC/db across, then dL/da along the balanced curve."""
        if self.slopes is None:
            assert self.jacobian is not None  # (probed before any increment)
            (l_a, l_b), (c_a, c_b) = self.jacobian
            c_b = c_b if c_b != 0 else 1.0
            self.slopes = [c_b, -c_a / c_b, l_a - l_b * c_a / c_b]  # dC/db; db/da along C = C_k; dL/da along it
        kcc, dbda, s = self.slopes
        if not (kcc and s):
            return math.inf
        a = rise[0] / s
        return math.hypot(a, dbda * a + rise[1] / kcc)

    def fields(self, target: float) -> dict:
        run = self.run
        out = run.fields(tuple(self.u), "load", target)
        out["cross_force"] = float(self.lc(run.force)[1])
        return out

    def cascade(self, load: float, phase) -> dict | None:
        """From the fold the array jumps: the surface moves on along u by numerics.step, each step committed,
        until the dead load ``load`` (along u, none across) is held again (None: a partial cascade, counted in
        the step's jumps) or no tip touches (the failure's fields, with the last equilibrium's force)."""
        run, report = self.run, self.report
        failure = {**self.fields(load), "how": "detached"}
        travelled, events = 0.0, 0
        tol = run.path.params.force_rtol * max(abs(load), 1e-15)
        while True:
            if run.s >= run.step_end or self.slide() >= self.max_slide:  # still touching: it slides on
                failure["how"] = "slid"
                break
            x, y = run.x + run.step * self.u[0], run.y + run.step * self.u[1]
            force = run.trial(x, y)
            run.commit(x, y, force, phase)
            travelled += run.step
            events += force.events
            report["unbalanced_steps"] += 1
            if self.touched and run.touching_committed == 0:
                break
            now = self.lc(force)
            if now[0] >= load - tol:  # it carries the load along u again: held, if it balances across too
                self.jacobian = self.slopes = None
                again = self.solve(now, np.array([load, 0.0]), tol)
                if again is not None:
                    ab, held, _ = again
                    run.commit(*self.point(ab), held, phase)
                    report["jumps"] += 1
                    run.held_steps.append((run.committed, "load", load, float(self.lc(held)[0])))
                    return None
                run.back()
        failure["cascade_events"], failure["cascade_travel"] = events, travelled
        return failure


def dead_load(run: _Run, step: ProtocolStep, u, until: Target, report: dict) -> None:
    """Run one pull under a dead load (see the module docstring); the report gains
    ``largest_relative_cross_force_error`` (the force across the pull less its target, over the committed
    equilibria, as a fraction of the scale its tolerance is force_rtol of) and ``unbalanced_steps`` (the
    cascades' steps, out of equilibrium)."""
    report.update({"largest_relative_cross_force_error": 0.0, "unbalanced_steps": 0})
    solve = _Solve(run, step, u, report)
    solve.run_step(end_load(step, until, u, run.d))
