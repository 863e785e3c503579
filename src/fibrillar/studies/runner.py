"""Running a sweep: every point once, on local processes, serially or on a Dask cluster; resumable.

Each finished run is kept in ``DIR/runs/<key>/`` (``key``: the hash of its resolved scene), with
``summary.json`` written last, whole, as the mark that it finished; a run that failed keeps
``error.json`` instead. A rerun skips every run so marked, so a sweep killed at any moment loses at
most the runs in flight. ``DIR/results.csv`` is rewritten whole as runs finish, one row per point in
grid order (``pending`` until it has run), so it is the same table however the sweep was interrupted
and on whichever executor it ran (wall times aside). A rewrite costs time ∝ the points, so after
every run it cost a sweep of n points time ∝ n² in this process, which a cluster's workers wait on (a
pad of 3,160 rows: 0.18 s a rewrite, ~280 s in all); it is rewritten after a run only once a second
passed since the last rewrite, and twenty of its own rewrite times (at most 1/20 of this process's
time), and after the last run or when the sweep is stopped. The runs' files, which a rerun resumes
from, are written as each run finishes. Runs are computed in the workers and written by
this process, and on a cluster at ``--scheduler`` the files the scenes read (a measured surface's, a
pad's rows' lines) go with the runs (:func:`run_shipped`), so a remote cluster needs no shared disk.
"""

from __future__ import annotations

import collections
import contextlib
import csv
import io
import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from fibrillar.engine.numerics import hit_bound
from fibrillar.scene.files import dump_scene
from fibrillar.studies.files import atomic_write
from fibrillar.studies.sweep import Point, Sweep, format_value

RESULTS = "results.csv"
RUNS = "runs"
EXECUTORS = ("local", "serial", "dask")
#: summary.json's top-level scalars, in the order results.csv gives them
SUMMARY_SCALARS = (
    "max_adhesion",
    "shear_at_max_adhesion",
    "path_position_at_max_adhesion",
    "max_shear",
    "mean_normal_drag",
    "mean_shear_drag",
    "pulloff_angle_deg",
    "steps",
    "engine",
    "wall_time_s",
)
#: summary.json's tables of counts, flattened to "table.key" columns
SUMMARY_TABLES = ("diagnostics", "events_by_cause", "final_modes", "transitions")
#: results.csv is rewritten after a run once this many seconds have passed since it was last written, and
#: at least 1/RESULTS_SHARE times its own rewrite's time (and after the last run)
RESULTS_EVERY_S = 1.0
RESULTS_SHARE = 0.05
#: the environment that keeps each worker to one thread of BLAS, of numba's parallel layer and of a run's steps
#: (engine/compiled/driver.threads)
ONE_THREAD = {
    k: "1"
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS", "FIBRILLAR_THREADS")
}
#: a private Dask cluster's settings (docs/performance.md, "A pad"): its workers' statistical profiler
#: (a stack sample every 10 ms, for the dashboard's profile page that no one opens on a private cluster) off,
#: and its processes' system and memory monitors every 5 s and 1 s rather than 0.5 s and 0.1 s: a worker's
#: own threads then take 1.4-2 % of a core while the rows run rather than 3 %, which on a machine of few
#: cores the rows get back. A cluster at --scheduler keeps its own settings.
QUIET_DASK = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


def run_one(scene_toml: str, trace: bool) -> dict[str, Any]:
    """Simulate one point (in a worker): its summary (and trace), or the error that stopped it."""
    from fibrillar.engine.select import simulate
    from fibrillar.scene.files import parse_scene

    try:
        result = simulate(parse_scene(scene_toml))
    except Exception as exc:  # recorded, and the sweep goes on
        return {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}
    return {"summary": result.summary, "trace": result.trace_csv() if trace else None}


def scene_files(scene) -> list[str]:
    """The files a resolved scene reads (a measured surface's profile or map), by their absolute paths."""
    return [scene.surface.file] if scene.surface.kind == "measured" else []


#: where a worker keeps the files shipped to it, one folder per file's content hash
SHIPPED = "fibrillar-shipped"


