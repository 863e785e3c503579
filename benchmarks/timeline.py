"""When each run of a sweep was submitted and finished: where a sweep's wall time goes.

    FIBRILLAR_CACHE_DIR=$(mktemp -d) NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/timeline.py SWEEP.toml OUT

Runs the sweep into OUT on the local executor (as ``fibrillar sweep`` does) and logs, for every run, the seconds
from the start at which it was handed to a worker and at which it finished, with its tip law; writes them to
``OUT.timeline.json`` ([submitted, done, law] rows, by finish) and prints when each law's first run finished (with
empty caches: when its engine was compiled) and the span of each law's runs. ``fibrillar paper`` writes its sweeps
to ``DIR/sweeps/*.toml``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path)
    parser.add_argument("out", type=Path)
    args = parser.parse_args()

    import fibrillar.studies.runner as runner
    from fibrillar.studies.sweep import load_sweep

    started = time.perf_counter()
    log: list[tuple[float, float, str]] = []
    gated = runner.gated

    def timed(tasks, submit, **options):
        def submit_timed(payload):
            future = submit(payload)
            law = "kendall" if 'law = "kendall"' in payload[0] else "jkr" if 'law = "jkr"' in payload[0] else "other"
            sent = time.perf_counter() - started
            future.add_done_callback(lambda _: log.append((sent, time.perf_counter() - started, law)))
            return future

        yield from gated(tasks, submit_timed, **options)

    runner.gated = timed  # the local session looks it up at each sweep
    runner.run_sweep(load_sweep(args.sweep), args.out, progress=None)
    log.sort(key=lambda row: row[1])
    Path(f"{args.out}.timeline.json").write_text(json.dumps(log) + "\n")
    print(f"{len(log)} runs in {time.perf_counter() - started:.1f} s")
    for law in sorted({row[2] for row in log}):
        rows = [row for row in log if row[2] == law]
        print(
            f"{law:8s} {len(rows):4d} runs: the first done at {rows[0][1]:6.1f} s (submitted at {rows[0][0]:5.1f} s), "
            f"the rest from {min(r[0] for r in rows[1:]) if rows[1:] else float('nan'):6.1f} s to {rows[-1][1]:6.1f} s"
        )


if __name__ == "__main__":  # the workers are spawned: they import this module, and must not run it
    main()
