"""Trial steps (fibrillar.engine.stepping): the interface a force-controlled path is built on.

Stepping through a path's own positions with trial and commit must give exactly the run's forces and
events, whether the rules are compiled or run as Python; a trial that is taken back must leave no trace."""

from __future__ import annotations

import numpy as np
import pytest

from fibrillar import Simulator, hookimpl, scene_from_dict
from fibrillar.scene.assembly import assemble

ENGINES = ("compiled", "python")  # [numerics] engine: the rules compiled, or run as Python


def small(law: str = "kendall", **numerics):
    return scene_from_dict(
        {
            "array": {"count": 8},
            "tip": {"law": law},
            "surface": {"kind": "sinusoid", "amplitude": 1e-6, "wavelength": 8e-6},
            "path": {"load_distance": 4e-6, "drag_distance": 4e-6, "unload_distance": 4e-6},
            "numerics": {"step": 2e-7, **numerics},
        }
    )


class Steps:
    """Records each step's events as delivered."""

    def __init__(self):
        self.by_step = {}

    @hookimpl
    def fibrillar_events(self, step, events):
        self.by_step[step] = events.copy()


def step_through(engine, positions, detour: bool):
    """Trial and commit at each of the path's positions; with ``detour``, first try a wrong position
    (the surface pressed 1 um further) and take it back."""
    path = engine.path
    forces = [engine.start()]
    for s in positions[1:]:
        x, y = (float(v) for v in path.offset(s))
        if detour:
            engine.trial(s, x, y + 1e-6)
            engine.back()
        forces.append(engine.trial(s, x, y))
        engine.commit()
    return forces


@pytest.mark.parametrize(
    "engine_name, law, detour",
    [("python", "jkr", False), ("compiled", "jkr", True), ("compiled", "kendall", False)],
)
def test_trial_and_commit_reproduce_the_run(engine_name, law, detour):
    scene = small(law, engine=engine_name)
    run_log, step_log = Steps(), Steps()
    result = Simulator(assemble(scene), observers=[run_log]).run()
    engine = Simulator(assemble(scene), observers=[step_log])
    positions = engine.path.positions(engine.step)
    forces = step_through(engine, positions, detour)
    normal = np.array([f.normal_force for f in forces])
    shear = np.array([f.shear_force for f in forces])
    assert sum(result.summary["events_by_cause"].values()) > 20  # the scene sticks, slides, peels
    np.testing.assert_array_equal(normal, result.trace.normal_force)
    np.testing.assert_array_equal(shear, result.trace.shear_force)
    assert [f.events for f in forces] == list(result.trace.events_in_step)
    assert run_log.by_step.keys() == step_log.by_step.keys()
    for k, events in run_log.by_step.items():
        np.testing.assert_array_equal(events, step_log.by_step[k])
    # the committed steps are the samples of a controlled run's trace
    np.testing.assert_array_equal(engine.modes, result.final_modes)  # each fibre's mode, as committed
    np.testing.assert_array_equal([row[5] for row in engine._rows], result.trace.modes)
    np.testing.assert_array_equal([row[3] for row in engine._rows], result.trace.phase)


@pytest.mark.parametrize("engine_name", ENGINES)
def test_a_trial_taken_back_changes_nothing(engine_name):
    engine = Simulator(assemble(small("kendall", engine=engine_name)))
    path = engine.path
    positions = engine.path.positions(engine.step)
    engine.start()
    for s in positions[1:40]:
        engine.trial(s, *(float(v) for v in path.offset(s)))
        engine.commit()
    s = positions[40]
    x, y = (float(v) for v in path.offset(s))
    first = engine.trial(s, x, y)
    engine.back()
    deeper = engine.trial(s, x, y + 2e-6)  # pressed 2 um further: a different force
    engine.back()
    again = engine.trial(s, x, y)
    assert again == first
    assert deeper.normal_force > first.normal_force  # pressing harder pushes harder


@pytest.mark.parametrize("engine_name", ENGINES)
def test_a_trial_must_move_forward(engine_name):
    engine = Simulator(assemble(small(engine=engine_name)))
    engine.start()
    with pytest.raises(ValueError, match="forward"):
        engine.trial(engine.path.positions(engine.step)[0], 0.0, 0.0)
    with pytest.raises(RuntimeError, match="trial"):
        engine.commit()


def test_the_papers_scheme_steps_too():
    """The paper's scheme (tips on the grid, docs/model.md 9.13) steps as the continuous one does."""
    scene = small("jkr", scheme="paper", surface_spacing=5e-9)
    result = Simulator(assemble(scene)).run()
    engine = Simulator(assemble(scene))
    forces = step_through(engine, engine.path.positions(engine.step), detour=True)
    np.testing.assert_array_equal([f.normal_force for f in forces], result.trace.normal_force)
