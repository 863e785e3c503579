"""Random valid scenes of 8 fibres hit no bound, keep to the N-tip tension bound and stay finite.

The scenes (``tests/strategies/scenes.py``) draw both laws with every law option, the flat, the 2 cm sphere
and sinusoids, every ``[effects]`` switch on or off, steps of 5-80 nm, both drag directions, leans past
vertical too, and the spreads; they run on the compiled engine. Every run must

- hit no bound of the simulation (``diagnostics.event_budget_hits`` and ``slid_off`` zero, docs/model.md
  9.12): a run that hits one is a run whose answer we do not know;
- keep the array's tension within N times the most one tip can transmit (docs/model.md 9.15), where that
  bound applies: Kendall with ``mu_c = 0``, JKR on surfaces no steeper than ``atan(1/mu)``; and with
  ``sliding`` on, or on the flat (with sliding off a compressed tip holds any shear, which on a slope has a
  tensile component without limit);
- give finite values only (a non-finite force stops a run with ``SimulationError``).

The default suite runs a fixed (derandomized) sample; ``pytest -m slow`` runs 1000 fresh ones, and
``python tests/count_random_scenes.py 1000`` counts the outcomes of a fixed 1000 without stopping at the first
(all scenes).

**Fixed: a spatula that peels and re-engages at once, at the jump of its hold region.** Where a Kendall tip's
region holds more shear just above its slide floor than just below it (``compression_shear = "max"``,
``mu_c > 0``, ``peel_angle = "shaft"``, or ``sliding`` off), a tip peeled through the floor and its swing-back
landed it a fraction of a nanometre along, on the slide side again with the same shear; the path restored the
axial load its release had removed within picometres, and it peeled again, thousands of times, until the event
budget stopped it. Such a tip now does not re-engage (docs/model.md 9.6, "A re-engagement that would peel at
once"), and the property below draws those options too.

**Fixed: a spatula that slides through the corner of its envelope.** With the default options a spatula pressed
against its lean can slide along its reverse limit, -F(pi), down to the floor, where that limit meets the peel
curve tangentially. It peeled there, its swing-back put it back on the surface 0.2 nm along, the path restored
the axial load its release had removed within 36 pm and it peeled again: 1025 stick-peel cycles along 231 nm of
path, their peels tracing the peel curve from 180 to 100 degrees, until the fibre was straight. Such a tip now
slides on below the floor along its envelope while its fibre would press it back onto the surface (docs/model.md
9.6, "A slide through the corner of a region continuous at its floor").

**Fixed: a held spatula at its reverse corner.** A spatula that friction holds (with ``sliding = false``, or on with
its force going into tension inside its region) reached its peel curve next to that corner against its lean, peeled,
was put back by its own fibre 60 pm along and peeled again 71 pm of path later, 2205 times (seed 4's scene below,
with the event budget raised). Such a tip now walks along its peel curve as a slid one does (docs/model.md 9.6, "A
held tip at the reverse corner").

**Fixed: a held spatula at the floor with more shear than its law holds below it, sliding off.** The same fibre,
held again where its walk comes back to the corner, is taken by the path to the floor with more shear than F(pi)
(with sliding off a compressed tip holds any shear, below the floor at most F(pi)): it peeled through the floor, its
release took its axial load (nearly all its shear) with it, its fibre put it back 57 pm along with a shear its law
holds, and the path brought it back to the floor 71 pm of path later, 750 times (seed 4's scene below, with the
event budget raised). Such a tip now walks along its floor while the force its release would remove is at most
F(pi/2), and peels there, into its ordinary stick-peel, beyond it (docs/model.md 9.6, "A held tip at the floor").
With sliding off the walk from the reverse corner takes in ``compression_shear = "max"`` too, whose held spatulas
stick-peeled there (fresh seeds 11 and 12 of the session of 2026-12-21; their scenes below).

**Not a bound of the model: the stick-peel of a held spatula on the half-circle of ``peel_angle = "shaft"``, with its
lean.** Fresh 1000s under ``pytest -m slow`` (hypothesis seeds 4 and 12 of that session) find spatulas with the
shaft's peel angle, sliding off, that peel on their half-circle with their lean every 0.16-3.8 nm of path, each
release removing their whole force (2.6-5.1 nN, more than F(pi/2)): a dragged spatula's ordinary stick-peel, which
the model resolves (the same 850 peels at steps of 5 to 40 nm, with no bound). 500 of them fall in one step of 80 nm,
which spent the event budget of 500 rule rounds a step: the budget is now one of the path, 500 rounds per 10 nm
(numerics.event_budget; docs/model.md 9.6, "A held spatula on the half-circle"), and the scenes give the same events
at 80 nm as at 40 and 10 nm (``SHAFT`` below).

**Fixed: a held spatula at its corners with ``compression_shear = "max"`` and sliding on.** A fresh 1000 after those
rules (hypothesis seed 11, a clean database) found the scene "held at the floor, compression_shear max" with sliding on
stick-peeling at its reverse corner every 80 pm of path, then at the floor (``CHATTER``'s "held at the corners,
compression_shear max, sliding on"): the walks were sliding off's only. Where the region jumps outward at that corner
(its lower limit at the floor, -F_max with "max", beyond the peel curve's -F(pi) just below it), friction holds the tip
at the floor above it with sliding on too, so both walks now take that case in: the tip walks along its curve, is held
where the walk comes back to the floor, and walks along the floor (docs/model.md 9.6, "The same corners with sliding
on, where the region jumps outward"). A fresh 1000 after that (hypothesis seed 42) found it holding walking tips
wherever their round's slide came back above the floor, on steep sinusoids a micron away with 33 uN of shear (17.8 uN
of tension in an array bounded at 1.03 uN) and, at a floor the walk only touched, every 5 pm of path (``STEEP``): a
walk is now held only back at the corner, follows its curve across the floor, and peels where it last followed its
branch otherwise. With the event budget one of the path (above) the 1000 fresh scenes are no longer an expected
failure. A fresh 1000 later that evening found one more scene of that rule, against the grain at 5 nm steps, that
spent its event budget (``AGAINST_THE_GRAIN``): a walk held back at the corner left through the floor and was taken
for a tip leaving through its curve, and walked again, every 0.47 pm of path. A tip on its slide side at the last
state found inside, with a shear its law does not hold just below the floor, now does not walk from the corner
(docs/model.md 9.6, "Held at the corner and off through the floor").
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from fibrillar import simulate
from fibrillar.engine.numerics import SimulationError
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import scene_from_dict
from strategies.scenes import scenes
from test_tension_bound import one_tip_bound

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])
SUMMARY_VALUES = ("max_adhesion", "shear_at_max_adhesion", "max_shear", "mean_normal_drag", "mean_shear_drag")
TRACE_VALUES = ("normal_force", "shear_force", "peak_tension_in_step", "normal_integral", "shear_integral")


def tension_bound(scene) -> float | None:
    """The array's tension bound, N (N times one tip's, docs/model.md 9.15), or None where it does not apply."""
    bound = one_tip_bound(scene, assemble(scene).law)
    return None if bound is None else scene.array.count * (bound * (1 + 1e-9) + 1e-12)


def outcome(scene, result=None) -> dict:
    """What the property checks, of one run on the compiled engine (``result``: that run, if made already): the bounds
    hit, the largest tension and its bound (None where none applies), and whether every value was finite."""
    try:
        result = simulate(scene) if result is None else result
    except SimulationError as exc:
        return {"bounds": {}, "tension": None, "limit": None, "finite": False, "error": str(exc)}
    assert result.summary["engine"] == "compiled"
    t = result.trace
    finite = all(np.all(np.isfinite(getattr(t, name))) for name in TRACE_VALUES) and all(
        result.summary[k] is None or np.isfinite(result.summary[k]) for k in SUMMARY_VALUES
    )
    diagnostics = result.summary["diagnostics"]
    bounds = {k: diagnostics[k] for k in ("event_budget_hits", "slid_off") if diagnostics[k]}
    tension = float(np.max(np.maximum(t.peak_tension_in_step, -t.normal_force)))
    return {"bounds": bounds, "tension": tension, "limit": tension_bound(scene), "finite": finite, "error": None}


def check(scene, result=None) -> None:
    out = outcome(scene, result)
    assert out["finite"], out["error"] or "a non-finite value in the trace or the summary"
    assert not out["bounds"], f"bounds hit: {out['bounds']}"
    if out["limit"] is not None:
        assert out["tension"] <= out["limit"], (
            f"{out['tension'] * 1e9:.3f} nN of tension, more than the bound {out['limit'] * 1e9:.3f} nN"
        )


@settings(max_examples=40, derandomize=True, **SETTINGS)
@given(scenes(engine="compiled"))
def test_random_scenes_hit_no_bound_keep_the_tension_bound_and_stay_finite(scene):
    check(scene)


@pytest.mark.slow
@settings(max_examples=1000, **SETTINGS)
@given(scenes(engine="compiled"))
def test_random_scenes_hit_no_bound_keep_the_tension_bound_and_stay_finite_1000(scene):
    """The same property on 1000 fresh random scenes (``pytest -m slow``)."""
    check(scene)


CHATTER = {
    "at the jump of the envelope": {
        # found by the derandomized property: 8 spatulas on a flat, sliding off, pulled off against the grain;
        # at 9.99 um fibre 3 peels at F_n = 0 holding 5.6 nN of shear, re-engages 0.37 nm along (sliding off:
        # any shear holds in compression), and peels again 5 pm of path later (steps 1999-2000)
        "seed": 1,
        "array": {"count": 8, "length_spread": 4e-08, "angle_deg": 83.89, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01},
        "surface": {"kind": "flat"},
        "path": {"indentation": 1.268e-06, "load_distance": 8e-06, "approach_angle_deg": 60.0,
                 "drag_distance": 0.0, "unload_distance": 6e-06, "direction": "against_grain"},
        "effects": {"sliding": False, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 5e-09, "engine": "compiled"},
    },
    "at the reverse edge, default options": {
        # found by the fresh 1000: fibre 7 slides along F_t = -F(pi) to the floor, peels at 8.0939 um at
        # F = (-2.9, 0.8) nN in world axes, and re-engages and peels again every 36 pm of path, 499 times in step 102
        "seed": 0,
        "array": {"count": 8, "length_spread": 0.0, "angle_deg": 78.82, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall"},
        "surface": {"kind": "sinusoid", "amplitude": 9.152e-07, "wavelength": 7.222e-06, "phase_deg": 1.44},
        "path": {"indentation": 2e-07, "load_distance": 8e-06, "approach_angle_deg": 60.0,
                 "drag_distance": 0.0, "unload_distance": 6e-06, "direction": "with_grain"},
        "effects": {"sliding": True, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08, "engine": "compiled"},
    },
    "held at the reverse corner, sliding off": {
        # found by a fresh 1000 (hypothesis seed 4): fibre 0, held, sliding off, stick-peeled at the reverse corner
        # every 71 pm of path (now it walks along its peel curve), then at the floor with more shear than F(pi), past
        # the event budget in step 93 (now it walks along its floor)
        "seed": 0,
        "array": {"count": 8, "angle_deg": 25.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01},
        "surface": {"kind": "sinusoid", "amplitude": 2e-07, "wavelength": 1.034e-06, "phase_deg": 0.0},
        "path": {"indentation": 2.114e-07, "load_distance": 8e-06, "drag_distance": 0.0, "unload_distance": 6e-06,
                 "direction": "against_grain"},
        "effects": {"sliding": False, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08},
    },
    "held at the reverse corner, sliding on": {
        # found by a fresh 1000 (hypothesis seed 11): the same fibres with sliding on; fibre 0's force goes into
        # tension inside its region, so no slide starts, and it stick-peeled at the reverse corner, 500 peels in step 91
        "seed": 0,
        "array": {"count": 8, "angle_deg": 25.0, "length_spread": 0.0, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01},
        "surface": {"kind": "sinusoid", "amplitude": 2e-07, "wavelength": 1.034e-06, "phase_deg": 0.0},
        "path": {"indentation": 2.152e-07, "load_distance": 8e-06, "approach_angle_deg": 60.0, "drag_distance": 0.0,
                 "unload_distance": 6e-06, "direction": "against_grain"},
        "effects": {"sliding": True, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08},
    },
    "held at the floor, compression_shear max": {
        # found by a fresh 1000 (hypothesis seed 11 of 2026-12-21): the scene held at the reverse corner with
        # compression_shear = "max"; fibre 0, held at the floor with more shear than F(pi), peels there and is put back
        # 58 pm along 80 pm of path later, 470 times in step 98, then from 7.8335 um at the floor with 1 to 275 nN of
        # shear every 80 pm to 22 nm of path: past the event budget in step 99 (now it walks along the floor)
        "seed": 0,
        "array": {"count": 8, "angle_deg": 25.0, "length_spread": 0.0, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01, "compression_shear": "max"},
        "surface": {"kind": "sinusoid", "amplitude": 2e-07, "wavelength": 1.034e-06, "phase_deg": 0.0},
        "path": {"indentation": 2.114e-07, "load_distance": 8e-06, "approach_angle_deg": 60.0, "drag_distance": 0.0,
                 "unload_distance": 6e-06, "direction": "against_grain"},
        "effects": {"sliding": False, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08},
    },
    "held at the corners, compression_shear max, sliding on": {
        # found by a fresh 1000 (hypothesis seed 11 of 2026-12-21, after the floor's rule): the scene held at the floor
        # with compression_shear = "max", sliding on; fibre 0 stick-peels on its peel curve next to the corner every
        # 80 pm of path (473 peels from 7.79572 to 7.83343 um, 543 events in step 98), then at the floor with 1 to 27 nN
        # of shear (now it walks along the curve, is held at the floor, then walks along it)
        "seed": 0,
        "array": {"count": 8, "angle_deg": 25.0, "length_spread": 0.0, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01, "compression_shear": "max"},
        "surface": {"kind": "sinusoid", "amplitude": 2e-07, "wavelength": 1.034e-06, "phase_deg": 0.0},
        "path": {"indentation": 2.114e-07, "load_distance": 8e-06, "approach_angle_deg": 60.0, "drag_distance": 0.0,
                 "unload_distance": 6e-06, "direction": "against_grain"},
        "effects": {"sliding": True, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08},
    },
    "held at the reverse corner, compression_shear max": {
        # found by a fresh 1000 (hypothesis seed 12 of 2026-12-21, with the floor's rule): all 8 fibres, sliding off,
        # stick-peel on the peel curve next to the corner every 80 pm of path (535 peels in step 89: the walk from the
        # corner left "max" out), then at the floor (now they walk along the curve, then along the floor)
        "seed": 0,
        "array": {"count": 8, "angle_deg": 25.0, "length_spread": 0.0, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01, "compression_shear": "max"},
        "surface": {"kind": "sinusoid", "amplitude": 2e-07, "wavelength": 1e-06, "phase_deg": 0.0},
        "path": {"indentation": 8.232e-07, "load_distance": 8e-06, "approach_angle_deg": 60.0, "drag_distance": 0.0,
                 "unload_distance": 6e-06, "direction": "against_grain"},
        "effects": {"sliding": False, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08},
    },
}  # fmt: skip

HELD = "held at the reverse corner, sliding off"  # the scene of the held tip's rules


@pytest.mark.parametrize("case", list(CHATTER))
def test_a_spatula_that_peels_and_re_engages_at_once_hits_no_bound(case):
    """Each scene of CHATTER ran out of events in a step before docs/model.md 9.6's rules: "at the jump of the
    envelope" before the rule on re-engagements that would peel at once (two budget hits, fibres 1 and 3 at step
    1999, 3050 re-engagements in all), "at the reverse edge" before the rule on a slide through the corner of a
    region continuous at its floor (fibre 7 at step 102, 1000 events in that step); "held at the reverse corner,
    sliding off" before the rules on a held tip at the reverse corner and at the floor (its stick-peel at the floor
    with more shear than F(pi), fibre 0 in step 93); "held at the reverse corner, sliding on" before the first of those
    (fibre 0, 500 peels in step 91); "held at the floor, compression_shear max" before the second (fibre 0 in step
    99); "held at the reverse corner, compression_shear max" before the first took in sliding off's "max" (8 budget
    hits, all fibres in step 89); "held at the corners, compression_shear max, sliding on" before both took in sliding on
    where the region jumps outward at that corner (fibre 0 in step 98)."""
    assert simulate(scene_from_dict(CHATTER[case])).summary["diagnostics"]["event_budget_hits"] == 0


def test_a_spatula_slid_through_its_reverse_corner_slides_on_along_its_peel_curve():
    """docs/model.md 9.6, "A slide through the corner of a region continuous at its floor": fibre 7 of the reverse
    edge's scene slides along its reverse limit F_t = -F(pi) down to the floor F_n = 0 at 8.0939 um, where that
    limit meets the peel curve |F| = F(alpha) tangentially. It slides on along the peel curve (at every step's
    end its force is on it, the law's margin within 1e-12 N of zero, and deep in tension, F_n < -1 nN at the
    last), its fibre unbending, until the fibre at its rest length no longer presses it onto the surface. There
    it peels and swings back to rest, at 8.32506 um: where the 1025 stick-peel cycles it went through before
    the rule ended too (8.3250607 um, within 1 nm), with 3 events after 8.09 um where it had 2052."""
    from fibrillar.plugins.hookspecs import hookimpl

    scene = scene_from_dict(CHATTER["at the reverse edge, default options"])
    parts = assemble(scene)
    fibre = 7
    seen = []

    class Watch:
        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            row = array[fibre]
            if row["mode"] == 2:
                angle = float(parts.surface_angle(row["tip_x"], path_position))  # 78.82 deg: not mirrored (9.4)
                n = row["force_x"] * np.sin(angle) - row["force_y"] * np.cos(angle)
                t = row["force_x"] * np.cos(angle) + row["force_y"] * np.sin(angle)
                seen.append((path_position, n, t, float(parts.law.hold_margin(n, t, 0.0))))

    result = simulate(scene, observers=[Watch()])
    below = [(s, n, t, m) for s, n, t, m in seen if n < 0 and s > 8.09e-6]
    assert len(below) >= 3, seen
    assert all(abs(m) <= 1e-12 for _, _, _, m in below), below
    assert below[-1][1] < -1e-9, below
    events = result.events[result.events["fibre"] == fibre]
    late = events[events["path_position"] > 8.09e-6]
    assert len(late) <= 6, late
    peel = late[late.cause_names == "adhesion_limit"]
    assert len(peel) == 1 and abs(peel["path_position"][0] - 8.3250607e-6) < 1e-9, peel


@pytest.mark.parametrize("law", ["jkr", "kendall"])
def test_the_re_engagement_rule_leaves_a_region_continuous_at_its_floor_alone(law):
    """docs/model.md 9.6's re-engagement rule asks the law's margin just below the slide floor (force_tol below
    it) at a landing force on the slide side. For the default Kendall law, whose region is continuous at the
    floor, that margin is never below -2 force_tol where the landing force is held; JKR's region does not go on
    below its floor (its margin there at zero shear is not above 2 force_tol), so the rule leaves it out; with
    the options that make Kendall's region jump at F_n = 0 it does fire (the shear in the jump)."""
    from fibrillar.engine.numerics import FORCE_TOL

    scene = scene_from_dict({"tip": {"law": law}})
    lawobj = assemble(scene).law
    peel = np.linspace(0.05, np.pi - 0.05, 41)
    floor = lawobj.slide_floor(peel)
    held = 0
    for fraction in np.linspace(-1.0, 1.0, 81):
        lower, upper = lawobj.shear_limits(floor, peel)
        t = np.where(fraction < 0, -fraction * lower, fraction * upper)
        for n in (floor, floor + 1e-12, floor + 1e-9):
            inside = lawobj.hold_margin(n, t, peel) >= 0
            below = lawobj.hold_margin(floor - FORCE_TOL, t, peel)
            assert np.all(below[inside] >= -2 * FORCE_TOL), (law, fraction)
            held += int(inside.sum())
    assert held > 1000
    goes_on = lawobj.hold_margin(floor - FORCE_TOL, np.zeros_like(peel), peel) > 2 * FORCE_TOL
    assert np.all(goes_on) if law == "kendall" else not np.any(goes_on)
    if law == "kendall":
        jump = scene_from_dict({"tip": {"law": "kendall", "compression_shear": "max"}})
        k = assemble(jump).law
        reverse = -0.5 * k.f_max  # held in compression against the lean, above F(pi) in tension
        assert k.hold_margin(1e-9, reverse, 1.0) > 0 > k.hold_margin(-FORCE_TOL, reverse, 1.0) + 2 * FORCE_TOL


