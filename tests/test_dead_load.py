"""A dead load: a pull whose force vector is prescribed along the pull (loading = "dead", docs/model.md 9.16),
on the analytic limits of identical fibres, against the guided load it must lie inside (9.17), and on bad
input."""

import math

import pytest

from fibrillar.engine.numerics import FORCE_TOL, STICK_TOL
from fibrillar.physics.deadload import FOLD_RTOL, TIP_FORCE_TOL
from fibrillar.plugins.registry import get_registry
from fibrillar.studies.limit import SLIDE
from strategies.command import fibrillar
from test_protocol import PRESS, held_steps_match_their_targets, identical, run


def test_the_dead_loads_resolution_is_the_engines():
    """The 2-D solve's tolerance floor is N times the engines' location of a tip's force (docs/model.md 9.16)."""
    assert TIP_FORCE_TOL == FORCE_TOL


def pull(angle_deg: float, loading: str = "dead") -> dict:
    return {"move": "pull", "angle_deg": angle_deg, "control": "force", "until": "detached", "loading": loading}


def across_is_balanced(result, rtol: float) -> dict:
    """The pull's report: every balanced step's force across the pull within force_rtol of its scale."""
    report = result.summary["protocol"]["cycles"][0]["steps"][-1]
    assert report["loading"] == "dead"
    assert 0.0 <= report["largest_relative_cross_force_error"] <= rtol * (1 + 1e-9)
    return report


def test_identical_vertical_jkr_fibres_under_a_dead_load_let_go_at_n_f_jkr():
    count = 20
    scene, path, result = run(identical("jkr", count, 90.0, [PRESS, pull(90.0)]))
    tip = scene.tip
    f_jkr = 1.5 * math.pi * tip.tip_radius * tip.work_of_adhesion  # JKR 1971
    limit = result.summary["protocol"]["cycles"][0]["limit"]
    # the fold is located to FOLD_RTOL force_rtol of the force (an increment that fine is not held past it)
    rel = 2 * FOLD_RTOL * scene.path.force_rtol
    assert -limit["normal_force"] == pytest.approx(count * f_jkr, rel=rel)
    assert limit["magnitude"] == pytest.approx(count * f_jkr, rel=rel)
    assert abs(limit["shear_force"]) <= 1e-6 * count * f_jkr  # the force along the pull: none across it
    assert limit["fibres_attached_at_failure"] == count
    assert result.summary["transitions"]["1->3"] == count
    across_is_balanced(result, scene.path.force_rtol)
    held_steps_match_their_targets(path, result, scene.path.force_rtol, count * FORCE_TOL)


@pytest.mark.parametrize("pull_deg", [30.0, 60.0, 120.0])
def test_identical_kendall_fibres_under_a_dead_load_let_go_at_kendalls_force_for_the_pull_angle(pull_deg):
    """Kendall 1975 (eq. 4.3) with alpha the force's own angle (peel_angle = "force"): under a dead load along
    the pull the force's angle is the pull's, so N identical tips let go at N F(alpha) with alpha the pull's
    angle to the surface, measured from the tips' side (alpha = atan2(sin beta, -d cos beta), d the drag
    direction)."""
    count = 10
    scene, path, result = run(identical("kendall", count, 51.0, [PRESS, pull(pull_deg)]))
    law = get_registry().law("kendall")(scene.tip, scene.fibre)
    d, beta = path.drag_direction, math.radians(pull_deg)
    alpha = math.atan2(math.sin(beta), -d * math.cos(beta))
    limit = result.summary["protocol"]["cycles"][0]["limit"]
    largest = limit["largest"]
    f_x, f_y = -d * largest["shear_force"] / count, -largest["normal_force"] / count  # one tip's force
    # along the pull, to the solve's tolerance across it (N FORCE_TOL, the engines' resolution, where that is more)
    assert math.atan2(f_y, f_x) == pytest.approx(alpha, abs=max(1e-5, count * FORCE_TOL / largest["magnitude"]))
    envelope = float(law.peel_force(alpha))
    # on the envelope, or at a fold of the array's path just short of it (as under a guided load)
    assert envelope * (1 - 1e-3) <= largest["magnitude"] / count <= envelope * (1 + 1e-9)
    assert largest["fibres_attached_at_failure"] == count
    across_is_balanced(result, scene.path.force_rtol)
    held_steps_match_their_targets(path, result, scene.path.force_rtol, count * FORCE_TOL)


