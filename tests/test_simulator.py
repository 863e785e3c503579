"""Analytic tests of the event-driven simulator (continuous scheme).

Every expectation here follows from the physics of the model or from the
simulator's own contract, never from a stored snapshot:

* closed forms: JKR pull-off, Kendall peel, force = -grad U;
* symmetries: identical fibres on a flat add up, a sinusoid shifted by a
  wavelength is the same surface, the same seed is the same array;
* limits: an effect that cannot trigger changes nothing, a smaller step
  converges, the grain decides the sign of a spatula array's drag force;
* bookkeeping: the event log replays to the final modes, the trace is finite,
  its mode counts add up and it has one row per step.

Conventions (``fibrillar.result``): trace ``normal_force`` > 0 compressive,
< 0 tensile; ``shear_force`` > 0 resists the drag; summary ``max_adhesion``
>= 0 is the largest tensile total. Event forces are the force a fibre exerts
on the surface just before the event, world axes, ``force_y`` > 0 tensile.

Scenes are kept small (a few fibres, paths of a few micrometres) so that the
file runs in well under a minute. Runs that several tests share are computed
once (:func:`shared_run`), inside the first test that needs them, so that they
too run under the ``np.errstate(all="raise")`` of ``conftest.py``.

Several tests were written against bugs found in the first version of the
simulator (3648164) and fixed since; their comments say which ("Regression").
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math

import numpy as np
import pytest

from fibrillar import hookimpl
from fibrillar.engine.events import count_kinds, replay
from fibrillar.engine.numerics import FORCE_TOL, STICK_TOL
from fibrillar.engine.observers import default_observers
from fibrillar.engine.select import Simulator, simulate
from fibrillar.physics.laws import local_components
from fibrillar.physics.modes import MARKERS, Cause, Mode
from fibrillar.physics.path import Phase
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import scene_from_dict
from fibrillar_jkr import jkr_pull_off_force
from fibrillar_kendall import kendall_peel_force
from strategies.approx import approx

# -- Table 1 numbers the closed forms need ------------------------------------

W = 0.03  # work of adhesion, J/m^2 (both laws)
R_TIP = 150e-9  # JKR tip radius, m
STRIP = dict(width=200e-9, thickness=10e-9, youngs_modulus=1e9)  # Kendall spatula
F_JKR = jkr_pull_off_force(R_TIP, W)  # 21.2 nN
L0 = 18.5e-6
K_AXIAL = math.pi * (300e-9) ** 2 * 1e9 / L0  # 15.28 N/m
F_EULER = math.pi**2 * 1e9 * (math.pi * (300e-9) ** 4 / 4) / (0.69 * L0) ** 2  # 385 nN


#: how far a force recorded at a located event may sit from the envelope, N: the root finder's
#: force tolerance (the sliding hysteresis band delays slides only, never a detachment)
ENVELOPE_TOL = 10 * FORCE_TOL
#: a slide that follows a stick waits until the force is STICK_TOL (0.01 nN) past the limit
SLIDE_TOL = STICK_TOL + ENVELOPE_TOL


def peel_force(alpha):
    return kendall_peel_force(alpha, W, STRIP["width"], STRIP["thickness"], STRIP["youngs_modulus"])


# -- scenes -------------------------------------------------------------------

#: one vertical fibre, pressed 1 um into a flat and pulled straight off (load-pull, no drag)
BASE = {
    "seed": 1,
    "array": {"count": 1, "length_spread": 0.0, "angle_spread_deg": 0.0, "angle_deg": 90.0},
    "tip": {"law": "jkr"},
    "surface": {"kind": "flat"},
    "path": {
        "indentation": 1e-6,
        "approach_angle_deg": 90.0,
        "unload_angle_deg": 90.0,
        "load_distance": 2e-6,
        "drag_distance": 0.0,
        "unload_distance": 3e-6,
    },
}

#: a short load-drag-pull path at the paper's 45 deg
LDP = {
    "indentation": 2e-6,
    "approach_angle_deg": 45.0,
    "unload_angle_deg": 45.0,
    "load_distance": 6e-6,
    "drag_distance": 1e-6,
    "unload_distance": 6e-6,
}

#: the paper's spreads (length +-1.5 um, angle +-5 deg) at theta0 = 51 deg
SPREAD = {"length_spread": 1.5e-6, "angle_spread_deg": 5.0, "angle_deg": 51.0}


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def scene(**tables):
    """BASE with some tables (or keys within them) replaced."""
    return scene_from_dict(_merge(BASE, tables))


# -- a probe: the simulator's state after every step ------------------------------


class StateProbe:
    """Observer of every step's end: from the array's view (the ``fibrillar_array`` hook: each fibre's mode,
    tip, shaft angle and force) it checks the state the trace came from, independently of the engine.

    ``fibrillar_array`` is called once per step, after the step's events (``fibrillar_events``). There the
    probe computes, for every tip in contact (modes 1 and 2):

    * the force as ``-grad U`` by central finite differences of ``fibres.energy`` at the tip, and its
      difference from the force the engine reports;
    * the sum over the array, for comparison with the trace row;
    * the law's hold margin of held tips (must not be negative: a held tip outside its envelope is a
      missed event), and how far sliding tips are outside their shear limits (must not be positive);
    * whether a tip held (mode 1) through a step without events moved on the surface (it must not: a
      held tip is pinned);
    * whether any free fibre (mode 0) has its rest tip inside the surface.
    """

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        parts = sim.parts
        self.fibres, self.law, self.surface, self.path = parts.fibres, parts.law, parts.surface, parts.path
        self.surface_height = parts.surface_height
        self.lean = 1.0 if math.cos(math.radians(parts.scene.array.angle_deg)) >= 0 else -1.0
        self.rest_x, self.rest_y = self.fibres.rest_tips()
        self.totals: list[complex] = []
        self.fd_error = 0.0
        self.held_margin = math.inf
        self.slide_excess = -math.inf
        self.pinned_drift = 0.0
        self.side_rows = 0
        self.inside_while_free: list[tuple[int, int, float]] = []  # (step, fibre, depth)
        self._last_u = None
        self._last_mode = None
        self._moved = np.empty(0, dtype=np.int64)

    @hookimpl
    def fibrillar_events(self, step, events):
        self._moved = events["fibre"]

    def law_frame(self, fx, fy, u, theta):
        """(normal, tangential, peel angle) as the law sees a tip at surface position u (docs/model.md 9.4)."""
        angle = self.surface.local_angle(u)
        n, t = local_components(fx, fy, angle)
        if self.lean > 0:
            return n, t, theta - angle
        return n, -t, math.pi - theta + angle

    @hookimpl
    def fibrillar_array(self, step, path_position, array):
        s = float(path_position)
        ox, _ = self.path.offset(s)
        mode = array["mode"].astype(np.int64)
        u = array["tip_x"] - ox  # the tip in the surface's frame
        total = 0j
        contact = np.flatnonzero((mode == Mode.STABLE) | (mode == Mode.SLIDING))
        if contact.size:
            x, y = array["tip_x"][contact], array["tip_y"][contact]
            h = 1e-12  # m: the energy is smooth on this scale (1e-7 of a fibre length)
            energy = self.fibres.energy
            fx = -(energy(x + h, y, contact) - energy(x - h, y, contact)) / (2 * h)
            fy = -(energy(x, y + h, contact) - energy(x, y - h, contact)) / (2 * h)
            gx, gy = array["force_x"][contact], array["force_y"][contact]
            self.fd_error = max(self.fd_error, float(np.max(np.hypot(fx - gx, fy - gy))))
            total = complex(fx.sum(), fy.sum())
            n, t, peel = self.law_frame(gx, gy, u[contact], array["theta"][contact])
            held = mode[contact] == Mode.STABLE
            if held.any():
                margin = self.law.hold_margin(n[held], t[held], peel[held])
                self.held_margin = min(self.held_margin, float(margin.min()))
            sliding = ~held
            if sliding.any():  # a sliding tip is on the limit it pushes against, so within both
                lower, upper = self.law.shear_limits(n[sliding], peel[sliding])
                excess = np.maximum(t[sliding] - upper, lower - t[sliding])
                self.slide_excess = max(self.slide_excess, float(excess.max()))
        self.totals.append(total)
        self.side_rows += int(np.count_nonzero(mode == Mode.SIDE))
        free = np.flatnonzero(mode == Mode.NONE)
        if free.size:
            depth = self.surface_height(self.rest_x[free], s) - self.rest_y[free]
            for i in np.flatnonzero(depth > 1e-9):
                self.inside_while_free.append((step, int(free[i]), float(depth[i])))
        if self._last_u is not None:
            quiet = (mode == Mode.STABLE) & (self._last_mode == Mode.STABLE)
            quiet[self._moved] = False
            if quiet.any():
                self.pinned_drift = max(self.pinned_drift, float(np.max(np.abs(u[quiet] - self._last_u[quiet]))))
        self._last_u, self._last_mode = u.copy(), mode.copy()


@dataclasses.dataclass(frozen=True)
class ProbedRun:
    result: object
    probe: StateProbe
    parts: object


def probed_run(sc) -> ProbedRun:
    """Run ``sc`` as :func:`fibrillar.simulate` does (with its event log), plus a :class:`StateProbe`."""
    parts = assemble(sc)
    builtin = default_observers(sc)
    sim = Simulator(parts, observers=builtin)
    probe = StateProbe(sim)
    sim.hooks.register(probe)
    result = sim.run().with_log(builtin[0])
    return ProbedRun(result, probe, parts)


#: the runs several tests share: modest arrays with the paper's spreads on the paper's 2 cm sphere
SHARED = {
    "jkr_with_grain": dict(
        array={"count": 6, **SPREAD},
        tip={"law": "jkr"},
        surface={"kind": "sphere"},
        path=LDP | {"drag_distance": 1.5e-6},
    ),
    "kendall_with_grain": dict(
        array={"count": 4, **SPREAD}, tip={"law": "kendall"}, surface={"kind": "sphere"}, path=LDP
    ),
    "kendall_against_grain": dict(
        array={"count": 4, **SPREAD},
        tip={"law": "kendall"},
        surface={"kind": "sphere"},
        path=LDP | {"direction": "against_grain"},
    ),
}


@functools.cache
def shared_run(name: str) -> ProbedRun:
    return probed_run(scene(**SHARED[name]))


def kendall_components(events):
    """(normal, tangential, alpha) of event forces on a flat, for fibres with theta0 < 90 deg.

    normal is compressive-positive (-force_y), tangential is +x (force_x), and
    alpha = atan2(-normal, tangential) is the direction of the force, the
    Kendall law's default reading of the peel angle (peel_angle = "force").
    """
    normal, tangential = -events["force_y"], events["force_x"]
    return normal, tangential, np.arctan2(-normal, tangential)


# -- 1. a single vertical fibre pulls off at F_JKR ----------------------------------


@pytest.mark.parametrize("step", [10e-9, 100e-9, 500e-9], ids=["default-10nm", "coarse-100nm", "coarse-500nm"])
def test_vertical_fibre_pulls_off_at_the_jkr_force(step):
    # A vertical fibre pulled straight off a flat carries only axial tension
    # (no shear, no rotation). Its tip holds until the tension reaches the JKR
    # pull-off force, and the array's largest tension is that force, at the
    # instant of detachment, whatever the sampling step.
    # Regression: at 3648164 every step <= 40 nm gave 19.10 nN = 0.9009 F_JKR, the
    # pre-event force being taken at the far end (`lo`) of the root finder's bracket.
    result = simulate(scene(numerics={"step": step}))
    assert result.summary["events_by_cause"].get("adhesion_limit") == 1
    assert result.summary["max_adhesion"] == approx(F_JKR, rel=0.01)


@pytest.mark.parametrize("step", [10e-9, 100e-9, 500e-9])
def test_vertical_pull_off_is_located_where_the_stretch_reaches_f_jkr(step):
    # Analytic event position: the surface is 1 um above the rest tip at the end
    # of the 2 um vertical load and falls 1 m per metre of path afterwards. The
    # tip is pinned and the stretch is along the axis, so the tension is
    # K_a (y_rest - y_surface), reaching F_JKR at s = load + Delta + F_JKR / K_a.
    # The event is located by root finding, to about 1e-14 m.
    result = simulate(scene(numerics={"step": step}))
    pull = result.events[result.events["cause"] == Cause.ADHESION_LIMIT]
    assert pull.size == 1
    expected = 2e-6 + 1e-6 + F_JKR / K_AXIAL
    assert pull["path_position"][0] == approx(expected, abs=1e-12)


def test_event_tip_lies_on_the_surface_at_the_event():
    # A tip that touches, holds, slides or detaches is on the surface at that
    # instant, so an event's recorded tip must be at the surface height at the
    # event's own path position. Minimal case: the vertical pull-off at 10 nm.
    # (Regression: at 3648164 the pull-off's tip was recorded 0.1375 nm below it.)
    sc = scene()
    result = simulate(sc)
    parts = assemble(sc)
    on_surface = np.isin(
        result.events["cause"],
        [Cause.TIP_TOUCHED, Cause.FRICTION_LIMIT, Cause.ADHESION_LIMIT, Cause.REENGAGED, Cause.LIMIT_HOLDS],
    )
    ev = result.events[on_surface]
    height = parts.surface_height(ev["tip_x"], ev["path_position"])
    np.testing.assert_allclose(ev["tip_y"], height, rtol=0, atol=1e-12)


# -- 2. identical fibres on a flat add up -----------------------------------------------


@pytest.mark.parametrize(
    "law, direction",
    [("jkr", "with_grain"), ("kendall", "against_grain")],
)
def test_identical_fibres_on_a_flat_add_up(law, direction):
    # A flat surface is the same under every fibre and the path only translates
    # it, so N identical fibres (no spreads) at any pitch each live through the
    # same history as one fibre alone: the same events at the same path
    # positions, the same force. The totals are N times the single fibre's and
    # every row's mode counts are N times its. Only rounding (tip x differs by
    # the pitch) and root-finding tolerances (~FORCE_TOL = 1e-13 N) separate them.
    n = 4
    tables = dict(
        array={"angle_deg": 60.0, "pitch": 3e-6},
        tip={"law": law},
        path={**LDP, "load_distance": 4e-6, "unload_distance": 4e-6, "direction": direction},
    )
    one = simulate(scene(**tables))
    many = simulate(scene(**_merge(tables, {"array": {"count": n}})))
    assert len(many.trace) == len(one.trace)
    np.testing.assert_array_equal(many.trace.modes, n * one.trace.modes)
    for name in ("normal_force", "shear_force", "peak_tension_in_step", "normal_integral", "shear_integral"):
        single = getattr(one.trace, name)
        scale = np.max(np.abs(single))
        assert scale > 0, name
        np.testing.assert_allclose(getattr(many.trace, name), n * single, rtol=0, atol=1e-9 * n * scale, err_msg=name)
    # every fibre's own event history is the single fibre's
    roots = assemble(scene(**_merge(tables, {"array": {"count": n}}))).fibres.root_x
    for i in range(n):
        mine = many.events[many.events["fibre"] == i]
        assert mine.size == one.events.size
        for key in ("cause", "before", "after", "step"):
            np.testing.assert_array_equal(mine[key], one.events[key], err_msg=key)
        np.testing.assert_allclose(mine["path_position"], one.events["path_position"], rtol=0, atol=1e-12)
        moved = np.isfinite(mine["tip_x"])
        np.testing.assert_allclose(mine["tip_x"][moved] - roots[i], one.events["tip_x"][moved], rtol=0, atol=1e-12)
    assert many.summary["max_adhesion"] == approx(n * one.summary["max_adhesion"], rel=1e-9)
    assert many.summary["mean_normal_drag"] == approx(n * one.summary["mean_normal_drag"], rel=1e-9)


# -- 3. a Kendall tip peels on Kendall's curve --------------------------------------

#: single spatula fibres, theta0 = 60 deg, on a flat, each with hundreds of peel events; the third
#: slides in compression up to the load->drag corner, where its slide must end and the peeling begin
KENDALL_SINGLE = {
    "against, peels in the unload": dict(
        array={"angle_deg": 60.0},
        tip={"law": "kendall"},
        path={
            **LDP,
            "indentation": 1e-6,
            "load_distance": 3e-6,
            "drag_distance": 2e-6,
            "unload_distance": 3e-6,
            "direction": "against_grain",
        },
    ),
    "against, peels in the drag": dict(
        array={"angle_deg": 60.0},
        tip={"law": "kendall"},
        path={**LDP, "load_distance": 4e-6, "unload_distance": 4e-6, "direction": "against_grain"},
    ),
    "with, slides into the drag": dict(
        array={"angle_deg": 60.0},
        tip={"law": "kendall"},
        path={**LDP, "indentation": 1e-6, "load_distance": 4e-6, "unload_distance": 4e-6},
    ),
}


@pytest.mark.parametrize("case", list(KENDALL_SINGLE))
def test_kendall_tip_peels_when_its_force_reaches_the_peel_force(case):
    # Kendall's law: in tension a spatula holds while |F| < F_peel(alpha) and
    # peels when |F| reaches it, alpha being the force's own direction
    # (peel_angle = "force"). Every adhesion_limit event records the force just
    # before it, which must therefore lie on the peel curve, to ENVELOPE_TOL
    # (0.01 nN, 0.05% of these forces). (A sliding tip that reaches F_n = 0 at the
    # reverse limit -F(pi) peels there too: alpha = pi, |F| = F(pi).)
    # Regressions: at 3648164 the recorded |F| fell up to 57% below F_peel
    # (pre-event state taken at the bracket's far end), and the with-grain fibre
    # was "peeled" in compression (+12.3 nN, |F| = 2.6 F_peel) at the load->drag
    # corner: _slide tested only the step's middle and end, so a force that came
    # back inside the envelope and left it again within the step went unseen.
    result = simulate(scene(**KENDALL_SINGLE[case]))
    peel = result.events[result.events["cause"] == Cause.ADHESION_LIMIT]
    assert peel.size >= 1
    normal, tangential, alpha = kendall_components(peel)
    np.testing.assert_allclose(np.hypot(normal, tangential), peel_force(alpha), rtol=0, atol=ENVELOPE_TOL)


@pytest.mark.parametrize("case", ["against, peels in the unload", "against, peels in the drag"])
def test_kendall_peel_is_located_where_the_held_force_reaches_the_peel_force(case):
    # The same statement about the event's *position*: a held tip (mode 1) is
    # pinned at the surface position where its hold began (the tip recorded by
    # the tip_touched / reengaged / limit_holds event that started it), so its
    # force at the peel event's path position follows from the fibre's energy.
    # That force must be on the peel curve.
    sc = scene(**KENDALL_SINGLE[case])
    result, parts = simulate(sc), assemble(sc)
    ev = result.events[~np.isin(result.events["cause"], list(MARKERS))]  # transitions only
    peels = np.flatnonzero((ev["cause"] == Cause.ADHESION_LIMIT) & (ev["before"] == Mode.STABLE))
    assert peels.size > 10
    starts = (Cause.TIP_TOUCHED, Cause.REENGAGED, Cause.LIMIT_HOLDS)
    for i in peels:
        start = ev[i - 1]  # one fibre: the previous transition began this hold
        assert Cause(int(start["cause"])) in starts and start["after"] == Mode.STABLE
        ox0, _ = parts.path.offset(start["path_position"])
        u = start["tip_x"] - ox0  # tip position in the surface frame
        ox, oy = parts.path.offset(ev["path_position"][i])
        fx, fy = parts.fibres.tip_force(np.array([ox + u]), np.array([oy]), np.array([0]))
        normal, tangential = -fy[0], fx[0]
        assert normal < 0  # it peels in tension
        alpha = math.atan2(-normal, tangential)
        assert math.hypot(normal, tangential) == approx(float(peel_force(alpha)), abs=ENVELOPE_TOL)


def test_jkr_limit_events_are_recorded_on_the_envelope():
    # The JKR envelope (eq. 4.2): a tip slides when |F_t| reaches mu (F_o + F_n)
    # and pulls off when F_n reaches -F_JKR, F_n compressive-positive in the
    # local surface frame. Every friction_limit and adhesion_limit event records
    # the force just before it, which is therefore on that boundary.
    # (Regression: at 3648164 friction_limit records were up to 3.9 nN inside.)
    run = shared_run("jkr_with_grain")
    ev = run.result.events
    ev = ev[np.isin(ev["cause"], [Cause.FRICTION_LIMIT, Cause.ADHESION_LIMIT])]
    angle = run.parts.surface_angle(ev["tip_x"], ev["path_position"])  # the sphere's slope under the tip
    normal = ev["force_x"] * np.sin(angle) - ev["force_y"] * np.cos(angle)  # against the outward normal
    tangential = ev["force_x"] * np.cos(angle) + ev["force_y"] * np.sin(angle)
    friction = ev["cause"] == Cause.FRICTION_LIMIT
    pull_off = ev["cause"] == Cause.ADHESION_LIMIT
    assert friction.sum() >= 6 and pull_off.sum() == 6
    mu, offset = 0.2, 4.5 * math.pi * R_TIP * W  # Table 1: mu, F_o = 9/2 pi R_t W
    limit = mu * (offset + normal[friction])
    np.testing.assert_allclose(np.abs(tangential[friction]), limit, rtol=0, atol=SLIDE_TOL)
    np.testing.assert_allclose(normal[pull_off], -F_JKR, rtol=0, atol=ENVELOPE_TOL)


# -- 4. held tips: force = -grad U, pinned, inside the envelope ----------------------


@pytest.mark.parametrize("name", list(SHARED))
def test_held_tips_exert_minus_grad_u_and_respect_the_envelope(name):
    # At every sample, for every tip in contact: the fibre's force on the surface
    # is -grad U of its strain energy (finite differences), the trace's totals
    # are the sums of those forces (no side contact on a sphere, which is
    # concave), a held tip is inside its law's hold region (else an event was
    # missed), a sliding tip is not past the limit it slides on (it is placed
    # on it), and a held tip with no event in a step has not moved on the
    # surface.
    run = shared_run(name)
    trace, probe = run.result.trace, run.probe
    assert probe.side_rows == 0
    assert np.count_nonzero(trace.modes[:, Mode.STABLE]) > 0
    assert probe.fd_error <= 1e-13
    total = np.array(probe.totals)
    sign = run.parts.path.drag_direction
    np.testing.assert_allclose(trace.normal_force, -total.imag, rtol=0, atol=1e-13)
    np.testing.assert_allclose(trace.shear_force, -sign * total.real, rtol=0, atol=1e-13)
    assert probe.held_margin >= -ENVELOPE_TOL
    assert probe.slide_excess <= ENVELOPE_TOL
    assert probe.pinned_drift <= 1e-18  # m: u = tip_x - offset, to rounding of the world position (~1e-21)


@pytest.mark.parametrize("name", list(SHARED))
def test_no_free_fibre_rests_inside_the_surface(name):
    # A rigid surface cannot hold a fibre that is free (no force) with its rest
    # tip inside it: with re-attachment on, a fibre that swings back into the
    # surface touches it on the way and re-engages. So at no sample may a
    # mode-0 fibre's rest tip be below the surface (1 nm allowance).
    # Regression: at 3648164 peeled spatulas swung back from a recorded tip that
    # lay inside the surface, never "entered" it, and stayed free inside the
    # sphere (flagged `embedded`), exerting nothing for hundreds of rows.
    run = shared_run(name)
    deepest = max((d for *_, d in run.probe.inside_while_free), default=0.0)
    assert run.probe.inside_while_free == [], f"{len(run.probe.inside_while_free)} rows, up to {deepest:.3g} m deep"


# -- 5. seeds -------------------------------------------------------------------


def _seeded(law, seed):
    return scene(
        seed=seed,
        array={"count": 4, **SPREAD},
        tip={"law": law},
        surface={"kind": "sphere"},
        path={
            **LDP,
            "load_distance": 4e-6,
            "unload_distance": 4e-6,
            "drag_distance": 0.5e-6,
            "direction": "against_grain",
        },
        numerics={"step": 20e-9},
    )


def _same_run(a, b, ignore=("wall_time_s",)) -> bool:
    """Bit-identical traces and events, and equal summaries but for the keys in ``ignore``.

    Event tips are NaN where there is none (step_limit markers): NaN == NaN here.
    """
    same_trace = all(
        np.array_equal(getattr(a.trace, f.name), getattr(b.trace, f.name)) for f in dataclasses.fields(a.trace)
    )
    same_events = a.events.dtype == b.events.dtype and all(
        np.array_equal(a.events[k], b.events[k], equal_nan=a.events[k].dtype.kind == "f") for k in a.events.dtype.names
    )
    strip = lambda s: {k: v for k, v in s.items() if k not in ignore}  # noqa: E731
    return same_trace and same_events and strip(a.summary) == strip(b.summary)


@pytest.mark.parametrize("law", ["jkr", "kendall"])
def test_same_seed_gives_identical_output(law):
    # The seed fixes the array (PCG64), and the simulator is deterministic:
    # the same scene must give bit-identical output.
    assert _same_run(simulate(_seeded(law, 7)), simulate(_seeded(law, 7)))


@pytest.mark.parametrize("law", ["jkr", "kendall"])
def test_different_seed_gives_different_output(law):
    # With spreads on, another seed draws other lengths and angles, so the
    # forces differ (the path, and so the trace's length, does not).
    a, b = simulate(_seeded(law, 7)), simulate(_seeded(law, 8))
    assert not np.array_equal(
        assemble(_seeded(law, 7)).fibres.rest_length, assemble(_seeded(law, 8)).fibres.rest_length
    )
    assert len(a.trace) == len(b.trace)
    assert not np.allclose(a.trace.normal_force, b.trace.normal_force, rtol=1e-6, atol=0)


# -- 6. a sinusoid shifted by one wavelength ----------------------------------------


def _sinusoid(phase_deg):
    return scene(
        array={"count": 2, "angle_deg": 60.0},
        tip={"law": "jkr"},
        surface={"kind": "sinusoid", "amplitude": 1e-6, "wavelength": 5e-6, "phase_deg": phase_deg},
        path={**LDP, "indentation": 1e-6, "load_distance": 4e-6, "unload_distance": 4e-6},
    )


@pytest.mark.parametrize("a, b", [(0.0, 360.0), (0.0, -360.0), (90.0, -270.0)])
def test_sinusoid_shifted_by_a_wavelength_changes_nothing(a, b):
    # h = (A/2) sin(2 pi x / lambda + phase) is the same function for phases
    # 360 deg apart, so the runs must agree: the same events in the same order
    # and, to rounding and the root finder's tolerances (~1e-13 N, ~1e-14 m),
    # the same positions and forces.
    ra, rb = simulate(_sinusoid(a)), simulate(_sinusoid(b))
    assert ra.events.size > 10  # the tips do interact with the waviness
    np.testing.assert_array_equal(ra.trace.modes, rb.trace.modes)
    for key in ("fibre", "cause", "before", "after", "step"):
        np.testing.assert_array_equal(ra.events[key], rb.events[key], err_msg=key)
    np.testing.assert_allclose(ra.events["path_position"], rb.events["path_position"], rtol=0, atol=1e-12)
    for name in ("normal_force", "shear_force", "peak_tension_in_step"):
        np.testing.assert_allclose(getattr(ra.trace, name), getattr(rb.trace, name), rtol=0, atol=1e-11, err_msg=name)
    for key in ("max_adhesion", "mean_normal_drag", "mean_shear_drag", "max_shear"):
        assert ra.summary[key] == approx(rb.summary[key], rel=1e-6, abs=1e-12), key


# -- 7. the grain decides the sign of a spatula array's drag force ------------------

#: a single spatula fibre on a flat: theta0 = 51 deg, pressed 1 um, dragged 1 um
SINGLE_ON_FLAT = dict(
    array={"angle_deg": 51.0},
    tip={"law": "kendall"},
    path={**LDP, "indentation": 1e-6, "load_distance": 4e-6, "unload_distance": 4e-6},
)


def test_spatula_array_dragged_with_the_grain_pulls():
    # Frictional adhesion (Autumn et al. 2006; the paper's Figs. 5 and 7 at 51 deg): dragged with the
    # grain, attached spatulas are pulled from under their roots, the fibres
    # flatten, the peel angle falls and the tips carry tension: the mean normal
    # force over the drag is tensile (< 0).
    mean = shared_run("kendall_with_grain").result.summary["mean_normal_drag"]
    assert mean < 0


def test_spatula_array_dragged_against_the_grain_pushes():
    # Against the grain the fibres are pushed upright and the tips peel at large
    # angles, at small forces: the array's mean normal force is compressive.
    mean = shared_run("kendall_against_grain").result.summary["mean_normal_drag"]
    assert mean > 0


def test_single_spatula_on_a_flat_dragged_with_the_grain_pulls():
    # The same physics for one fibre on a flat; a 1 um press is enough
    # (against the grain the same scene gives a clearly compressive mean).
    # Regression: at 3648164 the tip was "peeled" in compression at the load->drag
    # corner and the fibre then sat free 1 um inside the flat: mean +0.0102 nN.
    result = simulate(scene(**SINGLE_ON_FLAT))
    assert result.summary["mean_normal_drag"] < 0


def test_single_spatula_on_a_flat_dragged_against_the_grain_pushes():
    result = simulate(scene(**_merge(SINGLE_ON_FLAT, {"path": {"direction": "against_grain"}})))
    assert result.summary["mean_normal_drag"] > 0


# -- 8. convergence in the step --------------------------------------------------

STEPS = (40e-9, 20e-9, 10e-9, 5e-9)

CONVERGENCE = {
    "jkr, 5 fibres": dict(
        array={"count": 5, "angle_deg": 51.0},
        tip={"law": "jkr"},
        surface={"kind": "sphere"},
        path={**LDP, "load_distance": 4e-6, "unload_distance": 4e-6},
    ),
    "kendall, 2 fibres": dict(
        array={"count": 2, **SPREAD},
        tip={"law": "kendall"},
        surface={"kind": "sphere"},
        path={
            **LDP,
            "indentation": 1e-6,
            "load_distance": 3e-6,
            "drag_distance": 0.5e-6,
            "unload_distance": 2e-6,
            "unload_angle_deg": 90.0,
        },
    ),
    "kendall, 3 identical fibres": dict(
        array={"count": 3, "angle_deg": 51.0},
        tip={"law": "kendall"},
        surface={"kind": "sphere"},
        path=LDP,
    ),
}


@pytest.mark.parametrize(
    "case",
    [
        "jkr, 5 fibres",
        "kendall, 2 fibres",
        # 17 s: stick-slip of three spatulas all along the path. Regression: at 3648164 it gave
        # mean_normal_drag 0, -14.59, 0, 0 nN at 40, 20, 10, 5 nm (fibres left free inside the sphere)
        pytest.param("kendall, 3 identical fibres", marks=pytest.mark.slow),
    ],
)
def test_continuous_scheme_converges_as_the_step_shrinks(case):
    # Events are located inside the step and the step profile is exact for
    # forces linear between events, so the step is only a sampling interval:
    # the results must converge as it shrinks, the error of each step against
    # the finest one shrinking too. The floor is the root finder's own force
    # tolerance (FORCE_TOL per fibre, times 10), below which nothing is resolved.
    tables = CONVERGENCE[case]
    floor = 10 * FORCE_TOL * tables["array"]["count"]
    runs = [simulate(scene(**tables, numerics={"step": step})).summary for step in STEPS]
    for key in ("max_adhesion", "mean_normal_drag"):
        values = np.array([r[key] for r in runs])
        scale = np.max(np.abs(values))
        assert scale > 1e-9, key  # nN-sized: there is something to converge
        error = np.abs(values[:-1] - values[-1])  # 40, 20, 10 nm against 5 nm
        assert error[-1] <= 1e-3 * scale + floor, (key, values)
        assert np.all(error[1:] <= 2 * error[:-1] + floor), (key, values)


# -- 9. an effect that cannot trigger changes nothing ---------------------------------


def _effect_pair(effect, tables):
    on = simulate(scene(**_merge(tables, {"effects": {effect: True}})))
    off = simulate(scene(**_merge(tables, {"effects": {effect: False}})))
    return on, off


def assert_same_physics(on, off) -> None:
    """The same run to rounding: every discrete outcome exact, every number to 1e-12 of its scale.

    An effect that is off is a different component (a null twin, or a margin
    function that agrees with the law's where the effect cannot act), so the
    root finder may take different iterates to the same events: bit-identity
    is not promised, agreement to rounding is. The summary echoes the scene,
    whose [effects] differ, so the scene is left out.
    """
    assert on.summary["scene"]["effects"] != off.summary["scene"]["effects"]
    np.testing.assert_array_equal(on.trace.modes, off.trace.modes)
    np.testing.assert_array_equal(on.trace.events_in_step, off.trace.events_in_step)
    for key in ("step", "fibre", "before", "after", "cause"):
        np.testing.assert_array_equal(on.events[key], off.events[key], err_msg=key)
    for name, a, b in [
        *((f.name, getattr(on.trace, f.name), getattr(off.trace, f.name)) for f in dataclasses.fields(on.trace)),
        *((k, on.events[k], off.events[k]) for k in ("path_position", "tip_x", "tip_y", "force_x", "force_y")),
    ]:
        scale = float(np.max(np.abs(a[np.isfinite(a)]), initial=0.0))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale + 1e-300, err_msg=name)
    numbers = ("max_adhesion", "mean_normal_drag", "mean_shear_drag", "max_shear", "shear_at_max_adhesion")
    for key in numbers:
        x, y = on.summary[key], off.summary[key]
        assert (x is None and y is None) or x == approx(y, rel=1e-12, abs=1e-12 * on.summary["max_shear"]), key
    skip = {"wall_time_s", "scene", *numbers}
    assert {k: v for k, v in on.summary.items() if k not in skip} == {
        k: v for k, v in off.summary.items() if k not in skip
    }


def test_buckling_off_changes_nothing_below_the_euler_load():
    # A 60 deg fibre pressed 0.3 um and dragged: its force stays far below the
    # Euler load (385 nN), so capping the axial force there changes nothing and
    # no buckling event can occur.
    tables = dict(
        array={"angle_deg": 60.0}, path={**LDP, "indentation": 0.3e-6, "load_distance": 3e-6, "unload_distance": 3e-6}
    )
    on, off = _effect_pair("buckling", tables)
    force = np.hypot(on.trace.normal_force, on.trace.shear_force)
    assert 0 < force.max() < 0.5 * F_EULER  # |axial force| <= |force|: far from the cap
    assert "buckling_onset" not in on.summary["events_by_cause"]
    assert_same_physics(on, off)


def test_side_contact_off_changes_nothing_on_a_flat():
    # A straight shaft from a root on the backing to a tip on (or above) a flat
    # lies wholly above it: on a flat no shaft can touch, whichever way the
    # fibres bend, so side contact cannot trigger.
    tables = dict(
        array={"count": 3, **SPREAD}, tip={"law": "jkr"}, path={**LDP, "load_distance": 4e-6, "unload_distance": 4e-6}
    )
    on, off = _effect_pair("side_contact", tables)
    assert on.events.size > 0 and "shaft_touched" not in on.summary["events_by_cause"]
    assert_same_physics(on, off)


def test_reattachment_off_changes_nothing_for_a_straight_pull_off():
    # A vertical fibre pulled straight off swings back along its own axis
    # (theta = theta0 already) while the surface moves away: there is nothing
    # to re-attach to.
    on, off = _effect_pair("reattachment", {})
    assert on.summary["events_by_cause"].get("adhesion_limit") == 1
    assert "reengaged" not in on.summary["events_by_cause"]
    assert_same_physics(on, off)


def test_sliding_off_changes_nothing_without_shear():
    # A vertical fibre pressed and pulled vertically carries no shear (to
    # rounding of cos 90 deg), far inside the JKR friction limit
    # mu (F_o + F_n) >= 8.5 nN: friction is never tested, so switching
    # sliding off changes nothing.
    on, off = _effect_pair("sliding", {})
    assert np.max(np.abs(on.trace.shear_force)) < 1e-15
    assert "friction_limit" not in on.summary["events_by_cause"]
    assert_same_physics(on, off)


# -- 10, 11 and the trace contract: bookkeeping -------------------------------------------


@pytest.mark.parametrize("name", list(SHARED))
def test_replaying_the_event_log_gives_the_final_modes(name):
    # Every mode change is an event: replaying the log from the initial modes
    # (all free) reproduces the final modes, every event starts in the mode the
    # previous one left the fibre in (replay checks), and the trace's mode
    # counts at each row are those of the log replayed through that step.
    result = shared_run(name).result
    assert np.all(result.initial_modes == Mode.NONE)
    assert result.events.size > 0
    np.testing.assert_array_equal(replay(result.initial_modes, result.events), result.final_modes)
    assert count_kinds(result.events) == result.summary["transitions"]
    modes = result.initial_modes.copy()
    by_step = np.searchsorted(result.events["step"], np.arange(len(result.trace) + 1))
    for k in range(len(result.trace)):
        modes = replay(modes, result.events[by_step[k] : by_step[k + 1]])
        np.testing.assert_array_equal(result.trace.modes[k], np.bincount(modes, minlength=5), err_msg=f"row {k}")


@pytest.mark.parametrize(
    "case",
    [*SHARED, "jkr seeded"],
)
def test_no_step_runs_out_of_its_event_budget(case):
    # A tip crosses its envelope a finite number of times per step (a few
    # stick-slip cycles of a spatula, docs/model.md §9.2); hundreds of events for one
    # fibre in one step are a slide/hold chatter at one path position, not
    # physics. The simulator reports both kinds of give-up in its diagnostics.
    if case == "jkr seeded":
        result = simulate(_seeded("jkr", 7))
    else:
        result = shared_run(case).result
    bounds = {k: result.summary["diagnostics"][k] for k in ("event_budget_hits", "slid_off")}
    assert bounds == {"event_budget_hits": 0, "slid_off": 0}  # (a seeded scene may start pressed: not a bound)
    assert "step_limit" not in result.summary["events_by_cause"]


@pytest.mark.parametrize("name", list(SHARED))
def test_trace_is_finite_and_mode_counts_add_up(name):
    result = shared_run(name).result
    trace = result.trace
    for f in dataclasses.fields(trace):
        assert np.all(np.isfinite(getattr(trace, f.name))), f.name
    count = result.summary["scene"]["array"]["count"]
    assert np.all(trace.modes >= 0)
    np.testing.assert_array_equal(trace.modes.sum(axis=1), count)
    for key in ("max_adhesion", "mean_normal_drag", "mean_shear_drag", "max_shear"):
        assert math.isfinite(result.summary[key]), key


@pytest.mark.parametrize("name", list(SHARED))
def test_trace_has_one_row_per_step_plus_the_start(name):
    # The path is sampled at path.positions(step) (every step, plus the phase
    # breakpoints): row 0 is the start (s = 0), then one row per step.
    run = shared_run(name)
    result, path = run.result, run.parts.path
    positions = path.positions(run.parts.scene.numerics.step)
    trace = result.trace
    assert len(trace) == len(positions)
    assert result.summary["steps"] == len(trace) - 1
    np.testing.assert_array_equal(trace.step, np.arange(len(trace)))
    np.testing.assert_array_equal(trace.path_position, positions)
    np.testing.assert_array_equal(trace.phase, path.phase(positions))
    assert set(np.unique(trace.phase)) == {Phase.LOAD, Phase.DRAG, Phase.UNLOAD}
    ox, oy = path.offset(positions)
    np.testing.assert_array_equal(trace.surface_x, ox)
    np.testing.assert_array_equal(trace.surface_y, oy)
    # events_in_step counts every event of the step (markers too): the log is complete
    np.testing.assert_array_equal(trace.events_in_step, np.bincount(result.events["step"], minlength=len(trace)))
    assert np.all(np.diff(result.events["step"]) >= 0)
    within = (result.events["path_position"] >= positions[np.maximum(result.events["step"] - 1, 0)] - 1e-15) & (
        result.events["path_position"] <= positions[result.events["step"]] + 1e-15
    )
    assert within.all()  # each event lies inside the step it is filed under


@pytest.mark.parametrize("name", list(SHARED))
def test_every_detachment_is_below_the_slide_floor(name):
    # A tip detaches only where the law says so: outside the envelope, below the slide floor
    # (tension for both laws). A compressed tip that leaves the envelope slides. (Regression: a
    # tip that had just stuck on the compressive friction edge at the load-to-drag corner was
    # detached there, in compression, by the hysteresis band's re-location.)
    run = shared_run(name)
    ev = run.result.events
    ev = ev[ev["cause"] == Cause.ADHESION_LIMIT]
    assert ev.size > 0
    angle = run.parts.surface_angle(ev["tip_x"], ev["path_position"])
    normal = ev["force_x"] * np.sin(angle) - ev["force_y"] * np.cos(angle)  # compressive > 0
    floor = run.parts.law.slide_floor(np.zeros(ev.size))
    assert np.all(normal <= floor + ENVELOPE_TOL), normal[normal > floor + ENVELOPE_TOL]


@pytest.mark.parametrize("law", ["jkr", "kendall"])
def test_a_mirrored_array_gives_the_same_forces(law):
    # Fibres leaning past vertical (theta0 = 180 - 51 deg) are the mirror image of fibres at
    # 51 deg: with no spread the array is symmetric about its centre, the sphere is symmetric,
    # and "with the grain" mirrors the drag. So the normal force, and the shear measured
    # against the drag, must be the same at every sample and every event. This exercises the
    # mirrored frame in which a law sees such fibres (docs/model.md 9.4) and the drag sign.
    tables = dict(
        array={"count": 3, "length_spread": 0.0, "angle_spread_deg": 0.0, "angle_deg": 51.0},
        tip={"law": law},
        surface={"kind": "sphere"},
        path=LDP | {"drag_distance": 0.5e-6},
    )
    right = simulate(scene(**tables))
    mirrored = _merge(tables, {"array": {"angle_deg": 129.0}})
    left = simulate(scene(**mirrored))
    assert np.max(np.abs(right.trace.normal_force)) > 1e-9  # nN-sized forces to compare
    # equal to the root finder's tolerance per fibre: mirrored arithmetic takes other iterates
    tol = 3 * ENVELOPE_TOL
    np.testing.assert_allclose(left.trace.normal_force, right.trace.normal_force, rtol=0, atol=tol)
    np.testing.assert_allclose(left.trace.shear_force, right.trace.shear_force, rtol=0, atol=tol)
    assert left.summary["transitions"] == right.summary["transitions"]
    assert left.summary["max_adhesion"] == approx(right.summary["max_adhesion"], abs=tol)
