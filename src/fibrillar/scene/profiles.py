"""Measured profiles and maps from files (``[surface] kind = "measured"``; docs/model.md 5.2).

Plain formats in the core: text or CSV with two columns (x, height; comma, semicolon, tab or spaces
between them; ``#`` comments and one header line allowed), and ``.npy`` (an (n, 2) array of x and
height, a 1-D array of heights ``spacing`` apart, or a 2-D map (rows, columns) ``spacing`` apart along
a row and ``row_spacing`` between rows), in ``units``. Every other extension is read by
SurfaceTopography (``pip install "fibrillar[topography]"``), which knows the instruments' formats
(x3p, opd, sur, datx, plux, Gwyddion, ...) and their units.

A file that cannot be used raises :class:`ProfileError` with the file, the line (or row) where it
applies and the reason; scene validation reports it at ``surface.file`` (exit status 2).
"""

from __future__ import annotations

import functools
import math
import os
import re
import warnings
from pathlib import Path
from typing import cast

import numpy as np

from fibrillar.scene.rough import MAX_SAMPLES

UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9}
TEXT = {".csv", ".txt", ".dat", ".tsv", ".xy"}
_SPLIT = re.compile(r"[,;\t ]+")


class ProfileError(ValueError):
    """A profile file that cannot be used: its name, where, and why."""


def read_text(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(x, h) of a two-column text file, as written (no units applied)."""
    raw = _bytes(path)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        at = raw[: exc.start].count(b"\n") + 1
        raise ProfileError(f"{path}: line {at}: not text (byte {exc.start} is not UTF-8)") from None
    xs: list[float] = []
    hs: list[float] = []
    header_allowed = True
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        fields = [f for f in _SPLIT.split(body) if f]
        values: list[float | None] = []
        for f in fields[:2]:
            try:
                values.append(float(f))
            except ValueError:
                values.append(None)
        if None in values and header_allowed and not xs:
            header_allowed = False  # one header line, before the data
            continue
        if len(fields) < 2:
            raise ProfileError(f"{path}: line {number}: one column; need two (x, height) (got {body!r})")
        if None in values:
            bad = fields[values.index(None)]
            raise ProfileError(f"{path}: line {number}: not a number (got {bad!r})")
        x, h = cast("list[float]", values)  # no None: refused above
        if not (math.isfinite(x) and math.isfinite(h)):
            which, value = ("x", x) if not math.isfinite(x) else ("height", h)
            raise ProfileError(f"{path}: line {number}: {which} is {value} (every value must be finite)")
        if xs and not x > xs[-1]:
            raise ProfileError(f"{path}: line {number}: x = {x:g} does not increase (the line before has {xs[-1]:g})")
        xs.append(x)
        hs.append(h)
    if not xs:
        raise ProfileError(f"{path}: no data (the file is empty, or holds only comments and a header)")
    if len(xs) < 4:
        raise ProfileError(f"{path}: only {len(xs)} points; need at least 4")
    return np.array(xs), np.array(hs)


def _bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise ProfileError(f"{path}: cannot read the file: {exc.strerror or exc}") from None


def _cached(reader):
    """``reader(path)`` kept for the last two files read (a pad takes every row of one map), keyed by the
    file's modification time and size as well, so a changed file is read again."""
    keep = functools.lru_cache(maxsize=2)(lambda name, stamp: reader(Path(name)))

    @functools.wraps(reader)
    def read(path: Path):
        try:
            st = os.stat(path)
        except OSError:
            return reader(path)  # its own error
        return keep(str(path), (st.st_mtime_ns, st.st_size))

    return read


@_cached
def read_npy(path: Path):
    """('line', x, h) or ('map', heights, None): a .npy file's array, checked."""
    _bytes(path)  # missing or unreadable: said as for text
    try:
        data = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise ProfileError(f"{path}: not a readable .npy file: {exc}") from None
    if not np.issubdtype(data.dtype, np.number) or np.iscomplexobj(data):
        raise ProfileError(f"{path}: the array holds {data.dtype}, not real numbers")
    data = np.asarray(data, dtype=float)
    if data.size == 0:
        raise ProfileError(f"{path}: no data (an empty array)")
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        raise ProfileError(f"{path}: row {bad[0][0]}: {data[tuple(bad[0])]} (every value must be finite)")
    if data.ndim == 1:
        return "heights", None, data
    if data.ndim == 2 and data.shape[1] == 2:
        x = data[:, 0]
        step = np.diff(x)
        if step.size and not np.all(step > 0):
            k = int(np.argmin(step > 0)) + 1
            raise ProfileError(f"{path}: row {k}: x = {x[k]:g} does not increase (the row before has {x[k - 1]:g})")
        return "line", x, data[:, 1]
    if data.ndim == 2 and data.shape[1] == 1:
        raise ProfileError(f"{path}: one column; need two (x, height), a 1-D array of heights, or a 2-D map")
    if data.ndim == 2:
        return "map", None, data
    raise ProfileError(f"{path}: a {data.ndim}-D array; need (n, 2), 1-D heights or a 2-D map")


@_cached
def read_instrument(path: Path):
    """('map', heights (rows, columns), (dx, dy)) or ('line', x, h) in m, by SurfaceTopography."""
    _bytes(path)
    try:
        with warnings.catch_warnings():  # NuMPI warns on import that mpi4py is missing: it is not needed here
            warnings.simplefilter("ignore", ImportWarning)
            from SurfaceTopography import read_topography
    except ImportError:
        raise ProfileError(
            f"{path}: reading {path.suffix or 'extension-less'} files needs SurfaceTopography: "
            'pip install "fibrillar[topography]" (or give a .csv, .txt or .npy file)'
        ) from None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            topo = read_topography(str(path))
        to_m = _si(topo.unit)
        heights = np.asarray(topo.heights(), dtype=float) * to_m
        size = np.atleast_1d(topo.physical_sizes) * to_m
    except Exception as exc:  # the reader's own complaint, whatever its type
        raise ProfileError(f"{path}: SurfaceTopography cannot read it: {type(exc).__name__}: {exc}") from None
    if not np.all(np.isfinite(heights)):
        raise ProfileError(f"{path}: the topography has undefined (NaN) points; fill or crop them first")
    if heights.ndim == 1:
        n = heights.size
        return "line", np.arange(n) * (size[0] / n), heights
    # SurfaceTopography's heights are (nx, ny): a row of ours is a line along x
    nx, ny = heights.shape
    return "map", heights.T, (size[0] / nx, size[1] / ny)


def _si(unit) -> float:
    factors = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "nm": 1e-9, "pm": 1e-12, "km": 1e3, "A": 1e-10, "Å": 1e-10}
    if unit not in factors:
        raise ValueError(f"unknown unit {unit!r}")
    return factors[unit]


