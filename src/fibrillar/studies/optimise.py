"""Searching for a design: ``fibrillar optimise STUDY.toml -o DIR`` (Optuna, the ``optimise`` extra).

A study file (TOML)::

    scene = "base.toml"           # relative to this file; or an inline [scene] table
    seeds = [1, 2, 3]             # each design is averaged over these runs
    budget = 90                   # runs: budget // len(seeds) designs
    seed = 7                      # the sampler's
    batch = 8                     # designs proposed at once (default 8), then run in parallel
    [space]
    "array.angle_deg" = [30.0, 90.0]                 # a range of reals (two numbers, one of them a float)
    "array.count" = [5, 20]                          # a range of integers (two integers)
    "path.indentation" = {low = 1e-6, high = 5e-6, log = true}   # a range with options (log, step)
    tip = [{law = "jkr"}, {law = "kendall"}]         # choices (a list that is not two numbers)
    "surface.amplitude" = {choices = [1e-6, 2e-6]}   # two numbers as choices
    [objectives]
    max_adhesion = "maximise"                        # any number of summary.json's (results.csv's columns)
    mean_normal_drag = "minimise"
    [constraints]                                    # optional: bounds on the seeds' means
    mean_shear_drag = {min = 0.0}

One objective is searched by TPE, several by NSGA-II (``sampler = "tpe"`` or ``"nsga2"`` overrides),
with Optuna's constraints for ``[constraints]``. The study is kept in ``DIR/optuna.db`` (Optuna's
SQLite storage) and each run in ``DIR/runs/<hash>/`` as a sweep keeps them, so a study killed at any
moment resumes where it stopped and ends with the same trials as one never interrupted (wall times
aside): docs/model.md section 12 says how (designs proposed in batches from the trials completed
before each batch, each draw of the sampler seeded by the study's seed, the trial and the key, and a
trial that was running when the study died run again, not skipped). Runs go through the sweep's
executors (``local``, ``serial``, ``dask``).

Writes ``trials.csv`` (one row per design, as a sweep's ``results.csv``: the design keys, status,
hit_bound, the objectives and constraints, the seeds' means of summary.json's numbers), ``best.toml``
(one objective; the best feasible design's scene) or ``pareto/trial-N.toml`` (several: each design of
the Pareto front), and ``optimise.png``.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import hashlib
import io
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from fibrillar.engine.numerics import hit_bound
from fibrillar.scene.files import SceneError, dump_scene, load_scene_data, scene_from_dict
from fibrillar.studies.files import atomic_write, read_toml
from fibrillar.studies.runner import (
    RUNNERS,
    RUNS,
    SESSIONS,
    SUMMARY_SCALARS,
    SweepUsageError,
    _flat,
    default_workers,
    finished,
    keep,
)
from fibrillar.studies.sweep import LABEL, RUN_OUTPUT, Point, SweepError, apply, format_value, scene_key

if TYPE_CHECKING:
    from typing_extensions import TypeIs

STUDY_KEYS = {"scene", "seeds", "budget", "seed", "batch", "sampler", "startup", "population", "space",
              "objectives", "constraints"}  # fmt: skip
DIRECTIONS: dict[str, Literal["maximize", "minimize"]] = {
    "maximise": "maximize", "maximize": "maximize", "max": "maximize",
    "minimise": "minimize", "minimize": "minimize", "min": "minimize",
}  # fmt: skip
#: summary numbers that cannot be objectives: not a property of the design
NOT_OBJECTIVES = {"engine", "wall_time_s"}
DB = "optuna.db"
TRIALS = "trials.csv"


class OptimiseError(SweepError):
    """A study file that cannot run: one line per fault (exit status 2)."""


@dataclass(frozen=True)
class Dimension:
    """A design key: a range of reals or integers, or a list of choices."""

    key: str
    kind: str  #: "float", "int" or "choice"
    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    step: float | int | None = None
    choices: tuple = ()

    @property
    def labels(self) -> list[str]:
        """The choices as Optuna stores them (strings: tables as sorted JSON)."""
        return [format_value(c) for c in self.choices]

    def value(self, stored: Any) -> Any:
        """The scene value of a parameter as Optuna stores it."""
        if self.kind == "choice":
            return self.choices[self.labels.index(stored)]
        return int(stored) if self.kind == "int" else float(stored)

    def suggest(self, trial) -> Any:
        if self.kind == "float":
            return trial.suggest_float(self.key, self.low, self.high, log=self.log, step=self.step)
        if self.kind == "int":
            return trial.suggest_int(self.key, self.low, self.high, log=self.log, step=self.step or 1)
        return trial.suggest_categorical(self.key, self.labels)

    def corners(self) -> list:
        """Values to validate the base scene with before anything runs."""
        if self.kind == "choice":
            return list(self.choices)
        return [self.low, self.high]


@dataclass(frozen=True)
class Study:
    source: str
    base: dict = field(repr=False)
    where: str
    space: list[Dimension]
    objectives: list[tuple[str, Literal["maximize", "minimize"]]]  #: (summary key, direction)
    constraints: list[tuple[str, float | None, float | None]]  #: (summary key, min, max)
    seeds: list[int]
    budget: int
    seed: int
    batch: int
    sampler: str
    startup: int
    population: int

    @property
    def trials(self) -> int:
        """Designs the budget allows."""
        return self.budget // len(self.seeds)

    def fingerprint(self) -> str:
        """What fixes the study's trials: a study folder holds one study."""
        data = {"base": self.base, "space": [d.__dict__ for d in self.space], "objectives": self.objectives,
                "constraints": self.constraints, "seeds": self.seeds, "seed": self.seed, "batch": self.batch,
                "sampler": self.sampler, "startup": self.startup, "population": self.population}  # fmt: skip
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]

    def design_scene(self, values: dict[str, Any], seed: int, run: bool = True):
        """A design's scene at ``seed``; for a run of the study (``run``) it keeps no events, only counts."""
        raw = apply(self.base, "seed", seed)
        for key, value in values.items():
            raw = apply(raw, key, value)
        if run:
            raw = apply(raw, "output", {**raw.get("output", {}), **RUN_OUTPUT})
        label = ", ".join([*(f"{k} = {format_value(v)}" for k, v in values.items()), f"seed = {seed}"])
        return scene_from_dict(raw, source=f"{self.where} at ({label})")


