"""A dead load: a force-controlled pull whose force VECTOR is prescribed along the pull (``loading = "dead"``,
``docs/model.md`` 9.16), as a gripper carrying a hanging load applies it.

The backing is free to move in both directions of the drag plane: each committed step is the surface position
p at which the array's force has the target load T along the pull u and none across it,

    L(p) = -f(p) . u = T,     C(p) = -f(p) . n = 0,     n = u turned by +90 deg,

(f the fibres' total force on the surface, the trace's signs as in :func:`fibrillar.physics.protocol._load`).
From the preload's force, which has a component across the pull, the release takes the force in a straight line
to the pull's line at the present load (zero force if that is a push); where no increment towards it is held,
to the line at half that load, and so on down to zero force (every tip's hold region is star-shaped about the
origin); then C stays zero and L grows until the array lets go. A dead load's max_travel bounds the tips' slide
along the surface, not the backing's travel (the fibres swing by microns as the load turns them).

How it is solved: a 2-D Newton iteration on trial steps (each a chord from the committed state, so (L, C) is a
function of p alone), with the stiffness d(L, C)/dp probed by two trials (one along u, one along n) and
updated by Broyden's rank-one formula (Broyden 1965) at every trial; each move at most MAX_CHORD_STEPS
numerics.step from the committed position. A target it cannot reach in MAX_NEWTON trials is halved (the
force path's increment, both components), down to force_rtol of the force: a target no position in reach
holds at that resolution is the fold (the array's largest force along this branch); from it the array
jumps, and the surface moves on along u by numerics.step (committed, with its events, as under a guided load)
until the dead load is held again (a partial cascade) or no tip touches: the failure, reported with the last
equilibrium's force.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from fibrillar.physics.control import ArrayForce, ControlError

if TYPE_CHECKING:
    from fibrillar.physics.protocol import ProtocolStep, Target, _Run

__all__ = ["dead_load"]

#: Newton trials per target before its increment is halved
MAX_NEWTON = 12
#: the longest move a trial makes from the committed position, in numerics.step
MAX_CHORD_STEPS = 4
#: the fold is the load past which no increment of this many force_rtol of the force is held
FOLD_RTOL = 10.0
#: how finely the engines locate each tip's force, N (their FORCE_TOL, docs/model.md 9.2; physics imports no engine,
#: tests/test_dead_load.py checks that the two agree)
TIP_FORCE_TOL = 1e-13
#: the release's goal on the pull's line is lowered by this factor where no increment towards it is held
GOAL_FACTOR = 0.5
#: a goal below this fraction of the release's first goal is zero force
GOAL_FLOOR = 1e-2
#: the backing's travel, beyond max_travel, a dead load may take, in the longest fibre's rest length (the fibres
#: swing about their roots as the load turns them; the tips' slide is what max_travel bounds)
SWING_LENGTHS = 4.0


def _components(force: ArrayForce, u, n, d: float) -> np.ndarray:
    """(L, C): the array's resistance along the pull and across it, N (docs/model.md 9.16)."""
    from fibrillar.physics.protocol import _load

    return np.array([_load(force, u, d), _load(force, n, d)])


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

    def newton(self, present: np.ndarray, target: np.ndarray, tol: float):
        """(a, b, force, jump): the position from the committed one at which (L, C) = target within tol, pending;
        or, if the iteration closes on a position to the position tolerance with the force still off the
        target (it jumps past it there, at an event), that position with jump True; or None.

        The force is piecewise smooth about the committed state (a tip that slides sticks if the surface moves
        back, and slides on if it moves ahead), so one stiffness may not reach a target another does: the
        iteration starts from the last stiffness found, and if it fails, from each of the four one-sided ones
        (one quadrant of directions each, one of which lies wholly within any half-plane of directions)."""
        starts = [] if self.jacobian is None else [self.jacobian]
        for k, signs in enumerate([None, (1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)]):
            if k == 0:
                if not starts:
                    continue
                jac = starts[0]
            else:
                jac = self.probe(present, signs)
            found = self.iterate(present, target, tol, jac)
            if found is not None:
                return found
        return None

    def iterate(self, present: np.ndarray, target: np.ndarray, tol: float, jac: np.ndarray):
        """Newton from the committed state with the stiffness ``jac``, updated by Broyden's formula."""
        run = self.run
        jac = jac.copy()
        ab = np.zeros(2)
        r = present - target
        for _ in range(MAX_NEWTON):
            try:
                move = -np.linalg.solve(jac, r)
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(move)):
                return None
            if math.hypot(*ab) > 0 and math.hypot(*move) <= run.t_tol:  # no position nearer holds it: a jump
                force = run.trial(*self.point(ab))
                return ab, force, True
            nxt = ab + move
            size = math.hypot(*nxt)
            if size > self.window:  # a Newton step out of reach: towards it, at the edge
                nxt *= self.window / size
            force = run.trial(*self.point(nxt))
            if self.touched and run.touching() == 0:
                return None
            r_new = self.lc(force) - target
            step_ab = nxt - ab
            if abs(r_new[0]) <= tol and abs(r_new[1]) <= tol:
                self.jacobian = jac
                return nxt, force, False
            denominator = float(step_ab @ step_ab)
            if denominator > 0:  # Broyden's update
                jac += np.outer(r_new - r - jac @ step_ab, step_ab) / denominator
            ab, r = nxt, r_new
        return None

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
        goal = max(float(present[0]), 0.0)  # the load along the pull the release goes to
        first_goal = goal
        releasing = abs(present[1]) > rtol * max(float(np.abs(present).max()), 1e-15)
        report["release_goals"] = [goal] if releasing else []
        while True:
            present = self.lc(run.force)
            df = max(df, 1e-9 * float(np.abs(present).max()), 1e-15)
            # an increment finer than this is the fold: it is located to FOLD_RTOL force_rtol of the force
            floor = max(FOLD_RTOL * rtol * float(np.abs(present).max()), 1e-15)
            # the increment: first straight towards the goal on the pull's line (at first the present load, or
            # none if it is a push: the preload released), then the load up by df (to the end); each shortened so
            # that the predicted move is at most one numerics.step
            if releasing:
                gap = np.array([goal, 0.0]) - present
                rise = gap * min(1.0, df / max(math.hypot(*gap), 1e-300))
            else:
                rise = np.array([min(df, end - present[0]), -present[1]])
            if self.jacobian is None:
                self.jacobian = self.probe(present)
            try:
                predicted = math.hypot(*np.linalg.solve(self.jacobian, rise))
            except np.linalg.LinAlgError:
                predicted = math.inf
            if predicted > self.h:
                rise *= self.h / predicted if math.isfinite(predicted) else 0.5
            found = None
            while found is None and float(np.abs(rise).max()) >= floor:
                target = present + rise
                tol = max(rtol * max(abs(target[0]), float(np.abs(rise).max())), self.resolution())
                if releasing and math.hypot(target[0] - goal, target[1]) <= tol:
                    target = np.array([goal, 0.0])
                if abs(target[1]) <= tol:
                    target[1] = 0.0
                found = self.newton(present, target, tol)
                if found is None:
                    rise *= 0.5
            if found is None and releasing and goal > 0.0:
                # no increment towards the goal is held (the force path leaves what the array holds: its tips
                # would slide or peel): head for the pull's line at a smaller load, down to zero force, which every
                # tip holds (each tip's hold region is star-shaped about the origin, docs/model.md 4)
                goal = goal * GOAL_FACTOR if goal * GOAL_FACTOR >= GOAL_FLOOR * first_goal else 0.0
                report["release_goals"].append(goal)
                self.jacobian = None
                continue
            if found is None and releasing:  # not even towards zero force, at a kink: one guided step
                guided = max(self.guided_increment(present), floor)
                status, _ = run.advance(tuple(self.u), "load", float(present[0]) + guided, 1.0, self.h,
                                        rtol * max(abs(present[0]) + guided, guided), report)  # fmt: skip
                report["guided_steps"] += 1
                self.jacobian = None
                if status == "failed":  # the guided step's own cascade, reported by it
                    failure = report["failure"]
                    last = ArrayForce(failure["normal_force"], failure["shear_force"], 0)  # the last equilibrium's
                    failure["cross_force"] = float(self.lc(last)[1])
                    failure["largest"] = best[1] if best is not None else None  # never held along the pull
                    report["ended"] = "failed"
                    return
                continue
            if found is None:  # the fold: no target in reach, at force_rtol's resolution
                failure = self.cascade(present[0] + floor, phase)
                if failure is None:  # held again past a partial cascade: the ramp goes on from there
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
            along = target[1] == 0.0 and (not releasing or target[0] == goal)
            if releasing and along:
                report["released_at"] = {"load": float(held[0]), "path_position": run.s}
            releasing = releasing and not along
            if along and not jump and (best is None or held[0] > best[0]):  # (a jump is off its target)
                best = (float(held[0]), self.fields(float(target[0])))
            if along and target[0] >= end:
                report["ended"] = "reached"
                return
            slid = self.slide()
            report["tip_slide"] = slid
            if slid >= self.max_slide or run.s >= run.step_end:  # it holds each target only by sliding on
                failure = {**self.fields(float(target[0])), "how": "slid", "cascade_events": 0,
                           "cascade_travel": 0.0}  # fmt: skip
                failure["largest"] = best[1] if best is not None else None
                report["failure"], report["ended"] = failure, "failed"
                return
            if self.step.force_step is None:  # about one numerics.step per committed step
                moved = math.hypot(*ab)
                size = math.hypot(*rise)
                df = min(max(df * min(2.0, max(0.5, self.h / max(moved, 1e-3 * self.h))), size), 4 * size)

    def guided_increment(self, present: np.ndarray) -> float:
        """The load along u that one numerics.step of travel along u adds (shortened while a tip lets go)."""
        k = self.probe(present)
        return abs(k[0, 0]) * self.h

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
                self.jacobian = None
                again = self.newton(now, np.array([load, 0.0]), tol)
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
    report.update({"largest_relative_cross_force_error": 0.0, "unbalanced_steps": 0, "guided_steps": 0})
    solve = _Solve(run, step, u, report)
    solve.run_step(end_load(step, until, u, run.d))
