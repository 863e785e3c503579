"""The event log on disk: ``events.npz`` (the default) or ``events.jsonl``, and reading either back.

``events.npz`` is a zip of one ``.npy`` array per column (what ``np.load`` reads, no pickle),
deflated at zlib level 1, plus ``cause_names`` and ``mode_names``, the names of the codes::

    log = np.load("results/events.npz")
    log["cause_names"][log["cause"]]          # each event's cause, by name

Column types (``FILE_TYPES``) are narrowed only where the precision the engine guarantees survives:
positions stay float64, forces are float32; docs/model.md 9.10 gives the reasons and the sizes.
"""

from __future__ import annotations

import json
import math
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.lib import format as npy
from numpy.typing import NDArray

from fibrillar.engine.events import CAUSE_NAMES, EVENT_DTYPE, MODE_NAMES, EventArray

#: events.npz's column types (``None``: int32, or int64 if a value needs it)
FILE_TYPES: dict[str, np.dtype | None] = {
    "step": None,
    "order": None,
    "fibre": np.dtype(np.int32),
    "path_position": np.dtype(np.float64),
    "before": np.dtype(np.int8),
    "after": np.dtype(np.int8),
    "cause": np.dtype(np.int8),
    "tip_x": np.dtype(np.float64),
    "tip_y": np.dtype(np.float64),
    "force_x": np.dtype(np.float32),
    "force_y": np.dtype(np.float32),
}
#: rows written between two progress reports
_ROWS = 100_000

Progress = Callable[[float], None] | None


def _counter_type(column: NDArray) -> np.dtype:
    small = np.iinfo(np.int32)
    fits = column.size == 0 or (small.min <= column.min() and column.max() <= small.max)
    return np.dtype(np.int32 if fits else np.int64)


def file_columns(rows: NDArray) -> dict[str, NDArray]:
    """The arrays of events.npz: each event column in its file type, then the names of the codes."""
    out = {}
    for name, dtype in FILE_TYPES.items():
        column = rows[name]
        out[name] = np.ascontiguousarray(column, dtype=dtype or _counter_type(column))
    out["cause_names"] = np.array(CAUSE_NAMES)
    out["mode_names"] = np.array(MODE_NAMES)
    return out


def write_npz(path: Path, rows: NDArray, progress: Progress = None) -> Path:
    """Write ``rows`` as ``events.npz`` (see the module docstring), reporting the fraction written."""
    columns = file_columns(rows)
    total = max(1, sum(c.nbytes for c in columns.values()))
    done = 0
    with zipfile.ZipFile(path, "x", compression=zipfile.ZIP_DEFLATED, compresslevel=1, allowZip64=True) as zf:
        for name, column in columns.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                npy.write_array_header_1_0(fh, npy.header_data_from_array_1_0(column))
                step = _ROWS * column.itemsize
                data = column.reshape(-1).view(np.uint8)  # its bytes, in order (contiguous)
                for start in range(0, column.nbytes, step):
                    fh.write(data[start : start + step])  # type: ignore[call-overload]  # a buffer (stubs: 3.12+)
                    done += min(step, column.nbytes - start)
                    if progress is not None:
                        progress(done / total)
    if progress is not None:
        progress(1.0)
    return path


def write_jsonl(path: Path, rows: NDArray, progress: Progress = None) -> Path:
    """Write ``rows`` as JSON lines, one object per event, the cause by name; a tip position
    that is not finite is null."""
    template = (
        '{"step": %d, "order": %d, "fibre": %d, "path_position": %r, "before": %d, "after": %d, '
        '"cause": %s, "tip_x": %s, "tip_y": %s, "force_x": %r, "force_y": %r}\n'
    )
    names = [json.dumps(c) for c in CAUSE_NAMES]
    with open(path, "x", encoding="utf-8", newline="") as fh:
        for start in range(0, rows.size, _ROWS // 5):
            lines = []
            for step, order, fibre, s, before, after, cause, tx, ty, fx, fy in rows[
                start : start + _ROWS // 5
            ].tolist():
                tip_x = repr(tx) if math.isfinite(tx) else "null"
                tip_y = repr(ty) if math.isfinite(ty) else "null"
                lines.append(template % (step, order, fibre, s, before, after, names[cause], tip_x, tip_y, fx, fy))
            fh.write("".join(lines))
            if progress is not None:
                progress(min(1.0, (start + _ROWS // 5) / rows.size))
    if progress is not None:
        progress(1.0)
    return path


WRITERS = {"npz": write_npz, "jsonl": write_jsonl}


def read_events(path: str | Path) -> EventArray:
    """The events of an ``events.npz`` or ``events.jsonl`` file, in memory (:data:`EVENT_DTYPE`;
    the file's float32 forces widened, exactly)."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as log:
            rows = np.empty(len(log["fibre"]), dtype=EVENT_DTYPE)
            for name in EVENT_DTYPE.names or ():
                rows[name] = log[name]
            if tuple(log["cause_names"]) != CAUSE_NAMES:  # a log from a version with other causes
                codes = {n: i for i, n in enumerate(CAUSE_NAMES)}
                rows["cause"] = np.array([codes[str(n)] for n in log["cause_names"]], dtype=np.int8)[log["cause"]]
        return EventArray(rows)
    with open(path, encoding="utf-8") as fh:
        records = [json.loads(line) for line in fh if line.strip()]
    rows = np.empty(len(records), dtype=EVENT_DTYPE)
    codes = {n: i for i, n in enumerate(CAUSE_NAMES)}
    for name in EVENT_DTYPE.names or ():
        values = [r[name] for r in records]
        if name == "cause":
            values = [codes[v] for v in values]
        elif name in ("tip_x", "tip_y"):
            values = [math.nan if v is None else v for v in values]
        rows[name] = values
    return EventArray(rows)
