"""Fitting a scene to a measured load-drag-pull trace: ``fibrillar fit``.

A bench trace (a CSV of path position, or time at a stated speed, and the normal and shear forces)
is compared with fibrillar's trace of a scene on common path positions, and the varied scene keys
are found by robust least squares (``scipy.optimize.least_squares``, ``loss="soft_l1"``). Each
evaluation is one run of the scene per seed on its engine (the compiled one for every bundled law),
the seeds' traces averaged. ``docs/model.md`` section 11 states the model of the fit: the residual,
the scaled parameters, the finite-difference step and why it is large, the uncertainties, and the
criterion of a poor fit.

What a fit writes into its folder (created if needed; a rerun resumes, see :class:`Evaluations`):

- ``fit.json``: the best values, their standard errors and correlations (from the Jacobian at the
  optimum), the residual and its verdict, the number of runs;
- ``fit.csv``: every evaluation as it is made (the values tried, its cost, the runs so far);
- ``fit.png``: the measured and the fitted traces overlaid, in force space and in time space;
- ``fitted.toml``: the scene with the best values, which ``fibrillar run`` takes;
- ``evaluations/``: each evaluation's resampled traces, so that a fit killed at any moment
  resumes where it stopped (least squares is deterministic: a rerun replays it from the store).
"""

from __future__ import annotations

import csv
import difflib
import hashlib
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np
from pydantic import BaseModel

from fibrillar.scene.files import SceneError, dump_scene, load_scene_data, scene_from_dict
from fibrillar.studies.files import atomic_write
from fibrillar.studies.sweep import RUN_OUTPUT, SweepError, apply

#: units a trace may be written in, to SI
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9}
FORCE_UNITS = {"N": 1.0, "mN": 1e-3, "uN": 1e-6, "nN": 1e-9}
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
#: default finite-difference step (model.md 11.3): 5 % of a positive parameter, or 5 % of the range
FD_STEP = 0.05
#: the second stage's step, as a fraction of the first's (model.md 11.3)
FINE = 0.01
#: a fit whose residual's rms exceeds this many noise standard deviations is reported poor (model.md 11.4)
POOR_RMS = 1.5
#: default number of common path positions the traces are compared at
POINTS = 400


class FitError(SweepError):
    """A fit that cannot run (a bad trace file, a bad --vary): one line per fault, exit status 2."""


@dataclass(frozen=True)
class Measured:
    """A measured trace in fibrillar's units and signs: path position (m), normal force (N, > 0
    compressive) and shear force (N, > 0 resisting the drag), positions increasing."""

    source: str
    path_position: np.ndarray
    normal_force: np.ndarray
    shear_force: np.ndarray