def run_shipped(scene_toml: str, trace: bool, files: dict[str, bytes]) -> dict[str, Any]:
    """:func:`run_one` on a worker that need not see this machine's disk (a cluster at --scheduler): the
    scene's files (path -> bytes, :func:`scene_files`) are written into the worker's temporary folder, by
    content, and the scene names them there. The summary names the file as given, so the record is the
    one a shared disk would give, bit for bit (the run reads the same bytes)."""
    import hashlib
    import tempfile
    import tomllib

    import tomli_w

    raw = tomllib.loads(scene_toml)
    given = raw["surface"]["file"]
    data = files[given]
    folder = Path(tempfile.gettempdir()) / SHIPPED / hashlib.sha256(data).hexdigest()[:32]
    local = folder / Path(given).name  # its name kept: a reader may go by its suffix
    if not local.exists():
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{local.name}.{os.getpid()}.tmp"
        tmp.write_bytes(data)
        tmp.replace(local)
    raw["surface"]["file"] = str(local)
    outcome = run_one(tomli_w.dumps(raw), trace)
    if "summary" in outcome:
        outcome["summary"]["scene"]["surface"]["file"] = given
    return outcome


def finished(folder: Path) -> dict | None:
    """The record of a run that finished (its summary, or its error), else None."""
    for name in ("summary.json", "error.json"):
        path = folder / name
        if path.exists():
            try:
                return {name.split(".")[0]: json.loads(path.read_text())}
            except (OSError, ValueError):
                return None  # unreadable: run it again
    return None


def keep(folder: Path, point: Point, outcome: dict) -> None:
    """Write a run's files; its summary.json (or error.json) last."""
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write(folder / "scene.toml", dump_scene(point.scene))
    if "error" in outcome:
        atomic_write(folder / "error.json", json.dumps(outcome, indent=2) + "\n")
        return
    if outcome.get("trace") is not None:
        atomic_write(folder / "trace.csv", outcome["trace"])
    atomic_write(folder / "summary.json", json.dumps(outcome["summary"], indent=2) + "\n")


def _flat(summary: dict) -> dict[str, Any]:
    row = {k: summary.get(k) for k in SUMMARY_SCALARS}
    for table in SUMMARY_TABLES:
        for k, v in (summary.get(table) or {}).items():
            row[f"{table}.{k}"] = v
    return row


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def results_table(sweep: Sweep, records: dict[str, dict | None]) -> str:
    """results.csv: one row per point in grid order; a record is a finished run's, or None (pending)."""
    flats = {}
    for key, record in records.items():
        if record and "summary" in record:
            flats[key] = _flat(record["summary"])
    nested = sorted({c for f in flats.values() for c in f if c not in SUMMARY_SCALARS})
    columns = [*sweep.axes, "seed", "status", "hit_bound", *SUMMARY_SCALARS, *nested, "run"]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for p in sweep.points:
        record = records.get(p.key)
        flat = flats.get(p.key, {})
        if record is None:
            status, bound = "pending", None
        elif "error" in record:
            status, bound = "error: " + record["error"]["error"].splitlines()[0], None
        else:
            status = "ok"
            bound = hit_bound(record["summary"].get("diagnostics", {}))
        if status == "ok":  # a count that summary.json leaves out (none of that kind) is a zero here
            flat = {**dict.fromkeys(nested, 0), **flat}
        row = {**{k: format_value(v) for k, v in p.values.items()}, "seed": p.seed, "status": status}
        row.update({"hit_bound": bound, **flat, "run": p.key})
        writer.writerow([_cell(row.get(c)) for c in columns])
    return out.getvalue()


