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
        self.chunks: list[np.ndarray] = []

    @hookimpl
    def fibrillar_events(self, step, events):
        if not self.keep or events.size == 0:
            return
        if self.fibres is None and self.causes is None:  # every event: kept as handed over, copied once by rows()
            self.chunks.append(events)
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
            self.chunks.append(events[mask])

    def rows(self) -> np.ndarray:
        return np.concatenate(self.chunks) if self.chunks else np.empty(0, dtype=EVENT_DTYPE)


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
