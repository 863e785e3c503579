"""What a run gives back: the summary, the trace and the events, and the files they are written to.

Signs (the contract of ``fibrillar run``): ``normal_force`` > 0 is compressive
and < 0 tensile, as in the paper's figures; ``shear_force`` > 0 resists the
drag (it points against the surface's motion along the backing). Both are
totals over the array of the forces the fibres exert on the surface, in world
axes (section 5: F_x total, F_y total).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fibrillar.engine.events import EventArray, iter_events, kind
from fibrillar.eventlog import WRITERS, read_events
from fibrillar.outdir import MANIFEST, IncompleteRun, RunFolder, verify
from fibrillar.physics.modes import Cause
from fibrillar.physics.path import Phase

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fibrillar.engine.events import Event
    from fibrillar.engine.observers import EventLog
    from fibrillar.physics.laws import TipContactLaw
    from fibrillar.scene.models import Scene

#: trace.csv's columns, in order
TRACE_COLUMNS = (
    "step",
    "phase",
    "path_position",
    "surface_x",
    "surface_y",
    "normal_force",
    "shear_force",
    "peak_tension_in_step",
    "mode0",
    "mode1",
    "mode2",
    "mode3",
    "mode4",
    "events_in_step",
)


@dataclass(frozen=True)
class Trace:
    """One row per sample of the path (row 0 is the start, s = 0), as arrays.

    ``peak_tension_in_step`` is the largest tensile total normal force inside
    the step that ends at the row (N, > 0 tensile: it is ``-normal_force`` at
    its largest), from the located events; ``normal_integral`` and
    ``shear_integral`` are the integrals of the totals over the step (N m),
    exact for forces linear between events. ``modes`` is (rows, 5).
    """

    step: NDArray[np.int64]
    phase: NDArray[np.int8]
    path_position: NDArray
    surface_x: NDArray
    surface_y: NDArray
    normal_force: NDArray
    shear_force: NDArray
    peak_tension_in_step: NDArray
    shear_at_peak: NDArray
    max_shear_in_step: NDArray
    normal_integral: NDArray
    shear_integral: NDArray
    modes: NDArray[np.int64]
    events_in_step: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.step)

    def column(self, name: str) -> NDArray:
        if name.startswith("mode") and name[4:].isdigit():
            return self.modes[:, int(name[4:])]
        return getattr(self, name)


__all__ = ["IncompleteRun", "Result", "SavedRun", "Trace", "read_events", "read_run"]

#: adhesion below this fraction of what one tip can carry is no adhesion: its pull-off angle is null
#: (docs/model.md 9.9)
MEANINGFUL_ADHESION = 0.01


def tip_tension_limit(law: TipContactLaw, angle_deg: float) -> float:
    """The most tensile normal force one tip of ``law`` holds on a flat, at the rest peel angle (N, > 0):
    the largest -F_n on the law's boundary (F_JKR for JKR, max F(alpha) sin(alpha) for Kendall)."""
    theta0 = math.radians(angle_deg)
    peel = theta0 if math.cos(theta0) >= 0 else math.pi - theta0  # the law sees every fibre leaning to -x
    b = law.boundary(peel_angle=peel)
    return float(np.max(-b.normal[b.real]))


