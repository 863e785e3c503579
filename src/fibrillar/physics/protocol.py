"""``[path] kind = "protocol"``: the loads a device applies, written as a lab protocol (``docs/model.md`` 9.16).

A protocol is a list of steps, each a move (``approach``: the surface rises towards the backing;
``drag``: it moves along the backing; ``pull``: it falls away), a control (``displacement``: the move is
prescribed; ``force``: the backing goes where the array holds a target force) and an end (a
``distance``, a force reached, ``until = {normal_force = ...}``, or ``"detached"``); a drag may
``hold = {normal_force = ...}``; ``repeat = N`` runs the list N times on the same array::

    [[path.steps]]
    move = "approach"
    until = { normal_force = 5e-6 }       # press until the pad pushes back with 5 uN

    [[path.steps]]
    move = "drag"
    distance = 10e-6
    hold = { normal_force = 5e-6 }        # drag 10 um at that load

    [[path.steps]]
    move = "pull"
    angle_deg = 30.0
    control = "force"
    until = "detached"                    # a growing force at 30 deg until the pad lets go

The force components have the trace's signs: ``normal_force`` > 0 compressive, ``shear_force`` > 0 resists
the drag, and ``load`` is the array's resistance along the move (> 0 when it resists; under a pull at
90 degrees it is the tension). Under force control each committed step is the backing position at
which the controlled component equals the target (:mod:`fibrillar.physics.equilibrium`); a target no
position holds is a failure, located within the step and reported with the largest force held.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, Field, field_validator, model_serializer, model_validator
from pydantic_core import PydanticCustomError

from fibrillar.physics.control import ArrayForce, ControlError, ControlledPath, Stepper
from fibrillar.physics.equilibrium import Peak, golden_max, illinois
from fibrillar.physics.modes import Mode
from fibrillar.physics.params import FrozenModel, KindParams, SceneConflict
from fibrillar.physics.path import MAX_STEPS, Phase, nominal_tip

__all__ = ["Protocol", "ProtocolParams", "ProtocolStep", "Target"]

#: the force components a target may name
COMPONENTS = ("normal_force", "shear_force", "load")
#: each move's phase in the trace
PHASES = {"approach": Phase.LOAD, "drag": Phase.DRAG, "pull": Phase.UNLOAD}
#: a position search stops when its bracket is this fraction of numerics.step wide
T_TOL_STEPS = 1e-7
#: the longest chord a force search tries from the committed state, in numerics.step (it doubles up to this)
MAX_CHORD_STEPS = 4
#: a tooth's top is sampled this far (in numerics.step) before the event that ends it: four times the path
#: tolerance to which the engine locates an event (fibrillar.engine.numerics.S_TOL_STEPS, 1e-6), so that the
#: trial ends before the event (tests/test_protocol.py checks the relation)
TOOTH_GAP_STEPS = 4e-6
#: a tooth whose top the chord's profile puts within this fraction of the level sought is sampled (the profile
#: is exact to second order in the chord: its tops were within 1e-3 of a trial's in 99 % of a Kendall pull's)
TOP_MARGIN = 1e-2
#: past a fold, a position that holds more than the fold by this fraction of the force is not a failure: the
#: limit is resolved to it where a tooth beyond a cascade holds barely more than the fold (smaller rises are
#: left: on a plateau of sliding tips the force rises by rounding, and each rise would be a step)
REHOLD = 1e-3
#: the fold search: a best sample at its piece's end is the largest of the piece if the force just before it (this
#: fraction of the piece) is lower, the force then rising into it; else golden section finds the interior maximum
END_PROBE = 1e-3
#: the most tops of a window the fold search samples (the profile's largest first)
MAX_TOPS = 8
#: a free backing: the first bracket of its turn's search is at most this, rad (about 5.7 deg); it doubles to twice it
MAX_TURN = 0.1
#: a free backing: the rotation search stops when its bracket is this wide, rad
TURN_TOL = 1e-10
#: a free backing: the first probe of its rotational stiffness, rad
TURN_PROBE = 1e-7
#: the modes in which a fibre touches the surface
TOUCHING = (Mode.STABLE, Mode.SLIDING, Mode.SIDE)


class Target(FrozenModel):
    """A force to reach or hold: exactly one component, N, with the trace's signs."""

    normal_force: float | None = Field(None, ge=-1.0, le=1.0, description="normal force, N; > 0 compressive")
    shear_force: float | None = Field(None, ge=-1.0, le=1.0, description="shear force, N; > 0 resists the drag")
    load: float | None = Field(None, ge=-1.0, le=1.0, description="the array's resistance along the move, N")
    detached: bool = Field(False, description='internal: until = "detached"')

    @model_validator(mode="after")
    def _one(self) -> Target:
        named = [k for k in COMPONENTS if getattr(self, k) is not None]
        if self.detached and named:
            raise conflict(self, (named[0],), 'an end is either "detached" or a force, not both')
        if not self.detached and len(named) != 1:
            raise conflict(
                self,
                tuple(named) or COMPONENTS,
                "name exactly one force component: normal_force, shear_force or load"
                + (f" (got {', '.join(named)})" if named else ""),
            )
        return self

    @model_serializer(mode="wrap")
    def _as_written(self, handler) -> Any:
        """As a protocol writes it: ``"detached"``, or the one component (so a dumped scene reads as its file)."""
        if self.detached:
            return "detached"
        data = handler(self)
        data.pop("detached", None)
        return data

    @property
    def component(self) -> str:
        return next(k for k in COMPONENTS if getattr(self, k) is not None)

    @property
    def value(self) -> float:
        return float(getattr(self, self.component))


