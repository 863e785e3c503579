"""A sweep: a base scene, the keys it varies, and the seeds; every point of it as a validated scene.

A sweep file (TOML)::

    scene = "base.toml"              # relative to this file; or an inline [scene] table
    seeds = [1, 2, 3]
    [grid]                           # the Cartesian product, first key outermost
    "array.angle_deg" = [35, 50, 65] # a dotted scene key (quoted, or as nested tables)
    tip = [{law = "jkr"}, {law = "kendall"}]   # a whole table replaces the scene's
    [zip]                            # keys that vary together: one axis of the product
    "surface.amplitude" = [1e-6, 2e-6]
    "surface.wavelength" = [5e-6, 10e-6]
    label = ["fine", "coarse"]       # optional: a column of results.csv only, no scene key

Points are ordered grid-major: the grid keys in file order, then the zipped keys as one axis, then
the seeds, innermost. Every point is validated before anything runs, and a bad one is reported with
its values. A point's identity is a hash of its resolved scene (``dump_scene``), so a point's results
are found again whatever order the grid is written in.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fibrillar.scene.files import SceneError, dump_scene, load_scene_data, scene_from_dict
from fibrillar.scene.models import Scene
from fibrillar.studies.files import read_toml

#: a grid or zip key that names the points in the table and changes no scene key
LABEL = "label"
#: what a sweep's runs keep: counts of events, never the events themselves (a sweep keeps summaries)
RUN_OUTPUT = {"events": "none"}


@dataclass(frozen=True)
class Point:
    """One run of a sweep."""

    index: int  #: position in grid order
    values: dict[str, Any]  #: dotted key -> value, grid and zip keys
    seed: int
    scene: Scene = field(repr=False)
    key: str  #: hash of the resolved scene: the run's folder name

    @property
    def label(self) -> str:
        parts = [f"{k} = {format_value(v)}" for k, v in self.values.items()]
        return ", ".join([*parts, f"seed = {self.seed}"])


@dataclass(frozen=True)
class Sweep:
    source: str  #: the sweep file, for messages
    axes: list[str]  #: the varied dotted keys, in column order
    points: list[Point]
    trace: bool  #: keep each run's trace.csv too


def format_value(value: Any) -> str:
    """A grid value as a table cell: numbers and strings as they are, tables as sorted JSON."""
    if isinstance(value, dict | list):
        return json.dumps(value, sort_keys=True)
    return repr(value) if isinstance(value, float) else str(value)


def _leaves(table: dict, prefix: tuple[str, ...] = ()) -> dict[str, list]:
    """Dotted key -> list of values. A list is a leaf; a table is descended into (TOML's dotted keys
    and quoted keys with dots mean the same); a quoted key is split at its dots."""
    out: dict[str, list] = {}
    for name, value in table.items():
        path = (*prefix, *name.split("."))
        if isinstance(value, list):
            out[".".join(path)] = value
        elif isinstance(value, dict):
            out.update(_leaves(value, path))
        else:
            raise SweepError([f"grid key {'.'.join(path)!r} must be a list of values, got {value!r}"])
    return out


def apply(scene: dict, key: str, value: Any) -> dict:
    """``scene`` with ``key`` (dotted) set to ``value``; a table value replaces the table it names."""
    out = copy.deepcopy(scene)
    *tables, last = key.split(".")
    node = out
    for name in tables:
        child = node.get(name)
        if not isinstance(child, dict):
            child = node[name] = {}
        node = child
    node[last] = copy.deepcopy(value)
    return out


class SweepError(Exception):
    """A sweep file that cannot run: one line per fault (exit status 2)."""

    def __init__(self, lines: list[str]):
        super().__init__("\n".join(lines))
        self.lines = lines


def scene_key(scene: Scene) -> str:
    """The name of a run's folder (``runs/<key>``): a hash of its resolved scene, so that a rerun finds it."""
    return hashlib.sha256(dump_scene(scene).encode()).hexdigest()[:16]


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file: every point's scene, before anything runs."""
    path = Path(path)
    data = read_toml(path, SweepError)
    return sweep_from_dict(data, path)


def sweep_from_dict(data: dict, path: Path) -> Sweep:
    source = str(path)
    unknown = sorted(set(data) - {"scene", "grid", "zip", "seeds", "trace"})
    if unknown:
        raise SweepError([f"{source}: {k}: unknown key (a sweep has scene, grid, zip, seeds, trace)" for k in unknown])
    base = data.get("scene")
    if isinstance(base, str):
        scene_path = (path.parent / base) if not Path(base).is_absolute() else Path(base)
        try:
            base = load_scene_data(scene_path)
        except SceneError as exc:
            raise SweepError(exc.lines) from None
        where, base_dir = str(scene_path), scene_path.parent
    elif isinstance(base, dict):
        where, base_dir = f"{source} [scene]", path.parent
    elif base is None:
        raise SweepError([f"{source}: scene: missing (a scene file, or an inline [scene] table)"])
    else:
        raise SweepError([f"{source}: scene: must be a file name or a table, got {base!r}"])
    grid = _leaves(data.get("grid", {}))
    zipped = _leaves(data.get("zip", {}))
    for key, listed in [*grid.items(), *zipped.items()]:
        if not listed:
            raise SweepError([f"{source}: {key}: an empty list of values"])
    if len({len(v) for v in zipped.values()}) > 1:
        lengths = ", ".join(f"{k} has {len(v)}" for k, v in zipped.items())
        raise SweepError([f"{source}: zip: every key must have as many values ({lengths})"])
    both = sorted(set(grid) & set(zipped))
    if both:
        raise SweepError([f"{source}: {k}: in both [grid] and [zip]" for k in both])
    if "seed" in grid or "seed" in zipped:
        raise SweepError([f"{source}: seed: give the seeds as seeds = [...]"])
    seeds = data.get("seeds", [base.get("seed", 1)])
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)):
        raise SweepError([f"{source}: seeds: must be a non-empty list of integers, got {seeds!r}"])
    trace = data.get("trace", False)
    if not isinstance(trace, bool):
        raise SweepError([f"{source}: trace: must be true or false, got {trace!r}"])

    axes = [*grid, *zipped]
    n_zip = len(next(iter(zipped.values()))) if zipped else 1
    combos = itertools.product(*grid.values(), range(n_zip), seeds)
    points, faults = [], []
    for index, combo in enumerate(combos):
        *grid_values, z, seed = combo
        values = dict(zip(grid, grid_values, strict=True))
        values.update({k: v[z] for k, v in zipped.items()})
        raw = base
        for key, value in values.items():
            if key != LABEL:
                raw = apply(raw, key, value)
        raw = apply(raw, "seed", seed)
        raw = apply(raw, "output", {**raw.get("output", {}), **RUN_OUTPUT})
        label = ", ".join([*(f"{k} = {format_value(v)}" for k, v in values.items()), f"seed = {seed}"])
        try:
            scene = scene_from_dict(raw, source=f"{where} at ({label})", base_dir=base_dir)
        except SceneError as exc:
            faults.extend(exc.lines)
            continue
        points.append(Point(index, values, seed, scene, scene_key(scene)))
    if faults:
        raise SweepError(faults)
    return Sweep(source, axes, points, trace)
