"""[path] kind = "protocol": lab protocols with displacement and force control (docs/model.md 9.16), on the
analytic limits of identical fibres, against the displacement runs they must reproduce, and on bad input."""

import math
from pathlib import Path

import numpy as np
import pytest

from fibrillar import Phase, scene_from_dict
from fibrillar.engine.compiled.driver import CompiledEngine
from fibrillar.engine.select import simulate
from fibrillar.physics.modes import Mode
from fibrillar.physics.protocol import REHOLD, TOOTH_GAP_STEPS, _Run
from fibrillar.plugins.registry import get_registry
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import dump_scene, load_scene, parse_scene
from strategies.command import fibrillar

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "protocols" / "press-drag-pull.toml"


def identical(law: str, count: int, angle_deg: float, steps: list[dict], **path) -> dict:
    """A scene of ``count`` identical fibres at ``angle_deg`` on a flat, driven by ``steps``."""
    return {
        "seed": 1,
        "array": {"count": count, "angle_deg": angle_deg, "angle_spread_deg": 0.0, "length_spread": 0.0},
        "tip": {"law": law},
        "surface": {"kind": "flat"},
        "path": {"kind": "protocol", "gap": 0.5e-6, **path, "steps": steps},
    }


def run(data: dict):
    scene = scene_from_dict(data)
    parts = assemble(scene, get_registry())
    engine = CompiledEngine(parts)
    return scene, parts.path, engine.run()


PRESS = {"move": "approach", "until": {"normal_force": 0.3e-6}}


def held_steps_match_their_targets(path, result, rtol, floor: float = 0.0):
    """Every force-controlled committed step holds its target (force_rtol of the target, or of its increment, or
    ``floor``: a dead load's N FORCE_TOL, docs/model.md 9.16)."""
    trace = result.trace
    assert path.held_steps
    for row, which, target, held in path.held_steps:
        value = {"normal_force": trace.normal_force[row], "shear_force": trace.shear_force[row]}.get(which, held)
        assert value == pytest.approx(held, rel=1e-12, abs=1e-20)
        steps = [t for _, w, t, _ in path.held_steps if w == which]
        increment = max(np.abs(np.diff(steps)).max(initial=0.0), 1e-15)
        assert abs(held - target) <= max(rtol * max(abs(target), increment), floor) * (1 + 1e-9)


def test_identical_vertical_jkr_fibres_under_force_control_let_go_at_n_f_jkr():
    count = 20
    scene, path, result = run(identical("jkr", count, 90.0, [PRESS, {"move": "pull", "control": "force",
                                                                      "until": "detached", "loading": "guided"}]))  # fmt: skip
    tip = scene.tip
    f_jkr = 1.5 * math.pi * tip.tip_radius * tip.work_of_adhesion  # JKR 1971
    limit = result.summary["protocol"]["cycles"][0]["limit"]
    # the root finder's tolerance: positions to 1e-7 of a step, 20 fibres of K_a = 15.3 N/m: 3e-14 N
    assert -limit["normal_force"] == pytest.approx(count * f_jkr, rel=1e-6)
    assert limit["load"] == pytest.approx(count * f_jkr, rel=1e-6)
    assert limit["fibres_attached_at_failure"] == count
    assert result.summary["transitions"]["1->3"] == count  # one cascade: every tip lets go in the last step
    assert result.trace.modes[-1][1] == 0 and result.trace.normal_force[-1] == 0.0
    held_steps_match_their_targets(path, result, scene.path.force_rtol)


@pytest.mark.parametrize("pull_deg", [60.0, 120.0])
def test_identical_kendall_fibres_let_go_where_kendalls_peel_force_says(pull_deg):
    """Kendall 1975 (eq. 4.3): a tip lets go when its force reaches F(alpha), alpha the force's own angle
    (peel_angle = "force"); identical fibres let go together, each carrying an Nth of the array's force."""
    count = 10
    scene, path, result = run(identical("kendall", count, 51.0, [PRESS, {"move": "pull", "angle_deg": pull_deg,
                                                                          "control": "force", "until": "detached",
                                                                          "loading": "guided"}]))  # fmt: skip
    law = get_registry().law("kendall")(scene.tip, scene.fibre)
    # the cascade: the last step, in which every tip peels off for good
    last = len(result.trace) - 1
    events = result.events[result.events["step"] == last]
    peeled = events[(events["before"] == 1) & (events["after"] == 3)]
    assert len(np.unique(peeled["fibre"])) == count and (result.trace.modes[last][1:] == 0).all()
    for e in peeled:  # each on Kendall's envelope at its own angle, just before it let go
        alpha = math.atan2(e["force_y"], e["force_x"])
        assert math.hypot(e["force_x"], e["force_y"]) == pytest.approx(float(law.peel_force(alpha)), rel=1e-9)
    # the array's force at its last equilibrium: N such tips (the cascade starts within a step of it)
    limit = result.summary["protocol"]["cycles"][0]["limit"]
    d = path.drag_direction
    f_x, f_y = -d * limit["shear_force"] / count, -limit["normal_force"] / count  # one tip's force on the flat
    assert f_y > 0  # tensile
    envelope = float(law.peel_force(math.atan2(f_y, f_x)))
    assert envelope * (1 - 1e-3) <= math.hypot(f_x, f_y) <= envelope * (1 + 1e-9)
    held_steps_match_their_targets(path, result, scene.path.force_rtol)


