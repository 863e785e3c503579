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
import io
import json
import math
import os
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fibrillar.engine.events import EVENT_DTYPE, iter_events, kind
from fibrillar.physics.modes import Cause
from fibrillar.physics.path import Phase

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from fibrillar.engine.events import Event
    from fibrillar.engine.profile import StepProfile
    from fibrillar.physics.path import LoadPath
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


class TraceBuilder:
    """Fills a :class:`Trace` row by row (preallocated)."""

    def __init__(self, rows: int) -> None:
        self.n = 0
        self.cols = {
            f.name: np.zeros((rows, 5) if f.name == "modes" else rows, dtype=_dtype(f.name))
            for f in dataclasses.fields(Trace)
        }

    def add(self, k: int, s: float, path: LoadPath, forces: NDArray, profile: StepProfile | None, modes, events: int):
        c, i = self.cols, self.n
        sign = path.drag_direction
        total = complex(forces.sum())
        ox, oy = path.offset(s)
        c["step"][i], c["phase"][i], c["path_position"][i] = k, int(path.phase(s)), s
        c["surface_x"][i], c["surface_y"][i] = float(ox), float(oy)
        c["normal_force"][i] = 0.0 - total.imag  # 0.0 - x: no -0.0 in the files
        c["shear_force"][i] = 0.0 - sign * total.real
        if profile is None:
            c["peak_tension_in_step"][i] = total.imag
            c["shear_at_peak"][i] = -sign * total.real
            c["max_shear_in_step"][i] = -sign * total.real
        else:
            c["peak_tension_in_step"][i] = profile.peak.imag
            c["shear_at_peak"][i] = -sign * profile.peak.real
            c["max_shear_in_step"][i] = float(np.max(-sign * profile.knots.real))
            c["normal_integral"][i] = -profile.integral.imag
            c["shear_integral"][i] = -sign * profile.integral.real
        c["modes"][i] = np.bincount(modes, minlength=5)
        c["events_in_step"][i] = events
        self.n += 1

    def finish(self) -> Trace:
        return Trace(**{k: v[: self.n] for k, v in self.cols.items()})


def _dtype(name: str):
    return {"step": np.int64, "phase": np.int8, "modes": np.int64, "events_in_step": np.int64}.get(name, float)


@dataclass(frozen=True)
class Result:
    """A finished run: ``summary`` (the dict of summary.json), ``trace`` and the kept ``events``."""

    summary: dict[str, Any]
    trace: Trace
    events: NDArray = field(default_factory=lambda: np.empty(0, dtype=EVENT_DTYPE))
    initial_modes: NDArray = field(default_factory=lambda: np.empty(0, dtype=np.int8))
    final_modes: NDArray = field(default_factory=lambda: np.empty(0, dtype=np.int8))

    @classmethod
    def build(
        cls,
        scene: Scene,
        trace: Trace,
        counts: dict[tuple[int, int, int], int],
        initial_modes,
        final_modes,
        wall_time: float,
        diagnostics: dict[str, int],
        engine: str = "numpy",
    ) -> Result:
        peak = trace.peak_tension_in_step
        best = int(np.argmax(peak))
        max_adhesion = max(0.0, float(peak[best]))
        shear_at = float(trace.shear_at_peak[best])
        drag = trace.phase[1:] == Phase.DRAG
        widths = np.diff(trace.path_position)[drag]
        covered = float(widths.sum())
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
            "pulloff_angle_deg": math.degrees(math.atan2(max_adhesion, abs(shear_at))) if max_adhesion > 0 else None,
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

    def with_log(self, log) -> Result:
        """This result with the events an :class:`fibrillar.engine.observers.EventLog` kept."""
        return dataclasses.replace(self, events=log.rows())

    def event_objects(self) -> list[Event]:
        return iter_events(self.events)

    # -- files ----------------------------------------------------------------

    def write(self, directory: str | Path, columnar: bool = False, plot: bool = True) -> dict[str, Path]:
        """Write summary.json, trace.csv, events.jsonl (and events.npz, ldp.png); each file appears whole."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        written = {
            "summary": _atomic_text(directory / "summary.json", json.dumps(self.summary, indent=2) + "\n"),
            "trace": _atomic_text(directory / "trace.csv", self.trace_csv()),
            "events": _atomic_text(directory / "events.jsonl", self._jsonl_chunks()),
        }
        if columnar:
            written["columnar"] = _atomic_npz(directory / "events.npz", self.events)
        if plot:
            from fibrillar.figures import ldp_figure, save

            written["plot"] = save(ldp_figure(self), directory / "ldp.png")
        return written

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

    def events_jsonl(self) -> str:
        """The kept events as JSON lines (one object per event)."""
        return "".join(self._jsonl_chunks())

    def _jsonl_chunks(self, size: int = 20_000):
        names = [json.dumps(str(c)) for c in Cause]
        template = (
            '{"step": %d, "order": %d, "fibre": %d, "path_position": %r, "before": %d, "after": %d, '
            '"cause": %s, "tip_x": %s, "tip_y": %s, "force_x": %r, "force_y": %r}\n'
        )
        for start in range(0, self.events.size, size):
            lines = []
            for step, order, fibre, s, before, after, cause, tx, ty, fx, fy in self.events[
                start : start + size
            ].tolist():
                tip_x = repr(tx) if math.isfinite(tx) else "null"
                tip_y = repr(ty) if math.isfinite(ty) else "null"
                lines.append(template % (step, order, fibre, s, before, after, names[cause], tip_x, tip_y, fx, fy))
            yield "".join(lines)


def _public(tmp: str) -> None:
    """mkstemp makes files private (0600); results are ordinary files (0666 less the umask)."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)


def _atomic(path: Path, write, binary: bool) -> Path:
    """Run ``write(file)`` on a temporary file beside ``path``, then rename it into place: the file
    appears whole or not at all."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            write(fh)
        _public(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def _atomic_text(path: Path, text: str | Iterable[str]) -> Path:
    """``text``, a string or an iterable of chunks, written atomically."""
    return _atomic(path, lambda fh: fh.writelines([text] if isinstance(text, str) else text), binary=False)


def _atomic_npz(path: Path, rows: NDArray) -> Path:
    """The columns of a structured array as a compressed .npz, written atomically."""
    return _atomic(path, lambda fh: np.savez_compressed(fh, **{n: rows[n] for n in rows.dtype.names}), binary=True)