def test_without_re_attachment_a_spatula_slid_to_its_reverse_corner_detaches_there():
    """The rule's condition 3 (docs/model.md 9.6): with re-attachment off a released tip never re-engages, so the
    release is final, and fibre 7 of the reverse edge's scene detaches at the corner, where its slide reaches the
    floor (8.0939468 um, as before the rule), and swings back to rest."""
    case = CHATTER["at the reverse edge, default options"]
    scene = scene_from_dict({**case, "effects": {**case["effects"], "reattachment": False}})
    events = simulate(scene).events
    events = events[(events["fibre"] == 7) & (events["path_position"] > 8.09e-6)]
    assert list(events.cause_names) == ["friction_limit", "adhesion_limit", "swung_back"], events
    assert abs(events["path_position"][1] - 8.0939468e-6) < 1e-12, events


def test_a_spatula_held_to_its_reverse_corner_walks_along_its_peel_curve():
    """docs/model.md 9.6, "A held tip at the reverse corner": fibre 0 of the scene held at the reverse corner (sliding
    off) touches at 7.18859 um and is sheared against its lean with almost no normal force, until its force reaches
    the peel curve next to the corner (F_n = -0.014 nN, F_t = -F(pi) = -1.0 nN) at 7.188666 um. Before the rule it
    peeled there, its fibre put it back 60 pm along and it peeled again every 71 pm of path, 2205 times, the peels
    tracing the curve down to F_n = -0.039 nN and back to the corner, the last at 7.3449235 um (with the event budget
    raised; at 500 it ran out in step 91). Now it walks along the curve (one event, 1 -> 2, ``peeling``): at every step's
    end its force is on the curve (the law's margin within 1e-12 N of zero) and in tension, at 7.28 um that of the
    cycles' peel there (F_n = -0.0363256 nN) to 1e-13 N, and where its walk comes
    back to the floor friction holds it again (2 -> 1, ``limit_holds``), at 7.34507 um, within 1 nm of path of where
    the cycles' last peel on the curve was. What follows (the tip at the floor holding more shear than F(pi)) is the
    next test's."""
    from fibrillar.plugins.hookspecs import hookimpl

    scene = scene_from_dict(CHATTER[HELD])
    parts = assemble(scene)
    seen = []

    class Watch:
        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            row = array[0]
            if row["mode"] == 2:
                angle = float(parts.surface_angle(row["tip_x"], path_position))
                n = row["force_x"] * np.sin(angle) - row["force_y"] * np.cos(angle)
                t = row["force_x"] * np.cos(angle) + row["force_y"] * np.sin(angle)
                seen.append((path_position, n, t, float(parts.law.hold_margin(n, t, 0.0))))

    result = simulate(scene, observers=[Watch()])
    seen = [row for row in seen if row[0] < 7.345e-6]  # the walk along the floor that follows is the next test's
    assert len(seen) >= 2, seen
    assert all(abs(m) <= 1e-12 and n < 0 for _, n, _, m in seen), seen
    at = [n for s, n, _, _ in seen if abs(s - 7.28e-6) < 1e-12]
    assert len(at) == 1 and abs(at[0] - -3.63256e-11) < 1e-13, seen  # the cycles' peel 0.8 pm of path before
    events = result.events[(result.events["fibre"] == 0)][:3]
    assert list(events.cause_names) == ["tip_touched", "peeling", "limit_holds"], events
    assert abs(events["path_position"][1] - 7.188666e-6) < 1e-12, events
    assert abs(events["path_position"][2] - 7.3449235e-6) < 1e-9, events