def _number(v: Any) -> TypeIs[int | float]:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _dimension(source: str, key: str, spec: Any) -> Dimension:
    where = f"{source}: space.{key}"
    if isinstance(spec, dict):
        if "choices" in spec:
            extra = sorted(set(spec) - {"choices"})
            if extra or not isinstance(spec["choices"], list) or not spec["choices"]:
                raise OptimiseError([f"{where}: a choice table is {{choices = [...]}}, a non-empty list, nothing else"])
            return Dimension(key, "choice", choices=tuple(spec["choices"]))
        extra = sorted(set(spec) - {"low", "high", "log", "step"})
        if extra:
            raise OptimiseError([f"{where}: {extra[0]}: unknown (a range has low, high, log, step)"])
        low, high, log, step = spec.get("low"), spec.get("high"), spec.get("log", False), spec.get("step")
    elif isinstance(spec, list) and len(spec) == 2 and all(_number(v) for v in spec):
        low, high, log, step = spec[0], spec[1], False, None
    elif isinstance(spec, list) and spec:
        return Dimension(key, "choice", choices=tuple(spec))
    else:
        raise OptimiseError([f"{where}: must be [low, high], a table {{low, high, log, step}}, or a list of choices"])
    if not (_number(low) and _number(high) and low < high):
        raise OptimiseError([f"{where}: low and high must be finite numbers with low < high, got {low!r}, {high!r}"])
    if not isinstance(log, bool):
        raise OptimiseError([f"{where}: log must be true or false, got {log!r}"])
    if log and low <= 0:
        raise OptimiseError([f"{where}: a log range needs low > 0, got {low!r}"])
    if step is not None and not (_number(step) and step > 0):
        raise OptimiseError([f"{where}: step must be a number above 0, got {step!r}"])
    if log and step is not None:
        raise OptimiseError([f"{where}: a range is log or stepped, not both"])
    kind = (
        "int" if all(isinstance(v, int) for v in (low, high)) and (step is None or isinstance(step, int)) else "float"
    )
    if kind == "float":
        low, high, step = float(low), float(high), None if step is None else float(step)
    return Dimension(key, kind, low, high, log, step)