class ProtocolStep(FrozenModel):
    """One step of a protocol: a move, its control and its end."""

    move: Literal["approach", "drag", "pull"] = Field(
        description="approach: the surface rises towards the backing; drag: it moves along the backing, in "
        "the drag direction; pull: it falls away from the backing"
    )
    angle_deg: float | None = Field(
        None,
        ge=0,
        le=180,
        description="approach or pull: the move's angle to the backing, deg (default 90, straight; below 90 "
        "it also moves in the drag direction, above 90 against it); a pull may be 0 or 180 (along the backing)",
    )
    control: Literal["displacement", "force"] = Field(
        "displacement", description="displacement: the move is prescribed; force: the backing goes where the "
        "array holds a target force that grows to the end",
    )  # fmt: skip
    distance: float | None = Field(None, gt=0, le=1e-2, description="displacement control: the move's length, m")
    until: Target | None = Field(
        None, description='the end: {normal_force = ...}, {shear_force = ...}, {load = ...} (N) or "detached"'
    )
    hold: Target | None = Field(
        None, description="a drag under displacement control: {normal_force = ...} held by moving the backing "
        "up or down at each step",
    )  # fmt: skip
    max_travel: float | None = Field(
        None,
        gt=0,
        le=1e-2,
        description="the most this step travels, m (default: the protocol's max_travel); under force control, "
        "a target still not held after it is a failure by sliding",
    )
    force_step: float | None = Field(
        None,
        gt=0,
        le=1.0,
        description="force control: the target's increment per committed step, N (default: adapted so that "
        "each step moves the backing about numerics.step)",
    )
    loading: Literal["dead", "guided"] | None = Field(
        None,
        description="a force-controlled pull: guided (the default: the backing moves along the pull only, the "
        "force across it what the array carries) or dead (the force vector prescribed along the pull, the "
        "backing free to move across it too, as a hanging load) (docs/model.md 9.16)",
    )

    @field_validator("until", "hold", mode="before")
    @classmethod
    def _words(cls, value: Any) -> Any:
        if value == "detached":
            return {"detached": True}
        if isinstance(value, str):
            raise ValueError('must be "detached" or a table such as {normal_force = 5e-6}')
        return value

    @model_validator(mode="after")
    def _coherent(self) -> ProtocolStep:  # noqa: C901 - one rule per clause, each with its own message
        move, until, hold = self.move, self.until, self.hold
        if move == "drag" and self.angle_deg is not None:
            raise conflict(self, ("angle_deg",), "a drag moves along the backing: angle_deg is for approach and pull")
        if move == "approach" and self.angle_deg is not None and not 0 < self.angle_deg < 180:
            raise conflict(self, ("angle_deg",), "an approach must rise towards the backing: 0 < angle_deg < 180")
        if self.control == "force":
            if until is None:
                raise conflict(self, ("until",), 'a force-controlled step needs an end: until = {normal_force = ...}, '
                               '{shear_force = ...}, {load = ...} or "detached"')  # fmt: skip
            if self.distance is not None:
                raise conflict(self, ("distance",), "a force-controlled step ends at its target (until); distance "
                               "is for displacement control")  # fmt: skip
            if hold is not None:
                raise conflict(self, ("hold",), "hold is for a drag under displacement control")
            if until.detached and move != "pull":
                raise conflict(self, ("until",), 'only a pull ends "detached"')
        else:
            if self.force_step is not None:
                raise conflict(self, ("force_step",), 'force_step is for control = "force"')
            if until is None and self.distance is None:
                raise conflict(self, ("distance", "until"), 'a displacement-controlled step needs an end: a distance, '
                               'until = {normal_force = ...} or "detached"')  # fmt: skip
            if until is not None and until.detached and move != "pull":
                raise conflict(self, ("until",), 'only a pull ends "detached"')
        if hold is not None:
            if move != "drag":
                raise conflict(self, ("hold",), "hold is for a drag (it moves the backing up or down to keep the load)")
            if hold.detached or hold.component != "normal_force":
                raise conflict(self, ("hold",), "a drag holds a normal force: hold = {normal_force = ...}")
            if self.distance is None or until is not None:
                raise conflict(self, ("hold", "distance", "until"), "a drag that holds a load ends at its distance "
                               "(give distance, not until)")  # fmt: skip
        if self.loading is not None and (move != "pull" or self.control != "force"):
            raise conflict(self, ("loading",), 'loading (dead or guided) is for a pull under control = "force"')
        if self.loading == "dead" and until is not None and not until.detached and until.component != "load":
            # a force along the pull has no component across it: one the pull's angle zeroes cannot grow
            across = {"normal_force": math.sin(self.angle), "shear_force": math.cos(self.angle)}[until.component]
            if abs(across) < 1e-9:
                raise conflict_at(self, f"until.{until.component}", until.value,
                                  f"a dead load at {math.degrees(self.angle):g} deg has no {until.component}: end at "
                                  "{load = ...} (its magnitude) or detached")  # fmt: skip
        if until is not None and not until.detached:
            self._check_sign(until)
        return self

    def _check_sign(self, until: Target) -> None:
        """A target the move cannot reach from rest: a load the array does not resist, a pull to compression,
        an approach to tension, a drag to a shear that helps it."""
        which, value = until.component, until.value
        wrong = {
            "load": (value <= 0, "the load along the move is > 0 when the array resists it"),
            "normal_force": {
                "approach": (value <= 0, "an approach presses: its normal_force target must be > 0 (compressive)"),
                "pull": (value >= 0, "a pull ends in tension: its normal_force target must be < 0 (tensile)"),
                "drag": (False, ""),
            }[self.move],
            "shear_force": (
                self.move == "drag" and value <= 0,
                "a drag is resisted: its shear_force target must be > 0",
            ),
        }[which]
        if wrong[0]:
            key = f"until.{which}"
            article = "an" if self.move == "approach" else "a"
            raise conflict_at(self, key, value, f"wrong sign for {article} {self.move}: {wrong[1]}")

    @property
    def angle(self) -> float:
        """The move's angle to the backing, rad."""
        return math.radians(90.0 if self.angle_deg is None else self.angle_deg) if self.move != "drag" else 0.0


def conflict_at(model, key: str, value: Any, message: str):
    """A conflict error located at a dotted key inside ``model`` (the file reader reports ``...key: message``).
    The message is shown as written (pydantic fills only ``{key}``-style names of the context)."""
    return PydanticCustomError("conflict", message, {"key": key, "value": value})


def conflict(model, keys: tuple[str, ...], message: str):
    """As :func:`fibrillar.physics.params.conflict` (the first of ``keys`` the file set), with the braces of a
    TOML inline table shown as written."""
    key = next((k for k in keys if k in model.model_fields_set), keys[0])
    value = getattr(model, key)
    return conflict_at(model, key, value.model_dump(exclude_defaults=True) if isinstance(value, BaseModel) else value,
                       message)  # fmt: skip


class Pivot(FrozenModel):
    """The axis a free backing turns about, in the backing's frame (before any tilt), m."""

    x: float = Field(0.0, ge=-1e-2, le=1e-2, description="along the backing, from the array's centre, m")
    y: float = Field(0.0, ge=0.0, le=1e-2, description="above the backing (away from the fibres), m")


