"""The built-in observers of a run: the event log and DEBUG logging.

An observer is any object with one or more of the observer hooks of
:mod:`fibrillar.plugins.hookspecs`, decorated with ``@fibrillar.hookimpl``; pass it
to :func:`fibrillar.simulate` or ship it as a plugin (``docs/extending.md``).
"""

from __future__ import annotations

import logging

import numpy as np

from fibrillar.engine.events import EVENT_DTYPE, kind
from fibrillar.physics.modes import Cause
from fibrillar.plugins.hookspecs import hookimpl
from fibrillar.scene.models import EVENT_KINDS, Scene

debug_logger = logging.getLogger("fibrillar.engine.events")


class EventLog:
    """Keeps the events the scene's ``[output]`` table asks for."""

    def __init__(self, scene: Scene) -> None:
        out = scene.output
        self.keep = out.events == "all"
        self.fibres = np.array(sorted(set(out.fibres)), dtype=np.int64) if out.fibres else None
        causes = {Cause[k.upper()] for k in out.kinds if k in EVENT_KINDS}
        transitions = {tuple(int(v) for v in k.split("->")) for k in out.kinds if "->" in k}
        self.causes = np.array(sorted(causes), dtype=np.int8) if out.kinds else None
        self.transitions = transitions
        self._rows = np.empty(0, dtype=EVENT_DTYPE)  # the kept events are self._rows[: self._count]
        self._count = 0

    @hookimpl
    def fibrillar_events(self, step, events):
        if not self.keep or events.size == 0:
            return
        if self.fibres is None and self.causes is None:  # every event
            self._append(events)
            return
        mask = np.ones(events.size, dtype=bool)
        if self.fibres is not None:
            mask &= np.isin(events["fibre"], self.fibres)
        if self.causes is not None:
            by_kind = np.isin(events["cause"], self.causes)
            for before, after in self.transitions:
                by_kind |= (
                    (events["before"] == before) & (events["after"] == after) & (events["cause"] < Cause.BUCKLING_ONSET)
                )
            mask &= by_kind
        if mask.any():
            self._append(events[mask])

    #: the room for the first rows kept (16.5 MB), and how it grows when full: 8 times up to LARGE rows
    #: (264 MB), twice beyond. Room never written costs no memory (np.empty: the pages a process has not
    #: touched are not given it), only address space; what costs is a fresh page written (the kernel clears
    #: it) and the rows copied at a growth, so the room grows by a large factor while it is small
    FIRST_ROOM = 1 << 18
    LARGE = 1 << 22

    def _append(self, events: np.ndarray) -> None:
        """Copy ``events`` after the rows kept. One buffer for the run, grown geometrically: a spatula run's
        1.8 M events, kept as the steps' arrays and concatenated at the end, cost two fresh 112 MB arrays, whose
        page faults (the kernel clearing the pages) were 10-15 % of the run (docs/performance.md, "One engine")."""
        if events.dtype != EVENT_DTYPE:
            raise TypeError(f"events must have fibrillar.events.EVENT_DTYPE, not {events.dtype}")
        end = self._count + events.size
        _bytes(self.reserve(events.size))[:] = _bytes(np.ascontiguousarray(events))
        self._count = end

    @property
    def keeps_all(self) -> bool:
        """True if the log keeps every event it is handed (``[output] events = "all"``, no filter)."""
        return self.keep and self.fibres is None and self.causes is None

    def reserve(self, n: int) -> np.ndarray:
        """The room for the next ``n`` rows after those kept (the buffer grown as :meth:`_append` grows it), for
        the engine to write a log that keeps everything in place (:meth:`keeps_all`), then :meth:`kept`: a
        spatula run's 112 MB of events then pass through no array of their own (docs/performance.md)."""
        end = self._count + n
        if end > self._rows.size:
            size = self._rows.size
            room = np.empty(max(end, self.FIRST_ROOM, size * (8 if size < self.LARGE else 2)), dtype=EVENT_DTYPE)
            _bytes(room)[: self._count * EVENT_DTYPE.itemsize] = _bytes(self._rows[: self._count])
            self._rows = room
        return self._rows[self._count : end]

    def kept(self, n: int) -> None:
        """The ``n`` rows written in the room :meth:`reserve` gave are kept."""
        if self._count + n > self._rows.size:
            raise ValueError(f"{n} rows written past the room the log reserved")
        self._count += n

    def restart(self) -> None:
        """Forget the rows kept: a new run of the same Simulator keeps only its own. The buffer is let go, not
        written over, so a result already returned keeps its events (a view of it)."""
        self._rows = np.empty(0, dtype=EVENT_DTYPE)
        self._count = 0

    def rows(self) -> np.ndarray:
        """The events kept, in the order they were handed over (a view of the log's buffer)."""
        return self._rows[: self._count]


def _bytes(rows: np.ndarray) -> np.ndarray:
    """The bytes of contiguous rows of one dtype: copied as bytes, structured rows cost a tenth of numpy's
    field-by-field copy (EVENT_DTYPE is packed and unaligned)."""
    return rows.reshape(-1).view(np.uint8)


class DebugLog:
    """Logs every event at DEBUG level on the ``fibrillar.engine.events`` logger."""

    @hookimpl
    def fibrillar_events(self, step, events):
        for row in events:
            debug_logger.debug(
                "step %d s=%.9g m fibre %d: %d->%d %s (%s) tip (%.6g, %.6g) m force (%.4g, %.4g) nN",
                step,
                row["path_position"],
                row["fibre"],
                row["before"],
                row["after"],
                Cause(int(row["cause"])),
                kind(int(row["before"]), int(row["after"]), int(row["cause"])),
                row["tip_x"],
                row["tip_y"],
                row["force_x"] * 1e9,
                row["force_y"] * 1e9,
            )


def default_observers(scene: Scene) -> list[object]:
    """The event log, and DEBUG logging only when that logger would print (else it costs nothing)."""
    observers: list[object] = [EventLog(scene)]
    if debug_logger.isEnabledFor(logging.DEBUG):
        observers.append(DebugLog())
    return observers
