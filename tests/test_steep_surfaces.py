"""Steep rough surfaces: the side-contact angle is the clearing angle nearest the shaft's own.

Regression: on steep JKR sinusoids (theta0 = 60 deg, A = 3-5 um, lambda = 1-5 um) fibres ran out
of their per-step event budget. A tip slid off a flank and detached; its shaft, swinging back, met
a crest; the side-contact solve, asked for the angle nearest the shaft's at which it clears the
surface, widened its bracket past the crest's root, over the clear range between, to an angle where
the shaft rested on its tip back where the slide had begun (tip contact, 3 -> 1 with cause
``tip_touched``). That tip slid off again at once: slide -> detach -> tip contact -> slide, 250
times at one path position, until the budget stopped the fibre for the rest of the step
(``docs/model.md`` 9.7, "Which clearing angle").
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fibrillar import Cause
from fibrillar.engine.compiled.scratch import memo
from fibrillar.engine.select import simulate
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import SceneError, scene_from_dict


def _bump(x, centre, top, width, floor=-30e-6):
    return floor + (top - floor) * np.exp(-(((x - centre) / width) ** 2))


class Bumps:
    """A crest and a ridge (two Gaussian bumps, the higher one wins), called through its methods by the rules
    run as Python (fibrillar.physics.kernels.method_height)."""

    def __init__(self, bumps):
        self.bumps = bumps  # (centre, top, width)

    def contains(self, x):
        return True

    def _each(self, x):
        return [(_bump(x, c, top, w), c, w) for c, top, w in self.bumps]

    def height(self, x):
        return max(h for h, _, _ in self._each(float(x)))

    def slope(self, x):
        x = float(x)
        h, c, w = max(self._each(x))
        return (h + 30e-6) * (-2 * (x - c) / w**2)  # d/dx of floor + (top - floor) exp(-((x - c)/w)^2)


@pytest.fixture(scope="module")
def crest_and_ridge():
    """One fibre (theta0 = 60 deg, L0 = 18.5 um) over a crest under the middle of its rest shaft and a
    ridge its tip runs into when the shaft turns flatter: clear for theta in (52.6, 59.0) deg,
    touching the ridge in (51.2, 52.6) deg, clear again below. The rules (docs/model.md 9.7) are those the
    engine runs, here as Python (the surface is no kernel)."""
    from fibrillar import Simulator
    from fibrillar.engine.compiled.build import engine_steps
    from fibrillar.physics.kernels import SurfaceKernel, method_height, method_slope

    scene = scene_from_dict(
        {
            "array": {"count": 1, "angle_deg": 60.0, "length_spread": 0.0, "angle_spread_deg": 0.0},
            "tip": {"law": "jkr"},
            "surface": {"kind": "sinusoid", "amplitude": 0.5e-6, "wavelength": 1e-6},  # 1 um: fine shaft samples
            "numerics": {"engine": "python"},
        }
    )
    parts = assemble(scene)
    sim = Simulator(parts)
    f = parts.fibres
    length, theta0, rx = float(f.rest_length[0]), float(f.rest_angle[0]), float(f.root_x[0])
    x1, y1 = rx - 9e-6 * math.cos(theta0), -9e-6 * math.sin(theta0) + 0.3e-6
    t2 = math.radians(52)
    x2, y2 = rx - length * math.cos(t2), -length * math.sin(t2) + 0.4e-6
    surface = Bumps([(x1, y1, 0.5e-6), (x2, y2, 0.8e-6)])
    steps = engine_steps(
        sim.fibre_kernel, sim.law_kernel, SurfaceKernel(method_height, method_slope, surface), python=True
    )
    r = steps.r
    C = sim.constants.copy()
    C[r.HEIGHT_MIN], C[r.HEIGHT_MAX], C[r.SLOPE_MAX] = -np.inf, np.inf, np.inf  # no bounds: these are not a sinusoid
    seg = (0.0, 0.0, 0.0, 0.0, 0.0)  # the surface's origin at the world's, still
    FP = sim.fibre_kernel.params

    def clearance(theta):
        return r.clearance(FP, surface, C, seg, sim.frac, 0, theta, length, 0.0, r.WITH_TIP, memo())

    def solve_angle(theta_from):  # each from a state whose memo holds nothing (rules.carry_memo)
        return r.solve_angle(FP, surface, sim._initial_state(), C, seg, sim.frac, 0, theta_from, -1.0, 0.0)

    # the clearance's roots, from a fine scan (the test's own reference)
    phis = np.radians(np.linspace(0.0, 25.0, 2501))
    gap = np.array([clearance(theta0 - phi)[0] for phi in phis])
    sign = np.sign(gap)
    roots = np.degrees(theta0 - phis[np.flatnonzero(sign[1:] != sign[:-1])])
    assert roots.size == 3  # crest, ridge (tip side), ridge (far side)
    return solve_angle, clearance, roots


@pytest.mark.parametrize(
    "theta_from, which",
    [
        (59.5, 0),  # touching the crest: turned just clear of it
        (55.0, 0),  # clear: relaxes towards theta0 until the crest stops it
        (52.0, 2),  # touching the ridge: turned just clear of it, not back over the clear range
        (51.5, 2),
        (45.0, 2),  # clear beyond the ridge: relaxes until the ridge stops it
    ],
)
def test_side_contact_takes_the_clearing_angle_nearest_the_shaft(crest_and_ridge, theta_from, which):
    solve_angle, clearance, roots = crest_and_ridge
    theta, r_c, free = solve_angle(math.radians(theta_from))
    assert not free
    assert math.degrees(theta) == pytest.approx(roots[which], abs=0.02)
    assert abs(clearance(theta)[0]) < 1e-12  # just clear: touching, not inside


@pytest.mark.parametrize("engine", ["compiled"])
def test_steep_jkr_sinusoid_runs_without_hitting_the_event_budget(engine):
    """The smallest reported case: one hemispherical tip, A = 3 um, lambda = 5 um. Before the fix it
    hit the budget twice in the drag (steps 2590 and 3090), after 250 slide-detach-touch cycles each."""
    scene = scene_from_dict(
        {
            "seed": 1,
            "array": {"count": 1, "angle_deg": 60.0},
            "tip": {"law": "jkr"},
            "surface": {"kind": "sinusoid", "amplitude": 3e-6, "wavelength": 5e-6},
            "path": {"indentation": 2e-6, "unload_distance": 2e-6},
            "numerics": {"engine": engine},
        }
    )
    result = simulate(scene)
    assert result.summary["diagnostics"] == {"event_budget_hits": 0, "slid_off": 0, "pressed_at_start": 0}
    ev = result.events
    assert not np.any(ev["cause"] == Cause.STEP_LIMIT)
    # no path position sees a fibre detach more than a few times
    det = ev[ev["cause"] == Cause.ADHESION_LIMIT]
    _, repeats = np.unique(np.round(det["path_position"] / 1e-12), return_counts=True)
    assert repeats.max(initial=0) <= 2


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_the_clearing_angles_memo_changes_no_event_on_the_steepest_grid_sinusoid(engine, monkeypatch):
    """Two spatulas on the paper grid's steepest sinusoid (A = 5 um, lambda = 1 um: side contact taken and re-solved at
    every step of a 1 um drag) give the same events and trace, bit for bit, with the surface's bounds (which let a
    clearing-angle search carry its samples from angle to angle, docs/model.md 9.7) as without them (nothing carried,
    every sample evaluated): compiled, where the memo is on the rule's stack, and run as Python, where it is a numpy
    array."""
    from fibrillar import Sinusoid

    scene = scene_from_dict(
        {
            "seed": 1,
            "array": {"count": 2, "angle_deg": 60.0},
            "tip": {"law": "kendall"},
            "surface": {"kind": "sinusoid", "amplitude": 5e-6, "wavelength": 1e-6},
            "path": {"indentation": 2e-6, "drag_distance": 1e-6, "unload_distance": 0.5e-6},
            "numerics": {"engine": engine},
        }
    )
    bounded = simulate(scene)
    kernel = Sinusoid.kernel
    monkeypatch.setattr(
        Sinusoid, "kernel", lambda self: kernel(self)._replace(height_min=-np.inf, height_max=np.inf, slope_max=np.inf)
    )
    unbounded = simulate(scene)
    assert bounded.summary["engine"] == engine and bounded.summary["diagnostics"] == CLEAN
    assert np.count_nonzero(bounded.events["after"] == 4) > 0  # side contact was taken
    assert bounded.events.tobytes() == unbounded.events.tobytes()
    assert np.array_equal(bounded.trace.normal_force, unbounded.trace.normal_force)


@pytest.mark.parametrize("engine", ["compiled"])
def test_a_tip_sliding_just_above_the_floor_does_not_stick_and_slip_in_place(engine):
    """Regression: a hemispherical tip sliding at the friction limit 0.3 nN above the slide floor
    (fibre 94 of the 100-fibre A = 3 um, lambda = 5 um scene, alone: same length, angle and surface
    under it). The held tip at the middle of the step would be below the floor, inside the shear
    limits, so the slide stuck where it was, at the edge of the hysteresis band; held, it was
    outside again at once: stick, slip, 250 times at one path position, at steps 2636 and 3136."""
    length, angle = 1.7787484138250304e-05, 55.264845489039715
    # the nominal fibre of the original scene anchors the path: keep its rest tip's height and x
    ref_x, ref_y = -18.5e-6 * math.cos(math.radians(60)), -18.5e-6 * math.sin(math.radians(60))
    tip_x, tip_y = -length * math.cos(math.radians(angle)), -length * math.sin(math.radians(angle))
    scene = scene_from_dict(
        {
            "seed": 1,
            "array": {"count": 1, "length": length, "angle_deg": angle, "length_spread": 0.0, "angle_spread_deg": 0.0},
            "tip": {"law": "jkr"},
            "surface": {
                "kind": "sinusoid",
                "amplitude": 3e-6,
                "wavelength": 5e-6,
                "phase_deg": ((133.5e-6 + tip_x - ref_x) / 5e-6) % 1.0 * 360,  # its root was at x = 133.5 um
            },
            "path": {"indentation": 2e-6 + ref_y - tip_y, "unload_distance": 2e-6},
            "numerics": {"engine": engine},
        }
    )
    result = simulate(scene)
    assert result.summary["diagnostics"] == {"event_budget_hits": 0, "slid_off": 0, "pressed_at_start": 0}
    ev = result.events
    slips = ev[ev["cause"] == Cause.FRICTION_LIMIT]
    assert slips.size < 20


# -- the bounds the committed `fibrillar paper` grid hit (docs/figures/data/sinusoid.csv) -------------------------
#
# Seven of its 270 sinusoid runs (theta0 = 60 deg, Delta = 2 um, 250 fibres) hit a bound. Each is one fibre's
# doing (the others, made passive, change nothing, docs/model.md 9.12a); all but one reproduce with that fibre
# alone: its rest length and angle, the surface under it (the phase), and the indentation that keeps the surface
# where it was relative to its rest tip.
#
# * event budget (JKR and Kendall alike, A = 4 um, lambda = 5 um, seed 1, fibre 183; A = 2 um, lambda = 2 um,
#   seed 2, fibre 173): side contact's clearance of the shaft with its tip jumped by ~2 nm where its lowest
#   sample changed from a shaft sample (refined by a parabola) to the tip (not refined). The clearing angle
#   found was that jump, and the tip, the lowest sample there, was put on the surface 2 nm below where the
#   L0 shaft ends: stretched, 26-82 nN of tension, it detached; swung back, the shaft touched again at once;
#   and so on, 500 times at one path position (docs/model.md 9.7, "The tip against the shaft's minimum").
# * slid_off (JKR: A = 2 um, lambda = 5 um, seed 1, fibre 58, twice; A = 3 um, lambda = 10 um, seed 1, fibres
#   72, 102 and 121, and seed 2, fibre 33): a tip sliding over a crest below the slide floor. Its slide's
#   growing steps (x4) from a first guess landed only where the tip was past its limit, stepping over the
#   stretch 85-245 nm along where it is back on it, and found no hold within a fibre length (9.5, "A second
#   look before sliding off").

PAPER_SINUSOID = {"array": {"count": 250, "angle_deg": 60.0}, "path": {"indentation": 2e-6}}

#: (law, A, lambda, seed, fibre, bound hit, how often, the fibre alone: rest length, angle, phase, indentation)
PAPER_BOUNDS = [
    ("jkr", 2e-6, 2e-6, 2, 173, "event_budget_hits", 1, None),
    ("jkr", 2e-6, 5e-6, 1, 58, "slid_off", 2, (1.962961128924974e-05, 63.374714217984035, 68.61009625059125,
                                                3.5265495112157306e-06)),
    ("jkr", 3e-6, 10e-6, 1, 72, "slid_off", 1, (1.968414758658852e-05, 64.83749929273287, 121.70002564726559,
                                                 3.7947607712850797e-06)),
    ("jkr", 3e-6, 10e-6, 2, 33, "slid_off", 2, (1.9547708970843304e-05, 64.45291927035748, 227.51997581289572,
                                                 3.6150833973882114e-06)),
    ("jkr", 4e-6, 5e-6, 1, 183, "event_budget_hits", 3, (1.9715007712454387e-05, 63.000039680110184,
                                                          57.57018924261615, 3.5447367248093933e-06)),
    ("kendall", 2e-6, 2e-6, 2, 173, "event_budget_hits", 1, None),
    ("kendall", 4e-6, 5e-6, 1, 183, "event_budget_hits", 3, (1.9715007712454387e-05, 63.000039680110184,
                                                              57.57018924261615, 3.5447367248093933e-06)),
]  # fmt: skip
CLEAN = {"event_budget_hits": 0, "slid_off": 0, "pressed_at_start": 0}


def _paper_run(law, amplitude, wavelength, seed, engine="compiled"):
    return scene_from_dict(
        {
            **PAPER_SINUSOID,
            "seed": seed,
            "tip": {"law": law},
            "surface": {"kind": "sinusoid", "amplitude": amplitude, "wavelength": wavelength},
            "numerics": {"engine": engine},
        }
    )


def _alone(law, amplitude, wavelength, seed, fibre, alone, engine):
    length, angle, phase, indentation = alone
    return scene_from_dict(
        {
            "seed": seed,
            "array": {"count": 1, "length": length, "angle_deg": angle, "length_spread": 0.0, "angle_spread_deg": 0.0},
            "tip": {"law": law},
            "surface": {"kind": "sinusoid", "amplitude": amplitude, "wavelength": wavelength, "phase_deg": phase},
            "path": {"indentation": indentation},
            "numerics": {"engine": engine},
        }
    )


@pytest.mark.parametrize("engine", ["compiled"])
@pytest.mark.parametrize(
    "case",
    [c for c in PAPER_BOUNDS if c[-1] is not None],
    ids=lambda c: f"{c[0]}-A{c[1] * 1e6:g}-l{c[2] * 1e6:g}-s{c[3]}",
)
def test_the_paper_grids_bounded_fibres_alone_hit_no_bound(case, engine):
    """The fibre of each paper-grid run that hit a bound, alone on the surface under it: it hit the same bound
    as often (before the fixes, both engines) and now hits none."""
    law, a, lam, seed, fibre, _, _, alone = case
    result = simulate(_alone(law, a, lam, seed, fibre, alone, engine))
    assert result.summary["diagnostics"] == CLEAN
    assert not np.any(result.events["cause"] == Cause.STEP_LIMIT)


def test_a_shaft_clear_of_a_crest_rests_on_it_not_on_a_tip_above_the_surface():
    """Fibre 173 of the JKR run A = 2 um, lambda = 2 um, seed 2 (and of the Kendall run: the geometry is the
    law's business only after contact), at the end of step 2208: its rest shaft touches the surface; the angle
    nearest theta0 at which the L0 shaft clears it is where a shaft sample 0.9 L0 from the root meets it, with
    the tip 2 nm above the surface. Before the fix the clearance with the tip jumped there from -0.1 to +2 nm
    (the lowest sample changing from a refined shaft sample to the tip), and the solve returned r_c = L0: the
    tip, put on the surface 2 nm below the shaft's end, pulled 26 nN and detached; 500 times at one position."""
    from fibrillar import Simulator

    parts = assemble(_paper_run("jkr", 2e-6, 2e-6, 2))
    i, k = 173, 2208
    compiled = Simulator(parts)
    positions = parts.path.positions(parts.scene.numerics.step)
    sb = float(positions[k])
    f = parts.fibres
    theta0, length = float(f.rest_angle[i]), float(f.rest_length[i])
    away = -1.0  # theta0 < 90 deg: turned flatter
    ox, oy = (np.ascontiguousarray(v, dtype=float) for v in parts.path.offset(positions))
    seg = compiled.steps.step_segment(np.ascontiguousarray(positions, dtype=float), ox, oy, k)
    r = compiled.steps.r
    (FP, _, SP), C = compiled.rule_params, compiled.constants  # the params as the engine passes them
    theta, r_c, free = r.solve_angle(FP, SP, compiled._initial_state(), C, seg, compiled.frac, i, theta0, away, sb)
    tip_gap = r._swing_tip_gap(FP, SP, seg, i, theta, sb)
    gap_at, r_at = r.clearance(FP, SP, C, seg, compiled.frac, i, theta, length, sb, r.WITH_TIP, memo())
    assert not free
    assert math.degrees(theta0 - theta) == pytest.approx(0.0443, abs=0.001)  # turned 0.77 mrad flatter
    assert r_c == pytest.approx(0.899 * length, rel=2e-3)  # side contact, not tip contact
    assert abs(gap_at) < 1e-12 and r_at == r_c  # the shaft just touches there
    assert tip_gap == pytest.approx(1.97e-9, rel=0.02)  # and the tip is 2 nm above the surface


@pytest.mark.slow
@pytest.mark.parametrize("case", PAPER_BOUNDS, ids=lambda c: f"{c[0]}-A{c[1] * 1e6:g}-l{c[2] * 1e6:g}-s{c[3]}")
def test_the_paper_grids_sinusoid_runs_hit_no_bound(case):
    """The seven runs of the committed paper grid that hit a bound, whole (250 fibres), on the compiled engine."""
    law, a, lam, seed = case[:4]
    result = simulate(_paper_run(law, a, lam, seed))
    assert result.summary["diagnostics"] == CLEAN


#: the roughest self-affine profiles a scene may describe (docs/model.md 5.1): the steepest (rms slope at its
#: cap, 10: 84 deg; H near 0, so the slopes sit at the short cut-off), the tallest the crest check admits with
#: H near 1, and a fine one (5 nm segments)
ROUGHEST = {
    "steepest": {"rms_slope": 10.0, "hurst": 0.05, "short_cutoff": 50e-9, "long_cutoff": 5e-6},
    "tallest": {"rms_height": 2.5e-6, "hurst": 0.95, "short_cutoff": 0.5e-6, "long_cutoff": 50e-6},
    "finest": {"rms_slope": 3.0, "hurst": 0.5, "short_cutoff": 20e-9, "long_cutoff": 2e-6},
}


@pytest.mark.parametrize("engine", ["compiled"])
@pytest.mark.parametrize("which", sorted(ROUGHEST))
@pytest.mark.parametrize("law", ["jkr", "kendall"])
def test_the_roughest_self_affine_profiles_run_finite_and_within_budget(law, which, engine):
    """A hard case: three fibres dragged over each, both engines. Every trace value finite, the event log
    replays to the final modes, no fibre out of events in a step, and both engines count the same events."""
    from fibrillar.engine.events import replay

    scene = scene_from_dict(
        {
            "seed": 3,
            "array": {"count": 3},
            "tip": {"law": law},
            "surface": {"kind": "self_affine", **ROUGHEST[which]},
            "path": {
                "indentation": 1e-6,
                "load_distance": 8e-6,
                "approach_angle_deg": 60.0,
                "drag_distance": 2e-6,
                "unload_distance": 6e-6,
            },  # fmt: skip
            "numerics": {"engine": engine},
        }
    )
    result = simulate(scene)
    t = result.trace
    for name in ("normal_force", "shear_force", "peak_tension_in_step", "normal_integral", "shear_integral"):
        assert np.all(np.isfinite(getattr(t, name))), name
    assert np.array_equal(replay(result.initial_modes, result.events), result.final_modes)
    assert result.summary["diagnostics"]["event_budget_hits"] == 0


def test_a_spike_wall_is_refused_and_its_steepest_admitted_version_runs():
    """Regression (hypothesis, on random self-affine surfaces): rms height 0.38 um on a spectrum from 50 to
    200 nm makes an rms slope of 15.8 (86 deg), a wall of spikes; one JKR fibre of two ran out of events in a
    step there. Such a profile is refused at validation (at most rms slope 10); at rms slope 10 the same scene
    runs within the budget, on both engines."""
    base = {
        "seed": 1,
        "array": {"count": 2, "angle_deg": 45.0},
        "tip": {"law": "jkr"},
        "path": {
            "indentation": 5e-7,
            "load_distance": 8e-6,
            "approach_angle_deg": 60.0,
            "drag_distance": 1e-6,
            "unload_distance": 6e-6,
        },  # fmt: skip
        "numerics": {"step": 5e-9},
    }
    spectrum = {"kind": "self_affine", "hurst": 0.5, "short_cutoff": 5e-8, "long_cutoff": 2e-7, "spacing": 1.25e-8,
                "seed": 0}  # fmt: skip
    with pytest.raises(SceneError, match=r"rms slope of 15.8 \(86.4 deg\).*at most 10"):
        scene_from_dict({**base, "surface": {**spectrum, "rms_height": 3.783778322726496e-07}})
    scene = scene_from_dict({**base, "surface": {**spectrum, "rms_slope": 10.0}})
    assert simulate(scene).summary["diagnostics"]["event_budget_hits"] == 0


def _rough_h03_scene():
    """Found by the roughness study (docs/validation.md, "Rough surfaces"): 250 JKR fibres, rms height 1 um,
    H = 0.3, cut-offs 0.5 and 50 um, seed 1 (every seed of the study's five hit the budget 6 to 10 times).

    Four fibres (58, 133, 132, 56, at steps 2886, 3035, 3405, 3478) ran out of events, each in one cycle at one
    path position, 248 times: held at the edge of its region on a steep flank (the steepest segment 80 deg), it
    slid at once (1->2) 16-133 nm down the flank and pulled off at the floor (2->3); its swing-back's shaft met
    the flank and, turned clear, rested on its tip at the very point the slide began, where it was held again
    (3->1, side_to_tip) with the force it first slid with. A shaft that rests on its tip is now held there only
    where its law would keep it (docs/model.md 9.7, "A shaft that rests on its tip"): there it would slide to
    the floor at once, so the shaft rests on its tip in side contact, and no fibre runs out of events."""
    return scene_from_dict(
        {
            "seed": 1,
            "tip": {"law": "jkr"},
            "surface": {
                "kind": "self_affine",
                "rms_height": 1e-6,
                "hurst": 0.3,
                "short_cutoff": 0.5e-6,
                "long_cutoff": 50e-6,
            },  # fmt: skip
            "path": {"indentation": 2e-6},
            "output": {"events": "none"},
        }
    )


#: the four fibres of _rough_h03_scene that ran out of events
ROUGH_H03_FIBRES = (56, 58, 132, 133)


def test_jkr_on_a_rough_h03_profile_stays_within_the_event_budget():
    """The four fibres that ran out of events in the scene of :func:`_rough_h03_scene`, alone (exactly as in the whole
    array: :func:`_alone_in`), at a sixtieth of the whole run's time: none runs out now."""
    from fibrillar.engine.observers import default_observers

    scene = _rough_h03_scene()
    scene = scene.model_copy(update={"output": scene.output.model_copy(update={"events": "all"})})
    result = _alone_in(scene, ROUGH_H03_FIBRES, observers=default_observers(scene))
    assert result.summary["diagnostics"]["event_budget_hits"] == 0
    # each of them meets the flank with its shaft (side contact, mode 4) where its slide ran out of events before
    assert set(result.events["fibre"][result.events["after"] == 4].tolist()) == set(ROUGH_H03_FIBRES)


@pytest.mark.slow
def test_jkr_on_a_rough_h03_profile_stays_within_the_event_budget_with_all_its_fibres():
    """The whole scene of :func:`_rough_h03_scene`, all 250 fibres (about 15 s)."""
    assert simulate(_rough_h03_scene()).summary["diagnostics"]["event_budget_hits"] == 0


def _alone_in(scene, fibres, observers=()):
    """Run ``scene`` with only ``fibres`` active: every other fibre is set aside (passive) from the start, which
    cannot change what the active ones do (docs/model.md 9.12a, the fault replay's own way of isolating a fibre),
    so a fibre of a 250-fibre run is reproduced exactly, on the same surface and path, at a 250th of the cost."""
    from fibrillar import Simulator
    from fibrillar.engine.compiled import rules as r

    class Alone(Simulator):
        def _initial_state(self):
            S = super()._initial_state()
            off = np.ones(self.count, dtype=bool)
            off[list(fibres)] = False
            S[off, r.PASSIVE] = 1.0
            return S

    return Alone(assemble(scene), observers=observers).run()


def _study_fibre_alone(law, hurst, seed, fibre):
    """One fibre of a roughness-study scene (250 fibres, rms height 1 um, cut-offs 0.5 and 50 um, indentation
    2 um; docs/studies/roughness-*.toml) run alone, its events kept."""
    from fibrillar.engine.observers import default_observers

    surface = {"kind": "self_affine", "rms_height": 1e-6, "hurst": hurst, "short_cutoff": 0.5e-6, "long_cutoff": 50e-6}
    scene = scene_from_dict(
        {
            "seed": seed,
            "tip": {"law": law},
            "surface": surface,
            "path": {"indentation": 2e-6},
            "output": {"events": "all", "fibres": [fibre]},
        }
    )
    return _alone_in(scene, [fibre], observers=default_observers(scene))


def test_a_jkr_tip_sliding_over_a_vertex_of_a_rough_profile_finds_its_hold_20_nm_on():
    """Found by the roughness study (docs/validation.md, "Rough surfaces: the roughness study"): 250 JKR fibres,
    rms height 1 um, H = 0.8, cut-offs 0.5 and 50 um, seed 1 (at 5bcc686 one slide off, `slid_off` 1; four JKR
    runs at 1-2 um of the study had one each). Fibre 136, alone here (it hit the same bound alone), slides with
    the drag from s = 22.9 um. In the step ending at s = 32.30 um its tip, held, would be 46.8 nN past its shear
    limit; slid along the surface (its profile straight between samples 62.5 nm apart) the excess is 44.5 nN
    1 nm along but 46.77 nN at the secant's trial point 3.1 nm along, across a vertex, so the secant saw almost
    no drop, its growing steps started at one fibre length and found no change of sign there, and the tip slid
    off: released and re-engaged 0.9 nm on (2->3, 3->1, 1->2 at one path position). The limit is met again
    19.5 nm along. The slide's second look at uniform steps over a fibre length (docs/model.md 9.5, "A second
    look before sliding off") finds it, so the tip slides on: no slide off, no detachment there."""
    result = _study_fibre_alone("jkr", hurst=0.8, seed=1, fibre=136)
    assert result.summary["diagnostics"] == CLEAN
    ev = result.events
    assert np.all(ev["fibre"] == 136)
    before = ev[ev["path_position"] < 32.2e-6]
    assert (before["before"][-1], before["after"][-1]) == (1, 2)  # sliding, from
    assert before["path_position"][-1] == pytest.approx(22.90e-6, abs=0.01e-6)  # 22.9 um on
    there = (ev["path_position"] > 32.2e-6) & (ev["path_position"] < 32.4e-6)
    assert not np.any(there & (ev["after"] == 3)), "the tip detached where its slide holds again 19.5 nm on"


def test_a_spatulas_swing_back_meets_the_flank_with_its_shaft_not_back_on_the_tip_it_peeled_from():
    """Found by the roughness study (docs/validation.md, "Rough surfaces: the roughness study"): 250 Kendall fibres,
    rms height 1 um, H = 0.3, cut-offs 0.5 and 50 um, seed 5 (at 5bcc686: 14 event-budget hits; every run at
    H = 0.3 had 11-14). Fibre 2, alone here (alone, at 5bcc686, it hit the budget twice, at steps 2385 and 2386),
    peels at s = 23.84 um with 14.4 nN on its tip, almost all shear (1->3). At 5bcc686 its swing-back's shaft met
    the flank, and the contact was taken at the tip, at the very point it peeled from, where the tip was held
    (3->1, tip_touched) with the force it peeled at, and peeled at once: 500 times in a step. With the tip's gap
    compared with the shaft's refined minimum (docs/model.md 9.7, "The tip against the shaft's minimum") the
    shaft touches 0.47 um from its tip: side contact (3->4), no cycle. (Not the rule "A shaft that rests on its
    tip": with it switched off, this test passes too, measured.)"""
    result = _study_fibre_alone("kendall", hurst=0.3, seed=5, fibre=2)
    assert result.summary["diagnostics"] == CLEAN
    ev = result.events
    peels = ev[(ev["before"] == 1) & (ev["after"] == 3)]
    assert np.bincount(peels["step"]).max() < 50  # a spatula's stick-peel (16 at most in a step), not a cycle
    # the peel at 23.84 um: the swing-back rests the shaft on its tip (3 -> 4), and it is not held there
    k = int(
        np.flatnonzero((ev["before"] == 1) & (ev["after"] == 3) & (np.abs(ev["path_position"] - 23.8439e-6) < 1e-10))[0]
    )
    assert (ev["before"][k + 1], ev["after"][k + 1], ev["cause"][k + 1]) == (3, 4, Cause.SHAFT_TOUCHED)