DRAGGED = [{"move": "approach", "distance": 0.6e-6}, {"move": "drag", "distance": 1e-6}]  # test_limit's preload


def hold_limit(law, beta: float, d: float, band: float = 0.0) -> float:
    """The largest force along the pull at beta (rad) one tip holds on a flat, from its hold region
    (docs/model.md 4): the ray from the origin along the force f = -T u leaves the region there. JKR: the
    truncated wedge, T sin(beta) <= F_JKR and T |cos(beta)| <= mu (F_o - T sin(beta)); Kendall
    (peel_angle = "force"): F(alpha), alpha the force's angle to the surface from the tips' side. ``band``: a
    held tip slides again only that far past its friction limit (STICK_TOL, docs/model.md 9.5)."""
    if hasattr(law, "pull_off"):
        friction = (law.mu * law.adhesive_offset + band) / (abs(math.cos(beta)) + law.mu * math.sin(beta))
        return min(law.pull_off / math.sin(beta) if math.sin(beta) > 1e-12 else math.inf, friction)
    return float(law.peel_force(math.atan2(math.sin(beta), -d * math.cos(beta))))


@pytest.mark.parametrize(
    ("law_name", "pull_deg"), [("jkr", 30.0), ("jkr", 90.0), ("jkr", 120.0), ("jkr", 150.0), ("kendall", 30.0),
                               ("kendall", 90.0), ("kendall", 150.0)]
)  # fmt: skip
def test_identical_fibres_after_a_press_and_a_drag_hold_a_dead_load_to_their_tips_hold_region(law_name, pull_deg):
    """After a press and a 1 um drag (the tips slid, the force across most pulls), identical fibres under a dead
    load at beta, with the travel fibrillar limit gives each direction (SLIDE), carry their force along the pull
    and let go (or, at 0 deg on a flat, slide) where the ray along it leaves N times one tip's hold region
    (:func:`hold_limit`). They swing by microns as the load turns them (the Kendall pull at 30 deg moves the
    backing 9 um): a dead load's max_travel bounds the tips' slide, not that swing (docs/model.md 9.16). Before
    it did, and before the first increment came from the stiffest direction, the JKR pulls at 120 and 150 deg
    stopped "slid" at 0.84 and 0.89 of their limit and the one at 0 deg held nothing along the pull; before the
    release moved the backing (a straight line in force space instead), the JKR pull at 30 deg and the Kendall
    one at 90 deg crawled (stopped after 100 s of CPU)."""
    count = 5
    steps = [*DRAGGED, {**pull(pull_deg), "max_travel": SLIDE}]
    scene, path, result = run(identical(law_name, count, 60.0, steps, gap=0.3e-6))
    law = get_registry().law(law_name)(scene.tip, scene.fibre)
    d, beta = path.drag_direction, math.radians(pull_deg)
    report = across_is_balanced(result, scene.path.force_rtol)
    largest = report["failure"]["largest"]
    assert largest is not None, report["failure"]  # it held a force along the pull
    f_x, f_y = -d * largest["shear_force"] / count, -largest["normal_force"] / count  # one tip's force
    along = math.atan2(math.sin(beta), -d * math.cos(beta))
    assert math.atan2(f_y, f_x) == pytest.approx(along, abs=max(1e-5, count * FORCE_TOL / largest["magnitude"]))
    # on the region's edge, or within the hysteresis band past a friction limit (measured: 0.01 nN of shear more
    # at 0, 120 and 150 deg), or at a fold of the array's path just short of it (as under a guided load; measured:
    # Kendall at 150 deg, 1.5e-3 below F(alpha), where no increment of twice N FORCE_TOL is held past it)
    expected = hold_limit(law, beta, d)
    assert expected * (1 - 2e-3) <= largest["magnitude"] / count <= hold_limit(law, beta, d, STICK_TOL) * (1 + 1e-6)
    held_steps_match_their_targets(path, result, scene.path.force_rtol, count * FORCE_TOL)