def is_map(params) -> bool:
    """True if a measured surface's file holds a 2-D map (a pad's rows take its other lines)."""
    path = Path(params.file)
    suffix = path.suffix.lower()
    if suffix in TEXT:
        return False
    if suffix == ".npy":
        return read_npy(path)[0] == "map"
    return read_instrument(path)[0] == "map"


def prepare_line(params) -> tuple[np.ndarray, np.ndarray]:
    """The profile a measured surface uses: read, in m, the line y = line_y of a map, resampled to even
    spacing, detrended, scaled, and centred on x = 0 (docs/model.md 5.2)."""
    path = Path(params.file)
    suffix = path.suffix.lower()
    unit = UNITS[params.units]
    if suffix in TEXT:
        x, h = read_text(path)
        x, h = x * unit, h * unit
    elif suffix == ".npy":
        what, x, h = read_npy(path)
        if what in ("heights", "map") and params.spacing is None:
            raise ProfileError(
                f"{path}: {'a 1-D array of heights' if what == 'heights' else 'a 2-D map'} needs spacing (m)"
            )
        if what == "heights":
            x = np.arange(h.size) * params.spacing
            h = h * unit
        elif what == "line":
            x, h = x * unit, h * unit
        else:
            if params.row_spacing is None:
                raise ProfileError(f"{path}: a 2-D map needs row_spacing (m)")
            h = _map_line(path, h * unit, params.row_spacing, params.line_y)
            x = np.arange(h.size) * params.spacing
    else:
        what, x, h = read_instrument(path)
        if what == "map":
            dx, dy = h
            h = _map_line(path, x, dy, params.line_y)
            x = np.arange(h.size) * dx
    return finish_line(path, x, h, params.spacing, params.detrend, params.scale)


def _map_line(path: Path, heights: np.ndarray, row_spacing: float, y: float) -> np.ndarray:
    """The line y of a map (rows row_spacing apart), linear between its rows."""
    rows = heights.shape[0]
    t = y / row_spacing
    if t > rows - 1 + 1e-9:
        raise ProfileError(f"{path}: line_y = {y:g} m lies beyond the map's last row ({(rows - 1) * row_spacing:g} m)")
    k = min(int(math.floor(t)), rows - 2) if rows > 1 else 0
    if rows == 1:
        return heights[0]
    w = t - k
    return (1 - w) * heights[k] + w * heights[k + 1]


def finish_line(path, x, h, spacing, detrend, scale) -> tuple[np.ndarray, np.ndarray]:
    """Resample (x, h) to even spacing (linear; the file's mean spacing by default), detrend, scale, centre."""
    if x.size < 4:
        raise ProfileError(f"{path}: only {x.size} points; need at least 4")
    span = float(x[-1] - x[0])
    step = spacing if spacing is not None else span / (x.size - 1)
    count = int(math.floor(span / step * (1 + 1e-12))) + 1
    if count > MAX_SAMPLES:
        raise ProfileError(f"{path}: {count:.3g} samples at spacing {step:g} m; at most {MAX_SAMPLES:.0e}")
    if count < 4:
        raise ProfileError(f"{path}: spacing {step:g} m leaves {count} samples over its {span:g} m; need at least 4")
    even = x[0] + step * np.arange(count)
    uniform = np.allclose(np.diff(x), step, rtol=1e-9, atol=0) and x.size == count
    hh = h.copy() if uniform else np.interp(even, x, h)
    u = (even - even.mean()) / max(span / 2, 1e-300)
    if detrend != "none":
        degree = 1 if detrend == "tilt" else 2
        hh = hh - np.polyval(np.polyfit(u, hh, degree), u)
    hh = hh * scale
    return even - (even[0] + even[-1]) / 2, hh
