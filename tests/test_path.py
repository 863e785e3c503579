"""The load-drag-pull path of section 3 and its indentation reference."""

import math

import numpy as np
import pytest

from fibrillar.physics.array import build_fibres
from fibrillar.physics.path import LoadDragPull, LoadDragPullParams, Phase, nominal_tip
from fibrillar.scene.models import ArrayConfig, FibreConfig
from strategies.approx import approx

ARRAY = ArrayConfig()


def make(array=ARRAY, seed=1, **kw):
    fibres = build_fibres(array, FibreConfig(), np.random.default_rng(seed))
    return LoadDragPull.for_array(LoadDragPullParams(**kw), fibres, array), fibres


def test_lengths_and_phases():
    path, _ = make()
    assert path.length == approx(60e-6)
    assert list(path.breakpoints) == approx([0, 25e-6, 35e-6, 60e-6])
    assert path.phase(10e-6) == Phase.LOAD
    assert path.phase(25e-6) == Phase.LOAD  # a breakpoint ends its phase
    assert path.phase(30e-6) == Phase.DRAG
    assert path.phase(59e-6) == Phase.UNLOAD
    assert str(Phase.DRAG) == "drag"


def test_offset_is_continuous_and_piecewise_straight():
    path, _ = make()
    s = np.linspace(0, path.length, 6001)
    x, y = path.offset(s)
    step = np.hypot(np.diff(x), np.diff(y))
    assert np.allclose(step, s[1] - s[0], rtol=1e-9)  # unit speed along the path, no jumps


def test_indentation_reached_at_end_of_loading():
    path, fibres = make(indentation=3e-6)
    _, y_ref = nominal_tip(fibres, ARRAY)
    x, y = path.offset(25e-6)
    assert float(y) == approx(y_ref + 3e-6, rel=1e-12)
    assert y_ref == approx(-18.5e-6 * math.sin(math.radians(51)), rel=1e-12)


@pytest.mark.parametrize("direction", ["with_grain", "against_grain"])
def test_approach_and_unload_angles(direction):
    path, _ = make(approach_angle_deg=30, unload_angle_deg=60, direction=direction)
    sign = path.drag_direction
    x0, y0 = path.offset(0.0)
    x1, y1 = path.offset(25e-6)
    x2, y2 = path.offset(35e-6)
    x3, y3 = path.offset(60e-6)
    # loading rises towards the backing, unloading falls away, x moves in the drag direction throughout
    assert y1 > y0 and y3 < y2
    assert np.sign(x1 - x0) == np.sign(x2 - x1) == np.sign(x3 - x2) == sign
    assert math.degrees(math.atan2(float(y1 - y0), float(sign * (x1 - x0)))) == approx(30)
    assert math.degrees(math.atan2(float(y2 - y3), float(sign * (x3 - x2)))) == approx(60)
    assert float(y2) == approx(float(y1))  # the drag is parallel to the backing


def test_with_grain_drags_tips_away_from_their_roots():
    """Fibres at 51 deg lean their tips to -x of the roots: with the grain, the surface moves to -x."""
    path, _ = make(direction="with_grain")
    assert path.drag_direction == -1
    x1, _ = path.offset(25e-6)
    x2, _ = path.offset(35e-6)
    assert float(x2 - x1) == approx(-10e-6)
    against, _ = make(direction="against_grain")
    assert against.drag_direction == +1


def test_with_grain_follows_the_lean_past_vertical():
    leaning_back = ArrayConfig(angle_deg=120.0)
    path, _ = make(array=leaning_back, direction="with_grain")
    assert path.drag_direction == +1


def test_apex_under_the_array_centre_at_mid_drag():
    path, fibres = make()
    x_ref, _ = nominal_tip(fibres, ARRAY)
    x, _ = path.offset(30e-6)
    assert float(x) == approx(x_ref, abs=1e-18)


@pytest.mark.parametrize(("apex_at", "s"), [("drag_start", 25e-6), ("drag_middle", 30e-6), ("drag_end", 35e-6)])
@pytest.mark.parametrize("direction", ["with_grain", "against_grain"])
def test_apex_at_puts_the_apex_under_the_centre_there(apex_at, s, direction):
    path, fibres = make(apex_at=apex_at, direction=direction)
    x_ref, y_ref = nominal_tip(fibres, ARRAY)
    x, y = path.offset(s)
    assert float(x) == approx(x_ref, abs=1e-18)
    assert float(y) == approx(y_ref + 2e-6, rel=1e-12)  # the drag is level: Delta holds throughout
    # the whole path is the default one moved along the drag: only where it sits changes
    default, _ = make(direction=direction)
    shift = np.subtract(path.offset(np.linspace(0, 60e-6, 13))[0], default.offset(np.linspace(0, 60e-6, 13))[0])
    assert shift == approx(np.full(13, float(x) - float(default.offset(s)[0])), abs=1e-18)


@pytest.mark.parametrize("reference", ["nominal", "lowest", "mean"])
def test_indentation_references(reference):
    path, fibres = make(indentation_reference=reference)
    _, tip_y = fibres.rest_tips()
    expected = {"nominal": nominal_tip(fibres, ARRAY)[1], "lowest": tip_y.min(), "mean": tip_y.mean()}[reference]
    assert float(path.offset(25e-6)[1]) == approx(expected + 2e-6, rel=1e-12)


def test_zero_drag_is_load_pull():
    path, _ = make(drag_distance=0.0)
    assert path.length == approx(50e-6)
    assert not np.any(path.phase(np.linspace(0, 50e-6, 501)) == Phase.DRAG)


def test_positions_include_breakpoints():
    path, _ = make()
    s = path.positions(3e-6)
    assert s[0] == 0 and s[-1] == approx(60e-6)
    for b in path.breakpoints:
        assert np.min(np.abs(s - b)) == 0
    assert np.all(np.diff(s) > 0) and np.all(np.diff(s) <= 3e-6 * (1 + 1e-12))


@pytest.mark.parametrize("step", [1e-8, 5e-9, 2.5e-7, 1e-6, 1e-9])
def test_a_step_that_divides_the_phases_gives_no_extra_samples(step):
    path, _ = make()
    s = path.positions(step)
    assert len(s) == round(60e-6 / step) + 1
    assert np.diff(s).min() > 0.5 * step


@pytest.mark.parametrize("step", [7e-9, 3e-8, 7.3e-9])
def test_a_step_that_does_not_divide_keeps_the_breakpoints(step):
    path, _ = make()
    s = path.positions(step)
    assert np.all(np.diff(s) <= step * (1 + 1e-9))
    assert np.diff(s).min() > 1e-9 * step
    for b in path.breakpoints:
        assert b in s


def test_path_outside_range_is_an_error():
    path, _ = make()
    with pytest.raises(ValueError, match="outside"):
        path.offset(61e-6)