def test_a_bad_dead_load_fails_at_validation_with_the_key_and_the_reason(tmp_path):
    """loading on a step that is not a force-controlled pull, and a dead load's end on a component its pull
    has none of: exit 2, one line each."""
    scene = tmp_path / "bad.toml"
    scene.write_text(
        '[array]\ncount = 5\n[path]\nkind = "protocol"\n'
        '[[path.steps]]\nmove = "approach"\ndistance = 1e-6\nloading = "dead"\n'
        '[[path.steps]]\nmove = "pull"\nangle_deg = 0.0\ncontrol = "force"\nuntil = {normal_force = -1e-7}\n'
        'loading = "dead"\n'
        '[[path.steps]]\nmove = "pull"\ncontrol = "force"\nuntil = "detached"\nloading = "hanging"\n'
    )
    result = fibrillar("validate", str(scene))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    for message in (
        'path.steps.0.loading: loading (dead or guided) is for a pull under control = "force"',
        "path.steps.1.until.normal_force: a dead load at 0 deg has no normal_force",
        "path.steps.2.loading: must be 'dead' or 'guided' (got 'hanging')",
    ):
        assert f"{scene}: {message}" in result.stderr, result.stderr


def test_a_free_backing_that_finds_no_balancing_turn_stops_the_run_and_says_where():
    """One vertical fibre 10 um to the -x side of the pivot, pressed: its push has a moment about the pivot
    that only grows as the backing turns one way and falls to zero (the tip lifted off) the other way, never
    changing sign: no turn within 0.2 rad balances it, and the run stops (exit 1) naming the step, the force
    and the turn."""
    from fibrillar.engine.numerics import SimulationError
    from fibrillar.engine.select import simulate
    from fibrillar.scene.files import scene_from_dict

    data = identical("jkr", 1, 90.0, [{"move": "approach", "distance": 1e-6}], rotation="free",
                     pivot={"x": 10e-6, "y": 0.0})  # fmt: skip
    with pytest.raises(SimulationError) as raised:
        simulate(scene_from_dict(data))
    message = str(raised.value)
    assert (
        "protocol step 1 (approach): the backing, free to turn about its pivot, finds no turn within 11.4592 deg"
        in (message)
    )
    assert "of 0 deg that balances the fibres' moment (" in message
    import re

    found = re.search(r"moment \((\S+) N m, with normal_force = (\S+) N, shear_force = (\S+) N at the committed turn\) "
                      r"at path position (\S+) m", message)  # fmt: skip
    assert found, message
    moment, normal, _, position = (float(v) for v in found.groups())
    assert moment > 0 and normal > 0 and 0 < position <= 1e-6  # the tip pushes (compressive), to the pivot's -x


#: the paper's preload, as docs/studies/limit's scenes: its approach at 45 deg to Delta = 2 um past the nominal rest
#: tip (rising 7 um from 5 um below it), then its 10 um drag with the grain
PAPER_PRELOAD = {
    "gap_reference": "nominal",
    "gap": 5e-6,
    "steps": [{"move": "approach", "angle_deg": 45.0, "distance": 7e-6 * math.sqrt(2.0)},
              {"move": "drag", "distance": 10e-6}],
}  # fmt: skip


def paper_array(count: int, pull_step: dict) -> dict:
    """``count`` Kendall fibres at 51 deg with the paper's spreads of angle and length (seed 1), on a flat."""
    path = {"kind": "protocol", **PAPER_PRELOAD, "steps": [*PAPER_PRELOAD["steps"], pull_step]}
    return {"seed": 1, "array": {"count": count, "angle_deg": 51.0}, "tip": {"law": "kendall"},
            "surface": {"kind": "flat"}, "path": path}  # fmt: skip