def test_without_re_attachment_a_spatula_held_to_its_reverse_corner_detaches_there():
    """The held tip's rule asks for re-attachment too (docs/model.md 9.6): without it fibre 0 of the scene held at the
    reverse corner peels where its force first reaches the peel curve (7.188666 um, as before the rule) and swings
    back to rest, never to adhere again."""
    scene = scene_from_dict({**CHATTER[HELD], "effects": {**CHATTER[HELD]["effects"], "reattachment": False}})
    events = simulate(scene).events
    events = events[events["fibre"] == 0]
    assert list(events.cause_names) == ["tip_touched", "adhesion_limit", "swung_back"], events
    assert abs(events["path_position"][1] - 7.188666e-6) < 1e-12, events


def test_a_spatula_held_to_its_floor_with_more_shear_than_it_holds_below_walks_along_the_floor():
    """docs/model.md 9.6, "A held tip at the floor with more shear than its law holds below it": fibre 0 of the scene
    held at the reverse corner (sliding off), held again at 7.3450700 um where its walk along the peel curve came back
    to the corner, is brought back to the floor at once with F_t = -1.0007 nN, past F(pi) = 1.0 nN. Before the rule
    it peeled there, was put back 57 pm along with its bending force alone and peeled again 71 pm of path later, 750
    times (with the event budget raised; at 500 it ran out in step 93), its peels at F_n = 0 with a shear growing
    to -55 nN. Now it walks along its floor (1 -> 2, ``peeling``): at 7.36 um its force is on the floor (F_n within
    1e-12 N of 0) and its shear that of the cycles' peels either side (-1.16051 and -1.16155 nN, 38 and 44 pm of path
    away) to 2e-12 N; where the force its release would remove reaches F(pi/2) = 2.0 nN it peels (``adhesion_limit``, 2 -> 3),
    at 7.3982824 um, within 0.1 nm of path of the cycles' first peel past 2 nN (7.3982389 um), and its stick-peel goes
    on from there as before, to its release for good by 7.47 um."""
    from fibrillar.plugins.hookspecs import hookimpl

    scene = scene_from_dict(CHATTER[HELD])
    parts = assemble(scene)
    seen = {}

    class Watch:
        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            row = array[0]
            if row["mode"] == 2:
                angle = float(parts.surface_angle(row["tip_x"], path_position))
                n = row["force_x"] * np.sin(angle) - row["force_y"] * np.cos(angle)
                t = row["force_x"] * np.cos(angle) + row["force_y"] * np.sin(angle)
                seen[round(path_position * 1e9, 3)] = (n, t)

    result = simulate(scene, observers=[Watch()])
    assert result.summary["diagnostics"]["event_budget_hits"] == 0
    floor = [s for s in seen if s > 7345.07]  # after the walk along the curve, which ends there (the test above)
    assert floor == [7360.0], seen
    n, t = seen[7360.0]
    cycles = -1.16051e-9 + (7.36e-6 - 7.3599619e-6) / (7.3600441e-6 - 7.3599619e-6) * (-1.16155e-9 + 1.16051e-9)
    assert abs(n) <= 1e-12 and abs(t - cycles) <= 2e-12, (n, t, cycles)
    events = result.events[result.events["fibre"] == 0]
    assert list(events.cause_names[:6]) == ["tip_touched", "peeling", "limit_holds", "peeling", "adhesion_limit",
                                            "reengaged"], events[:6]  # fmt: skip
    assert abs(events["path_position"][3] - events["path_position"][2]) < 1e-12, events[:4]
    assert abs(events["path_position"][4] - 7.3982824e-6) < 1e-12, events[:6]
    assert abs(events["path_position"][4] - 7.3982389e-6) < 1e-10, events[:6]
    assert events.cause_names[-1] == "swung_back" and events["path_position"][-1] < 7.47e-6, events[-3:]
    assert len(events) < 400, len(events)  # 1503 before the rule, with the budget raised


