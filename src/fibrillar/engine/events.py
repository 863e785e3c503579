"""Events: every mode transition, and buckling onset and release (section 5).

Events are kept as rows of a numpy structured array (:data:`EVENT_DTYPE`):
a spatula run makes about a million of them, too many for one Python object
each. Within a step they are ordered by path position and then by ``order``,
a counter that grows as the simulator finds them, so the order is the same on
every machine. Observers receive them a step at a time through the
``fibrillar_events`` hook (:mod:`fibrillar.plugins.hookspecs`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fibrillar.physics.modes import MARKERS, Cause, Mode

EVENT_DTYPE = np.dtype(
    [
        ("step", np.int64),  # index of the step the event falls in (1 = first increment)
        ("order", np.int64),  # tie-breaking counter, increasing through the run
        ("fibre", np.int32),
        ("path_position", np.float64),  # s, m, located within the step
        ("before", np.int8),
        ("after", np.int8),
        ("cause", np.int8),
        ("tip_x", np.float64),  # world tip position at the event, m
        ("tip_y", np.float64),
        ("force_x", np.float64),  # force the fibre exerts on the surface just before the event, N
        ("force_y", np.float64),  # (y up, towards the backing: > 0 tensile)
    ]
)


@dataclass(frozen=True)
class Event:
    """One event, as a Python object (for observers that want one at a time)."""

    step: int
    order: int
    fibre: int
    path_position: float
    before: Mode
    after: Mode
    cause: Cause
    tip_x: float
    tip_y: float
    force_x: float
    force_y: float

    @classmethod
    def from_row(cls, row: np.void) -> Event:
        return cls(
            int(row["step"]),
            int(row["order"]),
            int(row["fibre"]),
            float(row["path_position"]),
            Mode(int(row["before"])),
            Mode(int(row["after"])),
            Cause(int(row["cause"])),
            float(row["tip_x"]),
            float(row["tip_y"]),
            float(row["force_x"]),
            float(row["force_y"]),
        )

    def as_dict(self) -> dict:
        return {
            "step": self.step,
            "order": self.order,
            "fibre": self.fibre,
            "path_position": self.path_position,
            "before": int(self.before),
            "after": int(self.after),
            "cause": str(self.cause),
            "tip_x": self.tip_x,
            "tip_y": self.tip_y,
            "force_x": self.force_x,
            "force_y": self.force_y,
        }


def iter_events(rows: NDArray) -> list[Event]:
    return [Event.from_row(r) for r in rows]


def kind(before: int, after: int, cause: int) -> str:
    """The key an event is counted under: ``"1->2"`` for a transition, the cause's name for a marker."""
    return str(Cause(cause)) if Cause(cause) in MARKERS else f"{before}->{after}"


def tally(rows: NDArray, counts: dict[tuple[int, int, int], int]) -> None:
    """Add the events in ``rows`` to ``counts``, keyed by (before, after, cause)."""
    if rows.size == 0:
        return
    keys = rows["before"].astype(np.int64) * 10_000 + rows["after"].astype(np.int64) * 100 + rows["cause"]
    values, n = np.unique(keys, return_counts=True)
    for v, c in zip(values.tolist(), n.tolist(), strict=True):
        trio = (v // 10_000, (v // 100) % 100, v % 100)
        counts[trio] = counts.get(trio, 0) + c


def count_kinds(rows: NDArray) -> dict[str, int]:
    """Counts of events by :func:`kind`."""
    counts: dict[tuple[int, int, int], int] = {}
    tally(rows, counts)
    out: dict[str, int] = {}
    for trio, c in counts.items():
        k = kind(*trio)
        out[k] = out.get(k, 0) + c
    return dict(sorted(out.items()))


def replay(initial_modes: NDArray, rows: NDArray) -> NDArray:
    """Apply the transitions in ``rows`` (in order) to ``initial_modes``; check each starts where the last ended."""
    modes = np.array(initial_modes, dtype=np.int8)
    for row in rows:
        if Cause(int(row["cause"])) in MARKERS:
            continue
        fibre = int(row["fibre"])
        if modes[fibre] != row["before"]:
            raise ValueError(
                f"event {int(row['order'])} takes fibre {fibre} from mode {int(row['before'])}, "
                f"but the log has it in mode {int(modes[fibre])}"
            )
        modes[fibre] = row["after"]
    return modes