class ProtocolParams(KindParams):
    """``[path] kind = "protocol"``: steps run in order, ``repeat`` times."""

    steps: list[ProtocolStep] = Field(description="the protocol's steps, [[path.steps]] tables, run in order")
    repeat: int = Field(1, ge=1, le=10_000, description="how many times the steps run, on the same array (cycles)")
    gap: float = Field(
        1e-6,
        ge=0,
        le=1e-3,
        description="start of the surface origin below the lowest (or nominal: gap_reference) rest tip, m",
    )
    gap_reference: Literal["lowest", "nominal", "mean"] = Field(
        "lowest",
        description="the tip height gap is measured from: the lowest rest tip (no tip starts pressed), the "
        "nominal fibre's (the same place for every seed; an approach of gap + D then indents D past it) or the "
        "mean rest tip (as the ldp path's indentation_reference)",
    )
    start_x: float = Field(
        0.0,
        ge=-1e-2,
        le=1e-2,
        description="where the surface origin (a sphere's apex) starts along the backing, from under the "
        "nominal rest tip, m, > 0 ahead in the drag direction (an ldp path's start is its load and half its drag "
        "behind: fibrillar limit on an ldp scene sets it so)",
    )
    tilt_deg: float = Field(
        0.0,
        ge=-45,
        le=45,
        description="misalignment: the backing rotated in the drag plane about the array's centre, deg "
        "(> 0 raises its +x end), the fibres with it, so that their tips reach the surface at different depths",
    )
    rotation: Literal["fixed", "free"] = Field(
        "fixed",
        description="fixed: the backing keeps its pose (tilt_deg); free: it turns in the drag plane about its "
        "pivot (a gimbal), to the rotation at which the fibres' forces have no moment about it (docs/model.md 9.16)",
    )
    pivot: Pivot | None = Field(
        None,
        description="rotation = \"free\": the gimbal's axis, in the backing's frame (x along it from the array's "
        "centre, y away from the fibres), m; default the array's centre on the backing",
    )
    direction: Literal["with_grain", "against_grain"] = Field(
        "with_grain", description="the drag direction, as for the ldp path (docs/model.md 6)"
    )
    max_travel: float = Field(
        100e-6, gt=0, le=1e-2, description="the most one step may travel before its end is given up as unreached, m"
    )
    force_rtol: float = Field(
        1e-6, gt=0, le=1e-2, description="force control: a committed step's force is within this fraction of "
        "its target (of the target's increment, if larger), dimensionless",
    )  # fmt: skip

    @model_validator(mode="after")
    def _pivot_turns(self) -> ProtocolParams:
        if self.pivot is not None and self.rotation != "free":
            raise conflict(self, ("pivot",), 'a pivot is for a backing free to turn: add rotation = "free"')
        return self

    @model_validator(mode="before")
    @classmethod
    def _some(cls, data: Any) -> Any:
        if isinstance(data, dict) and data and data.get("steps") in (None, []):  # ({}: the registry's own check)
            raise ValueError("a protocol needs at least one step: add [[path.steps]] tables (move, control, end)")
        return data

    def check_scene(self, scene) -> None:
        array = scene.array
        lo, hi = (
            array.angle_deg - array.angle_spread_deg + self.tilt_deg,
            array.angle_deg + array.angle_spread_deg + self.tilt_deg,
        )
        if not (0 < lo and hi < 180):
            raise SceneConflict(
                "tilt_deg",
                f"tilted by {self.tilt_deg:g} deg the rest angles span {lo:g}..{hi:g} deg from the world's x axis; "
                "every one must lie strictly between 0 and 180 deg",
            )
        step = scene.numerics.step
        if self.max_travel / step > MAX_STEPS:
            raise SceneConflict(
                "max_travel", f"{self.max_travel:g} m at step {step:g} m is more than {MAX_STEPS:.0e} steps"
            )


def component(normal, shear, which: str, u: tuple[float, float], d: float):
    """The force component ``which`` names (``normal_force``, ``shear_force`` or ``load``) of forces with the
    trace's signs, floats or arrays. The load is the array's resistance along the surface's move u (world,
    unit), N: -f . u with f the fibres' total force on the surface; with the trace's signs (f_x = -d shear,
    f_y = -normal) it is d shear u_x + normal u_y."""
    if which == "load":
        return d * shear * u[0] + normal * u[1]
    return normal if which == "normal_force" else shear


def _load(force: ArrayForce, u: tuple[float, float], d: float) -> float:
    """The load along u of an :class:`ArrayForce` (:func:`component`)."""
    return component(force.normal_force, force.shear_force, "load", u, d)


