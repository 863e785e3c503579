"""A pad's cost against its rows, and the 1 mm^2 pad (docs/performance.md, "A pad").

    python benchmarks/pad.py --rows 1 3 10 30 100 300     # cost against rows (~8 min on 2 cores)
    python benchmarks/pad.py --rows 333                   # the 1 mm^2 pad: 333 x 333 fibres (~5 min)
    python benchmarks/pad.py --rows 24 --executor dask --workers 1 2   # a local Dask cluster's scaling
    python benchmarks/pad.py --rows 48 --executor local dask --workers 1 2 --repeat 2   # both, interleaved
    python benchmarks/pad.py --rows 333 1000 --lines      # the lines' synthesis only (--direct: as before the FFT)
    python benchmarks/pad.py --rows 24 --workers 2 --breakdown [--executor dask]   # where a worker's CPU goes
    python benchmarks/pad.py --rows 333 1000 3160 --bookkeeping   # the parent's serial work per row

Each pad is JKR fibres at 3 um pitch both ways, ``count`` per row (333 by default: 1 mm), over an isotropic
2-D self-affine map (rms height 1 um, H = 0.8, cut-offs 0.5 and 50 um), events off, run by
``fibrillar.studies.pad.run_pad`` on local processes (``--workers``, default every core; several: one pad per
count) or on a local Dask cluster (``--executor dask``: ``distributed.LocalCluster``, one thread per worker,
started and closed by each pad, which its wall time includes) into a fresh temporary folder, so nothing is
resumed; with several executors, each pad runs on each in turn, and their summaries (wall times aside)
must be equal. The engine is compiled (warm) before the first pad. Prints a
Markdown table: rows, fibres, wall time, the lines' synthesis, the CPU time of the workers (``os.times``
of the finished worker processes: on a shared machine the wall time also holds the others' share), the
CPU time per row and per fibre, this process's CPU time (on Dask: the scheduler, the nannies and the client,
which a private cluster runs here; on both: writing the rows' files and the pad's totals), and the load
average before the pad. ``--dask-defaults``: the private cluster with Dask's default settings rather than
``runner.QUIET_DASK``; ``--table-every-run``: results.csv rewritten after every row, as before.

``--breakdown`` runs the rows on the executor's workers as ``run_sweep`` does (one task per row, the
runner's ``run_one``), and splits each worker's CPU (``psutil``, which comes with Dask; read before the
workers close) into its rows' own thread CPU (the first row, which loads the compiled engine from the
disk cache, apart), and the rest (its start and imports, and on Dask its event loop, heartbeats and
monitors); on Dask also how long a
thread that sleeps 1 ms waits for the GIL while the rows run (what the worker's event loop waits), and
Dask's own cost per task (200 tasks that return a row's 0.7 MB trace and do nothing else).

``--bookkeeping`` times the parent's serial work per row on pads of ``--rows`` rows, with no rows run: its
validation (``pad_sweep``), one rewrite of ``results.csv`` with every row finished, and reading one row's
trace for the totals (``combine``), and writing one row's files as it finishes (``runner.keep``: its scene,
trace and summary, each written whole and synced).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import platform
import shutil
import statistics
import tempfile
import time

import numba
import numpy as np

from fibrillar.scene.files import dump_scene, scene_from_dict
from fibrillar.studies import pad as pad_module
from fibrillar.studies import runner
from fibrillar.studies.pad import run_pad


def pad_scene(rows: int, count: int, width: float | None = None) -> dict:
    surface = {"kind": "self_affine", "dimensions": 2, "rms_height": 1e-6, "hurst": 0.8, "short_cutoff": 0.5e-6,
               "long_cutoff": 50e-6}  # fmt: skip
    if width is not None:
        surface["width"] = width
    return {"seed": 1, "array": {"count": count, "rows": rows, "row_pitch": 3e-6}, "tip": {"law": "jkr"},
            "surface": surface, "output": {"events": "none"}}  # fmt: skip


def lines(rows_list: list[int], count: int, direct: bool) -> None:
    """CPU time of the parent's part of a pad: its rows' lines (fibrillar.studies.pad.write_lines)."""
    from fibrillar.physics import roughness
    from fibrillar.studies import pad

    if direct:  # the sum and the batches before the FFT (issue 15's first version)
        fft_sum = roughness.sum_over_qy
        roughness.sum_over_qy = lambda a, j, w, ys, fft=None: fft_sum(a, j, w, ys, fft=False)
        pad.LINES_MEMORY = 0.0
    print(f"\n| rows | fibres per row | lines' CPU (s){' (direct sum, batches of 64)' if direct else ''} |")
    print("| ---: | ---: | ---: |")
    for rows in rows_list:
        scene = scene_from_dict(pad_scene(rows, count, rows * 3e-6 + 30e-6))
        folder = tempfile.mkdtemp(prefix="fibrillar-pad-lines-")
        try:
            c0 = time.process_time()
            pad.write_lines(scene, pathlib.Path(folder))
            cpu = time.process_time() - c0
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        print(f"| {rows} | {count} | {cpu:.1f} |", flush=True)


def timed_row(scene_toml: str, trace: bool) -> dict:
    """A row as run_sweep runs it (runner.run_one), with its thread's CPU time and the worker's pid."""
    t0 = time.thread_time()
    outcome = runner.run_one(scene_toml, trace)
    assert "summary" in outcome, outcome
    return {"cpu": time.thread_time() - t0, "pid": os.getpid()}


def start_sleeper() -> int:
    """In a worker: a thread that sleeps 1 ms at a time and keeps how late it wakes (its wait for the GIL)."""
    import builtins
    import threading

    late: list[float] = []

    def sleep() -> None:
        while True:
            t = time.perf_counter()
            time.sleep(1e-3)
            late.append(time.perf_counter() - t - 1e-3)

    threading.Thread(target=sleep, daemon=True).start()
    builtins._fibrillar_late = late  # type: ignore[attr-defined]
    return os.getpid()


def sleeper_lateness() -> tuple[int, list[float]]:
    import builtins

    return os.getpid(), list(builtins._fibrillar_late)  # type: ignore[attr-defined]


def noop_row(scene_toml: str, trace: bool) -> dict:
    return {"summary": {}, "trace": "0" * 700_000}


def worker_cpu(pid: int) -> float:
    import psutil

    t = psutil.Process(pid).cpu_times()
    return t.user + t.system


def breakdown(scene, executor: str, workers: int) -> None:
    """Where each worker's CPU goes on ``executor`` (see the module's docstring)."""
    folder = pathlib.Path(tempfile.mkdtemp(prefix="fibrillar-pad-breakdown-"))
    try:
        table = pad_module.write_lines(scene, folder / "lines")
        sweep = pad_module.pad_sweep(scene, folder, "<pad>", table)
        payloads = [(dump_scene(p.scene), True) for p in sweep.points]
        load = os.getloadavg()[0]
        t0, p0 = time.perf_counter(), time.process_time()
        late: dict[int, list[float]] = {}
        if executor == "dask":
            import dask
            from distributed import Client, LocalCluster

            with dask.config.set(runner.QUIET_DASK):
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address="127.0.0.1:0", env=runner.ONE_THREAD)  # fmt: skip
            with cluster, Client(cluster) as client:
                started = time.perf_counter() - t0
                pids = list(client.run(start_sleeper).values())
                at_start = {pid: worker_cpu(pid) for pid in pids}
                t1 = time.perf_counter()
                rows = client.gather([client.submit(timed_row, *p, pure=False) for p in payloads])
                rows_wall = time.perf_counter() - t1
                at_end = {pid: worker_cpu(pid) for pid in pids}
                late = dict(client.run(sleeper_lateness).values())
                q0, w0 = time.process_time(), sum(worker_cpu(pid) for pid in pids)
                n = 200
                client.gather([client.submit(noop_row, "", True, pure=False) for _ in range(n)])
                per_task = ((time.process_time() - q0) / n, (sum(worker_cpu(pid) for pid in pids) - w0) / n)
        else:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            context = multiprocessing.get_context("spawn")
            with runner._environment(runner.ONE_THREAD), ProcessPoolExecutor(workers, mp_context=context) as pool:
                started = 0.0
                t1 = time.perf_counter()
                rows = [f.result() for f in [pool.submit(timed_row, *p) for p in payloads]]
                rows_wall = time.perf_counter() - t1
                pids = list(pool._processes)
                at_start = dict.fromkeys(pids, 0.0)
                at_end = {pid: worker_cpu(pid) for pid in pids}
                per_task = None
        parent = time.process_time() - p0
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(f"\n{executor}, {workers} workers, {len(payloads)} rows of {scene.array.count}: wall {wall:.1f} s (the "
          f"cluster's start {started:.1f} s, the rows {rows_wall:.1f} s), this process's CPU {parent:.1f} s, "
          f"load {load:.1f}")  # fmt: skip
    print("\n| worker | rows | its rows' CPU (s) | first row (s) | median of the others (s) | start (s) | "
          "the rest while the rows ran (s) | GIL wait, mean / max (ms) |")  # fmt: skip
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for i, pid in enumerate(pids):
        mine = [r["cpu"] for r in rows if r["pid"] == pid]
        if not mine:
            continue
        rest = at_end[pid] - at_start[pid] - sum(mine)
        wait = f"{statistics.mean(late[pid]) * 1e3:.1f} / {max(late[pid]) * 1e3:.0f}" if pid in late else ""
        others = f"{statistics.median(mine[1:]):.3f}" if len(mine) > 1 else ""
        start = f"{at_start[pid]:.2f}" if executor == "dask" else "(in the rest)"
        print(f"| {i} | {len(mine)} | {sum(mine):.1f} | {mine[0]:.2f} | {others} | {start} | {rest:.2f} | {wait} |")
    if per_task:
        print(f"\nDask's own cost per task (200 tasks returning 0.7 MB): this process {per_task[0] * 1e3:.1f} ms, "
              f"the workers {per_task[1] * 1e3:.1f} ms")  # fmt: skip


def bookkeeping(rows_list: list[int], count: int) -> None:
    """The parent's serial work per row (see the module's docstring): no rows are run; every row's line is a
    copy of one line, and every row's summary and trace one row's, run first."""
    folder = pathlib.Path(tempfile.mkdtemp(prefix="fibrillar-pad-bookkeeping-"))
    try:
        one = run_pad(scene_from_dict(pad_scene(1, count)), folder / "one", executor="serial")
        assert one["complete"], one
        run = next((folder / "one" / "rows" / runner.RUNS).iterdir())
        summary = json.loads((run / "summary.json").read_text())
        line = folder / "one" / "lines" / "row-000000.npy"
        print("\n| rows | validation per row (ms) | one results.csv (ms) | after every row, in all (s) | "
              "writing a row's files, CPU / wall (ms) | reading a row's trace (ms) | load |")  # fmt: skip
        print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for rows in rows_list:
            scene = scene_from_dict(pad_scene(rows, count, rows * 3e-6 + 30e-6))
            pad = folder / f"pad-{rows}"
            (pad / "lines").mkdir(parents=True)
            for j in range(rows):
                shutil.copy(line, pad / "lines" / f"row-{j:06d}.npy")
            table = {"kind": "measured", "spacing": scene.surface.resolved_spacing,
                     "short_cutoff": scene.surface.short_cutoff}  # fmt: skip
            load = os.getloadavg()[0]
            c0 = time.process_time()
            sweep = pad_module.pad_sweep(scene, pad, "<pad>", table)
            validation = (time.process_time() - c0) / rows
            done: dict[str, dict | None] = {p.key: {"summary": summary} for p in sweep.points}
            c0 = time.process_time()
            for _ in range(3):
                runner.results_table(sweep, done)
            rewrite = (time.process_time() - c0) / 3
            # rewritten after every row: after row k, k rows finished and the rest pending (a pending row costs
            # less than a finished one), so at most rows x the full table's cost; half that is the estimate
            every = rewrite * rows / 2
            c0 = time.process_time()
            for _ in range(5):
                pad_module._read_trace(run / "trace.csv")
            read = (time.process_time() - c0) / 5
            outcome = {"summary": summary, "trace": (run / "trace.csv").read_text()}
            t0, c0 = time.perf_counter(), time.process_time()
            for p in sweep.points[:20]:  # its three files, each written whole and synced
                runner.keep(pad / "runs" / p.key, p, outcome)
            n = min(20, rows)
            kept = ((time.process_time() - c0) / n, (time.perf_counter() - t0) / n)
            print(f"| {rows:,} | {validation * 1e3:.1f} | {rewrite * 1e3:.1f} | {every:.1f} | "
                  f"{kept[0] * 1e3:.1f} / {kept[1] * 1e3:.1f} | {read * 1e3:.1f} | {load:.1f} |",
                  flush=True)  # fmt: skip
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", type=int, nargs="+", default=[1, 3, 10, 30, 100, 300])
    parser.add_argument("--count", type=int, default=333, help="fibres per row (default 333: 1 mm at 3 um)")
    parser.add_argument("--workers", type=int, nargs="+", default=None, help="one pad per count (default every core)")
    parser.add_argument("--executor", choices=("local", "dask"), nargs="+", default=["local"],
                        help="several: interleaved, each pad on each in turn")  # fmt: skip
    parser.add_argument("--repeat", type=int, default=1, help="rounds of the whole table (interleaved)")
    parser.add_argument("--lines", action="store_true", help="time only the rows' lines (write_lines), in CPU s")
    parser.add_argument("--direct", action="store_true", help="with --lines: the direct sum, batches of 64 (as before)")
    parser.add_argument("--breakdown", action="store_true", help="split each worker's CPU (see above)")
    parser.add_argument("--bookkeeping", action="store_true", help="the parent's serial work per row (see above)")
    parser.add_argument("--dask-defaults", action="store_true", help="a private cluster with Dask's default settings")
    parser.add_argument("--table-every-run", action="store_true", help="rewrite results.csv after every row")
    args = parser.parse_args()
    if args.lines:
        lines(args.rows, args.count, args.direct)
        return
    if args.bookkeeping:
        bookkeeping(args.rows, args.count)
        return
    if args.dask_defaults:
        runner.QUIET_DASK = {}
    if args.table_every_run:
        runner.RESULTS_EVERY_S, runner.RESULTS_SHARE = 0.0, math.inf
    counts = args.workers or [len(os.sched_getaffinity(0))]
    print(f"# numpy {np.__version__}, numba {numba.__version__}, Python {platform.python_version()}, "
          f"executor {' and '.join(args.executor)}, {args.count} fibres per row")  # fmt: skip
    # warm: compile the engine the rows run (JKR on a measured line: each row's surface) once, serially, into
    # the disk cache that every worker process then loads it from
    folder = tempfile.mkdtemp(prefix="fibrillar-pad-warm-")
    try:
        run_pad(scene_from_dict(pad_scene(1, 5)), folder, executor="serial")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    width = max(args.rows) * 3e-6 + 30e-6
    if args.breakdown:
        for _ in range(args.repeat):
            for workers in counts:
                for rows in args.rows:
                    for executor in args.executor:
                        breakdown(scene_from_dict(pad_scene(rows, args.count, width)), executor, workers)
        return
    print("\n| executor | workers | rows | fibres | wall (s) | lines (s) | workers' CPU (s) | CPU per row (s) | "
          "CPU per fibre (ms) | this process's CPU (s) | load |")  # fmt: skip
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    results: dict[int, dict] = {}  # rows -> the pad's summary, wall times aside: the same on every executor
    for _ in range(args.repeat):
        for workers in counts:
            for rows in args.rows:
                for executor in args.executor:
                    scene = scene_from_dict(pad_scene(rows, args.count, width))
                    folder = tempfile.mkdtemp(prefix="fibrillar-pad-")
                    load = os.getloadavg()[0]
                    try:
                        t0, c0 = time.perf_counter(), os.times()
                        summary = run_pad(scene, folder, executor=executor, workers=workers)
                        wall, c1 = time.perf_counter() - t0, os.times()
                    finally:
                        shutil.rmtree(folder, ignore_errors=True)
                    assert summary["complete"], summary
                    same = {k: v for k, v in summary.items() if not k.endswith("wall_time_s")}
                    assert results.setdefault(rows, same) == same, f"{executor}, {workers} workers: another result"
                    # the finished worker processes' (a Dask worker's through its nanny, which waits for it)
                    cpu = (c1.children_user + c1.children_system) - (c0.children_user + c0.children_system)
                    own = (c1.user + c1.system) - (c0.user + c0.system)
                    print(f"| {executor} | {workers} | {rows} | {rows * args.count:,} | {wall:.1f} | "
                          f"{summary['lines_wall_time_s']:.1f} | {cpu:.1f} | {cpu / rows:.2f} | "
                          f"{cpu / rows / args.count * 1e3:.2f} | {own:.1f} | {load:.1f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
