"""The engine's speed: the rules compiled and run as Python, scaling with the array, memory, effects off.

    python benchmarks/engines.py            # everything (~6 min: the rules as Python are the slow part)
    python benchmarks/engines.py --quick    # the compiled figures, as Python on the one-fibre scene only

The Python column is what a part numba cannot compile costs (``[numerics] engine = "python"``: the same
rules, uncompiled; docs/model.md 9.12a). Prints Markdown tables for docs/performance.md. Times are warm
(each scene has run once before it is timed, so compilation is not counted),
in one process, of ``simulate`` with the scene's events kept; the best of
``--repeat`` runs, in wall time and in this process's CPU time (on a shared machine the wall time
includes the other processes' share). Peak memory is the resident set of a fresh process that
runs one scene (``VmHWM``), so it includes Python, numpy and numba.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numba
import numpy as np

from fibrillar.engine.select import simulate
from fibrillar.scene.files import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]


def load(name: str, **tables) -> dict:
    data = tomllib.loads((ROOT / "examples" / name).read_text())
    for table, values in tables.items():
        data.setdefault(table, {}).update(values)
    return data


def timed(data: dict, repeat: int) -> tuple[float, dict, float]:
    """(best wall time, the summary, best CPU time of this process), s: on a shared machine the CPU
    time is what the run itself cost, the wall time also what the other processes took."""
    scene = scene_from_dict(data)
    simulate(scene)  # warm: compile (or load from the cache) first
    best, cpu, summary = float("inf"), float("inf"), {}
    for _ in range(repeat):
        started, c0 = time.perf_counter(), time.process_time()
        summary = simulate(scene).summary
        best = min(best, time.perf_counter() - started)
        cpu = min(cpu, time.process_time() - c0)
    return best, summary, cpu


def engine(data: dict, name: str) -> dict:
    return {**data, "numerics": {**data.get("numerics", {}), "engine": name}}


def speed(quick: bool, repeat: int) -> None:
    print("\n### Speed: the examples (250 fibres, 60 um at 10 nm: 6000 steps), warm, best of", repeat, "\n")
    print("| scene | events | as Python (s) | compiled (s) | compiled CPU (s) | ratio | same transitions |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
    cases = [
        ("fig5-jkr.toml", load("fig5-jkr.toml")),
        ("fig5-kendall.toml", load("fig5-kendall.toml")),
        ("sinusoid-kendall.toml", load("sinusoid-kendall.toml")),
        ("one fibre, fig5-jkr", load("fig5-jkr.toml", array={"count": 1})),
        ("fig5-jkr, side contact off", load("fig5-jkr.toml", effects={"side_contact": False})),
        ("sinusoid-kendall, side contact off", load("sinusoid-kendall.toml", effects={"side_contact": False})),
    ]
    for label, data in cases:
        t_c, s_c, cpu = timed(engine(data, "compiled"), repeat)
        assert s_c["engine"] == "compiled"
        events = sum(s_c["transitions"].values())
        if "kendall" in label or (quick and "one fibre" not in label):  # as Python: hours for 1.8 M events
            print(f"| {label} | {events:,} | – | {t_c:.3f} | {cpu:.3f} | – | – |")
        else:
            t_n, s_n, _ = timed(engine(data, "python"), 1)
            same = "yes" if s_n["transitions"] == s_c["transitions"] else "no"
            print(f"| {label} | {events:,} | {t_n:.2f} | {t_c:.3f} | {cpu:.3f} | {t_n / t_c:.0f}x | {same} |")
        sys.stdout.flush()


def scaling(quick: bool, repeat: int) -> None:
    print("\n### Cost against the number of fibres (fig5-jkr as it is, N fibres at its 3 um pitch; events not kept)\n")
    print("| fibres | compiled (s) | compiled CPU (s) | per fibre (ms) | as Python (s) |")
    print("| ---: | ---: | ---: | ---: | ---: |")
    counts = [10, 100, 1000, 10_000] if quick else [10, 30, 100, 300, 1000, 3000, 10_000]
    for n in counts:
        data = load("fig5-jkr.toml", array={"count": n}, output={"events": "none"})
        t_c, _, cpu = timed(engine(data, "compiled"), repeat if n <= 1000 else 1)
        t_n = ""
        if n <= (10 if quick else 100):
            t_n = f"{timed(engine(data, 'python'), 1)[0]:.2f}"
        print(f"| {n:,} | {t_c:.3f} | {cpu:.3f} | {1e3 * t_c / n:.3f} | {t_n} |")
        sys.stdout.flush()


_CHILD = """
import json, sys
from fibrillar.scene.files import scene_from_dict
from fibrillar.engine.select import simulate
data = json.loads(sys.argv[1])
summary = simulate(scene_from_dict(data)).summary
# VmHWM, the peak resident set of this process's memory (getrusage's maxrss survives exec on Linux,
# so it would report the parent's peak)
peak = next(int(line.split()[1]) for line in open("/proc/self/status") if line.startswith("VmHWM:"))
print(json.dumps({"rss_mb": peak / 1024, "events": sum(summary["transitions"].values())}))
"""


def memory() -> None:
    print("\n### Peak memory of one run (fig5-kendall, 250 fibres; resident set of a fresh process)\n")
    print("| engine | [output] events | events | peak RSS (MB) |")
    print("| --- | --- | ---: | ---: |")
    for name in ("compiled",):
        for keep in ("all", "none"):
            data = engine(load("fig5-kendall.toml", output={"events": keep}), name)
            out = subprocess.run(
                [sys.executable, "-c", _CHILD, json.dumps(data)], capture_output=True, text=True, check=True
            )
            got = json.loads(out.stdout.strip().splitlines()[-1])
            print(f"| {name} | {keep} | {got['events']:,} | {got['rss_mb']:.0f} |")
            sys.stdout.flush()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the compiled rows, as Python on one fibre only")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case (the best is shown)")
    parser.add_argument("--memory-only", action="store_true", help="only the peak-memory table")
    args = parser.parse_args()
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"{platform.machine()}, {platform.processor() or 'cpu'}"
    )
    if not args.memory_only:
        speed(args.quick, args.repeat)
        scaling(args.quick, args.repeat)
    if not args.quick:
        memory()


if __name__ == "__main__":
    main()