def read_trace(
    path: str | Path,
    position: str | None = "path_position",
    normal: str = "normal_force",
    shear: str = "shear_force",
    time: str | None = None,
    speed: float | None = None,
    length_unit: str = "m",
    force_unit: str = "N",
    time_unit: str = "s",
    flip_normal: bool = False,
    flip_shear: bool = False,
) -> Measured:
    """Read a trace CSV (a header row, then one row per sample).

    The path position is the column ``position`` (in ``length_unit``), or ``time`` (in ``time_unit``)
    times ``speed`` (``length_unit`` per ``time_unit``); forces are in ``force_unit``, with
    fibrillar's signs unless flipped. A fault raises :class:`FitError` naming the file and line.
    """
    path = Path(path)
    src = str(path)
    if length_unit not in LENGTH_UNITS:
        raise FitError([f"{src}: unknown length unit {length_unit!r} (one of {', '.join(LENGTH_UNITS)})"])
    if force_unit not in FORCE_UNITS:
        raise FitError([f"{src}: unknown force unit {force_unit!r} (one of {', '.join(FORCE_UNITS)})"])
    if time_unit not in TIME_UNITS:
        raise FitError([f"{src}: unknown time unit {time_unit!r} (one of {', '.join(TIME_UNITS)})"])
    if time is not None:
        if speed is None or not (math.isfinite(speed) and speed > 0):
            raise FitError([f"{src}: a time column ({time!r}) needs a speed above 0 (--speed), got {speed!r}"])
        along = time
    elif position is not None:
        along = position
    else:
        raise FitError([f"{src}: name the path position's column (position), or a time column (time) and a speed"])
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise FitError([f"{src}: cannot read: {getattr(exc, 'strerror', None) or exc}"]) from None
    rows = list(csv.reader(io.StringIO(text)))
    # skip blank lines and '#' comments, keeping line numbers
    numbered = [
        (n, r) for n, r in enumerate(rows, start=1) if r and any(c.strip() for c in r) and not r[0].startswith("#")
    ]
    if not numbered:
        raise FitError([f"{src}: empty: a header row and samples are needed"])
    head_line, header = numbered[0]
    header = [h.strip() for h in header]
    index: dict[str, int] = {}
    for role, name in (("position" if time is None else "time", along), ("normal", normal), ("shear", shear)):
        if name not in header:
            near = difflib.get_close_matches(name, header, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise FitError([f"{src}:{head_line}: no {role} column {name!r} (columns: {', '.join(header)}){hint}"])
        index[role] = header.index(name)
    values: dict[str, list[float]] = {role: [] for role in index}
    for line, row in numbered[1:]:
        if len(row) != len(header):
            raise FitError([f"{src}:{line}: {len(row)} cells, the header has {len(header)}"])
        for role, j in index.items():
            cell = row[j].strip()
            try:
                v = float(cell)
            except ValueError:
                raise FitError([f"{src}:{line}: {header[j]}: not a number (got {cell!r})"]) from None
            if not math.isfinite(v):
                raise FitError([f"{src}:{line}: {header[j]}: not finite (got {cell!r})"])
            values[role].append(v)
    n = len(values["normal"])
    if n < 10:
        raise FitError([f"{src}: {n} samples; a fit needs at least 10"])
    first = "time" if time is not None else "position"
    s = np.array(values[first])
    if time is not None:
        s = s * TIME_UNITS[time_unit] * speed
    s = s * LENGTH_UNITS[length_unit]
    steps = np.diff(s)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise FitError(
            [f"{src}:{numbered[1 + k][0]}: {along}: must increase from row to row (got {values[first][k]!r} after "
             f"{values[first][k - 1]!r})"]
        )  # fmt: skip
    scale = FORCE_UNITS[force_unit]
    return Measured(
        src,
        s,
        np.array(values["normal"]) * scale * (-1.0 if flip_normal else 1.0),
        np.array(values["shear"]) * scale * (-1.0 if flip_shear else 1.0),
    )


def noise_level(force: np.ndarray) -> float:
    """The noise standard deviation of a sampled force, from its successive differences: the median
    absolute deviation of the differences, 1.4826 MAD / sqrt 2 (robust to the trace's jumps)."""
    d = np.diff(force)
    mad = float(np.median(np.abs(d - np.median(d))))
    return 1.4826 * mad / math.sqrt(2.0)


@dataclass(frozen=True)
class Parameter:
    """A varied scene key, its bounds, its start, and its scaled coordinate u (model.md 11.2):
    u = ln x for a key whose lower bound is above 0, u = (x - lo) / (hi - lo) otherwise."""

    key: str
    lo: float
    hi: float
    start: float

    @property
    def log(self) -> bool:
        return self.lo > 0

    def to_u(self, x: float) -> float:
        return math.log(x) if self.log else (x - self.lo) / (self.hi - self.lo)

    def from_u(self, u: float) -> float:
        x = math.exp(u) if self.log else self.lo + u * (self.hi - self.lo)
        return min(max(x, self.lo), self.hi)

    def dx_du(self, x: float) -> float:
        return x if self.log else self.hi - self.lo

    @property
    def u_bounds(self) -> tuple[float, float]:
        return self.to_u(self.lo), self.to_u(self.hi)


def parse_vary(text: str) -> tuple[str, float | None, float | None]:
    """``KEY`` or ``KEY=LO:HI`` -> (key, lo, hi); None for a bound not given."""
    key, _, rng = text.partition("=")
    key = key.strip()
    if not key:
        raise FitError([f"--vary {text!r}: no key"])
    if not rng:
        return key, None, None
    lo, sep, hi = rng.partition(":")
    try:
        if not sep:
            raise ValueError
        bounds = float(lo), float(hi)
    except ValueError:
        raise FitError([f"--vary {text!r}: the range must be LO:HI, two numbers"]) from None
    if not all(math.isfinite(b) for b in bounds) or not bounds[0] < bounds[1]:
        raise FitError([f"--vary {text!r}: the range must be finite with LO < HI"])
    return key, *bounds


def field_range(scene, key: str) -> tuple[float, float, float | None]:
    """(lo, hi, value) of a float key of a validated scene: its Field's own bounds (an open bound
    moved to the next float inside), and its resolved value. Raises FitError for a key that is not a
    number of the scene."""
    *tables, last = key.split(".")
    node: Any = scene
    for name in tables:
        child = getattr(node, name, None)
        if not isinstance(child, BaseModel):
            raise FitError([f"--vary {key}: {name!r} is not a table of the scene"])
        node = child
    fields = type(node).model_fields
    if last not in fields:
        near = difflib.get_close_matches(last, list(fields), n=1)
        hint = f"; did you mean {'.'.join([*tables, near[0]])!r}?" if near else ""
        raise FitError([f"--vary {key}: unknown key{hint}"])
    info = fields[last]
    value = getattr(node, last)
    if isinstance(value, bool) or not (isinstance(value, float) or value is None):
        what = "an integer" if isinstance(value, int) and not isinstance(value, bool) else repr(type(value).__name__)
        raise FitError([f"--vary {key}: {what} key cannot be fitted by least squares (only real numbers)"])
    if value is None and float not in getattr(info.annotation, "__args__", ()):
        raise FitError([f"--vary {key}: not a number of the scene"])
    lo, hi = -math.inf, math.inf
    for m in info.metadata:
        if hasattr(m, "ge"):
            lo = max(lo, float(m.ge))
        if hasattr(m, "gt"):
            lo = max(lo, math.nextafter(float(m.gt), math.inf))
        if hasattr(m, "le"):
            hi = min(hi, float(m.le))
        if hasattr(m, "lt"):
            hi = min(hi, math.nextafter(float(m.lt), -math.inf))
    return lo, hi, value


def parameters(scene, vary: list[str | tuple]) -> list[Parameter]:
    """The varied keys checked against the scene: each a real number, its range inside the Field's."""
    out: list[Parameter] = []
    faults: list[str] = []
    for item in vary:
        try:
            key, lo, hi = parse_vary(item) if isinstance(item, str) else (item[0], *(list(item[1:]) + [None, None])[:2])
            flo, fhi, value = field_range(scene, key)
        except FitError as exc:
            faults.extend(exc.lines)
            continue
        if lo is None:
            lo, hi = flo, fhi
            if not (math.isfinite(lo) and math.isfinite(hi)):
                faults.append(f"--vary {key}: its range is open ({flo:g} to {fhi:g}); give one as {key}=LO:HI")
                continue
        elif lo < flo or hi > fhi:
            faults.append(f"--vary {key}={lo:g}:{hi:g}: outside the key's own range {flo:g} to {fhi:g}")
            continue
        if any(p.key == key for p in out):
            faults.append(f"--vary {key}: given twice")
            continue
        start = value if value is not None else math.sqrt(lo * hi) if lo > 0 else (lo + hi) / 2
        start = min(max(start, lo), hi)
        if start in (lo, hi):  # least squares starts strictly inside its bounds
            start = math.sqrt(lo * hi) if lo > 0 and hi / lo > 10 else lo + (hi - lo) * (0.01 if start == lo else 0.99)
        out.append(Parameter(key, lo, hi, start))
    if faults:
        raise FitError(faults)
    if not out:
        raise FitError(["nothing to fit: give at least one --vary KEY"])
    return out


def _digest(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:16]


@dataclass
class Evaluations:
    """Every evaluation of a fit: the simulated traces resampled, kept in ``directory/evaluations/``
    under a hash of the resolved scenes, and ``fit.csv``, rewritten whole after each."""

    directory: Path
    keys: list[str]
    rows: list[dict] = field(default_factory=list)
    runs: int = 0  #: simulations run (a stored evaluation costs none)
    stored: int = 0  #: evaluations read back from a previous run of the fit

    def __post_init__(self):
        (self.directory / "evaluations").mkdir(parents=True, exist_ok=True)

    def path(self, digest: str) -> Path:
        return self.directory / "evaluations" / f"{digest}.json"

    def get(self, digest: str) -> dict | None:
        try:
            return json.loads(self.path(digest).read_text())
        except (OSError, ValueError):
            return None

    def put(self, digest: str, record: dict) -> None:
        atomic_write(self.path(digest), json.dumps(record) + "\n")

    def log(self, values: dict[str, float], purpose: str, cost: float, rms: float, runs: int) -> None:
        self.rows.append({"evaluation": len(self.rows), "purpose": purpose, **values, "cost": cost, "rms": rms,
                          "runs": runs})  # fmt: skip
        out = io.StringIO()
        writer = csv.DictWriter(out, ["evaluation", "purpose", *self.keys, "cost", "rms", "runs"], lineterminator="\n")
        writer.writeheader()
        for row in self.rows:
            writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
        atomic_write(self.directory / "fit.csv", out.getvalue())


class Problem:
    """The least-squares problem: the residual of a point u of the scaled parameters."""

    def __init__(self, base: dict, source: str, params: list[Parameter], measured: Measured, seeds: list[int],
                 noise: tuple[float, float], points: int, store: Evaluations, progress=None):  # fmt: skip
        self.base, self.source, self.params, self.seeds = base, source, params, seeds
        self.measured, self.noise, self.store, self.progress = measured, noise, store, progress
        # the common positions are measured samples themselves, evenly spread (not interpolated
        # between, which would average the noise away and understate it)
        inside = np.flatnonzero(measured.path_position >= 0)
        pick = inside[np.unique(np.round(np.linspace(0, len(inside) - 1, min(points, len(inside)))).astype(int))]
        self.grid = measured.path_position[pick]
        self.normal = measured.normal_force[pick]
        self.shear = measured.shear_force[pick]
        self.memo: dict[tuple, np.ndarray] = {}
        self.seen: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def values(self, u) -> dict[str, float]:
        return {p.key: p.from_u(float(x)) for p, x in zip(self.params, u, strict=True)}

    def scene(self, values: dict[str, float], seed: int, run: bool = True):
        """The scene at ``values``; for a run of the fit (``run``) it keeps no events, only counts."""
        raw = apply(self.base, "seed", seed)
        for key, v in values.items():
            raw = apply(raw, key, v)
        if run:
            raw = apply(raw, "output", {**raw.get("output", {}), **RUN_OUTPUT})
        label = ", ".join(f"{k} = {v!r}" for k, v in values.items())
        try:
            return scene_from_dict(raw, source=f"{self.source} at ({label}, seed = {seed})")
        except SceneError as exc:
            raise FitError(exc.lines) from None

    def traces(self, values: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """The seed-averaged simulated normal and shear forces on the common positions."""
        from fibrillar.engine.select import simulate

        scenes = [self.scene(values, seed) for seed in self.seeds]
        digest = _digest([dump_scene(s) for s in scenes] + [self.grid.tolist()])
        if digest in self.seen:  # evaluated in this process already
            return self.seen[digest]
        record = self.store.get(digest)
        if record is None:
            normal, shear, engines = np.zeros_like(self.grid), np.zeros_like(self.grid), set()
            for scene in scenes:
                result = simulate(scene)
                t = result.trace
                # beyond the simulated path's end the array hangs free: no force
                normal += np.interp(self.grid, t.path_position, t.normal_force, right=0.0)
                shear += np.interp(self.grid, t.path_position, t.shear_force, right=0.0)
                engines.add(result.summary["engine"])
                self.store.runs += 1
                if self.progress:
                    self.progress(self.store.runs)
            record = {"normal": (normal / len(scenes)).tolist(), "shear": (shear / len(scenes)).tolist(),
                      "engines": sorted(engines)}  # fmt: skip
            self.store.put(digest, record)
        else:
            self.store.stored += 1
        self.seen[digest] = np.array(record["normal"]), np.array(record["shear"])
        return self.seen[digest]

    def residual(self, u, purpose: str = "step") -> np.ndarray:
        """(simulated - measured) / noise, normal then shear, on the common positions."""
        k = tuple(float(x) for x in u)
        if k not in self.memo:
            values = self.values(u)
            normal, shear = self.traces(values)
            r = np.concatenate([(normal - self.normal) / self.noise[0], (shear - self.shear) / self.noise[1]])
            self.memo[k] = r
            self.store.log(values, purpose, 0.5 * float(r @ r), float(np.sqrt(np.mean(r * r))), self.store.runs)
        return self.memo[k]

    def jacobian(self, u, step: float) -> np.ndarray:
        """Forward differences with a fixed step in u, taken inwards at an upper bound (model.md 11.3)."""
        f0 = self.residual(u)
        jac = np.empty((len(f0), len(u)))
        for j, p in enumerate(self.params):
            lo, hi = p.u_bounds
            h = step if u[j] + step <= hi else -step
            if not lo <= u[j] + h <= hi:
                h = (hi - lo) / 2 * (1 if u[j] < (lo + hi) / 2 else -1)
            v = np.array(u, dtype=float)
            v[j] += h
            jac[:, j] = (self.residual(v, purpose=f"d/d {p.key}") - f0) / h
        return jac


def fit_trace(
    scene: str | Path | dict,
    measured: Measured,
    vary: list[str | tuple],
    directory: str | Path,
    seeds: list[int] | None = None,
    noise: tuple[float, float] | float | None = None,
    fd_step: float = FD_STEP,
    max_runs: int = 200,
    points: int = POINTS,
    plot: bool = True,
    progress: Callable[[int], None] | None = None,
) -> dict:
    """Fit the varied keys of ``scene`` (a file, or a scene's tables) to ``measured``; write the
    fit's folder (see the module docstring) and return what ``fit.json`` holds.

    ``vary``: ``"KEY"`` or ``"KEY=LO:HI"`` (or ``(key, lo, hi)``); ``seeds``: runs averaged per
    evaluation (default the scene's seed); ``noise``: the measurement noise, N, of the normal and the
    shear force (one number for both; default estimated from the trace, :func:`noise_level`);
    ``fd_step``: the finite-difference step in the scaled coordinates (model.md 11.3); ``max_runs``:
    the simulations allowed (a fit that needs more stops there and says so).
    """
    try:
        from scipy.optimize import least_squares
    except ImportError:
        raise FitError(["fibrillar fit needs scipy: pip install 'fibrillar[fit]'"]) from None

    if isinstance(scene, dict):
        base, source = scene, "<scene>"
    else:
        base, source = load_scene_data(scene), str(scene)
    try:
        resolved = scene_from_dict(base, source=source)
    except SceneError as exc:
        raise FitError(exc.lines) from None
    params = parameters(resolved, vary)
    seeds = list(seeds) if seeds else [resolved.seed]
    if not (math.isfinite(fd_step) and 0 < fd_step <= 0.5):
        raise FitError([f"fd_step must be above 0 and at most 0.5, got {fd_step!r}"])
    if not (isinstance(points, int) and points >= 10):
        raise FitError([f"points must be an integer of at least 10, got {points!r}"])
    if noise is None:
        estimated = True
        sigma = (noise_level(measured.normal_force), noise_level(measured.shear_force))
    else:
        estimated = False
        if np.isscalar(noise):  # one for both
            sigma = (float(cast(float, noise)), float(cast(float, noise)))
        else:
            pair = cast("tuple[float, float]", noise)
            sigma = (float(pair[0]), float(pair[1]))
    # a noise-free trace (one fibrillar wrote): weigh by a millionth of its largest force instead
    floor = 1e-6 * max(float(np.max(np.abs(measured.normal_force))), float(np.max(np.abs(measured.shear_force))), 1e-30)
    sigma = (max(sigma[0], floor), max(sigma[1], floor))
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    for stale in [*directory.glob(".*.tmp"), *directory.glob("evaluations/.*.tmp")]:
        stale.unlink(missing_ok=True)
    store = Evaluations(directory, [p.key for p in params])
    problem = Problem(base, source, params, measured, seeds, sigma, points, store, progress)
    u0 = np.array([p.to_u(p.start) for p in params])
    lower, upper = (np.array(b) for b in zip(*(p.u_bounds for p in params), strict=True))
    n = len(params)
    # each iteration costs 1 + n evaluations; stop before the budget of runs is spent
    max_nfev = max(1, max_runs // (len(seeds) * (1 + n)))
    # two stages (model.md 11.3): a coarse step across the staircase of events to the optimum's basin,
    # then a fine one inside it, where the cost is smooth between the events that bound the basin
    result: Any = None  # scipy's OptimizeResult
    for step in (fd_step, fd_step * FINE):
        budget = max_nfev if result is None else max(1, max_nfev - int(result.nfev))
        result = least_squares(
            problem.residual,
            u0 if result is None else result.x,
            jac=lambda u, step=step: problem.jacobian(u, step),
            bounds=(lower, upper),
            loss="soft_l1",
            f_scale=1.0,
            x_scale=1.0,
            xtol=step / 20,
            ftol=1e-8,
            gtol=1e-10,
            max_nfev=budget,
            method="trf",
        )
        if result.status == 0 or store.runs >= max_runs:
            break
    u = result.x
    best = problem.values(u)
    r = problem.residual(u)
    m = len(r)
    rms = float(np.sqrt(np.mean(r * r)))
    jac = problem.jacobian(u, fd_step)  # of the plain residual (least_squares' own is weighted by the loss)
    s2 = float(r @ r) / max(m - n, 1)
    jtj = jac.T @ jac
    with np.errstate(all="ignore"):
        cov_u = np.linalg.pinv(jtj) * s2
    identifiable = bool(np.linalg.matrix_rank(jtj) == n)
    sd_u = np.sqrt(np.clip(np.diag(cov_u), 0, None))
    with np.errstate(all="ignore"):
        corr = cov_u / np.outer(sd_u, sd_u)
    stderr = {p.key: float(sd_u[j] * p.dx_du(best[p.key])) for j, p in enumerate(params)}
    measured_rms = float(np.sqrt(np.mean(np.concatenate([problem.normal, problem.shear]) ** 2)))
    sim_n, sim_s = problem.traces(best)
    misfit = float(np.sqrt(np.mean(np.concatenate([sim_n - problem.normal, sim_s - problem.shear]) ** 2)))
    verdict = "good" if rms <= POOR_RMS else "poor"
    fitted = problem.scene(best, seeds[0], run=False)  # the base scene's own [output]
    report = {
        "scene": source,
        "trace": measured.source,
        "best": best,
        "stderr": stderr,
        "correlation": {
            a.key: {b.key: (float(corr[i, j]) if math.isfinite(corr[i, j]) else None) for j, b in enumerate(params)}
            for i, a in enumerate(params)
        },
        "identifiable": identifiable,
        "start": {p.key: p.start for p in params},
        "bounds": {p.key: [p.lo, p.hi] for p in params},
        "scaling": {p.key: "log" if p.log else "linear" for p in params},
        "residual": {
            "rms_over_noise": rms,
            "chi2_reduced": s2,
            "rms_N": misfit,
            "relative": misfit / measured_rms if measured_rms > 0 else None,
            "points": m,
            "verdict": verdict,
            "criterion": f"good if the rms residual is at most {POOR_RMS} noise standard deviations",
        },
        "noise_N": {"normal": sigma[0], "shear": sigma[1], "estimated": estimated},
        "seeds": seeds,
        "runs": store.runs,
        "evaluations": len(store.rows),
        "stored_evaluations": store.stored,
        "optimiser": {
            "status": int(result.status),
            "message": str(result.message),
            "nfev": int(result.nfev),
            "loss": "soft_l1",
            "fd_step": fd_step,
        },  # fmt: skip
        "budget_spent": bool(result.status == 0),
    }
    atomic_write(directory / "fitted.toml", dump_scene(fitted))
    if plot:
        from fibrillar.engine.select import simulate
        from fibrillar.figures import save

        save(fit_figure(simulate(fitted), measured, report), directory / "fit.png")
    atomic_write(directory / "fit.json", json.dumps(report, indent=2) + "\n")
    return report


def fit_figure(result, measured: Measured, report: dict):
    """The fitted scene's trace as ``ldp.png`` draws it (figures.draw_ldp), the measured trace over it."""
    from matplotlib.figure import Figure

    from fibrillar.figures import draw_ldp

    micro = 1e6
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    force_ax, time_ax = fig.subplots(1, 2, width_ratios=(1, 1.4))
    draw_ldp(force_ax, time_ax, result)
    kw = dict(color="k", ms=1.5, marker=".", ls="none", alpha=0.5, label="measured")
    force_ax.plot(measured.shear_force * micro, measured.normal_force * micro, **kw)
    time_ax.plot(measured.path_position * micro, measured.normal_force * micro, **kw)
    time_ax.plot(measured.path_position * micro, measured.shear_force * micro, **{**kw, "label": None})
    force_ax.legend(fontsize=8)
    time_ax.legend(fontsize=8)
    best = ", ".join(f"{k} = {v:.4g} +- {report['stderr'][k]:.2g}" for k, v in report["best"].items())
    res = report["residual"]
    fig.suptitle(
        f"fit of {Path(report['scene']).name} to {Path(report['trace']).name}: {best}\n"
        f"rms residual {res['rms_over_noise']:.2f} noise sd ({res['verdict']}), {report['runs']} runs",
        fontsize=10,
    )
    return fig