def test_force_control_along_a_displacement_runs_forces_recovers_its_positions_and_events():
    """Random JKR fibres pressed straight onto a flat by a prescribed distance; then the same array driven by
    force control to each normal force that run produced: the same heights and the same events."""
    data = {
        "seed": 3,
        "array": {"count": 30, "angle_deg": 90.0},
        "tip": {"law": "jkr"},
        "surface": {"kind": "flat"},
        "path": {"kind": "protocol", "gap": 0.2e-6, "steps": [{"move": "approach", "distance": 1e-6}]},
    }
    scene, _, shown = run(data)
    trace = shown.trace
    force = trace.normal_force
    # the samples whose force is a new record reached in a step without events (the force rises smoothly to
    # it): the first position ahead that holds it is that sample's (between them, buckling fibres make
    # plateaus that the force-controlled run jumps across)
    record = (force[1:] > np.maximum.accumulate(force)[:-1]) & (force[1:] > 1e-9) & (trace.events_in_step[1:] == 0)
    rows = np.flatnonzero(record) + 1
    assert len(rows) >= 10 and shown.summary["transitions"]["buckling_onset"] > 0

    parts = assemble(scene, get_registry())
    engine = CompiledEngine(parts)
    path = parts.path
    x0, y0 = path.start()
    control = _Run(path, engine, engine.start(0.0, x0, y0), None)
    up = (0.0, 1.0)
    report = {"move": "approach", "jumps": 0, "step": 1}
    tol_y = 1e-12
    for row in rows:
        target = float(trace.normal_force[row])
        status = "tip"
        while status in ("tip", "rehold"):  # short of the target (a fold's tip, or past a cascade): on from there
            status, _ = control.advance(up, "normal_force", target, 1.0, engine.step, 1e-9 * target, report)
        assert status == "held"
        assert control.force.normal_force == pytest.approx(target, rel=1e-8)
        assert control.y == pytest.approx(trace.surface_y[row], abs=tol_y)
        assert engine.mode_counts().tolist() == trace.modes[row].tolist()
    # the events: every tip that touched did so once, in both runs
    assert engine.counts.sum() == sum(shown.summary["transitions"].values())


def test_the_example_protocol_runs_its_cycles_and_reports_each_limit():
    scene = load_scene(EXAMPLE)
    result = simulate(scene)
    cycles = result.summary["protocol"]["cycles"]
    assert [c["cycle"] for c in cycles] == [1, 2]
    for cycle in cycles:
        ended = [s["ended"] for s in cycle["steps"]]
        assert ended == ["reached", "distance", "failed"]
        limit = cycle["limit"]
        assert limit["largest"]["load"] > 0 and limit["normal_force"] < 0  # it failed in tension
        drag = cycle["steps"][1]
        assert drag["move"] == "drag" and drag["travel"] >= 2e-6
    trace = result.trace
    drag = trace.phase == Phase.DRAG
    # the drag held its normal force at every step
    assert np.allclose(trace.normal_force[drag], 0.5e-6, rtol=1e-5)
    assert result.summary["diagnostics"]["event_budget_hits"] == 0


# -- bad protocols: exit 2, the key and the reason -----------------------------------------------------

