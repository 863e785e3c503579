"""The run's event log (engine/observers.py EventLog): what it is handed, kept in order in one growing buffer."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fibrillar.engine.events import EVENT_DTYPE
from fibrillar.engine.observers import EventLog
from fibrillar.scene.files import parse_scene

SCENE = """\
[array]
count = 2
[tip]
law = "jkr"
[surface]
kind = "flat"
"""


def _rows(start: int, count: int) -> np.ndarray:
    """``count`` distinct events, numbered from ``start`` (each field set from the number)."""
    rows = np.zeros(count, dtype=EVENT_DTYPE)
    k = np.arange(start, start + count)
    rows["step"], rows["order"], rows["fibre"] = k, 2 * k, k % 7
    rows["path_position"], rows["tip_x"], rows["force_y"] = k * 1e-9, -k * 1e-9, k * 1e-12
    rows["before"], rows["after"], rows["cause"] = k % 5, (k + 1) % 5, k % 11
    return rows


def _log(scene: str = SCENE) -> EventLog:
    return EventLog(parse_scene(scene))


@given(st.lists(st.integers(0, 40), max_size=30))
def test_the_log_keeps_every_event_in_the_order_handed_over_across_its_growths(sizes):
    log = _log()
    log.FIRST_ROOM = 8  # grow often: 8, 64, ...
    handed, start = [], 0
    for step, size in enumerate(sizes):
        rows = _rows(start, size)
        log.fibrillar_events(step=step, events=rows)
        handed.append(rows.copy())
        start += size
    kept = log.rows()
    expected = np.concatenate(handed) if handed else np.empty(0, dtype=EVENT_DTYPE)
    assert kept.dtype == EVENT_DTYPE
    assert kept.tobytes() == expected.tobytes()


def test_what_the_log_gave_stays_as_it_was_when_more_is_kept():
    log = _log()
    log.FIRST_ROOM = 4
    log.fibrillar_events(step=0, events=_rows(0, 3))
    first = log.rows().copy()
    given_out = log.rows()
    for step in range(1, 10):  # through several growths
        log.fibrillar_events(step=step, events=_rows(3 * step, 3))
    assert given_out.tobytes() == first.tobytes()
    assert log.rows().size == 30


def test_a_strided_or_filtered_hand_over_is_kept_too():
    log = _log(SCENE + "[output]\nfibres = [1]\n")
    rows = _rows(0, 20)
    log.fibrillar_events(step=0, events=rows[::2])  # not contiguous
    expected = rows[::2][rows[::2]["fibre"] == 1]
    assert log.rows().tobytes() == expected.tobytes()


def test_rows_of_another_dtype_are_refused():
    with pytest.raises(TypeError, match="EVENT_DTYPE"):
        _log().fibrillar_events(step=0, events=np.zeros(3, dtype=[("step", "i8")]))


def test_an_event_log_that_keeps_nothing_has_no_rows():
    log = _log(SCENE + '[output]\nevents = "none"\n')
    log.fibrillar_events(step=0, events=_rows(0, 5))
    assert log.rows().size == 0 and log.rows().dtype == EVENT_DTYPE


def test_a_log_alone_takes_the_chunks_events_and_keeps_what_step_by_step_delivery_keeps():
    """Where the event logs are the only observers of the events, the engine hands them a chunk of steps' events
    in one call (driver._logs_only); another observer is still called once per step, empty steps included. The
    log keeps the same rows either way, for every event and for a filtered log."""
    from fibrillar import scene_from_dict, simulate
    from fibrillar.plugins.hookspecs import hookimpl

    class Steps:
        def __init__(self):
            self.seen = []

        @hookimpl
        def fibrillar_events(self, step, events):
            self.seen.append((step, len(events)))

    for output in ({}, {"kinds": ["adhesion_limit", "1->2"], "fibres": [0, 2]}):
        data = {"array": {"count": 3}, "surface": {"kind": "flat"}, "output": output}
        alone = simulate(scene_from_dict(data))
        steps = Steps()
        watched = simulate(scene_from_dict(data), observers=[steps])
        assert (
            np.array_equal(np.asarray(alone.events), np.asarray(watched.events)) and len(np.asarray(alone.events)) > 0
        )
        assert [k for k, _ in steps.seen] == list(range(len(watched.trace)))
        assert sum(n for _, n in steps.seen) >= len(np.asarray(watched.events))


@given(st.lists(st.integers(0, 300_000), max_size=4))
def test_rows_written_in_the_room_the_log_reserves_are_kept_in_order_across_its_growths(sizes):
    """The engine writes a log that keeps every event in place (EventLog.reserve, then kept): the same rows as
    handing them over, across the buffer's growths (its first room is 2^18 rows)."""
    log, start = _log(), 0
    assert log.keeps_all
    for n in sizes:
        log.reserve(n)[:] = _rows(start, n)
        log.kept(n)
        start += n
    assert np.array_equal(log.rows(), _rows(0, start))
    with pytest.raises(ValueError, match="past the room"):
        log.kept(log._rows.size - start + 1)


def test_a_runs_event_log_goes_with_its_simulator_and_result_not_with_the_next_cyclic_collection():
    # pluggy's manager is a reference cycle: the log it held (112 MB in a spatula run) lived on until the
    # collector ran; the Simulator's end unregisters its observers (engine/hooks.py release_observers)
    import gc
    import weakref

    from fibrillar import scene_from_dict
    from fibrillar.engine.observers import default_observers
    from fibrillar.engine.select import Simulator
    from fibrillar.scene.assembly import assemble

    scene = scene_from_dict({"array": {"count": 3}, "tip": {"law": "jkr"}, "surface": {"kind": "flat"}})
    was = gc.isenabled()
    gc.disable()
    try:
        simulator = Simulator(assemble(scene), observers=default_observers(scene))
        result = simulator.run()
        log = weakref.ref(simulator.log)
        assert result.events.size > 0
        del simulator
        assert log() is None  # the result keeps its events (a view of the log's rows), not the log
        assert result.events.size > 0
    finally:
        if was:
            gc.enable()


def test_a_second_run_of_one_simulator_returns_its_own_events_and_leaves_the_firsts():
    # the log was made once per Simulator and never emptied: a second run returned both runs' events (36 of a
    # run's 18), beside a summary that counted 18
    from fibrillar import scene_from_dict
    from fibrillar.engine.observers import default_observers
    from fibrillar.engine.select import Simulator
    from fibrillar.scene.assembly import assemble

    scene = scene_from_dict({"array": {"count": 3}, "tip": {"law": "jkr"}, "surface": {"kind": "flat"}})
    simulator = Simulator(assemble(scene), observers=default_observers(scene))
    first = simulator.run()
    kept = first.events.copy()
    second = simulator.run()
    assert len(first.events) == sum(first.summary["transitions"].values()) > 0
    assert second.events.tobytes() == kept.tobytes()  # the same run again: the same events, and only those
    assert first.events.tobytes() == kept.tobytes()  # the first result's own, untouched by the second run
