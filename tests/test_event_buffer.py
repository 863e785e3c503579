"""The compiled engine's event buffer: sized from the event budget, and never written past its end."""

import numpy as np
import pytest

from fibrillar.engine.compiled import rules as r
from fibrillar.engine.compiled.driver import CompiledEngine
from fibrillar.engine.numerics import EVENT_BUDGET, SimulationError


def test_emit_into_a_full_buffer_writes_nothing_and_names_the_fibre():
    ev = np.zeros((3, len(r.EVENT_COLUMNS)))
    guard = np.full((1, len(r.EVENT_COLUMNS)), 7.0)  # what lies past the end must stay as it was
    buffer = np.concatenate([ev, guard])[:3]  # a view whose base holds the guard row after it
    cnt = np.zeros(r.N_COUNTERS, dtype=np.int64)
    for _ in range(5):
        r.emit(buffer, cnt, 4, 1e-6, r.NONE, r.STABLE, r.TIP_TOUCHED, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert cnt[r.N_EV] == 3 and cnt[r.OVERFLOW] == 4 + 1
    assert (buffer.base[3] == 7.0).all()
    assert (buffer[:, r.E_FIBRE] == 4).all()


def test_an_overflow_stops_the_run_naming_step_fibre_and_mode():
    S = np.zeros((3, len(r.STATE_COLUMNS)))
    S[2, r.MODE] = r.SLIDING
    with pytest.raises(SimulationError, match=r"step 12 \(path position 1.2e-06 m\): fibre 2 in mode 2 \(sliding\)"):
        CompiledEngine._non_finite(None, 12, 1.2e-6, S, 2, 2)


def test_the_room_a_fibre_needs_follows_the_event_budget():
    """The room kept per fibre is derived from the budget a run is given (C[BUDGET]), not fixed."""
    from fibrillar.engine.compiled import steps

    C = np.zeros(len(r.CONSTANTS))
    rooms = []
    for budget in (10, EVENT_BUDGET, 4 * EVENT_BUDGET):
        C[r.BUDGET] = budget
        rooms.append(steps.room(C))
        assert rooms[-1] >= r.EVENTS_PER_ROUND * budget + r.EVENTS_AFTER_ROUNDS
    assert rooms == sorted(rooms) and rooms[0] < rooms[-1]


def test_the_event_budget_is_one_of_the_path():
    """docs/model.md 9.6, "The event budget": 500 rounds per 10 nm of path, at least 500 in any step, and that is what
    a run's rules are given (C[BUDGET])."""
    from fibrillar import Simulator
    from fibrillar.engine.numerics import event_budget
    from fibrillar.scene.assembly import assemble
    from fibrillar.scene.files import scene_from_dict

    assert [event_budget(s) for s in (1e-9, 5e-9, 1e-8, 2e-8, 8e-8)] == [500, 500, 500, 1000, 4000]
    for step, budget in ((5e-9, 500), (8e-8, 4000)):
        scene = scene_from_dict({"array": {"count": 2}, "numerics": {"step": step}})
        assert Simulator(assemble(scene)).constants[r.BUDGET] == budget