def _summary_key(source: str, table: str, key: str) -> None:
    from fibrillar.studies.runner import SUMMARY_TABLES

    head, _, tail = key.partition(".")
    if key in NOT_OBJECTIVES or (key not in SUMMARY_SCALARS and not (head in SUMMARY_TABLES and tail)):
        names = [k for k in SUMMARY_SCALARS if k not in NOT_OBJECTIVES]
        raise OptimiseError(
            [f"{source}: {table}.{key}: not a number of summary.json (one of {', '.join(names)}, or a count such "
             f"as transitions.1->3 or diagnostics.slid_off)"]
        )  # fmt: skip


def load_study(path: str | Path) -> Study:
    """Read and validate a study file: every design key at its bounds and choices, before anything runs."""
    path = Path(path)
    data = read_toml(path, OptimiseError)
    return study_from_dict(data, path)


def study_from_dict(data: dict, path: Path) -> Study:
    source = str(path)
    unknown = sorted(set(data) - STUDY_KEYS)
    if unknown:
        raise OptimiseError(
            [f"{source}: {k}: unknown key (a study has {', '.join(sorted(STUDY_KEYS))})" for k in unknown]
        )
    base = data.get("scene")
    if isinstance(base, str):
        scene_path = Path(base) if Path(base).is_absolute() else path.parent / base
        try:
            base = load_scene_data(scene_path)
        except SceneError as exc:
            raise OptimiseError(exc.lines) from None
        where = str(scene_path)
    elif isinstance(base, dict):
        where = f"{source} [scene]"
    else:
        raise OptimiseError([f"{source}: scene: a scene file name or an inline [scene] table is needed"])
    faults = []

    def integer(name, default, low):
        value = data.get(name, default)
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
            faults.append(f"{source}: {name}: must be an integer >= {low}, got {value!r}")
            return default if isinstance(default, int) else low
        return value

    seeds = data.get("seeds", [base.get("seed", 1)])
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)):
        raise OptimiseError([f"{source}: seeds: must be a non-empty list of integers, got {seeds!r}"])
    if len(set(seeds)) != len(seeds):
        raise OptimiseError([f"{source}: seeds: {seeds!r} repeats a seed"])
    if "budget" not in data:
        faults.append(f"{source}: budget: missing (the runs the study may make)")
    budget = integer("budget", len(seeds), 1)
    seed = integer("seed", 0, 0)
    batch = integer("batch", 8, 1)
    space_raw = data.get("space")
    if not isinstance(space_raw, dict) or not space_raw:
        raise OptimiseError([*faults, f"{source}: space: a table of design keys and their ranges is needed"])
    space = []
    for key, spec in _space_items(space_raw):
        if key in (LABEL, "seed"):
            faults.append(f"{source}: space.{key}: not a design key (seeds are given as seeds = [...])")
            continue
        try:
            space.append(_dimension(source, key, spec))
        except OptimiseError as exc:
            faults.extend(exc.lines)
    objectives_raw = data.get("objectives")
    if not isinstance(objectives_raw, dict) or not objectives_raw:
        raise OptimiseError([*faults, f'{source}: objectives: a table of summary keys = "maximise" or "minimise"'])
    objectives: list[tuple[str, Literal["maximize", "minimize"]]] = []
    for key, direction in _flat_table(objectives_raw).items():
        try:
            _summary_key(source, "objectives", key)
        except OptimiseError as exc:
            faults.extend(exc.lines)
            continue
        if direction not in DIRECTIONS:
            faults.append(f'{source}: objectives.{key}: must be "maximise" or "minimise", got {direction!r}')
            continue
        objectives.append((key, DIRECTIONS[direction]))
    constraints = []
    for key, bound in _flat_table(data.get("constraints", {}), leaf=lambda v: isinstance(v, dict)).items():
        try:
            _summary_key(source, "constraints", key)
        except OptimiseError as exc:
            faults.extend(exc.lines)
            continue
        if not (
            isinstance(bound, dict)
            and bound
            and set(bound) <= {"min", "max"}
            and all(_number(v) for v in bound.values())
        ):
            faults.append(
                f"{source}: constraints.{key}: must be a table {{min = x}}, {{max = y}} or both, got {bound!r}"
            )
            continue
        constraints.append((key, bound.get("min"), bound.get("max")))
    sampler = data.get("sampler", "tpe" if len(objectives) <= 1 else "nsga2")
    if sampler not in ("tpe", "nsga2"):
        faults.append(f'{source}: sampler: must be "tpe" or "nsga2", got {sampler!r}')
    trials = budget // len(seeds)
    if trials < 1:
        faults.append(f"{source}: budget: {budget} runs is less than one design of {len(seeds)} seeds")
    startup = integer("startup", max(2, min(10, trials // 3)), 1)
    population = integer("population", max(8, min(50, trials // 3)), 2)
    if faults:
        raise OptimiseError(faults)
    study = Study(source, base, where, space, objectives, constraints, seeds, budget, seed, batch, sampler,
                  startup, population)  # fmt: skip
    # every bound and choice of every key, the others at the base scene's, validates
    for d in space:
        for value in d.corners():
            try:
                study.design_scene({d.key: value}, seeds[0])
            except SceneError as exc:
                faults.extend(exc.lines)
    if faults:
        raise OptimiseError(list(dict.fromkeys(faults)))
    return study


def _space_items(table: dict, prefix: tuple[str, ...] = ()):
    """Dotted key -> spec. A list or a range/choice table is a leaf; another table is descended into."""
    for name, value in table.items():
        path = (*prefix, *name.split("."))
        if isinstance(value, dict) and not (set(value) & {"low", "high", "choices", "log", "step"}):
            yield from _space_items(value, path)
        else:
            yield ".".join(path), value


def _flat_table(table: Any, leaf=lambda v: False) -> dict[str, Any]:
    if not isinstance(table, dict):
        return {"": table}
    out = {}
    for name, value in table.items():
        if isinstance(value, dict) and not leaf(value):
            out.update({f"{name}.{k}": v for k, v in _flat_table(value, leaf).items()})
        else:
            out[name] = value
    return out


def _draw_seed(*parts: Any) -> int:
    digest = hashlib.sha256(json.dumps(parts).encode()).digest()
    return int.from_bytes(digest[:4], "little")


def seeded_sampler(study: Study):
    """An Optuna sampler whose every draw is seeded by (the study's seed, the trial, the key): a fresh
    TPE or NSGA-II sampler for each call, so that a trial's parameters are a function of the study's
    seed and the trials in the storage, never of what this process drew before (docs/model.md 12.2)."""
    import optuna

    def make(*parts):
        s = _draw_seed(study.seed, *parts)
        if study.sampler == "tpe":
            return optuna.samplers.TPESampler(seed=s, n_startup_trials=study.startup)
        return optuna.samplers.NSGAIISampler(seed=s, population_size=study.population)

    import numpy as np

    def numpy_defaults():
        # Optuna's samplers are written for numpy's default error handling (underflow ignored, the rest
        # warned of, which Optuna silences where it expects them), whatever the caller has set
        return np.errstate(divide="warn", over="warn", invalid="warn", under="ignore")

    class Seeded(optuna.samplers.BaseSampler):
        def infer_relative_search_space(self, ostudy, trial):
            with numpy_defaults():
                return make(trial.number, "space").infer_relative_search_space(ostudy, trial)

        def sample_relative(self, ostudy, trial, search_space):
            with numpy_defaults():
                return make(trial.number, "relative").sample_relative(ostudy, trial, search_space)

        def sample_independent(self, ostudy, trial, param_name, param_distribution):
            with numpy_defaults():
                return make(trial.number, param_name).sample_independent(ostudy, trial, param_name, param_distribution)

        def before_trial(self, ostudy, trial):
            with numpy_defaults():
                make(trial.number, "before").before_trial(ostudy, trial)

        def after_trial(self, ostudy, trial, state, values):
            with numpy_defaults():
                make(trial.number, "after").after_trial(ostudy, trial, state, values)

        def reseed_rng(self) -> None:  # every draw is seeded already
            pass

    return Seeded()


@contextlib.contextmanager
def _locked(directory: Path):
    """One optimise process per folder: a trial found running is then one a dead process left."""
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / ".lock", "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepUsageError(f"{directory}: another fibrillar optimise is running in this folder") from None
        yield


def _journal(engine) -> None:
    """SQLite in write-ahead-log mode, synced at checkpoints rather than at every commit: a commit is
    then safe against the process being killed (the log is in the operating system's hands), and only a
    power cut can lose the last ones (never corrupt the file), which a resumed study proposes again, the
    same (docs/model.md 12.2). Syncing every commit costs 10 ms here, over a thousand times a study."""
    from sqlalchemy import event

    def pragmas(connection, record):
        cursor = connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    event.listen(engine, "connect", pragmas)
    engine.dispose()  # connections made before the listener close, and reopen with it


def open_study(study: Study, directory: Path):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = optuna.storages.RDBStorage(f"sqlite:///{(directory / DB).resolve()}")
    _journal(storage.engine)
    ostudy = optuna.create_study(
        storage=storage,
        study_name="fibrillar",
        directions=[d for _, d in study.objectives],
        sampler=seeded_sampler(study),
        load_if_exists=True,
    )
    mark = ostudy.user_attrs.get("fingerprint")
    if mark is None:
        ostudy.set_user_attr("fingerprint", study.fingerprint())
        ostudy.set_user_attr("study", study.source)
    elif mark != study.fingerprint():
        raise SweepUsageError(
            f"{directory} holds another study (changed since it began: its scene, space, objectives, seeds, seed or "
            "batch); give another -o, or remove the folder to start again"
        )
    return ostudy


def _design(study: Study, params: dict) -> dict[str, Any]:
    return {d.key: d.value(params[d.key]) for d in study.space}


def run_optimise(
    study: Study,
    directory: str | Path,
    executor: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[int, int, int], None] | None = None,
    plot: bool = True,
    stop_after: int | None = None,
) -> dict:
    """Run (or resume) the study in ``directory``; returns ``{"trials", "complete", "failed", "runs",
    "best"}``. ``progress(done, failed, total)`` is called after each batch, in designs.
    ``stop_after``: stop once that many designs are finished (for tests and a first look)."""
    try:
        import optuna  # noqa: F401 (the extra is installed)
    except ImportError:
        raise SweepUsageError("fibrillar optimise needs Optuna: pip install 'fibrillar[optimise]'") from None
    from optuna.trial import Trial, TrialState

    if executor not in RUNNERS:
        raise SweepUsageError(f"unknown executor {executor!r} (one of {', '.join(RUNNERS)})")
    directory = Path(directory)
    runs_made = 0
    with _locked(directory), SESSIONS[executor](workers or default_workers(), scheduler) as run:
        for stale in [*directory.glob(".*.tmp"), *(directory / RUNS).glob("*/.*.tmp")]:
            stale.unlink(missing_ok=True)
        ostudy = open_study(study, directory)
        total = study.trials
        while True:
            trials = ostudy.get_trials(deepcopy=False)
            if progress:
                done = [t for t in trials if t.state.is_finished()]
                progress(len(done), sum(t.state == TrialState.FAIL for t in done), total)
            if stop_after is not None and sum(t.state.is_finished() for t in trials) >= stop_after:
                break
            running = [t for t in trials if t.state == TrialState.RUNNING]
            n = len(trials)
            if not running and n >= total:
                break
            # 1. a trial a dead process left half-suggested gets its remaining keys (seeded draws: the same)
            pending = []
            for frozen in running:
                trial = Trial(ostudy, frozen._trial_id)
                pending.append((frozen.number, trial, {d.key: d.suggest(trial) for d in study.space}))
            # 2. the batch in progress (or a new one) is proposed whole before any of it runs
            if not running or n % study.batch:
                end = min(n - n % study.batch + study.batch, total)
                for _ in range(n, end):
                    trial = ostudy.ask()
                    pending.append((trial.number, trial, {d.key: d.suggest(trial) for d in study.space}))
            write_trials(study, directory, ostudy)
            # 3. run the batch's designs (every seed), then tell each its values, in trial order
            runs_made += _evaluate(study, directory, ostudy, sorted(pending, key=lambda p: p[0]), run)
            write_trials(study, directory, ostudy)
        summary = finish(study, directory, ostudy, plot=plot)
    return {**summary, "runs": runs_made}


def _evaluate(study, directory, ostudy, pending, run) -> int:
    from optuna.trial import TrialState

    runs = directory / RUNS
    plans: dict[int, tuple[Any, list[Point] | str]] = {}  # trial number -> (trial, its runs or why none)
    tasks: list[tuple[Point, tuple[str, bool]]] = []
    seen: set[str] = set()
    for number, trial, params in pending:
        design = _design(study, params)
        try:
            points = [
                Point(
                    number,
                    design,
                    seed,
                    scene := study.design_scene(design, seed),
                    scene_key(scene),
                )  # fmt: skip
                for seed in study.seeds
            ]
        except SceneError as exc:
            plans[number] = (trial, exc.lines[0])
            continue
        plans[number] = (trial, points)
        for p in points:
            if finished(runs / p.key) is None and p.key not in seen:
                seen.add(p.key)
                tasks.append((p, (dump_scene(p.scene), False)))
    if tasks:
        for point, outcome in run(tasks):
            keep(runs / point.key, point, outcome)
    for number in sorted(plans):
        trial, plan = plans[number]
        if isinstance(plan, str):
            trial.set_user_attr("error", plan)
            ostudy.tell(trial, state=TrialState.FAIL)
            continue
        points = plan
        records = [finished(runs / p.key) for p in points]
        trial.set_user_attr("runs", [p.key for p in points])
        errors = [
            "a run left no record (it did not finish)" if r is None else r["error"]["error"].splitlines()[0]
            for r in records
            if r is None or "error" in r
        ]
        summaries = [r["summary"] for r in records if r and "summary" in r]
        values, bad = [], None
        for key, _ in study.objectives:
            got = [_flat(s).get(key, 0 if "." in key else None) for s in summaries]
            if any(g is None for g in got):
                bad = f"objective {key} is null in a run (see summary.json)"
            else:
                values.append(sum(g for g in got if g is not None) / len(got))
        if errors or bad or not summaries:
            trial.set_user_attr("error", errors[0] if errors else bad)
            ostudy.tell(trial, state=TrialState.FAIL)
            continue
        cons = []
        for key, lo, hi in study.constraints:
            got = [_flat(s).get(key, 0 if "." in key else None) for s in summaries]
            mean = math.inf if any(g is None for g in got) else sum(g for g in got if g is not None) / len(got)
            cons.append(max((lo - mean) if lo is not None else -math.inf, (mean - hi) if hi is not None else -math.inf))
        trial.set_user_attr("constraints", cons)
        for (key, _, _), c in zip(study.constraints, cons, strict=True):  # Optuna's: feasible when <= 0
            trial.set_constraint(key, c)
        trial.set_user_attr("hit_bound", any(hit_bound(s.get("diagnostics", {})) for s in summaries))
        ostudy.tell(trial, values)
    return len(tasks)


def feasible(trial) -> bool:
    return all(c <= 0 for c in trial.user_attrs.get("constraints", []))


def pareto(ostudy, study: Study) -> list:
    """The complete, feasible trials no other such trial dominates (in every objective at least as good,
    in one better)."""
    from optuna.trial import TrialState

    sign = [1.0 if d == "minimize" else -1.0 for _, d in study.objectives]
    good = [t for t in ostudy.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) if feasible(t)]
    pts = {t.number: [s * v for s, v in zip(sign, t.values, strict=True)] for t in good}

    def dominated(a):
        return any(all(x <= y for x, y in zip(pts[b], pts[a], strict=True)) and pts[b] != pts[a] for b in pts if b != a)

    return [t for t in good if not dominated(t.number)]


def _means(directory: Path, keys: list[str]) -> dict[str, str]:
    """The seeds' means of summary.json's numbers, from a design's runs."""
    summaries = [r["summary"] for k in keys if (r := finished(directory / RUNS / k)) and "summary" in r]
    means = {}
    for key in SUMMARY_SCALARS:
        got = [s.get(key) for s in summaries]
        if key != "engine" and summaries and all(_number(g) for g in got):
            means["wall_time_s" if key == "wall_time_s" else f"mean.{key}"] = repr(sum(got) / len(got))
    return means


def trials_table(study: Study, ostudy, directory: Path) -> str:
    """trials.csv: one row per design in trial order (``pending`` until it has run)."""
    from optuna.trial import TrialState

    trials = ostudy.get_trials(deepcopy=False)
    front = {t.number for t in pareto(ostudy, study)}
    objective_cols = [k for k, _ in study.objectives]
    constraint_cols = [f"constraint.{k}" for k, _, _ in study.constraints]
    scalars = [k for k in SUMMARY_SCALARS if k not in ("engine", "wall_time_s")]
    mark = "best" if len(study.objectives) == 1 else "pareto"
    columns = ["trial", *[d.key for d in study.space], "status", "hit_bound", *objective_cols, *constraint_cols,
               "feasible", mark, *[f"mean.{k}" for k in scalars], "wall_time_s", "runs"]  # fmt: skip
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for t in trials:
        row: dict[str, Any] = {"trial": t.number}
        for d in study.space:
            row[d.key] = format_value(d.value(t.params[d.key])) if d.key in t.params else ""
        if t.state == TrialState.COMPLETE:
            row["status"] = "ok"
            row["hit_bound"] = "true" if t.user_attrs.get("hit_bound") else "false"
            row.update({k: repr(float(v)) for k, v in zip(objective_cols, t.values, strict=True)})
            cons = t.user_attrs.get("constraints", [])
            row.update({c: repr(float(v)) for c, v in zip(constraint_cols, cons, strict=True)})
            row["feasible"] = "true" if feasible(t) else "false"
            row[mark] = "true" if t.number in front else "false"
        elif t.state == TrialState.FAIL:
            row["status"] = "error: " + str(t.user_attrs.get("error", "failed"))
        else:
            row["status"] = "pending"
        row["runs"] = " ".join(t.user_attrs.get("runs", []))
        if t.state.is_finished():
            row.update(_means(directory, t.user_attrs.get("runs", [])))
        writer.writerow([row.get(c, "") for c in columns])
    return out.getvalue()


def write_trials(study: Study, directory: Path, ostudy) -> None:
    atomic_write(directory / TRIALS, trials_table(study, ostudy, directory))


def finish(study: Study, directory: Path, ostudy, plot: bool = True) -> dict:
    """best.toml or pareto/, optimise.png; what the study found."""
    from optuna.trial import TrialState

    write_trials(study, directory, ostudy)
    front = pareto(ostudy, study)
    complete = ostudy.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    failed = ostudy.get_trials(deepcopy=False, states=(TrialState.FAIL,))
    best = []
    if len(study.objectives) == 1 and front:
        sign = 1 if study.objectives[0][1] == "minimize" else -1
        top = min(front, key=lambda t: (sign * t.values[0], t.number))
        atomic_write(directory / "best.toml", _design_toml(study, top))
        best = [top]
    elif front:
        folder = directory / "pareto"
        folder.mkdir(exist_ok=True)
        for old in folder.glob("trial-*.toml"):
            old.unlink()
        for t in front:
            atomic_write(folder / f"trial-{t.number}.toml", _design_toml(study, t))
        best = front
    if plot and complete:
        from fibrillar.figures import save

        save(optimise_figure(study, ostudy, best), directory / "optimise.png")
    return {
        "trials": len(ostudy.get_trials(deepcopy=False)),
        "complete": len(complete),
        "failed": len(failed),
        "best": [
            {
                "trial": t.number,
                "design": _design(study, t.params),
                "values": dict(zip([k for k, _ in study.objectives], t.values, strict=True)),
            }
            for t in best
        ],  # fmt: skip
    }


def _design_toml(study: Study, trial) -> str:
    design = _design(study, trial.params)
    scene = study.design_scene(design, study.seeds[0], run=False)  # the base scene's own [output]
    head = [f"# trial {trial.number} of {study.source}: " + ", ".join(f"{k} = {format_value(v)}" for k, v in
            design.items()), "# " + ", ".join(f"{k} = {v:.6g} (mean of seeds {study.seeds})" for (k, _), v in
            zip(study.objectives, trial.values, strict=True))]  # fmt: skip
    return "\n".join(head) + "\n" + dump_scene(scene)


def optimise_figure(study: Study, ostudy, best: list):
    """The objectives' history (each design, the best so far); the front (several objectives) or the best
    design's neighbourhood in the first two design keys (one objective)."""
    import numpy as np
    from matplotlib.figure import Figure
    from optuna.trial import TrialState

    complete = ostudy.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    names = [k for k, _ in study.objectives]
    force = [k in SUMMARY_SCALARS and k not in ("steps", "pulloff_angle_deg", "path_position_at_max_adhesion")
             for k in names]  # fmt: skip
    scale = [1e9 if f else 1.0 for f in force]
    unit = [" (nN)" if f else "" for f in force]
    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    hist_ax, right = fig.subplots(1, 2)
    numbers = np.array([t.number for t in complete])
    for j, (name, direction) in enumerate(study.objectives):
        v = np.array([t.values[j] for t in complete]) * scale[j]
        line = hist_ax.plot(numbers, v, ".", ms=5, label=f"{name}{unit[j]}")[0]
        if len(study.objectives) == 1:
            run = np.maximum.accumulate(v) if direction == "maximize" else np.minimum.accumulate(v)
            hist_ax.step(numbers, run, where="post", color=line.get_color(), lw=1.2, label="best so far")
    hist_ax.set_xlabel("trial (design)")
    hist_ax.set_ylabel("objective (mean over seeds)")
    hist_ax.set_title(f"history: {len(complete)} designs, {study.sampler.upper()}, seed {study.seed}")
    hist_ax.legend(fontsize=8)
    hist_ax.grid(alpha=0.3)
    if len(study.objectives) >= 2:
        x = np.array([t.values[0] for t in complete]) * scale[0]
        y = np.array([t.values[1] for t in complete]) * scale[1]
        right.plot(x, y, "o", color="0.7", ms=4, label="designs")
        fx = np.array([t.values[0] for t in best]) * scale[0]
        fy = np.array([t.values[1] for t in best]) * scale[1]
        order = np.argsort(fx)
        right.plot(fx[order], fy[order], "o-", color="tab:red", ms=5, label=f"Pareto front ({len(best)})")
        right.set_xlabel(f"{names[0]}{unit[0]} ({study.objectives[0][1]})")
        right.set_ylabel(f"{names[1]}{unit[1]} ({study.objectives[1][1]})")
        right.set_title("the front")
    else:
        dims = [d for d in study.space if d.kind != "choice"][:2]
        v = np.array([t.values[0] for t in complete]) * scale[0]
        if len(dims) == 2:
            xs = np.array([float(t.params[dims[0].key]) for t in complete])
            ys = np.array([float(t.params[dims[1].key]) for t in complete])
            sc = right.scatter(xs, ys, c=v, cmap="viridis", s=25)
            fig.colorbar(sc, ax=right, label=f"{names[0]}{unit[0]}")
            if best:
                right.plot(float(best[0].params[dims[0].key]), float(best[0].params[dims[1].key]), "*", ms=16,
                           color="gold", mec="k", label="best")  # fmt: skip
            right.set_xlabel(dims[0].key)
            right.set_ylabel(dims[1].key)
            if dims[0].log:
                right.set_xscale("log")
            if dims[1].log:
                right.set_yscale("log")
        else:
            key = dims[0].key if dims else study.space[0].key
            d = next(dd for dd in study.space if dd.key == key)
            xs = np.array(
                [d.labels.index(t.params[key]) if d.kind == "choice" else float(t.params[key]) for t in complete]
            )
            right.plot(xs, v, "o", ms=4)
            if d.kind == "choice":
                right.set_xticks(range(len(d.labels)), d.labels, rotation=15, fontsize=7)
            right.set_xlabel(key)
            right.set_ylabel(f"{names[0]}{unit[0]}")
        right.set_title("the best design's neighbourhood")
    if right.get_legend_handles_labels()[0]:
        right.legend(fontsize=8)
    right.grid(alpha=0.3)
    return fig