def test_a_spatula_held_to_its_reverse_corner_with_compression_shear_max_walks_along_the_curve_then_the_floor():
    """docs/model.md 9.6, "A held tip at the reverse corner" with sliding off: the compressive limits play no part, so
    with ``compression_shear = "max"`` too fibre 0 of that scene walks along its peel curve from where it first reaches
    it (7.0772521 um, F = (-0.111, -0.997) nN). Before the rule it stick-peeled there every 80 pm of path: 689 peels on
    the curve to 7.1322454 um, then at the floor from 7.1323252 um (with the event budget raised; at 500 it ran out in
    step 89, all 8 fibres). Now at 7.12 um its force is on the curve (the law's margin within 1e-12 N of zero) and its
    normal force that of the cycles' peel 37 pm of path later (-0.0284357 nN) to 2e-13 N; it is held again at the floor
    at 7.1326566 um, within 0.5 nm of path of where the cycles went from the curve to the floor, walks along the floor
    at once (``peeling``) and peels where its release would remove F(pi/2), at 7.1528425 um, within 0.1 nm of path of
    the cycles' first peel at the floor past 2 nN (7.1528827 um)."""
    from fibrillar.plugins.hookspecs import hookimpl

    scene = scene_from_dict(CHATTER["held at the reverse corner, compression_shear max"])
    parts = assemble(scene)
    seen = {}

    class Watch:
        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            row = array[0]
            if row["mode"] == 2:
                angle = float(parts.surface_angle(row["tip_x"], path_position))
                n = row["force_x"] * np.sin(angle) - row["force_y"] * np.cos(angle)
                t = row["force_x"] * np.cos(angle) + row["force_y"] * np.sin(angle)
                seen[round(path_position * 1e9, 3)] = (n, t, float(parts.law.hold_margin(n, t, 0.0)))

    result = simulate(scene, observers=[Watch()])
    assert result.summary["diagnostics"]["event_budget_hits"] == 0
    n, t, margin = seen[7120.0]
    assert abs(margin) <= 1e-12 and abs(n - -2.84357e-11) <= 2e-13, seen
    events = result.events[result.events["fibre"] == 0]
    assert list(events.cause_names[:5]) == ["tip_touched", "peeling", "limit_holds", "peeling", "adhesion_limit"]
    s = events["path_position"]
    assert abs(s[1] - 7.0772521e-6) < 1e-12 and abs(s[2] - 7.1326566e-6) < 1e-12, events[:5]
    assert 7.1322454e-6 - 5e-10 < s[2] < 7.1323252e-6 + 5e-10 and abs(s[3] - s[2]) < 1e-12, events[:5]
    assert abs(s[4] - 7.1528425e-6) < 1e-12 and abs(s[4] - 7.1528827e-6) < 1e-10, events[:5]
    assert len(events) < 400, len(events)  # 1959 before the rule, with the budget raised