BAD = {
    "no step": ("steps = []\n", "path: a protocol needs at least one step"),
    "no steps key": ("", "path: a protocol needs at least one step"),
    "force step with no end": (
        '[[path.steps]]\nmove = "pull"\ncontrol = "force"\n',
        "path.steps.0.until: a force-controlled step needs an end",
    ),
    "approach to tension": (
        '[[path.steps]]\nmove = "approach"\nuntil = {normal_force = -1e-6}\n',
        "path.steps.0.until.normal_force: wrong sign for an approach",
    ),
    "pull to compression": (
        '[[path.steps]]\nmove = "pull"\ncontrol = "force"\nuntil = {normal_force = 1e-6}\n',
        "path.steps.0.until.normal_force: wrong sign for a pull",
    ),
    "load the array helps": (
        '[[path.steps]]\nmove = "pull"\ncontrol = "force"\nuntil = {load = -1e-6}\n',
        "path.steps.0.until.load: wrong sign for a pull",
    ),
    "unknown key": ('[[path.steps]]\nmove = "pull"\ndistanse = 1e-6\n', "path.steps.0.distanse: unknown key"),
    "unknown component": (
        '[[path.steps]]\nmove = "pull"\nuntil = {normal = -1e-6}\n',
        "path.steps.0.until.normal: unknown key",
    ),
    "unknown end": ('[[path.steps]]\nmove = "pull"\nuntil = "gone"\n', 'path.steps.0.until: must be "detached"'),
    "hold on a pull": (
        '[[path.steps]]\nmove = "pull"\ndistance = 1e-6\nhold = {normal_force = 1e-6}\n',
        "path.steps.0.hold: hold is for a drag",
    ),
    "pivot on a fixed backing": (
        'pivot = {x = 0.0, y = 1e-5}\n[[path.steps]]\nmove = "pull"\ndistance = 1e-6\n',
        'path.pivot: a pivot is for a backing free to turn: add rotation = "free"',
    ),
    "detached approach": (
        '[[path.steps]]\nmove = "approach"\ncontrol = "force"\nuntil = "detached"\n',
        'path.steps.0.until: only a pull ends "detached"',
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_protocols_fail_at_validation_with_the_key_and_the_reason(tmp_path, case):
    body, message = BAD[case]
    scene = tmp_path / "bad.toml"
    scene.write_text('[array]\ncount = 5\n[path]\nkind = "protocol"\n' + body)
    result = fibrillar("validate", str(scene))
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert f"{scene}: {message}" in result.stderr


def test_bad_values_of_the_backing_keys_each_fail_with_the_key_and_the_reason(tmp_path):
    """start_x, gap_reference, rotation and pivot, all wrong in one file: exit 2, one line for each."""
    scene = tmp_path / "bad.toml"
    scene.write_text('[array]\ncount = 5\n[path]\nkind = "protocol"\nstart_x = 1.0\ngap_reference = "median"\n'
                     'rotation = "gimbal"\npivot = {x = 0.0, y = -1e-5}\n[[path.steps]]\nmove = "pull"\n'
                     'distance = 1e-6\n')  # fmt: skip
    result = fibrillar("validate", str(scene))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    for message in (
        "path.start_x: must be at most 0.01 (got 1.0)",
        "path.gap_reference: must be 'lowest', 'nominal' or 'mean' (got 'median')",
        "path.rotation: must be 'fixed' or 'free' (got 'gimbal')",
        "path.pivot.y: must be at least 0 (got -1e-05)",
    ):
        assert f"{scene}: {message}" in result.stderr


def test_a_tilted_backing_brings_the_tips_to_the_surface_one_by_one():
    """tilt_deg rotates the backing and its fibres rigidly: identical vertical fibres 3 um apart, tilted by
    0.5 deg, reach a flat approached straight up a path distance pitch sin(tilt) apart, lowest root first."""
    tilt, pitch, count = 0.5, 3e-6, 6
    data = identical("jkr", count, 90.0, [{"move": "approach", "distance": 0.7e-6}], tilt_deg=tilt)
    data["array"]["pitch"] = pitch
    scene, path, result = run(data)
    touched = result.events[(result.events["before"] == 0) & (result.events["after"] == 1)]
    assert sorted(touched["fibre"].tolist()) == list(range(count))
    order = np.argsort(touched["path_position"])
    assert touched["fibre"][order].tolist() == list(range(count))  # the -x end is the lowest
    gaps = np.diff(touched["path_position"][order])
    assert gaps == pytest.approx(np.full(count - 1, pitch * math.sin(math.radians(tilt))), rel=1e-6)


def test_a_tilt_that_turns_a_fibre_past_the_backing_is_refused(tmp_path):
    scene = tmp_path / "tilted.toml"
    scene.write_text('[array]\nangle_deg = 150.0\n[path]\nkind = "protocol"\ntilt_deg = 40.0\n'
                     '[[path.steps]]\nmove = "approach"\ndistance = 1e-6\n')  # fmt: skip
    result = fibrillar("validate", str(scene))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert f"{scene}: path.tilt_deg: tilted by 40 deg the rest angles span" in result.stderr


def test_an_end_never_reached_stops_the_run_with_status_1_and_says_why(tmp_path):
    scene = tmp_path / "press.toml"
    scene.write_text('[array]\ncount = 3\n[surface]\nkind = "flat"\n[path]\nkind = "protocol"\nmax_travel = 2e-6\n'
                     '[[path.steps]]\nmove = "approach"\nuntil = {normal_force = 1e-3}\n')  # fmt: skip
    result = fibrillar("run", str(scene), "-o", str(tmp_path / "out"), "-q", timeout=300)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert "protocol step 1 (approach): its end (normal_force = 0.001 N) was not reached within max_travel" in (
        result.stderr
    )
    assert not (tmp_path / "out").exists()


def test_a_dumped_protocol_reads_as_it_was_written():
    """dump_scene writes each end as a protocol file writes it (until = "detached", one force component)."""
    steps = [{"move": "approach", "until": {"normal_force": 1e-7}}, {"move": "pull", "control": "force",
                                                                     "until": "detached"}]  # fmt: skip
    scene = scene_from_dict(identical("jkr", 2, 90.0, steps))
    text = dump_scene(scene)
    assert 'until = "detached"' in text and "until = { normal_force = 1e-07 }" in text and "detached =" not in text
    assert parse_scene(text) == scene


def test_the_engine_reports_each_fibres_committed_mode():
    """CompiledEngine.modes: each fibre's mode as committed (the counts mode_counts gives), before and after a
    trial taken back."""
    scene = scene_from_dict(identical("jkr", 4, 90.0, [PRESS], gap=0.0))
    engine = CompiledEngine(assemble(scene, get_registry()))
    engine.start(0.0, *engine.path.start())
    x, y = engine.path.start()
    engine.trial(0.2e-6, x, y + 0.2e-6)
    engine.commit()
    pressed = engine.modes
    assert pressed.dtype == np.int8 and pressed.shape == (4,)
    assert np.all(pressed == Mode.STABLE)
    assert np.bincount(pressed, minlength=5).tolist() == engine.mode_counts().tolist()
    engine.trial(0.3e-6, x, y - 0.1e-6)  # taken away, then forgotten: the committed modes stand
    engine.back()
    assert engine.modes.tolist() == pressed.tolist()


# -- a backing free to turn about a pivot (rotation = "free", docs/model.md 9.16) ----------------------------

FORCE_PRESS = {"move": "approach", "control": "force", "until": {"normal_force": 0.6e-6}}
FORCE_PULL = {"move": "pull", "control": "force", "until": "detached"}


def moments_balance(path, result, rtol=1e-6):
    """Every committed step of a free backing balances the fibres' moment about the pivot within force_rtol of
    its scale, but for the few at which the moment jumps across zero at an event (counted in the summary)."""
    rotation = result.summary["protocol"]["rotation"]
    assert len(path.turns) == result.trace.step.size - 1
    jumps = [row for row, _, m, scale, jump in path.turns if jump]
    for _, _, m, scale, jump in path.turns:
        assert jump or abs(m) <= rtol * scale
    assert rotation["moment_jumps"] == len(jumps) <= 0.05 * len(path.turns)
    assert rotation["largest_relative_moment"] <= rtol


def tilted(tilt: float, rotation: str, steps: list[dict]) -> dict:
    data = identical("jkr", 6, 90.0, steps, tilt_deg=tilt, rotation=rotation, gap=0.6e-6)
    data["array"]["pitch"] = 3e-6
    return data


def test_identical_fibres_pressed_symmetrically_do_not_turn_a_free_backing():
    """Five identical vertical fibres about the pivot: the moment is zero at every turn, so the backing stays
    level, and the pull-off is that of a fixed backing."""
    fixed = run(identical("jkr", 5, 90.0, [FORCE_PRESS, FORCE_PULL]))
    _, path, free = run(identical("jkr", 5, 90.0, [FORCE_PRESS, FORCE_PULL], rotation="free"))
    assert max(abs(t) for _, t, *_ in path.turns) <= 1e-12
    moments_balance(path, free)
    assert free.summary["max_adhesion"] == pytest.approx(fixed[2].summary["max_adhesion"], rel=1e-9)


@pytest.mark.parametrize("tilt", [0.5, -0.5])
def test_a_free_backing_turns_a_tilted_array_back_to_equal_load_sharing(tilt):
    """Booth et al. 2018: a misaligned flat array shares its load unequally and peels, fibre by fibre; a
    gimbal turns it back (by -tilt, to level, for identical fibres on a flat), so the fibres share the press
    equally and let go together, at N F_JKR, far above the tilted array's pull-off."""
    pressed = {}
    for rotation in ("fixed", "free"):
        scene = scene_from_dict(tilted(tilt, rotation, [FORCE_PRESS]))
        engine = CompiledEngine(assemble(scene, get_registry()))
        engine.run()
        pressed[rotation] = engine.tip_forces()[:, 3]  # each tip's f_y after the press
        if rotation == "free":
            turn = engine.path.turns[-1][1]
            assert math.degrees(turn) == pytest.approx(-tilt, abs=1e-6)  # turned back to level
    spread = {k: np.ptp(v) / np.abs(v).mean() for k, v in pressed.items()}
    assert spread["free"] <= 1e-5 < 0.5 < spread["fixed"]  # equal shares, against the lowest tip carrying most
    _, _, fixed = run(tilted(tilt, "fixed", [FORCE_PRESS, FORCE_PULL]))
    _, path, free = run(tilted(tilt, "free", [FORCE_PRESS, FORCE_PULL]))
    moments_balance(path, free)
    share = {"move": "approach", "control": "force", "until": {"normal_force": 0.1e-6}}
    one = run(identical("jkr", 1, 90.0, [share, FORCE_PULL]))[2].summary["max_adhesion"]
    assert free.summary["max_adhesion"] == pytest.approx(6 * one, rel=1e-3)
    assert free.summary["max_adhesion"] > 3 * fixed.summary["max_adhesion"]


def test_the_gimbal_example_turns_back_to_level_and_lets_go_all_at_once():
    result = simulate(load_scene(ROOT / "examples" / "protocols" / "gimbal.toml"))
    rotation = result.summary["protocol"]["rotation"]
    assert rotation["final_turn_deg"] == pytest.approx(-0.5, abs=1e-6)
    assert rotation["largest_relative_moment"] <= 1e-6
    assert result.summary["transitions"]["1->3"] == 20  # each fibre lets go once: no peeling and re-attaching


def test_a_tooths_top_is_tried_before_its_event_as_the_engine_locates_it():
    """TOOTH_GAP_STEPS is four times the path tolerance of a located event (docs/model.md 9.16)."""
    from fibrillar.engine import numerics

    assert TOOTH_GAP_STEPS >= 4 * numerics.S_TOL_STEPS


@pytest.mark.parametrize("law", ["jkr", "kendall"])
def test_a_force_controlled_pull_holds_the_largest_force_of_the_displacement_controlled_one(law):
    """docs/model.md 9.16: a guided force-controlled pull visits the positions of the displacement-controlled
    pull along the same line, so the largest load it holds is the largest force of that pull, teeth included:
    its max adhesion at 90 deg (9.9: the peak inside each step, from the located events). Found open
    (2026-12-21): 250 Kendall fibres pulled at 90 deg held 1.726 uN where the pull reaches 1.986 uN 0.73 nm
    ahead of the fold (the window's first sample stepped over the rise, and golden section turned away), and
    250 JKR fibres 1.139 where 1.194 uN (the ramp's increment, set by the stiff press, overshot the limit and
    the cascade sought the target, not a force above the fold's)."""

    def pull(control: str) -> dict:
        return {
            "seed": 1, "array": {"count": 250}, "tip": {"law": law}, "surface": {"kind": "flat"},
            "output": {"events": "none"},
            "path": {"kind": "protocol", "steps": [
                {"move": "approach", "until": {"normal_force": 2e-6}},
                {"move": "pull", "angle_deg": 90.0, "control": control, "until": "detached"},
            ]},
        }  # fmt: skip

    _, _, shown = run(pull("displacement"))
    _, _, held = run(pull("force"))
    limit = held.summary["protocol"]["cycles"][0]["limit"]["largest"]["load"]
    pulling = shown.trace.phase == Phase.UNLOAD
    # every sample of the displacement run is a state the force-controlled run passes (its chords differ: a
    # sliding tip is where its own chord puts it, so to REHOLD)
    tension = -shown.trace.normal_force[pulling]
    assert tension.max() > 0.5 * limit and limit >= tension.max() * (1 - REHOLD)
    # and the peak between samples: the profile is exact to second order in the step, the limit's search to
    # REHOLD (1e-3) past a cascade; measured 3e-5 (Kendall) and 1e-9 (JKR)
    assert limit == pytest.approx(shown.summary["max_adhesion"], rel=2e-4)
