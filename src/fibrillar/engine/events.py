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
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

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


#: the names of the causes and of the modes, by code: ``CAUSE_NAMES[row["cause"]]``
CAUSE_NAMES = tuple(str(c) for c in Cause)
MODE_NAMES = tuple(m.name.lower() for m in Mode)
_CAUSE_NAMES = np.array(CAUSE_NAMES, dtype=object)
_MODE_NAMES = np.array(MODE_NAMES, dtype=object)


class EventArray(np.ndarray):
    """The events a run kept (``Result.events``): a structured array of :data:`EVENT_DTYPE` that
    also names its codes.

    Index it, mask it and read its columns as any structured array (a column, ``events["cause"]``,
    is a plain numpy array of codes); ``cause_names``, ``before_names`` and ``after_names`` are the
    same rows' names (numpy arrays of str), so ``events[events.cause_names == "adhesion_limit"]``
    reads as it says. Its repr shows names beside the codes.
    """

    def __new__(cls, rows: ArrayLike | None = None) -> EventArray:
        rows = np.empty(0, dtype=EVENT_DTYPE) if rows is None else np.asarray(rows)
        if rows.dtype != EVENT_DTYPE:
            raise TypeError(f"events must have fibrillar.events.EVENT_DTYPE, not {rows.dtype}")
        return rows.view(cls)

    def __getitem__(self, key: Any) -> Any:
        out = super().__getitem__(key)
        if isinstance(out, np.ndarray) and out.dtype != EVENT_DTYPE:
            return out.view(np.ndarray)  # a column, or several: plain arrays
        return out

    def __array_wrap__(
        self, array: NDArray[Any], context: tuple[Any, ...] | None = None, return_scalar: bool = False
    ) -> Any:
        if array.dtype != EVENT_DTYPE:  # comparisons and the like give plain arrays
            return array.view(np.ndarray)[()] if return_scalar else array.view(np.ndarray)
        return super().__array_wrap__(array, context, return_scalar)

    @property
    def cause_names(self) -> NDArray[np.object_]:
        """Each row's cause, by name (``str(Cause)``: ``"tip_touched"``, ``"adhesion_limit"``, ...)."""
        return _CAUSE_NAMES[self.view(np.ndarray)["cause"]]

    @property
    def before_names(self) -> NDArray[np.object_]:
        """Each row's mode before the event, by name (``"none"``, ``"stable"``, ``"sliding"``, ...)."""
        return _MODE_NAMES[self.view(np.ndarray)["before"]]

    @property
    def after_names(self) -> NDArray[np.object_]:
        """Each row's mode after the event, by name."""
        return _MODE_NAMES[self.view(np.ndarray)["after"]]

    def __repr__(self) -> str:
        if self.ndim != 1:
            return super().__repr__()
        rows = self.view(np.ndarray)
        shown = list(range(len(rows))) if len(rows) <= 10 else [*range(5), -1, *range(len(rows) - 5, len(rows))]
        lines = [f"EventArray({len(rows)} events; codes, with names from .cause_names, .before_names, .after_names)"]
        lines.append(
            f"{'step':>8} {'order':>8} {'fibre':>6} {'path_position':>15}  {'before -> after':<24} {'cause':<17}"
            f"{'tip_x':>13} {'tip_y':>13} {'force_x':>12} {'force_y':>12}"
        )
        for i in shown:
            if i < 0:
                lines.append(f"{'...':>8}")
                continue
            r = rows[i]
            b, a, c = int(r["before"]), int(r["after"]), int(r["cause"])
            change = f"{b} {MODE_NAMES[b]} -> {a} {MODE_NAMES[a]}"
            lines.append(
                f"{int(r['step']):>8} {int(r['order']):>8} {int(r['fibre']):>6} {float(r['path_position']):>15.9g}  "
                f"{change:<24} {c:>2} {CAUSE_NAMES[c]:<14}{float(r['tip_x']):>13.6g} {float(r['tip_y']):>13.6g} "
                f"{float(r['force_x']):>12.4g} {float(r['force_y']):>12.4g}"
            )
        return "\n".join(lines)

    __str__ = __repr__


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