@pytest.mark.parametrize("pull_deg", [30.0, 90.0])
def test_fibres_that_differ_hold_a_dead_load_after_the_papers_drag(pull_deg):
    """20 Kendall fibres with the paper's spreads, after its preload and 10 um drag, pulled by a dead load (as
    fibrillar limit pulls each direction). On the base of this change (a 2-D Newton solve, the release a straight
    line in force space) the pull at 90 deg never held its force along the pull: the array's force is piecewise
    (tips at their limits peel or slide within a trial chord, a jump of 10-50 nN for 2e-11 m) and its stiffness
    nearly singular, and Newton converged on neither (docs/model.md 9.16). Now the release moves the backing across
    the pull to no cross force, and each dead load is two nested bracketed roots: the pull has a limit, along the
    pull, inside N times one tip's hold region (docs/model.md 9.15: no more tension than N F_max, and on the tensile
    side no more force), and no larger than the guided load's limit in that direction; every held step holds its
    target."""
    count = 20
    pull_step = {**pull(pull_deg), "max_travel": SLIDE}
    scene, path, result = run(paper_array(count, pull_step))
    report = across_is_balanced(result, scene.path.force_rtol)
    largest = report["failure"]["largest"]
    assert largest is not None, report["failure"]  # a dead-load limit
    assert abs(largest["cross_force"]) <= max(scene.path.force_rtol * largest["magnitude"], count * FORCE_TOL)
    law = get_registry().law("kendall")(scene.tip, scene.fibre)
    f_max = float(law.peel_force(0.0))  # Kendall 1975 at alpha = 0: sqrt(2 W b^2 d E), docs/model.md 9.15
    assert -largest["normal_force"] <= count * f_max
    if largest["normal_force"] < 0:  # tensile: each tip's force at most F(alpha) <= F_max
        assert largest["magnitude"] <= count * f_max
    if path.held_steps or pull_deg == 90.0:  # (at 30 deg the released state is the limit: no load is added to it)
        held_steps_match_their_targets(path, result, scene.path.force_rtol, count * FORCE_TOL)
    _, _, guided = run(paper_array(count, {**pull(pull_deg, "guided"), "max_travel": SLIDE}))
    guided_largest = guided.summary["protocol"]["cycles"][0]["limit"]["largest"]
    assert largest["magnitude"] <= guided_largest["magnitude"]


def test_jkr_fibres_that_differ_slide_at_n_tips_friction_edge_under_a_dead_load_after_the_papers_drag():
    """20 JKR fibres with the paper's spreads, after its preload and 10 um drag, pulled at 30 deg by a dead load:
    the limit is the array's, not its release's. Every tip slides at its friction edge F_t = mu (F_o + F_n) (a line
    in the (F_n, F_t) plane), so their sum lies on N times it, and the ray along the pull leaves N times one tip's
    hold region there: T = N mu F_o / (cos beta + mu sin beta) (docs/model.md 4, 9.16), which no path can pass.
    The release across the pull reaches that edge, and the ramp adds nothing past it (measured: 2e-6 below it at
    20-35 deg; the hysteresis band, 9.5, above it)."""
    count, beta = 20, 30.0
    data = paper_array(count, {**pull(beta), "max_travel": SLIDE})
    data["tip"]["law"] = "jkr"
    scene, path, result = run(data)
    report = across_is_balanced(result, scene.path.force_rtol)
    law = get_registry().law("jkr")(scene.tip, scene.fibre)
    d = path.drag_direction
    largest = report["failure"]["largest"]
    assert report["failure"]["how"] == "slid" and largest["fibres_attached_at_failure"] == count
    expected = count * hold_limit(law, math.radians(beta), d)
    assert (
        expected * (1 - 1e-5)
        <= largest["load"]
        <= count * hold_limit(law, math.radians(beta), d, STICK_TOL) * (1 + 1e-6)
    )