SHAFT = {
    "on the half-circle with the lean, sliding off": {
        # found by a fresh 1000 (hypothesis seed 4 of 2026-12-21): fibre 2, held on a flank falling at 28-52 deg under
        # its tip, peels on its half-circle with its lean (F = 5.1 to 2.6 nN, the whole force), lands 0.37-0.56 nm along
        # and peels again 3.8 to 0.16 nm of path later: 850 peels from 7.3499 to 8.0873 um, 500 in step 101
        "seed": 0,
        "array": {"count": 8, "angle_deg": 25.0, "length_spread": 0.0, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01, "peel_angle": "shaft"},
        "surface": {"kind": "sinusoid", "amplitude": 6.56e-07, "wavelength": 1.306e-06, "phase_deg": 0.0},
        "path": {"indentation": 2.57e-07, "load_distance": 8e-06, "approach_angle_deg": 60.0, "drag_distance": 0.0,
                 "unload_distance": 6e-06, "direction": "with_grain"},
        "effects": {"sliding": False, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08},
    },
    "on the half-circle with the lean, pulled off": {
        # found by a fresh 1000 (hypothesis seed 12 of 2026-12-21): every fibre stick-peels on its half-circle with its
        # lean as the array is dragged and pulled off (2059-3083 events a fibre); fibre 2 at |F| = 2.1-3.3 nN every
        # 0.13-0.23 nm of path, 500 peels in step 110
        "seed": 0,
        "array": {"count": 8, "angle_deg": 62.44, "length_spread": 0.0, "angle_spread_deg": 0.0},
        "tip": {"law": "kendall", "work_of_adhesion": 0.01, "peel_angle": "shaft"},
        "surface": {"kind": "sinusoid", "amplitude": 2e-07, "wavelength": 1.272e-06, "phase_deg": 0.0},
        "path": {"indentation": 2e-07, "load_distance": 8e-06, "approach_angle_deg": 60.0, "drag_distance": 6.1e-07,
                 "unload_distance": 6e-06, "direction": "with_grain"},
        "effects": {"sliding": False, "buckling": False, "side_contact": False, "reattachment": True},
        "numerics": {"step": 8e-08},
    },
}  # fmt: skip
#: fibre 2's events in each SHAFT scene at 80 nm steps with the event budget raised to 20 000
SHAFT_EVENTS = {
    "on the half-circle with the lean, sliding off": 1701,
    "on the half-circle with the lean, pulled off": 2361,
}


