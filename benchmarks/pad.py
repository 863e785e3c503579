"""A pad's cost against its rows, and the 1 mm^2 pad (docs/performance.md, "A pad").

    python benchmarks/pad.py --rows 1 3 10 30 100 300     # cost against rows (~8 min on 2 cores)
    python benchmarks/pad.py --rows 333                   # the 1 mm^2 pad: 333 x 333 fibres (~5 min)
    python benchmarks/pad.py --rows 24 --executor dask --workers 1 2   # a local Dask cluster's scaling
    python benchmarks/pad.py --rows 333 1000 --lines      # the lines' synthesis only (--direct: as before the FFT)

Each pad is JKR fibres at 3 um pitch both ways, ``count`` per row (333 by default: 1 mm), over an isotropic
2-D self-affine map (rms height 1 um, H = 0.8, cut-offs 0.5 and 50 um), events off, run by
``fibrillar.studies.pad.run_pad`` on local processes (``--workers``, default every core; several: one pad per
count) or on a local Dask cluster (``--executor dask``: ``distributed.LocalCluster``, one thread per worker,
started and closed by each pad, which its wall time includes) into a fresh temporary folder, so nothing is
resumed. The engine is compiled (warm) before the first pad. Prints a
Markdown table: rows, fibres, wall time, the lines' synthesis, the CPU time of the workers (``os.times``
of the finished worker processes: on a shared machine the wall time also holds the others' share), the
CPU time per row and per fibre, and the load average before the pad.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import shutil
import tempfile
import time

import numba
import numpy as np

from fibrillar.scene.files import scene_from_dict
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", type=int, nargs="+", default=[1, 3, 10, 30, 100, 300])
    parser.add_argument("--count", type=int, default=333, help="fibres per row (default 333: 1 mm at 3 um)")
    parser.add_argument("--workers", type=int, nargs="+", default=None, help="one pad per count (default every core)")
    parser.add_argument("--executor", choices=("local", "dask"), default="local")
    parser.add_argument("--lines", action="store_true", help="time only the rows' lines (write_lines), in CPU s")
    parser.add_argument("--direct", action="store_true", help="with --lines: the direct sum, batches of 64 (as before)")
    args = parser.parse_args()
    if args.lines:
        lines(args.rows, args.count, args.direct)
        return
    counts = args.workers or [len(os.sched_getaffinity(0))]
    print(f"# numpy {np.__version__}, numba {numba.__version__}, Python {platform.python_version()}, "
          f"executor {args.executor}, {args.count} fibres per row")  # fmt: skip
    # warm: compile the engine the rows run (JKR on a measured line: each row's surface) once, serially, into
    # the disk cache that every worker process then loads it from
    folder = tempfile.mkdtemp(prefix="fibrillar-pad-warm-")
    try:
        run_pad(scene_from_dict(pad_scene(1, 5)), folder, executor="serial")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print("\n| workers | rows | fibres | wall (s) | lines (s) | workers' CPU (s) | CPU per row (s) | "
          "CPU per fibre (ms) "
          "| load |")  # fmt: skip
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    width = max(args.rows) * 3e-6 + 30e-6
    for workers in counts:
        for rows in args.rows:
            scene = scene_from_dict(pad_scene(rows, args.count, width))
            folder = tempfile.mkdtemp(prefix="fibrillar-pad-")
            load = os.getloadavg()[0]
            try:
                t0, c0 = time.perf_counter(), os.times()
                summary = run_pad(scene, folder, executor=args.executor, workers=workers)
                wall, c1 = time.perf_counter() - t0, os.times()
            finally:
                shutil.rmtree(folder, ignore_errors=True)
            assert summary["complete"], summary
            # the finished worker processes' (a Dask worker's through its nanny, which waits for it)
            cpu = (c1.children_user + c1.children_system) - (c0.children_user + c0.children_system)
            print(f"| {workers} | {rows} | {rows * args.count:,} | {wall:.1f} | {summary['lines_wall_time_s']:.1f} | "
                  f"{cpu:.1f} | {cpu / rows:.2f} | {cpu / rows / args.count * 1e3:.2f} | {load:.1f} |",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