class _Run:
    """The state of a protocol being driven: the committed position and force, and the report."""

    def __init__(self, path: Protocol, array: Stepper, start: ArrayForce, progress) -> None:
        self.path, self.array, self.progress = path, array, progress
        self.d = path.drag_direction
        self.step = float(getattr(array, "step", 10e-9))
        self.t_tol = T_TOL_STEPS * self.step
        self.s = 0.0
        self.x, self.y = path.start()
        self.force = start
        self.trials = 0
        self.step_end = math.inf  #: the path position past which a force-controlled step's target is given up
        self.hold_guess = (0.0, 0.0)  #: a holding drag's last height offset, m, and stiffness dF_n/dy, N/m
        self.last = None  #: the pending trial: ((x, y), force)
        self.touching_committed = int(sum(array.mode_counts()[m] for m in TOUCHING))
        self.current = (0, "")  #: the step being run: (its number, its move)
        self.committed = 0  #: steps committed after the start (the trace's row of the last one)
        self.max_tension = 0.0
        #: each force-controlled committed step: (trace row, controlled component, target, force held)
        self.held_steps: list[tuple[int, str, float, float]] = []
        self.total = path.length
        # a backing free to turn about its pivot (rotation = "free"): its committed turn from the mounted pose, rad
        self.free = path.params.rotation == "free"
        self.turn = 0.0
        self.turn_slope = 0.0  #: the last rotational stiffness dM/dpsi found, N m / rad
        self.force_scale = math.hypot(start.normal_force, start.shear_force)  #: the largest force committed, N
        #: the pending trial's (turn, moment, moment scale, jump)
        self.pending_turn: tuple[float, float, float, bool] | None = None
        #: each committed step of a free backing: (trace row, turn rad, moment N m, moment scale N m, jump)
        self.turns: list[tuple[int, float, float, float, bool]] = []
        if self.free:
            self.mounted = array.fibres  # type: ignore[attr-defined]  # the fibres as mounted (tilt_deg): the pose turns are measured from
            phi, pivot = math.radians(path.params.tilt_deg), path.params.pivot or Pivot()
            self.pivot = (pivot.x * math.cos(phi) - pivot.y * math.sin(phi),
                          pivot.x * math.sin(phi) + pivot.y * math.cos(phi))  # fmt: skip

    # -- the array, with the bookkeeping -------------------------------------------

    def touching(self) -> int:
        counts = self.array.mode_counts()
        return int(sum(counts[m] for m in TOUCHING))

    def trial(self, x: float, y: float) -> ArrayForce:
        """The force with the surface at (x, y); the pending trial again if it was there (no second trial). A
        free backing is turned to the rotation that balances its moment there (:meth:`balanced`)."""
        if self.last is not None and self.last[0] == (x, y):
            return self.last[1]
        s = self.s + math.hypot(x - self.x, y - self.y)
        if self.free:
            force = self.balanced(s, x, y)
        else:
            self.trials += 1
            force = self.array.trial(s, x, y)
        self.last = ((x, y), force)
        return force

    def at(self, p) -> ArrayForce:
        """:meth:`trial` at the world point p."""
        return self.trial(float(p[0]), float(p[1]))

    def moment(self) -> tuple[float, float]:
        """The moment about the pivot of the fibres' forces on the surface at their tips, M = sum (r_i - P) x f_i
        (docs/model.md 9.16), N m, at the pending trial, and the scale its tolerance is a fraction of: the larger
        of sum |(r_i - P) x f_i| and the largest force the run has committed times the longest arm |r_i - P|."""
        tips = self.array.tip_forces()  # type: ignore[attr-defined]  # the Simulator's (an optional member)
        px, py = self.pivot
        rx, ry = tips[:, 0] - px, tips[:, 1] - py
        arms = rx * tips[:, 3] - ry * tips[:, 2]
        reach = float(np.sqrt(rx * rx + ry * ry).max(initial=0.0))
        return float(arms.sum()), max(float(np.abs(arms).sum()), self.force_scale * reach)

    def balanced(self, s: float, x: float, y: float) -> ArrayForce:
        """The trial with the surface at (x, y) and the backing turned about its pivot to the rotation psi at
        which the moment M(psi) is zero, within force_rtol of its scale: a first trial at the committed turn, a
        secant step with the last rotational stiffness (or a probe), bracketing by doubling (either way, up to
        2 MAX_TURN from the committed turn), then Illinois on psi. If the moment jumps across zero at an event (a
        tip that touches or lets go as the backing turns), the bracket closes to TURN_TOL and the step counts as
        a jump. The pending trial is left at the rotation found."""
        rtol = self.path.params.force_rtol
        seen = {}

        def at(psi):  # the moment with the backing turned by psi (this trial left pending)
            self.trials += 1
            fibres = self.mounted if psi == 0.0 else turned(self.mounted, psi, *self.pivot)
            force = self.array.trial(s, x, y, fibres=fibres)
            m, scale = self.moment()
            seen["last"] = (psi, force, m, scale)
            seen["scale"] = min(seen.get("scale", scale), scale)  # the tolerance is of the smallest scale met
            return m

        def settle(psi, jump=False):
            if seen["last"][0] != psi:
                at(psi)
            _, force, m, scale = seen["last"]
            self.pending_turn = (psi, m, scale, jump)
            return force

        psi0 = self.turn
        m0 = at(psi0)
        force0 = seen["last"][1]
        tol = rtol * seen["last"][3]
        if abs(m0) <= tol:
            return settle(psi0)
        slope = self.turn_slope
        if slope == 0.0:
            slope = (at(psi0 + TURN_PROBE) - m0) / TURN_PROBE
            if slope == 0.0:  # the moment does not change as the backing turns: let it be
                return settle(psi0)
        for way in (-math.copysign(1.0, m0 * slope), math.copysign(1.0, m0 * slope)):
            d = way * min(max(1.2 * abs(m0 / slope), 10 * TURN_TOL), MAX_TURN)
            prev, m_prev = psi0, m0
            while abs(d) <= 2 * MAX_TURN:
                psi = psi0 + d
                m = at(psi)
                if (m >= 0) != (m_prev >= 0):  # a bracket: (turn, moment) below and above zero
                    (t_lo, r_lo), (t_hi, r_hi) = sorted(((prev, m_prev), (psi, m)), key=lambda p: p[1])
                    root = illinois(at, t_lo, r_lo, t_hi, r_hi, rtol * seen["scale"], TURN_TOL)
                    while not root.jump and abs(root.r) > rtol * seen["scale"]:  # a scale met on the way is smaller
                        (t_lo, r_lo), (t_hi, r_hi) = sorted(
                            ((root.t, root.r), (t_hi if root.r < 0 else t_lo, r_hi if root.r < 0 else r_lo)),
                            key=lambda p: p[1],
                        )
                        root = illinois(at, t_lo, r_lo, t_hi, r_hi, rtol * seen["scale"], TURN_TOL)
                    self.turn_slope = (r_hi - r_lo) / (t_hi - t_lo)
                    return settle(root.t, root.jump)
                prev, m_prev, d = psi, m, 2 * d
        number, move = self.current
        raise ControlError(
            f"protocol step {number} ({move}): the backing, free to turn about its pivot, finds no turn within "
            f"{math.degrees(2 * MAX_TURN):g} deg of {math.degrees(self.turn):.6g} deg that balances the fibres' moment "
            f"({m0:.6g} N m, with normal_force = {force0.normal_force:.6g} N, shear_force = {force0.shear_force:.6g} N "
            f"at the committed turn) at path position {s:.6g} m"
        )

    def back(self) -> None:
        self.array.back()
        self.last = None

    def commit(self, x: float, y: float, force: ArrayForce, phase: Phase) -> None:
        if self.last is None or self.last[0] != (x, y):
            self.trial(x, y)
        self.touching_committed = self.touching()
        self.array.commit(int(phase))
        self.last = None
        self.committed += 1
        self.force_scale = max(self.force_scale, math.hypot(force.normal_force, force.shear_force))
        if self.free:  # a step whose moment is not balanced is one where it jumps across zero (balanced)
            assert self.pending_turn is not None  # set by the trial of a free backing
            psi, m, scale, _ = self.pending_turn
            self.turn = psi
            self.turns.append((self.committed, psi, m, scale, abs(m) > self.path.params.force_rtol * scale))
        self.s += math.hypot(x - self.x, y - self.y)
        self.x, self.y, self.force = x, y, force
        self.max_tension = max(self.max_tension, -force.normal_force)
        if self.progress is not None:
            self.progress(min(1.0, self.s / self.total))

    def value(self, force: ArrayForce, which: str, u) -> float:
        return float(component(force.normal_force, force.shear_force, which, u, self.d))

    def direction(self, step: ProtocolStep) -> tuple[float, float]:
        """The surface's move, world unit vector."""
        a, d = step.angle, self.d
        return {"approach": (d * math.cos(a), math.sin(a)), "drag": (d, 0.0), "pull": (d * math.cos(a), -math.sin(a))}[
            step.move
        ]

    # -- the steps -------------------------------------------------------------------

    def displacement(self, step: ProtocolStep, report: dict) -> None:
        """A prescribed move in increments of numerics.step, to its distance, its force or detachment; a force
        end is placed within its last increment by root finding."""
        u, phase = self.direction(step), PHASES[step.move]
        until, hold = step.until, step.hold
        limit = step.distance if step.distance is not None else self.travel_limit(step)
        travelled, touched = 0.0, self.touching() > 0
        sign = None
        if until is not None and not until.detached:
            start = self.value(self.force, until.component, u)
            if start == until.value:
                report["ended"] = "reached"
                return
            sign = 1.0 if until.value > start else -1.0
        while True:
            if until is not None and until.detached and touched and self.touching() == 0:
                report["ended"] = "detached"
                return
            h = min(self.step, limit - travelled)
            if h <= 1e-9 * self.step:
                if step.distance is None:
                    raise ControlError(
                        f"protocol step {report['step']} ({step.move}): its end ({_describe(until)}) was not reached "
                        f"within max_travel = {limit:g} m"
                    )
                report["ended"] = "distance"
                return
            x, y = self.x + h * u[0], self.y + h * u[1]
            if hold is not None:
                x, y, force = self.held(x, y, hold.value, report)
            else:
                force = self.trial(x, y)
            if sign is not None:
                r = sign * (self.value(force, until.component, u) - until.value)
                if r >= 0:
                    x, y, force = self.reach(u, until.component, until.value, sign, h, r, report)
                    self.commit(x, y, force, phase)
                    report["ended"] = "reached"
                    return
            self.commit(x, y, force, phase)
            travelled += h
            touched = touched or self.touching() > 0

    def reach(self, u, which: str, target: float, sign: float, h: float, r_h: float, report: dict):
        """The position within the chord [0, h] along u from the committed one at which ``which`` = target."""
        r0 = sign * (self.value(self.force, which, u) - target)
        tol = self.path.params.force_rtol * max(abs(target), abs(r_h - r0))

        def g(t):
            return sign * (self.value(self.trial(self.x + t * u[0], self.y + t * u[1]), which, u) - target)

        root = illinois(g, 0.0, r0, h, r_h, tol, self.t_tol)
        report["jumps"] += int(root.jump)
        x, y = self.x + root.t * u[0], self.y + root.t * u[1]
        return x, y, self.trial(x, y)

    def held(self, x: float, y: float, target: float, report: dict):
        """The backing moved up or down from (x, y) so that the normal force is ``target`` (a drag that holds
        its load): the first trial at the last step's height offset, a secant step with the last step's
        stiffness, bracketing by doubling, then Illinois on the height."""
        tol = self.path.params.force_rtol * max(abs(target), 1e-15)

        def g(t):
            return self.trial(x, y + t).normal_force - target

        t0, slope = self.hold_guess
        r0 = g(t0)
        if abs(r0) <= tol:
            return x, y + t0, self.trial(x, y + t0)
        up = 1.0 if r0 < 0 else -1.0  # the surface rises to press harder
        dt = -1.2 * r0 / slope if slope > 0 else up * 0.1 * self.step
        if not 0 < abs(dt) <= MAX_CHORD_STEPS * self.step:
            dt = up * 0.1 * self.step
        t_prev, r_prev, t = t0, r0, t0 + dt
        while abs(t - t0) <= 2 * MAX_CHORD_STEPS * self.step:
            r = g(t)
            if (r >= 0) != (r_prev >= 0):
                lo, hi = ((t_prev, r_prev), (t, r)) if r_prev < 0 else ((t, r), (t_prev, r_prev))
                root = illinois(g, lo[0], lo[1], hi[0], hi[1], tol, self.t_tol)
                report["jumps"] += int(root.jump)
                self.hold_guess = (root.t, (hi[1] - lo[1]) / (hi[0] - lo[0]) if hi[0] != lo[0] else 0.0)
                return x, y + root.t, self.trial(x, y + root.t)
            t_prev, r_prev, dt = t, r, 2 * dt
            t = t + dt
        raise ControlError(
            f"protocol step {report['step']} (drag): no height within {2 * MAX_CHORD_STEPS * self.step:g} m holds "
            f"normal_force = {target:g} N at path position {self.s:.6g} m (the array lets go or cannot carry it)"
        )

    def travel_limit(self, step: ProtocolStep) -> float:
        return step.max_travel if step.max_travel is not None else self.path.params.max_travel

    def force_controlled(self, step: ProtocolStep, report: dict) -> None:
        """A target that grows from the present force to the end (or until the array lets go); each committed
        equilibrium the position along the move at which the array holds the target (docs/model.md 9.16)."""
        u, until = self.direction(step), step.until
        if step.move == "pull":
            report["loading"] = step.loading or "guided"
        if step.loading == "dead":
            from fibrillar.physics.deadload import dead_load

            dead_load(self, step, u, until, report)
            return
        which = "load" if until.detached else until.component
        present = self.value(self.force, which, u)
        if until.detached:
            sign, end = 1.0, math.inf
        else:
            sign, end = (1.0 if until.value >= present else -1.0), until.value
        rtol = self.path.params.force_rtol
        df, h = (step.force_step, self.step) if step.force_step is not None else self.first_increment(u, which, present)
        best = None  # the largest force held: (value, the failure fields)
        self.step_end = self.s + self.travel_limit(step)  # past it, a target not held is a failure by sliding
        while True:
            df = max(df, 1e-9 * abs(present), 1e-15)  # an increment the target's float can hold
            target = present + sign * df
            last = math.isfinite(end) and sign * (target - end) >= 0
            if last:
                target = end
            tol = rtol * max(abs(target), df)
            before, jumps = present, report["jumps"]
            status, t = self.advance(u, which, target, sign, h, tol, report)
            if status == "failed":
                report["ended"] = "failed"
                report["failure"]["largest"] = best[1] if best is not None else dict(report["failure"])
                return
            held = self.value(self.force, which, u)
            # a step that holds its target within tol; one that jumps across it is past it, the nearest position
            held_to = target if status == "held" and report["jumps"] == jumps else held
            self.held_steps.append((self.committed, which, held_to, held))
            if best is None or sign * held > sign * best[0]:
                best = (held, self.fields(u, which, target))
            present = held
            if status == "held" and last:
                report["ended"] = "reached"
                return
            if self.s >= self.step_end:  # it holds each target only by sliding on: a failure by sliding
                report["failure"] = {**self.fields(u, which, target), "how": "slid", "cascade_events": 0,
                                     "cascade_travel": 0.0, "largest": best[1]}  # fmt: skip
                report["ended"] = "failed"
                return
            if status == "held" and step.force_step is None:  # about one numerics.step per committed step
                grow = min(2.0, max(0.5, self.step / max(t, 1e-3 * self.step)))
                df *= grow
                h = t * grow
            elif status == "held":
                h = t
            elif status == "tip" and step.force_step is None:  # the target was out of reach: half the rise made
                df, h = 0.5 * max(sign * (held - before), 0.0), 0.5 * t
            elif status == "rehold" and step.force_step is None:  # past a cascade: a finer ramp
                df *= 0.5

    def fields(self, u, which: str, target: float) -> dict:
        """The committed equilibrium, as the summary reports a failure."""
        force = self.force
        return {
            "target": target,
            "load": _load(force, u, self.d),
            "normal_force": force.normal_force,
            "shear_force": force.shear_force,
            "magnitude": math.hypot(force.normal_force, force.shear_force),
            "controlled": which,
            "fibres_attached_at_failure": self.touching_committed,
            "path_position": self.s,
            "surface_x": self.x,
            "surface_y": self.y,
        }

    def first_increment(self, u, which: str, present: float) -> tuple[float, float]:
        """(df, h): the force that a move of h along u adds, h one numerics.step or less, shortened (by quarters)
        until no tip lets go on the way: the ramp is then as fine as a displacement run's samples."""
        h, touching = self.step, self.touching_committed
        df = 0.0
        for _ in range(12):
            probe = self.trial(self.x + h * u[0], self.y + h * u[1])
            kept = self.touching() >= touching
            self.back()
            df = abs(self.value(probe, which, u) - present)
            if kept and df > 0:
                return df, h
            h *= 0.25
        return max(df, 1e-15), h

    def knots_ahead(self, u, which: str, sign: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The pending trial's knots (the engine's ``trial_knots``, an optional member of a Stepper: None where it
        does not say) as (t, before, after): the travel from the committed position of each event that moves a
        force, ascending, and the controlled component (signed: more is larger) just before each (one more: the
        trial's end) and just after. Straight between them, they are the trial's profile (docs/model.md 9.9,
        exact to second order in the chord)."""
        knots = getattr(self.array, "trial_knots", None)
        if knots is None:
            return None
        where, before, after = knots()

        def signed(rows):
            return sign * component(rows[:, 0], rows[:, 1], which, u, self.d)

        return where - self.s, signed(before), signed(after)

    def tops_ahead(self, u, which: str, sign: float) -> tuple[np.ndarray, np.ndarray]:
        """The tops of the pending trial's teeth (:meth:`knots_ahead`): (t, estimate) for each event at which the
        force drops (a tip that touches ends no tooth); none where the engine does not say."""
        knots = self.knots_ahead(u, which, sign)
        if knots is None:
            return np.empty(0), np.empty(0)
        t, before, after = knots
        drops = after < before[:-1]
        return t[drops], before[:-1][drops]

    def pending_at(self, u, t: float) -> bool:
        """Whether the pending trial is the one at travel t along u."""
        return self.last is not None and self.last[0] == (self.x + t * u[0], self.y + t * u[1])

    def profile_root(self, u, which: str, sign: float, v0: float, lo: float, hi: float, level: float) -> float | None:
        """Where the pending trial's profile (:meth:`knots_ahead`: its chord from the committed position, force v0
        there, to hi) first reaches ``level`` after lo, or None (the engine does not say, or the profile does not
        reach it there). A jump across the level at an event gives the event."""
        knots = self.knots_ahead(u, which, sign)
        if knots is None:
            return None
        t_event, end_v, after = knots
        ts = np.concatenate((t_event, [hi]))
        starts = np.concatenate(([0.0], t_event))
        start_v = np.concatenate(([v0], after))
        for a, b, va, vb in zip(starts, ts, start_v, end_v, strict=True):
            if b <= lo or b <= a:
                continue
            if va >= level:  # it jumps across at the event that starts this piece
                t = float(a)
            elif vb >= level:
                t = float(a + (b - a) * (level - va) / (vb - va))
            else:
                continue
            return t if lo + self.t_tol < t < hi else None  # a guess at the bracket's end is no guess
        return None

    def teeth(
        self, f, lo: float, hi: float, level: float, tol: float, samples: list, tops
    ) -> tuple[float, float] | None:
        """The force at ``hi`` is below ``level`` (both signed so that more is larger), but it may have reached it
        on the way from ``lo``: the force is continuous between located events and drops where a tip lets go,
        a sawtooth whose teeth end at the events, so a chord can step over a tooth's top. ``tops`` is the
        chord's (:meth:`tops_ahead`, read before any other trial): each top in (lo, hi) whose estimate comes
        within TOP_MARGIN of the level is tried, TOOTH_GAP_STEPS before its event, nearest first (a top within
        two gaps of the last tried is the same tooth), into ``samples``; returns the
        first (t, f(t)) within ``tol`` of the level or above it, or None."""
        gap = TOOTH_GAP_STEPS * self.step
        where, estimate = tops
        where = where - gap
        near = np.flatnonzero(
            (where > max(lo, self.t_tol)) & (where < hi) & (estimate >= level - tol - TOP_MARGIN * abs(level))
        )
        seen = lo
        for t in where[near]:  # a chord of a Kendall pull has hundreds of events: only the near ones are looked at
            if not t > seen:
                continue
            t = float(t)
            v = f(t)
            samples.append((t, v, True))
            if v >= level - tol:
                return t, v
            seen = t + 2 * gap
        return None

    def advance(self, u, which: str, target: float, sign: float, h: float, tol: float, report: dict):
        """One force-controlled step to ``target`` along u; returns (status, t), t the travel committed:

        - ``held``: the nearest position ahead that holds the target (within a window of MAX_CHORD_STEPS
          steps, or past a cascade), committed;
        - ``tip``: no position in the window holds it, but the force rises before it falls: the largest force
          in the window (the fold's tip, or the window's end if the force is still rising), committed;
        - ``rehold``: from the committed position (the fold) the force only falls ahead, the array jumps
          (traversed in chords of numerics.step like a displacement run, committed), and past the cascade a
          position holds more than the fold's force, by REHOLD of the force or half way to the target, but
          not the target: its crossing of that level, committed (the ramp goes on from there);
        - ``failed``: it jumps and no position holds that level before no tip touches: the failure, reported
          with the fold's force (docs/model.md 9.16).

        Each position is a trial from the committed state, and each chord that ends below what it seeks has
        the tops of its teeth sampled (:meth:`teeth`): where tips let go the force is a sawtooth whose largest
        values are just before the events, and a chord's end can miss them."""
        window = MAX_CHORD_STEPS * self.step
        goal = sign * target  # signed, as every force here, so that more is larger
        v0 = sign * self.value(self.force, which, u)
        samples = [(0.0, v0, False)]  # (t, force, whether it is a tooth's top): every one before the answer is below it
        phase = PHASES[report["move"]]
        touched = self.touching_committed > 0  # a free array that reaches the surface is not letting go

        def f(t):
            return sign * self.value(self.trial(self.x + t * u[0], self.y + t * u[1]), which, u)

        def commit_at(t, v, level, jumped):
            """The force reaches ``level`` at t (v = f(t)) and is below it at each sample before: commit the crossing
            from the last of those (Illinois; t itself within tol). Passing a lower tooth's top, or a jump of the
            force across the level, is a jump (the array snaps forward at its load)."""
            before = [p for p in samples if p[0] < t]
            jumped = jumped or any(p[2] for p in before)
            if abs(v - level) > tol:
                lo, v_lo, _ = max(p for p in before if p[1] < level)
                # the chord's profile puts the crossing to second order (its kinks and jumps at the events, where
                # regula falsi is slow): try there first, and keep it as an end of the bracket
                start = samples[0][1]  # the committed position's force (the cascade's committed on from the fold)
                guess = self.profile_root(u, which, sign, start, lo, t, level) if self.pending_at(u, t) else None
                if guess is not None:
                    v_g = f(guess)
                    if abs(v_g - level) <= tol:
                        t, v = guess, level
                    elif v_g > level:
                        t, v = guess, v_g
                    else:
                        lo, v_lo = guess, v_g
            if abs(v - level) > tol:
                found = illinois(lambda q: f(q) - level, lo, v_lo - level, t, v - level, tol, self.t_tol)
                t, jumped = found.t, jumped or found.jump
            report["jumps"] += int(jumped)
            x, y = self.x + t * u[0], self.y + t * u[1]
            self.commit(x, y, self.trial(x, y), phase)
            return t

        t_prev, t = 0.0, min(max(1.25 * h, 1e3 * self.t_tol), window)
        while True:
            v = f(t)
            samples.append((t, v, False))
            let_go = touched and self.touching() == 0  # no tip touches at t
            if not let_go and v >= goal - tol:
                return "held", commit_at(t, v, goal, False)
            tops = self.tops_ahead(u, which, sign)
            top = self.teeth(f, t_prev, t, goal, tol, samples, tops)
            if top is not None:
                return "held", commit_at(*top, goal, False)
            if let_go or t >= window:
                break
            t_prev, t = t, min(2 * t, window)
        # the largest force in the window: the tops the last chord's profile puts near the best sample's force
        # (exact at each, largest first), then golden section on the piece about the best sample, from the sample
        # before it to it if it is a tooth's top (the force drops just after), else to the sample after it
        best = max(p[1] for p in samples)
        gap = TOOTH_GAP_STEPS * self.step
        for k in np.argsort(-tops[1])[:MAX_TOPS]:
            t_top = float(tops[0][k]) - gap
            if tops[1][k] < best - TOP_MARGIN * max(abs(best), abs(goal)):
                break
            if self.t_tol < t_top < window:
                samples.append((t_top, f(t_top), True))
        samples.sort()
        holds = [p for p in samples if p[0] > self.t_tol and p[1] >= goal - tol]
        if holds:  # a top sampled here holds the target after all: the nearest that does
            return "held", commit_at(*min(holds)[:2], goal, False)
        j = max(range(len(samples)), key=lambda k: samples[k][1])
        a = samples[max(j - 1, 0)][0]
        b = samples[j][0] if samples[j][2] else samples[min(j + 1, len(samples) - 1)][0]
        t_j, v_j = samples[j][:2]
        if b > a and t_j == b and f(b - END_PROBE * (b - a)) < v_j:
            peak = Peak(t_j, v_j, 1)  # rising into its piece's end (a tooth's top, the window's end): the largest
        elif b > a:
            peak = golden_max(f, a, b, self.t_tol, (t_j, v_j))  # an interior maximum
        else:
            peak = Peak(t_j, v_j, 0)
        if peak.t > 0 and peak.value > v0 + tol:  # the fold's tip lies ahead: hold the largest force there
            if peak.value >= goal - tol:  # it holds the target after all (between two samples)
                return "held", commit_at(peak.t, peak.value, goal, False)
            x, y = self.x + peak.t * u[0], self.y + peak.t * u[1]
            self.commit(x, y, self.trial(x, y), phase)
            return "tip", peak.t
        # the committed equilibrium is the fold's tip: the array jumps (a cascade), in chords of numerics.step,
        # until a position holds the target, or more than the fold by REHOLD of the force (or half way to the
        # target: the fold was not the largest force, and the ramp goes on from there), or no tip touches
        level = min(goal, v0 + max(tol, min(0.5 * (goal - v0), REHOLD * max(abs(v0), self.force_scale))))
        failure = {**self.fields(u, which, target), "how": "detached", "cascade_events": 0}
        travelled = 0.0
        while True:
            if self.s >= self.step_end:
                failure["how"] = "slid"  # still touching after the step's max_travel: it slides on
                break
            samples = [(0.0, sign * self.value(self.force, which, u), False)]
            v = f(self.step)
            samples.append((self.step, v, False))
            top = (self.step, v) if v >= level and (self.touching() > 0 or not touched) else None
            top = top or self.teeth(f, 0.0, self.step, level, 0.0, samples, self.tops_ahead(u, which, sign))
            if top is not None:  # it holds more than the fold again, past the cascade: a jump
                if top[1] >= goal - tol:
                    return "held", commit_at(*top, goal, True)
                return "rehold", commit_at(*top, level, True)
            x, y = self.x + self.step * u[0], self.y + self.step * u[1]
            self.commit(x, y, self.trial(x, y), phase)
            travelled += self.step
            failure["cascade_events"] += self.force.events
            if touched and self.touching_committed == 0:
                break
        failure["cascade_travel"] = travelled
        report["failure"] = failure
        return "failed", travelled


