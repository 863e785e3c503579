"""The numerical constants of the continuous scheme, one source for the rules and the driver, and the error a run
stops with. Each tolerance is stated, with its reason, in ``docs/model.md`` section 9."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

#: rule rounds one fibre may take per BUDGET_PATH of path before it is stopped for the rest of its step (and a
#: STEP_LIMIT event raised), and at least this many in any step: a budget of the path, not of the step, because the
#: step only samples the path (docs/model.md 9.2) and resolved cycles come at their own spacing (9.6, event_budget)
EVENT_BUDGET = 500
#: the path the budget is given for, m (the default step)
BUDGET_PATH = 10e-9
#: the most samples side contact takes along a shaft (16 per feature length, docs/model.md 9.3, up to this)
SHAFT_SAMPLES_MAX = 2048
#: spacing of the tip's path sampled during swing-back, m (finer on rough surfaces)
SWEEP_SPACING = 20e-9
#: path-position tolerance of located events, in steps
S_TOL_STEPS = 1e-6
#: tip-position tolerance of a sliding tip, m (K_a U_TOL ~ 1e-12 N)
U_TOL = 1e-13
#: a positive stand-in for a margin of exactly zero at a bracket's start
TINY = 1e-300
#: force tolerance of located events and sliding tips, N (1e-4 nN)
FORCE_TOL = 1e-13
#: distance tolerance of a tip meeting the surface, m (K_a GAP_TOL ~ 1.5e-14 N)
GAP_TOL = 1e-15
#: sliding hysteresis, N (0.01 nN): a sliding tip holds again once its held force is this far inside
#: the envelope, and a tip that has just stopped slides again once this far outside (detachment is
#: never delayed: see hold_margin). Where a tip moves almost normal to its shaft (stiffness
#: K_t / L^2 ~ 3e-3 N/m) its held force wanders in and out of the envelope by ~0.005 nN within a
#: step, which would make it stick and slip at every round; it changes modes, not forces
STICK_TOL = 1e-11
#: samples of a slide's second look, at uniform steps over one fibre length, where its growing steps found
#: neither a hold nor the floor: growing steps can step over the short stretches of a crest where the tip is
#: back on its limit (docs/model.md 9.5, "A second look before sliding off"); 4096 over a 20 um fibre is 5 nm
SLIDE_SCAN = 4096


#: the diagnostics that count a bound of the simulation reached (docs/model.md 9.12): a run with any of
#: them is marked ``hit_bound`` in a study and never averaged in. ``pressed_at_start`` is not one: it
#: counts tips the path did not bring into contact, which the run then handles exactly (9.3).
BOUND_DIAGNOSTICS = ("event_budget_hits", "slid_off", "paper_oscillations")


def event_budget(step: float) -> int:
    """The rule rounds one fibre may take in a step of ``step`` metres (docs/model.md 9.6): EVENT_BUDGET per BUDGET_PATH
    of path, at least EVENT_BUDGET. A dragged spatula's resolved stick-peel can peel every 0.16 nm of path (9.6, "A
    held spatula on the half-circle"), 500 cycles in one 80 nm step: a fixed budget per step stopped at 80 nm steps
    what it lets through at 40 nm, so the answer depended on the sampling interval."""
    return max(EVENT_BUDGET, math.ceil(EVENT_BUDGET * step / BUDGET_PATH - 1e-9))


def hit_bound(diagnostics: dict[str, Any]) -> bool:
    """True if a run's ``summary["diagnostics"]`` counts a bound reached."""
    return any(diagnostics.get(k) for k in BOUND_DIAGNOSTICS)


def pressed_at_start(gap: ArrayLike) -> int:
    """How many rest tips the surface overlaps at s = 0 (``gap``: each rest tip's height above it, m). Such a
    tip is in contact from the start, pressed onto the surface at once rather than by the path
    (docs/model.md 9.3), and may be past buckling before the first step: ``diagnostics.pressed_at_start``."""
    return int(np.count_nonzero(np.asarray(gap) < -GAP_TOL))


class SimulationError(RuntimeError):
    """The simulation cannot go on: the message names the step, the fibre and its mode."""