@pytest.mark.parametrize("step", [8e-8, 4e-8, 1e-8])
@pytest.mark.parametrize("case", list(SHAFT))
def test_the_stick_peel_on_the_shaft_half_circle_is_resolved_at_every_step(case, step):
    """docs/model.md 9.6, "A held spatula on the half-circle of peel_angle = "shaft"": its cycles are the ordinary
    stick-peel, which the model resolves: at steps of 80, 40 and 10 nm each scene hits no bound, and fibre 2 has the
    events it has at 80 nm steps with the event budget raised to 20 000 (SHAFT_EVENTS); in the first scene its 850
    peels run from 7.3499044 to 8.0872628 um at every step, and the array's largest adhesion is the same to 3e-6 of
    itself (229.17993 uN at 80 nm). At 80 nm, 500 of those peels fall in one step: the event budget of a step
    (numerics.event_budget) is one of the path, 500 rule rounds per 10 nm, so it holds them (a budget of 500 rounds
    in any step stopped them there, and only there)."""
    result = simulate(scene_from_dict({**SHAFT[case], "numerics": {"step": step}}))
    assert result.summary["diagnostics"]["event_budget_hits"] == 0
    events = result.events[result.events["fibre"] == 2]
    assert len(events) == SHAFT_EVENTS[case], len(events)
    if case == "on the half-circle with the lean, sliding off":
        peels = events[events.cause_names == "adhesion_limit"]
        assert len(peels) == 850, len(peels)
        assert abs(peels["path_position"][0] - 7.3499044e-6) < 1e-12, peels[:1]
        assert abs(peels["path_position"][-1] - 8.0872628e-6) < 1e-12, peels[-1:]
        assert abs(result.summary["max_adhesion"] / 2.2917993e-4 - 1) < 3e-6, result.summary["max_adhesion"]


SLIDING_ON = "held at the corners, compression_shear max, sliding on"