def turned(fibres, phi: float, px: float, py: float):
    """The fibres on their backing turned by ``phi`` (rad, > 0 anticlockwise: it raises the +x end) about world
    (px, py), as one rigid body: each root rotated about the point and each rest angle turned by phi; the fibres
    themselves (lengths, stiffnesses) unchanged (docs/model.md 9.16)."""
    from fibrillar.physics.fibre import EulerCappedAxial, PseudoRigidFibre

    c, s = math.cos(phi), math.sin(phi)
    x, y = np.asarray(fibres.root_x) - px, np.asarray(fibres.root_y) - py
    return PseudoRigidFibre(
        px + x * c - y * s,
        py + x * s + y * c,
        fibres.rest_length,
        np.asarray(fibres.rest_angle) + phi,
        fibres.config,
        buckling=isinstance(fibres.axial, EulerCappedAxial),
    )


def _describe(target: Target | None) -> str:
    if target is None:
        return "none"
    return '"detached"' if target.detached else f"{target.component} = {target.value:g} N"


class Protocol(ControlledPath):
    """The steps of :class:`ProtocolParams`, run ``repeat`` times (see the module docstring)."""

    name = "protocol"
    Params = ProtocolParams

    def __init__(self, params: ProtocolParams, reference_x: float, reference_y: float, lean_cos: float) -> None:
        super().__init__(params, reference_x, reference_y)
        with_grain = -1.0 if lean_cos >= 0 else 1.0  # as the ldp path (docs/model.md 6)
        self.drag_sign = with_grain if params.direction == "with_grain" else -with_grain
        self._tables: dict[str, Any] = {}

    @classmethod
    def for_array(cls, params, fibres, array):
        return cls(params, *cls.reference(params, fibres, array), lean_cos=math.cos(math.radians(array.angle_deg)))

    @classmethod
    def mount(cls, params: ProtocolParams, fibres):
        """The fibres on a backing tilted by ``tilt_deg`` (docs/model.md 9.16): each root rotated about the
        array's centre (x = 0 on y = 0) and each rest angle turned by the tilt, so the array is the same
        rigid body, rotated; the fibres themselves (lengths, stiffnesses) are unchanged."""
        if params.tilt_deg == 0.0:
            return fibres
        return turned(fibres, math.radians(params.tilt_deg), 0.0, 0.0)

    @classmethod
    def reference(cls, params, fibres, array) -> tuple[float, float]:
        """The nominal tip's x, and the height of the lowest rest tip (the surface starts ``gap`` below every
        tip) or of the nominal one (``gap_reference``)."""
        x, y = nominal_tip(fibres, array)
        if params.gap_reference == "nominal":
            return x, y
        _, tip_y = fibres.rest_tips()
        return x, float(np.min(tip_y) if params.gap_reference == "lowest" else np.mean(tip_y))

    @property
    def length(self) -> float:
        p = self.params
        return p.repeat * sum(s.distance or p.max_travel for s in p.steps)

    @property
    def drag_direction(self) -> float:
        return self.drag_sign

    def start(self) -> tuple[float, float]:
        return self.reference_x + self.drag_sign * self.params.start_x, self.reference_y - self.params.gap

    def drive(self, array, start, progress=None) -> None:
        run = _Run(self, array, start, progress)
        key = _preload_key(array, self.params)
        kept = _PRELOADS.get(key) if key is not None else None
        cycles = []
        for cycle in range(1, self.params.repeat + 1):
            steps = []
            run.max_tension = max(0.0, -run.force.normal_force)
            if kept is not None:  # this process ran these steps for this scene already: go on from there
                saved, state, reports = kept
                array.restore(saved)
                run.__dict__.update(copy.deepcopy(state))
                steps = copy.deepcopy(reports)
            for number, step in enumerate(self.params.steps, start=1):
                if number <= len(steps):
                    continue
                if key is not None and kept is None and number == len(self.params.steps):
                    _keep_preload(key, array, run, steps)
                report = {"cycle": cycle, "step": number, "move": step.move, "control": step.control,
                          "ended": None, "jumps": 0}  # fmt: skip
                s0, trials0, n0, held0 = run.s, run.trials, run.committed, len(run.held_steps)
                run.current = (number, step.move)
                if step.control == "force":
                    run.force_controlled(step, report)
                else:
                    run.displacement(step, report)
                errors = [abs(h - tg) / max(abs(tg), 1e-300) for _, _, tg, h in run.held_steps[held0:]]
                report.update({
                    "travel": run.s - s0, "trials": run.trials - trials0, "committed_steps": run.committed - n0,
                    "normal_force": run.force.normal_force, "shear_force": run.force.shear_force,
                    "largest_relative_force_error": max(errors) if errors else None,
                })  # fmt: skip
                if run.free:
                    report["turn_deg"] = math.degrees(run.turn)
                steps.append(_jsonable(report))
            self.held_steps = run.held_steps
            failures = [s["failure"] for s in steps if "failure" in s]
            cycles.append({"cycle": cycle, "max_tension_committed": run.max_tension,
                           "limit": failures[0] if failures else None, "steps": steps})  # fmt: skip
        self._tables = {"protocol": {"force_rtol": self.params.force_rtol, "position_tol": run.t_tol,
                                     "trials": run.trials, "cycles": cycles}}  # fmt: skip
        self.turns = run.turns
        if run.free:
            balanced = [abs(m) / scale for _, _, m, scale, jump in run.turns if not jump and scale > 0]
            self._tables["protocol"]["rotation"] = {
                "pivot_world": list(run.pivot),
                "turn_tol_deg": math.degrees(TURN_TOL),
                "final_turn_deg": math.degrees(run.turn),
                "turn_range_deg": [math.degrees(min(t for _, t, *_ in run.turns)) if run.turns else 0.0,
                                   math.degrees(max(t for _, t, *_ in run.turns)) if run.turns else 0.0],
                "largest_relative_moment": max(balanced, default=0.0),
                "moment_jumps": sum(1 for *_, jump in run.turns if jump),
            }  # fmt: skip

    def summary_tables(self) -> dict[str, Any]:
        return self._tables


