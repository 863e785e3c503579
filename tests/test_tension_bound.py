"""The physical bound on adhesion: N tips can pull no harder than N times the most one tip transmits.

The most tensile world force one tip can exert through a law's hold region (``docs/model.md`` 9.15):

* Kendall, with the default ``mu_c = 0``: ``F_max = sqrt(2 W b^2 d E)``, on any surface;
* JKR: ``sqrt(F_JKR^2 + (mu (F_o - F_JKR))^2)``, on surfaces no steeper than ``atan(1 / mu)``
  (79 deg for mu = 0.2); on steeper walls friction under compression can carry more.

Side contact only pushes (along the inward normal), so the bound holds for the array's total at
every instant: the trace's normal force at each sample and its peak tension inside each step (which
includes the force just before every located event, where a detaching tip pulls hardest).

Regressions: a slide followed the shear alone and could jump microns to a far root, through states
below the slide floor; one spatula fibre reported 12.8 uN of adhesion (the bound is 155 nN). Then a
slide's floor was watched along u at a coarse step's end, through states the tip never passes; one
JKR tip reported 228 nN (the bound is 22.8 nN).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings

from fibrillar import Mode, simulate
from fibrillar.engine.compiled.driver import Simulator
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import scene_from_dict
from test_stability import rough_scenes, scenes


def one_tip_bound(scene, law) -> float | None:
    """The most tensile world force one tip can transmit, N; None where the law has no such bound. With
    sliding off a tip holds any shear above the slide floor, which on a slope has a tensile component without
    limit: then only the flat has the bound (docs/model.md 9.15)."""
    if not scene.effects.sliding and scene.surface.kind != "flat":
        return None
    if scene.tip.law == "kendall":
        return None if law.mu_c != 0 else law.f_max
    if scene.tip.law == "jkr":
        surface = scene.surface
        if surface.kind == "sinusoid":  # steepest slope pi A / lambda (A peak to peak)
            if math.atan(math.pi * surface.amplitude / surface.wavelength) > math.atan(1.0 / law.mu):
                return None
        if surface.kind == "self_affine":  # its steepest segment (the kernel's proven slope bound)
            if assemble(scene).surface.kernel().slope_max > 1.0 / law.mu:
                return None
        return math.hypot(law.pull_off, law.mu * (law.adhesive_offset - law.pull_off))
    return None


def assert_within_bound(scene) -> None:
    # the continuous scheme only: the paper's moves tips by whole grid indices, far outside the envelope
    assert scene.numerics.scheme == "continuous"
    parts = assemble(scene)
    bound = one_tip_bound(scene, parts.law)
    assert bound is not None, "the bound does not apply to this scene"
    trace = Simulator(parts).run().trace
    tension = np.maximum(trace.peak_tension_in_step, -trace.normal_force)
    limit = scene.array.count * (bound * (1 + 1e-9) + 1e-12)
    worst = int(np.argmax(tension))
    assert tension[worst] <= limit, (
        f"{tension[worst] * 1e9:.3f} nN of tension at step {worst}, more than {scene.array.count} x {bound * 1e9:.3f} nN"
    )


SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])
CONTINUOUS = scenes(schemes=("continuous",))


@settings(max_examples=25, derandomize=True, **SETTINGS)
@given(CONTINUOUS)
def test_array_tension_never_exceeds_n_tips_at_their_strongest(scene):
    assume(one_tip_bound(scene, assemble(scene).law) is not None)  # only where the bound applies
    assert_within_bound(scene)


#: rough profiles are refused at validation more often (crests reaching the backing), and the bound does not
#: apply to those steeper than atan(1/mu): more draws are filtered than on the shared strategy's surfaces
ROUGH = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


@settings(max_examples=8, derandomize=True, **ROUGH)
@given(rough_scenes())
def test_array_tension_within_the_bound_on_self_affine_surfaces(scene):
    """The same bound on random self-affine profiles no steeper than atan(1/mu) (JKR), any (Kendall);
    8 scenes here, 100 fresh ones under ``pytest -m slow``."""
    assume(scene.numerics.scheme == "continuous" and one_tip_bound(scene, assemble(scene).law) is not None)
    assert_within_bound(scene)


@pytest.mark.slow
@settings(max_examples=100, **ROUGH)
@given(rough_scenes())
def test_array_tension_within_the_bound_on_self_affine_surfaces_random(scene):
    assume(scene.numerics.scheme == "continuous" and one_tip_bound(scene, assemble(scene).law) is not None)
    assert_within_bound(scene)


@pytest.mark.slow
@settings(max_examples=200, **SETTINGS)
@given(CONTINUOUS)
def test_array_tension_never_exceeds_n_tips_at_their_strongest_random(scene):
    """The same property on fresh random scenes (``pytest -m slow``)."""
    assume(one_tip_bound(scene, assemble(scene).law) is not None)
    assert_within_bound(scene)


def test_the_bounds_are_the_closed_forms():
    """F_max and the JKR corner from Table 1 (154.9 nN; 21.2 and 8.48 nN)."""
    kendall = assemble(scene_from_dict({"tip": {"law": "kendall"}, "array": {"count": 1}}))
    w, b, d, e = 0.03, 200e-9, 10e-9, 1e9
    assert kendall.law.f_max == pytest.approx(math.sqrt(2 * w * b**2 * d * e), rel=1e-12)
    jkr_scene = scene_from_dict({"tip": {"law": "jkr"}, "array": {"count": 1}})
    jkr = assemble(jkr_scene)
    f_jkr, f_o = 1.5 * math.pi * 150e-9 * w, 4.5 * math.pi * 150e-9 * w
    expected = math.hypot(f_jkr, 0.2 * (f_o - f_jkr))
    assert one_tip_bound(jkr_scene, jkr.law) == pytest.approx(expected, rel=1e-12)


def test_a_slide_ends_where_its_normal_force_reaches_the_floor():
    """Regression: one spatula (theta0 = 51 deg) against the grain on a steep sinusoid. Buckled,
    compressed, its tip slid off a -48 deg flank; the slide, following the shear alone, jumped
    3 um over the crest to a +65 deg flank, through states far below the floor (tensile), and
    peeled there at 168 nN of world tension: more than F_max = 155 nN. Ended where its normal force
    reaches the floor on the way, no slide passes tensile states."""
    scene = scene_from_dict(
        {
            "seed": 0,
            "array": {"count": 1, "angle_deg": 51.0, "length_spread": 0.0, "angle_spread_deg": 0.0},
            "tip": {"law": "kendall"},
            "surface": {"kind": "sinusoid", "amplitude": 4e-6, "wavelength": 5e-6},
            "path": {
                "indentation": 1e-6,
                "load_distance": 8e-6,
                "approach_angle_deg": 60.0,
                "drag_distance": 0.0,
                "unload_distance": 6e-6,
                "direction": "against_grain",
            },
            "numerics": {"step": 5e-9},
        }
    )
    assert_within_bound(scene)


def slide_from_side_contact(step: float, engine: str = "auto"):
    """One JKR tip, theta0 = 30 deg, on a sinusoid with A = 0.5 um, lambda = 2 um (38 deg at its
    steepest, well below atan(1/mu) = 79 deg), dragged and pulled: it slides out of side contact."""
    return scene_from_dict(
        {
            "seed": 0,
            "array": {"count": 1, "length_spread": 0.0, "angle_deg": 30.0, "angle_spread_deg": 0.0},
            "tip": {"law": "jkr"},
            "surface": {"kind": "sinusoid", "amplitude": 5e-7, "wavelength": 2e-6},
            "path": {
                "indentation": 5e-7,
                "load_distance": 8e-6,
                "approach_angle_deg": 60.0,
                "drag_distance": 1e-6,
                "unload_distance": 6e-6,
                "direction": "with_grain",
            },
            "numerics": {"step": step, "engine": engine},
        }
    )


def test_a_slide_from_side_contact_stays_within_the_bound():
    """Regression, found by the fresh-random property (``-m slow``): at 80 nm steps the tip reported
    228 nN of tension at step 116, ten times the 22.8 nN one tip can carry. The slide's floor was
    watched along u at the step's end, through states the tip never passes (its unslid shear there
    1.15 uN past the limit); on its limit the tip stayed 21.7 nN above the floor (docs/model.md 9.5)."""
    assert_within_bound(slide_from_side_contact(8e-8))


@pytest.mark.parametrize("engine", ["compiled"])
def test_a_slide_detaches_where_finer_steps_put_it(engine):
    """The same tip at 40 nm steps slides out of side contact and detaches once, where and as it does
    at 5 nm steps (at 9.71 um, 11.4 nN). With the floor watched through states the tip never passes
    it detached at 9.20 um at 228 nN, then re-engaged. The step is a sampling interval (docs/model.md
    9.2): the quasi-static path, and where it meets the floor, must not depend on it."""

    def slide_detachments(step):
        result = simulate(slide_from_side_contact(step, engine))
        ev = result.events
        return result.summary["transitions"], ev[(ev["before"] == Mode.SLIDING) & (ev["after"] == Mode.DETACHING)]

    coarse_counts, coarse = slide_detachments(4e-8)
    fine_counts, fine = slide_detachments(5e-9)
    assert fine.size >= 1
    assert coarse_counts == fine_counts
    assert np.allclose(coarse["path_position"], fine["path_position"], rtol=0, atol=1e-9)  # within 1 nm
    for name in ("force_x", "force_y"):
        assert np.allclose(coarse[name], fine[name], rtol=1e-3, atol=0), name