@contextlib.contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables while worker processes start (they inherit them), then restore."""
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _serial(tasks, workers, scheduler):
    for point, payload in tasks:
        yield point, run_one(*payload)


def engine_to_build(scene_toml: str):
    """The compiled engine (its module) this scene runs on if it is not compiled yet on this
    machine's disk cache; None if the scene's rules run as Python or its engine is compiled already."""
    from fibrillar.engine.compiled.build import is_cached
    from fibrillar.engine.compiled.driver import Simulator
    from fibrillar.scene.assembly import assemble
    from fibrillar.scene.files import parse_scene

    try:
        engine = Simulator(assemble(parse_scene(scene_toml)))
    except Exception:  # the run itself will report it, with the sweep's other failures
        return None
    return None if engine.python or is_cached(engine.steps) else engine.steps


def _engine_built(steps) -> bool:
    from fibrillar.engine.compiled.build import is_cached

    return is_cached(steps)


def gated(tasks, submit, to_build=engine_to_build, built=_engine_built, poll: float = 0.5):
    """Run ``tasks`` through ``submit`` (payload -> future) so that each engine not yet compiled is
    compiled once, not by every worker at once: the first run needing it goes first, the others
    needing it wait until it is in the disk cache (``built``, asked every ``poll`` seconds) or that
    run has finished, and runs of other engines go on meanwhile, so distinct engines compile in
    parallel. Yields (point, outcome) as runs finish."""
    from concurrent.futures import FIRST_COMPLETED, wait

    first: dict[int, tuple[Any, Any, Any]] = {}  # engine id -> (engine, point, payload) of its first run
    held: dict[int, list[tuple[Any, Any]]] = {}  # engine id -> the (point, payload) waiting for it
    ready: list[tuple[Any, Any]] = []
    for point, payload in tasks:
        engine = to_build(payload[0])
        key = None if engine is None else id(engine)
        if key is None:
            ready.append((point, payload))
        elif key not in first:
            first[key] = (engine, point, payload)
            held[key] = []
        else:
            held[key].append((point, payload))
    futures = {submit(payload): (point, key) for key, (_, point, payload) in first.items()}
    futures.update({submit(payload): (point, None) for point, payload in ready})

    def release(key):
        for p, payload in held.pop(key, []):
            futures[submit(payload)] = (p, None)

    while futures:
        done, _ = wait(futures, timeout=poll if held else None, return_when=FIRST_COMPLETED)
        for key in [k for k in held if built(first[k][0])]:
            release(key)
        for future in done:
            point, key = futures.pop(future)
            release(key)
            yield point, future.result()


@contextlib.contextmanager
def _local_session(workers, scheduler):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("spawn")  # fresh interpreters: no forked locks or threads
    # workers start as runs are submitted, and inherit the environment then
    with _environment(ONE_THREAD), ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        yield lambda tasks: gated(tasks, lambda payload: pool.submit(run_one, *payload))


@contextlib.contextmanager
def _dask_session(workers, scheduler):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepUsageError("--executor dask needs Dask: pip install 'fibrillar[dask]'") from None
    with contextlib.ExitStack() as stack:
        if scheduler:
            client = stack.enter_context(Client(scheduler))
        else:  # a private cluster on this machine, reachable from loopback only
            import dask

            with dask.config.set(QUIET_DASK):  # the nannies hand it to their workers as they start them
                cluster = stack.enter_context(
                    LocalCluster(
                        n_workers=workers,
                        threads_per_worker=1,
                        processes=True,
                        host="127.0.0.1",
                        dashboard_address="127.0.0.1:0",
                        env=ONE_THREAD,
                    )
                )
            client = stack.enter_context(Client(cluster))

        def run(tasks):
            # a cluster at --scheduler need not see this disk: the files the scenes read go with the runs, each
            # scattered to the cluster once and dropped once no run left needs it (a pad's rows: each its line);
            # a private cluster shares this machine's disk, and nothing is shipped
            tasks = list(tasks)
            needs = {point.key: scene_files(point.scene) if scheduler else [] for point, _ in tasks}
            users = collections.Counter(path for paths in needs.values() for path in paths)
            shipped: dict[str, Any] = {}
            futures = {}
            for point, payload in tasks:
                files = {}
                for path in needs[point.key]:
                    if path not in shipped:
                        shipped[path] = client.scatter(Path(path).read_bytes())
                    files[path] = shipped[path]
                submit = (run_shipped, *payload, files) if files else (run_one, *payload)
                futures[client.submit(*submit, key=f"fibrillar-run-{point.key}", pure=False)] = point
            for future in as_completed(futures):
                point = futures[future]
                outcome = future.result()
                for path in needs[point.key]:
                    users[path] -= 1
                    if not users[path]:
                        shipped.pop(path).release()
                yield point, outcome

        yield run


@contextlib.contextmanager
def _serial_session(workers, scheduler):
    yield lambda tasks: _serial(tasks, workers, scheduler)


#: executor -> a context manager that starts its workers once and yields ``run(tasks)``, an iterator of
#: (point, outcome) as runs finish: for studies that submit runs in rounds (fibrillar optimise)
SESSIONS = {"serial": _serial_session, "local": _local_session, "dask": _dask_session}


def _local(tasks, workers, scheduler):
    with _local_session(workers, scheduler) as run:
        yield from run(tasks)


def _dask(tasks, workers, scheduler):
    with _dask_session(workers, scheduler) as run:
        yield from run(tasks)


RUNNERS = {"serial": _serial, "local": _local, "dask": _dask}


class SweepUsageError(Exception):
    """A sweep that cannot start as asked (exit status 2)."""


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def run_sweep(
    sweep: Sweep,
    directory: str | Path,
    executor: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    retry_failed: bool = False,
    progress: Callable[[int, int, int], None] | None = None,
) -> dict[str, int]:
    """Run every point not yet finished in ``directory``. Returns counts: ``ok`` and ``failed`` (run
    now), ``skipped`` (finished before), ``failed_total`` (points whose run failed, now or before).
    ``progress(done, failed, total)`` is called after each run."""
    if executor not in RUNNERS:
        raise SweepUsageError(f"unknown executor {executor!r} (one of {', '.join(EXECUTORS)})")
    directory = Path(directory)
    runs = directory / RUNS
    runs.mkdir(parents=True, exist_ok=True)
    for stale in [*directory.glob(".*.tmp"), *runs.glob("*/.*.tmp")]:  # left by a sweep that was killed
        stale.unlink(missing_ok=True)
    records: dict[str, dict | None] = {}
    for p in sweep.points:
        record = finished(runs / p.key)
        if record is not None and "error" in record and retry_failed:
            record = None
        records[p.key] = record
    atomic_write(directory / RESULTS, results_table(sweep, records))
    todo = [p for p in sweep.points if records[p.key] is None]
    seen: set[str] = set()
    tasks = []
    for p in todo:  # two points with one resolved scene (a grid that repeats itself) run once
        if p.key not in seen:
            seen.add(p.key)
            tasks.append((p, (dump_scene(p.scene), sweep.trace)))
    counts = {"ok": 0, "failed": 0, "skipped": len(sweep.points) - len(todo)}
    total = len(tasks)
    if progress:
        progress(0, 0, total)
    if tasks:
        written, behind, cost = time.monotonic(), False, 0.0
        try:
            for point, outcome in RUNNERS[executor](tasks, workers or default_workers(), scheduler):
                keep(runs / point.key, point, outcome)
                records[point.key] = finished(runs / point.key)
                counts["failed" if "error" in outcome else "ok"] += 1
                behind = True
                now = time.monotonic()
                if now - written >= max(RESULTS_EVERY_S, cost / RESULTS_SHARE):
                    atomic_write(directory / RESULTS, results_table(sweep, records))
                    written, behind = time.monotonic(), False
                    cost = written - now
                if progress:
                    progress(counts["ok"] + counts["failed"], counts["failed"], total)
        finally:  # after the last run, or when stopped (Ctrl-C): the table as the runs' files are
            if behind:
                atomic_write(directory / RESULTS, results_table(sweep, records))
    counts["failed_total"] = sum(1 for p in sweep.points if (r := records[p.key]) is not None and "error" in r)
    return counts


def progress_bar(stream=sys.stderr):
    """A tqdm bar (runs done, failed, time left) on a terminal; None when output is redirected."""
    if not stream.isatty():
        return None
    from tqdm import tqdm

    bar = None

    def show(done: int, failed: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, unit="run", file=stream, dynamic_ncols=True)
        bar.n = done
        bar.set_postfix(failed=failed, refresh=False)
        bar.refresh()
        if done >= total:
            bar.close()

    return show