#: the preload a process ran last, for protocols that differ only in their last step (fibrillar limit's
#: directions, docs/model.md 9.17): key -> (the engine's saved state, the run's, the reports of the steps)
_PRELOADS: dict[str, tuple] = {}
#: the run's attributes that are not its state
_NOT_STATE = ("path", "array", "progress", "mounted")


def _preload_key(array, params: ProtocolParams) -> str | None:
    """The name of a protocol's steps but its last, on this scene and engine; None if they cannot be kept (one
    step, cycles, or an engine that cannot save and restore its committed state)."""
    scene = getattr(array, "scene", None)
    if scene is None or not hasattr(array, "save") or params.repeat != 1 or len(params.steps) < 2:
        return None
    data = scene.model_dump(mode="json")
    data["path"]["steps"] = data["path"]["steps"][:-1]
    text = json.dumps([type(array).__qualname__, data], sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _keep_preload(key: str, array, run: _Run, reports: list) -> None:
    """Keep the committed state before the last step (one preload kept per process: the newest)."""
    saved = array.save() if run.last is None else None
    if saved is None:
        return
    state = {k: v for k, v in vars(run).items() if k not in _NOT_STATE}
    _PRELOADS.clear()
    _PRELOADS[key] = (saved, copy.deepcopy(state), copy.deepcopy(reports))


def _jsonable(report: dict) -> dict:
    out = {}
    for k, v in report.items():
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = None
        out[k] = v
    return out
