"""A pad, not a row: ``[array] rows = K`` rows of fibres, ``row_pitch`` apart, each dragged over its own line
of a 2-D topography (docs/model.md 9.18), run as a resumable sweep of rows on the sweep executors.

Each row is an ordinary scene: the pad's, with its own seed for the fibres' spreads and, on a 2-D
surface, the line of the topography under it (y = line_y + j row_pitch). The lines are written once by
this process, one ``.npy`` file per row (``DIR/lines/``), and the row's surface is that file, a
measured profile: so a worker holds one row's line and one row's fibres, whatever the pad's size. A
1-D surface (a sinusoid, a 1-D self-affine profile, a measured line) is the same under every row.
The rows share the backing and the path, so the pad's trace is the sum of the rows' at each path
position, and its summary is that trace's (``summary.json``; each row's summary in ``rows.csv``).

Folder ``DIR``: ``lines/`` (the rows' profiles), ``rows/`` (the sweep: ``results.csv`` and
``runs/<key>/{summary.json, trace.csv, scene.toml}``, resumable), and, once every row has run,
``summary.json``, ``trace.csv``, ``rows.csv`` and ``pad.png``. Running again resumes.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fibrillar.result import TRACE_COLUMNS
from fibrillar.scene.files import SceneError, scene_from_dict
from fibrillar.scene.models import Scene
from fibrillar.scene.rough import default_span, self_affine_lines
from fibrillar.studies.files import atomic_write
from fibrillar.studies.runner import RESULTS, RUNS, run_sweep
from fibrillar.studies.sweep import RUN_OUTPUT, Point, Sweep, scene_key

#: at least this many rows of a 2-D self-affine map are synthesised at once
LINES_AT_ONCE = 64
#: and as many more as fit this many bytes of the synthesis' arrays (about three complex half-spectra a row):
#: every batch draws and sums the whole map's modes again, so the fewer batches the better (the 1 mm^2
#: pad's 333 lines: 7.0 CPU s in batches of 64, 1.6 s in one, with the FFT sum of roughness.sum_over_qy)
LINES_MEMORY = 512e6
#: trace.csv columns that add across rows
ADDED = ("normal_force", "shear_force", "peak_tension_in_step", "mode0", "mode1", "mode2", "mode3", "mode4",
         "events_in_step")  # fmt: skip


def row_seed(seed: int, row: int) -> int:
    """Row ``row``'s seed for its fibres' spreads: from numpy's SeedSequence of (pad seed, row), < 2^63."""
    return int(np.random.SeedSequence([seed, row]).generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def row_positions(scene: Scene) -> np.ndarray:
    """y of each row, m: row j at j row_pitch."""
    rows = scene.array.rows or 1
    pitch = scene.array.row_pitch or scene.array.pitch
    return pitch * np.arange(rows)


def is_two_dimensional(scene: Scene) -> bool:
    surface = scene.surface
    if surface.kind == "self_affine":
        return surface.dimensions == 2
    if surface.kind == "measured":
        from fibrillar.scene.profiles import is_map

        return is_map(surface)
    return False


def _line_file(folder: Path, row: int) -> Path:
    return folder / f"row-{row:06d}.npy"


def write_lines(scene: Scene, folder: Path, progress: Callable[[int, int], None] | None = None) -> dict | None:
    """Write each row's profile (heights, evenly spaced, centred on x = 0) into ``folder``; the surface
    table a row's scene takes, with ``file`` to fill in, or None for a 1-D surface (every row the pad's own).

    A periodic self-affine line is repeated an odd number of periods, centred, to cover the path; a
    line already written (a resumed pad) is kept."""
    if not is_two_dimensional(scene):
        return None
    folder.mkdir(parents=True, exist_ok=True)
    surface = scene.surface
    ys = row_positions(scene)
    if surface.kind == "self_affine":
        width = surface.width or surface.length
        need = default_span(json.loads(scene.model_dump_json())) or surface.length
        table = {"kind": "measured", "spacing": surface.resolved_spacing, "short_cutoff": surface.short_cutoff}
        at_once = max(LINES_AT_ONCE, int(LINES_MEMORY / (3 * 16 * (surface.length / surface.resolved_spacing / 2))))
        for start in range(0, ys.size, at_once):
            rows = range(start, min(start + at_once, ys.size))
            if all(_line_file(folder, j).exists() for j in rows):
                continue
            x, lines = self_affine_lines(surface, (surface.line_y + ys[list(rows)]) % width)
            repeats = 2 * math.ceil((need / (x[-1] - x[0]) - 1) / 2) + 1 if need > x[-1] - x[0] else 1
            for j, line in zip(rows, lines, strict=True):
                tiled = np.concatenate([np.tile(line[:-1], repeats), line[:1]]) if repeats > 1 else line
                _save(_line_file(folder, j), tiled)
            if progress:
                progress(rows[-1] + 1, ys.size)
        return table
    from fibrillar.scene.profiles import prepare_line

    table = {"kind": "measured", "spacing": None, "short_cutoff": surface.short_cutoff}
    for j, y in enumerate(ys):
        path = _line_file(folder, j)
        if not path.exists():
            params = type(surface).model_construct(**{**surface.__dict__, "line_y": surface.line_y + float(y)})
            x, h = prepare_line(params)
            _save(path, h)
        table["spacing"] = table["spacing"] or _measured_spacing(surface)
        if progress:
            progress(j + 1, ys.size)
    return table


def _measured_spacing(surface) -> float:
    from fibrillar.scene.rough import measured_line

    x, _ = measured_line(surface)
    return float(x[1] - x[0])


def _save(path: Path, heights: np.ndarray) -> None:
    """np.save, whole or not at all."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        np.save(f, np.ascontiguousarray(heights, dtype=np.float64))
    tmp.replace(path)


def pad_sweep(scene: Scene, directory: Path, source: str = "<pad>", surface_table: dict | None = None) -> Sweep:
    """The pad as a sweep: one point per row, each a validated scene."""
    base = json.loads(scene.model_dump_json())
    base["array"] = {k: v for k, v in base["array"].items() if k not in ("rows", "row_pitch")}
    base["output"] = {**base.get("output", {}), **RUN_OUTPUT}
    points, faults = [], []
    ys = row_positions(scene)
    for j, y in enumerate(ys):
        raw = {**base, "seed": row_seed(scene.seed, j)}
        if surface_table is not None:
            raw["surface"] = {**surface_table, "file": str((directory / "lines" / f"row-{j:06d}.npy").resolve())}
        try:
            row = scene_from_dict(raw, source=f"{source} (row {j}, y = {y:g} m)")
        except SceneError as exc:
            faults.extend(exc.lines)
            continue
        points.append(Point(j, {"row": j, "y": float(y)}, row.seed, row, scene_key(row)))
    if faults:
        raise SceneError(faults)
    return Sweep(source, ["row", "y"], points, trace=True)


def check_pad(scene: Scene, source: str = "<pad>") -> None:
    """SceneError for a pad that cannot be run: the rows must share one reference height, and on a 2-D
    surface every row must lie on the topography (on a periodic map, within one width: no row repeated)."""
    rows = scene.array.rows or 1
    faults = []
    extent = float(row_positions(scene)[-1])
    if rows > 1 and getattr(scene.path, "indentation_reference", "nominal") != "nominal":
        faults.append(f"{source}: path.indentation_reference: a pad's rows share one backing and one path: "
                      f"use 'nominal' (got {scene.path.indentation_reference!r})")  # fmt: skip
    surface = scene.surface
    if surface.kind == "self_affine" and surface.dimensions == 2:
        width = surface.width or surface.length
        if surface.line_y + extent >= width:
            faults.append(f"{source}: array.rows: the rows span {extent:g} m from line_y = {surface.line_y:g} m, "
                          f"beyond the map's periodic width {width:g} m (rows would repeat) (got {rows})")  # fmt: skip
    if surface.kind == "measured" and is_two_dimensional(scene):
        from fibrillar.scene.profiles import ProfileError, prepare_line

        last = type(surface).model_construct(**{**surface.__dict__, "line_y": surface.line_y + extent})
        try:
            prepare_line(last)
        except ProfileError as exc:
            faults.append(f"{source}: array.rows: the last row (y = {extent:g} m): {exc} (got {rows})")
    if faults:
        raise SceneError(faults)


def run_pad(
    scene: Scene,
    directory: str | Path,
    executor: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    source: str = "<pad>",
    progress: Callable[[int, int, int], None] | None = None,
) -> dict[str, Any]:
    """Run every row of the pad not yet run into ``directory``, then write the pad's totals. Returns the
    pad's summary (``complete`` False if a row failed: then no totals are written)."""
    check_pad(scene, source)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    table = write_lines(scene, directory / "lines")
    lines_s = time.perf_counter() - started
    sweep = pad_sweep(scene, directory, source, table)
    counts = run_sweep(sweep, directory / "rows", executor=executor, workers=workers, scheduler=scheduler,
                       progress=progress)  # fmt: skip
    summary = {"rows": len(sweep.points), "fibres": len(sweep.points) * scene.array.count, "counts": counts,
               "lines_wall_time_s": lines_s, "wall_time_s": time.perf_counter() - started}  # fmt: skip
    if counts["failed_total"]:
        summary["complete"] = False
        return summary
    summary.update(combine(sweep, directory))
    summary["complete"] = True
    summary["scene"] = json.loads(scene.model_dump_json())
    atomic_write(directory / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def combine(sweep: Sweep, directory: Path) -> dict[str, Any]:
    """The pad's trace (the rows' summed at each sample) and its summary; writes trace.csv, rows.csv, pad.png."""
    runs = directory / "rows" / RUNS
    total: dict[str, np.ndarray] = {}
    first: dict[str, list] = {}
    row_stats = []
    for p in sweep.points:
        cols = _read_trace(runs / p.key / "trace.csv")
        if not total:
            first = {k: cols[k] for k in ("step", "phase", "path_position", "surface_x", "surface_y")}
            total = {k: np.zeros(len(cols["step"])) for k in ADDED}
        for k in ADDED:
            total[k] += np.asarray(cols[k], dtype=float)
        s = json.loads((runs / p.key / "summary.json").read_text())
        row_stats.append(s)
    n = total["normal_force"]
    t = total["shear_force"]
    best = int(np.argmax(-n))
    means = [s["mean_normal_drag"] for s in row_stats]
    shears = [s["mean_shear_drag"] for s in row_stats]
    summary = {
        # sampled: the rows' peaks between samples fall at different path positions, so they do not add
        "max_adhesion": max(0.0, float(-n[best])),
        "shear_at_max_adhesion": float(t[best]),
        "path_position_at_max_adhesion": float(first["path_position"][best]),
        # the sum of the rows' largest tension inside each step: at least the pad's, at most this
        "max_adhesion_bound": max(0.0, float(np.max(total["peak_tension_in_step"]))),
        "max_shear": float(np.max(t)),
        "mean_normal_drag": None if None in means else float(np.sum(means)),
        "mean_shear_drag": None if None in shears else float(np.sum(shears)),
        "row_max_adhesion_sum": float(sum(s["max_adhesion"] for s in row_stats)),
        "rows_hit_bound": int(sum(1 for line in _rows_csv(directory) if line.get("hit_bound") == "true")),
        "row_wall_time_s": float(sum(s["wall_time_s"] for s in row_stats)),
    }
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(TRACE_COLUMNS)
    for i in range(len(n)):
        writer.writerow(
            [first["step"][i], first["phase"][i], first["path_position"][i], first["surface_x"][i],
             first["surface_y"][i], repr(float(n[i])), repr(float(t[i])), repr(float(total["peak_tension_in_step"][i])),
             *(int(total[f"mode{m}"][i]) for m in range(5)), int(total["events_in_step"][i])]
        )  # fmt: skip
    atomic_write(directory / "trace.csv", out.getvalue())
    atomic_write(directory / "rows.csv", (directory / "rows" / RESULTS).read_text())
    _figure(directory, first, total, row_stats, summary)
    return summary


def _rows_csv(directory: Path) -> list[dict]:
    with open(directory / "rows" / RESULTS, newline="") as f:
        return list(csv.DictReader(f))


def _read_trace(path: Path) -> dict[str, list]:
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        cols: dict[str, list] = {h: [] for h in header}
        for row in reader:
            for h, v in zip(header, row, strict=True):
                cols[h].append(v)
    return cols


def _figure(directory: Path, first, total, row_stats, summary) -> None:
    from matplotlib.figure import Figure

    from fibrillar.figures import save

    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    trace_ax, rows_ax = fig.subplots(1, 2, width_ratios=(1.4, 1))
    s = np.asarray(first["path_position"], dtype=float) * 1e6
    trace_ax.plot(s, total["normal_force"] * 1e6, label="normal (> 0 compressive)", color="tab:blue")
    trace_ax.plot(s, total["shear_force"] * 1e6, label="shear (> 0 resists the drag)", color="tab:green")
    trace_ax.set_xlabel("path position (um)")
    trace_ax.set_ylabel("pad force (uN)")
    trace_ax.legend(loc="upper left")
    trace_ax.grid(alpha=0.3)
    ys = np.arange(len(row_stats))
    rows_ax.plot(ys, [r["max_adhesion"] * 1e9 for r in row_stats], ".", color="tab:red", label="max adhesion")
    rows_ax.plot(ys, [-(r["mean_normal_drag"] or 0) * 1e9 for r in row_stats], ".", color="tab:blue",
                 label="mean tension in the drag")  # fmt: skip
    rows_ax.set_xlabel("row")
    rows_ax.set_ylabel("per row (nN)")
    rows_ax.legend(loc="best")
    rows_ax.grid(alpha=0.3)
    fig.suptitle(
        f"pad of {len(row_stats)} rows: max adhesion {summary['max_adhesion'] * 1e6:.4g} uN, "
        f"mean shear in the drag {summary['mean_shear_drag'] * 1e6 if summary['mean_shear_drag'] else 0:.4g} uN"
    )
    save(fig, directory / "pad.png")