def test_a_held_spatula_at_its_corners_with_compression_shear_max_and_sliding_on_walks_along_the_curve_then_the_floor():
    """docs/model.md 9.6, "The same corners with sliding on, where the region jumps outward": fibre 0 of the scene held at
    the floor with ``compression_shear = "max"``, sliding on, is held against its lean with almost no normal force and
    reaches its peel curve next to the corner at 7.7957154 um, F = (-0.082, -0.998) nN. Before the rule it stick-peeled
    there every 80 pm of path, 473 peels tracing the curve up to the floor (the last at 7.8334322 um), then at the floor
    from 7.8335121 um with a shear growing from 1.0 to 27 nN, 1366 events (with the event budget raised; at 500 it ran
    out in step 98). Now it walks along the curve from where the cycles' first peel was (``peeling``): at 10 nm steps its
    force at each step's end on the walk is on the curve (the law's margin within 1e-12 N) and its normal force that of
    the cycles' peels either side to 2e-14 N. Friction holds it where the walk comes back to the floor (``limit_holds``:
    above the floor "max" holds 89 nN against the lean), between the cycles' last peel on the curve and their first at
    the floor, where the curve's root along u (the walk's branch, followed across the floor) reaches it, and walks
    along the floor at once (``peeling``; at 10 nm steps it first peels once at the corner, as the cycles did): at
    7.84 um its force is on the floor and its shear that of the cycles' peels either side to 2e-12 N; it peels where its
    release would remove F(pi/2), between the cycles' peels at 7.8478537 and 7.8480144 um (-1.995 and -2.011 nN). Its
    stick-peel goes on from there as before, until the held tip reaches its lower limit -F_max in compression, slides
    on it and peels at the floor at 9.8500077 um, as before the rule. 163 events at 80 nm steps, 165 at 10 nm."""
    from fibrillar.plugins.hookspecs import hookimpl

    def run(step):
        """Fibre 0's events, and its force (normal, tangential, the law's margin) at each step's end in mode 2."""
        scene = scene_from_dict({**CHATTER[SLIDING_ON], "numerics": {"step": step}})
        parts = assemble(scene)
        seen = {}

        class Watch:
            @hookimpl
            def fibrillar_array(self, step, path_position, array):
                row = array[0]
                if row["mode"] == 2:
                    angle = float(parts.surface_angle(row["tip_x"], path_position))
                    n = row["force_x"] * np.sin(angle) - row["force_y"] * np.cos(angle)
                    t = row["force_x"] * np.cos(angle) + row["force_y"] * np.sin(angle)
                    seen[round(path_position * 1e9, 3)] = (n, t, float(parts.law.hold_margin(n, t, 0.0)))

        result = simulate(scene, observers=[Watch()])
        assert result.summary["diagnostics"]["event_budget_hits"] == 0
        return result.events[result.events["fibre"] == 0], seen

    events, seen = run(8e-8)
    assert list(events.cause_names[:5]) == ["tip_touched", "peeling", "limit_holds", "peeling", "adhesion_limit"], (
        events[:5]
    )
    s = events["path_position"]
    assert abs(s[1] - 7.7957154e-6) < 1e-12, events[:2]  # the cycles' first peel
    assert 7.8334322e-6 < s[2] < 7.8335121e-6 and s[3] - s[2] < 1e-12, events[:4]
    assert 7.8478537e-6 < s[4] < 7.8480144e-6, events[:5]
    n, t, _ = seen[7840.0]  # the walk along the floor; the cycles' peels at 7.8399051 and 7.8400135 um, interpolated
    assert abs(n) <= 1e-13 and abs(t - -1.3561246e-9) <= 2e-12, seen  # the walk starts 63 pm before the cycles
    assert list(events.cause_names[-3:]) == ["friction_limit", "adhesion_limit", "swung_back"], events[-3:]
    assert abs(s[-2] - 9.8500077e-6) < 1e-12, events[-3:]
    assert len(events) < 200, len(events)  # 1366 before the rule, with the budget raised
    events, seen = run(1e-8)  # the walk along the curve has no step's end at 80 nm steps
    assert len(events) < 200, len(events)
    # the normal force of the cycles' peels either side (at 80 nm steps), interpolated to the step's end
    cycles = {7800.0: -7.353443e-11, 7810.0: -5.287570e-11, 7820.0: -3.113197e-11, 7830.0: -8.266621e-12}
    for at, n_cycles in cycles.items():
        n, t, margin = seen[at]
        assert abs(margin) <= 1e-12 and abs(n - n_cycles) <= 2e-14, (at, seen[at])


#: found by a fresh 1000 (hypothesis seed 42 of 2026-12-21) with the sliding-on corner rule as first written: Kendall
#: spatulas with compression_shear = "max", sliding on, dragged with the grain over sinusoids of ~5 um amplitude and 1 um
#: wavelength (flanks at up to 88 degrees, crests of 5 nm radius). Their held tips reach their peel curve against the
#: lean below the floor and walk along it (docs/model.md 9.6, "The same corners with sliding on"); without the rule they
#: stick-peel there (29 160 and 79 521 events, no bound, largest tension 1.7225013 and 0.9471044 uN)
STEEP = {
    "5 nm steps, buckling on": {
        "seed": 950,
        "array": {"count": 8, "pitch": 3e-06, "length": 1.85e-05, "length_spread": 2.6e-07, "angle_deg": 47.1,
                  "angle_spread_deg": 4.168},
        "fibre": {"youngs_modulus": 1e9, "radius": 3e-07, "radius_factor": 0.82, "buckling_factor": 0.69},
        "tip": {"law": "kendall", "work_of_adhesion": 0.06688, "width": 2e-07, "thickness": 1e-08,
                "youngs_modulus": 1e9, "peel_angle": "force", "compression_shear": "max",
                "compression_friction_coefficient": 0.0},
        "surface": {"kind": "sinusoid", "amplitude": 5e-06, "wavelength": 1e-06, "phase_deg": 42.84},
        "path": {"indentation": 4.698e-07, "approach_angle_deg": 60.0, "unload_angle_deg": 45.0, "load_distance": 8e-06,
                 "drag_distance": 3.1e-07, "unload_distance": 6e-06, "direction": "with_grain"},
        "numerics": {"step": 5e-09, "surface_spacing": 5e-09},
        "effects": {"sliding": True, "buckling": True, "side_contact": False, "reattachment": True},
    },
    "25.7 nm steps": {
        "seed": 19,
        "array": {"count": 8, "pitch": 3e-06, "length": 1.85e-05, "length_spread": 1.24e-07, "angle_deg": 47.1,
                  "angle_spread_deg": 4.144},
        "fibre": {"youngs_modulus": 1e9, "radius": 3e-07, "radius_factor": 0.82, "buckling_factor": 0.69},
        "tip": {"law": "kendall", "work_of_adhesion": 0.02062, "width": 2e-07, "thickness": 1e-08,
                "youngs_modulus": 1e9, "peel_angle": "force", "compression_shear": "max",
                "compression_friction_coefficient": 0.0},
        "surface": {"kind": "sinusoid", "amplitude": 4.822e-06, "wavelength": 1e-06, "phase_deg": 1.44},
        "path": {"indentation": 2e-07, "approach_angle_deg": 60.0, "unload_angle_deg": 45.0, "load_distance": 8e-06,
                 "drag_distance": 0.0, "unload_distance": 6e-06, "direction": "with_grain"},
        "numerics": {"step": 2.57e-08, "surface_spacing": 5e-09},
        "effects": {"sliding": True, "buckling": False, "side_contact": False, "reattachment": True},
    },
}  # fmt: skip
#: the largest tension of each scene without the rule (the cycles), N
STEEP_TENSION = {"5 nm steps, buckling on": 1.7225013e-06, "25.7 nm steps": 9.471044e-07}