@dataclass(frozen=True)
class Result:
    """A finished run: ``summary`` (the dict of summary.json), ``trace`` and the kept ``events``
    (an :class:`fibrillar.engine.events.EventArray`: codes, and ``.cause_names`` and the like)."""

    summary: dict[str, Any]
    trace: Trace
    events: EventArray = field(default_factory=EventArray)
    initial_modes: NDArray = field(default_factory=lambda: np.empty(0, dtype=np.int8))
    final_modes: NDArray = field(default_factory=lambda: np.empty(0, dtype=np.int8))

    @classmethod
    def build(
        cls,
        scene: Scene,
        trace: Trace,
        counts: dict[tuple[int, int, int], int],
        initial_modes: ArrayLike,
        final_modes: ArrayLike,
        wall_time: float,
        diagnostics: dict[str, int],
        engine: str = "numpy",
        law: TipContactLaw | None = None,
    ) -> Result:
        """``law``, the run's tip law, sets what adhesion is meaningful (None: any above zero)."""
        peak = trace.peak_tension_in_step
        best = int(np.argmax(peak))
        max_adhesion = max(0.0, float(peak[best]))
        shear_at = float(trace.shear_at_peak[best])
        drag = trace.phase[1:] == Phase.DRAG
        widths = np.diff(trace.path_position)[drag]
        covered = float(widths.sum())
        meaningful = MEANINGFUL_ADHESION * tip_tension_limit(law, scene.array.angle_deg) if law is not None else 0.0
        transitions: dict[str, int] = {}
        causes: dict[str, int] = {}
        for (before, after, cause), n in sorted(counts.items()):
            k = kind(before, after, cause)
            transitions[k] = transitions.get(k, 0) + n
            causes[str(Cause(cause))] = causes.get(str(Cause(cause)), 0) + n
        summary = {
            "max_adhesion": max_adhesion,
            "shear_at_max_adhesion": shear_at,
            "path_position_at_max_adhesion": float(trace.path_position[best]),
            "max_shear": float(max(np.max(trace.shear_force), np.max(trace.max_shear_in_step))),
            "mean_normal_drag": float(trace.normal_integral[1:][drag].sum() / covered) if covered > 0 else None,
            "mean_shear_drag": float(trace.shear_integral[1:][drag].sum() / covered) if covered > 0 else None,
            "pulloff_angle_deg": (
                math.degrees(math.atan2(max_adhesion, abs(shear_at)))
                if max_adhesion > 0 and max_adhesion >= meaningful
                else None
            ),
            "steps": len(trace) - 1,
            "transitions": transitions,
            "events_by_cause": dict(sorted(causes.items())),
            "final_modes": {f"mode{m}": int(v) for m, v in enumerate(np.bincount(final_modes, minlength=5))},
            "diagnostics": diagnostics,
            "engine": engine,
            "wall_time_s": wall_time,
            "scene": scene.model_dump(mode="json"),
        }
        return cls(summary, trace, initial_modes=np.asarray(initial_modes), final_modes=np.asarray(final_modes))

    def with_log(self, log: EventLog) -> Result:
        """This result with the events an :class:`fibrillar.engine.observers.EventLog` kept."""
        return dataclasses.replace(self, events=EventArray(log.rows()))

    def event_objects(self) -> list[Event]:
        return iter_events(self.events)

    # -- files ----------------------------------------------------------------

    def write(
        self,
        directory: str | Path,
        format: str | None = None,
        plot: bool = True,
        overwrite: bool = False,
        progress: Callable[[str], Callable[[float], None] | None] | None = None,
    ) -> dict[str, Path]:
        """Write the run to ``directory`` as one whole folder (:class:`fibrillar.outdir.RunFolder`:
        the folder is replaced as a whole, only if it holds a run or nothing, unless ``overwrite``).
        ``format``: the event log's, ``"npz"`` or ``"jsonl"`` (default: the scene's ``[output] format``).
        Returns the paths written, by role."""
        with RunFolder(directory, overwrite=overwrite) as folder:
            names = self.write_files(folder.path, format=format, plot=plot, progress=progress)
            folder.commit()
        return {role: Path(directory) / name for role, name in names.items()}

    def write_files(
        self,
        directory: Path,
        format: str | None = None,
        plot: bool = True,
        progress: Callable[[str], Callable[[float], None] | None] | None = None,
    ) -> dict[str, str]:
        """Write summary.json, trace.csv, the event log and ldp.png into the existing folder
        ``directory`` (a :class:`RunFolder`'s, which makes them appear whole); ``progress(name)``
        may return a callback for the fraction of the event log written. Returns names by role."""
        fmt = format or self.summary["scene"]["output"]["format"]
        if fmt not in WRITERS:
            raise ValueError(f"unknown event log format {fmt!r}: must be one of {', '.join(WRITERS)}")
        names = {"summary": "summary.json", "trace": "trace.csv", "events": f"events.{fmt}"}
        with open(directory / names["summary"], "x", encoding="utf-8") as fh:
            fh.write(json.dumps(self.summary, indent=2) + "\n")
        with open(directory / names["trace"], "x", encoding="utf-8", newline="") as fh:
            fh.write(self.trace_csv())
        WRITERS[fmt](directory / names["events"], self.events, progress(names["events"]) if progress else None)
        if plot:
            from fibrillar.figures import ldp_figure, save

            names["plot"] = save(ldp_figure(self), directory / "ldp.png").name
        names["manifest"] = MANIFEST
        return names

    def trace_csv(self) -> str:
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(TRACE_COLUMNS)
        t = self.trace
        phases = [str(Phase(p)) for p in range(3)]
        for i in range(len(t)):
            writer.writerow(
                [
                    int(t.step[i]),
                    phases[t.phase[i]],
                    repr(float(t.path_position[i])),
                    repr(float(t.surface_x[i])),
                    repr(float(t.surface_y[i])),
                    repr(float(t.normal_force[i])),
                    repr(float(t.shear_force[i])),
                    repr(float(t.peak_tension_in_step[i])),
                    *(int(v) for v in t.modes[i]),
                    int(t.events_in_step[i]),
                ]
            )
        return out.getvalue()


@dataclass(frozen=True)
class SavedRun:
    """A complete run read back from its folder (:func:`read_run`)."""

    path: Path
    manifest: dict[str, Any]  #: run.json: each file's size and sha256, the fibrillar version
    summary: dict[str, Any]  #: summary.json

    def events(self) -> EventArray:
        """The event log (events.npz or events.jsonl), in memory."""
        name = next(n for n in self.manifest["files"] if n.startswith("events."))
        return read_events(self.path / name)


def read_run(directory: str | Path) -> SavedRun:
    """The run in ``directory``, checked whole against its manifest (run.json); raises
    :class:`IncompleteRun` for a folder that is partial, damaged or not a run."""
    directory = Path(directory)
    manifest = verify(directory)
    if "summary.json" not in manifest["files"]:
        raise IncompleteRun(f"{directory}: {MANIFEST} lists no summary.json")
    data = (directory / "summary.json").read_bytes()
    if hashlib.sha256(data).hexdigest() != manifest["files"]["summary.json"]["sha256"]:
        raise IncompleteRun(f"{directory}: summary.json changed while it was read (the run was replaced)")
    return SavedRun(directory, manifest, json.loads(data))
