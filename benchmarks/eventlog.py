"""Benchmark of writing a run's files: the event log as events.npz and as events.jsonl, the whole folder.

Run: python benchmarks/eventlog.py [--scene examples/fig5-kendall.toml] [--repeat 2]

Simulates the scene once (the Kendall example logs 1.8 million events), then reports, for each
repeat, the time and size of ``fibrillar.eventlog.write_npz`` and ``write_jsonl`` on its events,
the time of ``Result.write`` (the log, trace, summary, plot, the manifest's hashes, fsync and the
swap into place), and the time ``np.load`` takes to read every column back.
"""

from __future__ import annotations

import argparse
import platform
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from fibrillar import load_scene, simulate
from fibrillar.eventlog import write_jsonl, write_npz


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", type=Path, default=Path("examples/fig5-kendall.toml"))
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()

    result = simulate(load_scene(args.scene))
    print(f"{args.scene}: {result.events.size} events (Python {platform.python_version()}, numpy {np.__version__})")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for _ in range(args.repeat):
            for name, write in (("npz", write_npz), ("jsonl", write_jsonl)):
                path = tmp / f"events.{name}"
                path.unlink(missing_ok=True)
                started = time.perf_counter()
                write(path, result.events)
                print(f"  events.{name:5s} {time.perf_counter() - started:6.2f} s  {path.stat().st_size / 1e6:7.1f} MB")
            shutil.rmtree(tmp / "run", ignore_errors=True)
            started = time.perf_counter()
            result.write(tmp / "run")
            size = sum(p.stat().st_size for p in (tmp / "run").iterdir())
            print(f"  whole folder {time.perf_counter() - started:6.2f} s  {size / 1e6:7.1f} MB")
        started = time.perf_counter()
        with np.load(tmp / "events.npz") as log:
            columns = {k: log[k] for k in log.files}
        print(f"  np.load, every column: {time.perf_counter() - started:.2f} s ({len(columns)} arrays)")


if __name__ == "__main__":
    main()