@pytest.mark.parametrize("case", list(STEEP))
def test_held_spatulas_walking_on_steep_sinusoids_with_sliding_on_are_held_only_inside_their_region(case):
    """docs/model.md 9.6, "The same corners with sliding on", on the STEEP scenes: no bound hit and the N-tip tension
    bound kept (``check``). As first written the rule held a walking tip where its round's slide came back above the
    floor, whatever it came back to: in the 25.7 nm scene fibre 0's slide found a root 2.6 um down the flank and was held
    there with 33 uN of shear (limit_holds, F_max = 128 nN), fibre 1 one over a crest in compression, whose slide later
    detached with 12.7 uN of tension, so the array carried 17.8 uN, 17 times its bound; and in the 5 nm scene a walk
    whose branch touched the floor at the corner was held there and walked again every 5 pm of path (4 event budget
    hits). Now every tip an event leaves held is inside its region to the stick tolerance, and the largest tension is
    that of the cycles to 0.5 %."""
    scene = scene_from_dict(STEEP[case])
    result = simulate(scene)
    check(scene, result)
    # held back at the corner, a walk went on walking 16 fm-2.3 pm of path later, up to 6 times in a row, until the
    # rule of docs/model.md 9.6, "Held at the corner and off through the floor"
    assert returns_to_the_corner(result.events) <= 1
    parts = assemble(scene)
    events = result.events[result.events["after"] == 1]
    angle = np.array(
        [float(parts.surface_angle(x, s)) for x, s in zip(events["tip_x"], events["path_position"], strict=True)]
    )
    fx, fy = events["force_x"], events["force_y"]
    n, t = fx * np.sin(angle) - fy * np.cos(angle), fx * np.cos(angle) + fy * np.sin(angle)
    margin = np.array([float(parts.law.hold_margin(a, b, 0.0)) for a, b in zip(n, t, strict=True)])
    assert margin.min() >= -1e-11, events[np.argmin(margin)]
    assert abs(result.summary["max_adhesion"] / STEEP_TENSION[case] - 1) < 5e-3, result.summary["max_adhesion"]


#: found by a fresh slow 1000 on 2026-12-21 (23:00 UTC, a random draw, shrunk by hypothesis): spatulas with
#: compression_shear = "max", sliding on, 5 nm steps, against the grain over a shallow sinusoid (A = 0.35 um,
#: lambda = 1.03 um). Fibre 7 spent its event budget at step 2028, 10.136 um along the path, held back at the corner
#: and walking again every 0.47 pm (docs/model.md 9.6, "Held at the corner and off through the floor"); at 008018c,
#: before "The same corners with sliding on", the scene hit no bound (2982 events, fibre 7's cycles 1503)
AGAINST_THE_GRAIN = {
    "seed": 0,
    "array": {"count": 8, "pitch": 3e-06, "length": 1.85e-05, "length_spread": 0.0, "angle_deg": 45.15,
              "angle_spread_deg": 0.0},
    "fibre": {"youngs_modulus": 1e9, "radius": 3e-07, "radius_factor": 0.82, "buckling_factor": 0.69},
    "tip": {"law": "kendall", "work_of_adhesion": 0.0532, "width": 2e-07, "thickness": 1e-08, "youngs_modulus": 1e9,
            "peel_angle": "force", "compression_shear": "max", "compression_friction_coefficient": 0.0},
    "surface": {"kind": "sinusoid", "amplitude": 3.488e-07, "wavelength": 1.034e-06, "phase_deg": 135.4},
    "path": {"indentation": 2e-07, "approach_angle_deg": 60.0, "unload_angle_deg": 45.0, "load_distance": 8e-06,
             "drag_distance": 0.0, "unload_distance": 6e-06, "direction": "against_grain"},
    "numerics": {"step": 5e-09, "surface_spacing": 5e-09},
    "effects": {"sliding": True, "buckling": False, "side_contact": False, "reattachment": True},
}  # fmt: skip


def returns_to_the_corner(events) -> int:
    """The longest run, over the fibres, of walks held again (2 -> 1) and walking again at once (1 -> 2, peeling: along
    its curve or its floor) within 1 nm of path of the hold: a walk held back at the corner and taken off again."""
    longest = 0
    for fibre in np.unique(events["fibre"]):
        rows, run = events[events["fibre"] == fibre], 0
        names = rows.cause_names
        for k, (a, b) in enumerate(zip(rows[:-1], rows[1:], strict=True)):
            again = (a["before"], a["after"], b["before"], b["after"]) == (2, 1, 1, 2)
            if again and names[k + 1] == "peeling" and b["path_position"] - a["path_position"] < 1e-9:
                run += 1
                longest = max(longest, run)
            elif not (a["before"], a["after"]) == (1, 2):
                run = 0
    return longest


def test_a_walk_held_back_at_the_corner_that_leaves_through_the_floor_peels_and_walks_along_the_floor():
    """The fresh 1000's scene above hits no bound and keeps the tension bound (``check``). Fibre 7, held back at the
    corner at 10.1359 um, left through the floor 0.5 pm of path later with 6.3e-14 N more shear than its curve holds,
    was taken for a tip leaving through its curve (sliding off's test, which the law's jump at the floor defeats),
    walked, was held again, every 0.47 pm, 500 events in step 2028. A tip on its slide side at the last state found
    inside, with a shear its law does not hold just below the floor, did not leave through its curve: fibre 7 now
    peels twice at the corner, as its cycles did, walks along the floor and its curve, and has 10 events, and no walk
    is held and walks again at once."""
    scene = scene_from_dict(AGAINST_THE_GRAIN)
    result = simulate(scene)
    check(scene, result)
    fibre_7 = result.events[result.events["fibre"] == 7]
    assert len(fibre_7) < 20, len(fibre_7)
    assert returns_to_the_corner(result.events) == 0


def test_a_tip_that_leaves_through_its_curve_below_the_floor_walks_whatever_the_last_state_found_inside():
    """The same scene at 20 nm steps: fibre 7 leaves its region at 10.0756546 um through its curve, below the floor,
    where its shear is one its law holds just below the floor; the search for that crossing stopped with its inside
    end 5.65 nm of path back, in compression. Taken by that end alone for a tip off through the floor, it peeled and
    re-engaged before walking; it walks along its curve there, as before the rule (docs/model.md 9.6, "Held at the
    corner and off through the floor", its two limits)."""
    data = {**AGAINST_THE_GRAIN, "numerics": {**AGAINST_THE_GRAIN["numerics"], "step": 2e-08}}
    scene = scene_from_dict(data)
    result = simulate(scene)
    check(scene, result)
    fibre_7 = result.events[result.events["fibre"] == 7]
    names = fibre_7.cause_names
    assert (fibre_7[1]["before"], fibre_7[1]["after"], names[1]) == (1, 2, "peeling"), fibre_7[:3]
    assert abs(fibre_7[1]["path_position"] - 10.0756546e-6) < 1e-12
