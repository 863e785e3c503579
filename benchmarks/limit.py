"""What a limit surface costs: 19 pull directions of 250 fibres (docs/performance.md).

    python benchmarks/limit.py                  # examples/protocols/limit-jkr.toml at 250 fibres, 2 workers
    python benchmarks/limit.py --fibres 60 --workers 1 --law kendall
    python benchmarks/limit.py --law kendall --load dead     # a dead load (docs/model.md 9.16)
    python benchmarks/limit.py --law kendall --load dead --each  # and each direction's cost, in this process

Runs ``fibrillar limit`` (fibrillar.studies.limit.run_limit) on the example's preload and drag with the
array's count set, into a fresh temporary folder (nothing resumed), on the local executor, and prints the
wall time, the CPU time of the whole limit (this process and its workers: on a machine shared with other
work the wall time is the CPU time spread over the cores it gets), the CPU time of the preload and drag alone
and of one whole direction (the 90 deg pull) run in this process, the largest tensile force and the critical
angle. With ``--each`` it first runs every direction in this process (one preload, kept between them) and
prints each one's CPU time, trials, committed steps (of them the cascades', out of equilibrium), located jumps,
how the pull ended and its largest load along the pull: where a limit's time goes.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
import tomllib
from pathlib import Path

import tomli_w

from fibrillar.engine.select import simulate
from fibrillar.physics.protocol import _PRELOADS
from fibrillar.scene.files import scene_from_dict
from fibrillar.studies.limit import SLIDE, parse_angles, run_limit

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fibres", type=int, default=250)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--law", default="jkr")
    parser.add_argument("--angles", default="0:180:10")
    parser.add_argument("--load", choices=("guided", "dead"), default="guided")
    parser.add_argument("--each", action="store_true", help="first, each direction's cost, in this process")
    args = parser.parse_args()
    data = tomllib.loads((ROOT / "examples" / "protocols" / "limit-jkr.toml").read_text())
    data["array"]["count"] = args.fibres
    data["tip"]["law"] = args.law
    angles = parse_angles(args.angles)
    with tempfile.TemporaryDirectory() as folder:
        scene = Path(folder) / "scene.toml"
        scene.write_text(tomli_w.dumps(data))
        one = {**data, "path": {**data["path"], "steps": [*data["path"]["steps"], {"move": "pull", "control": "force",
                                                                                 "until": "detached",
                                                                                 "loading": args.load}]}}  # fmt: skip
        simulate(scene_from_dict(one))  # the engine compiled (or loaded) before timing
        if args.each:
            each(data, angles, args.load)
        t0 = time.process_time()
        simulate(scene_from_dict(data))
        preload = time.process_time() - t0
        _PRELOADS.clear()  # the whole direction, its preload too
        t0 = time.process_time()
        simulate(scene_from_dict(one))
        per_direction = time.process_time() - t0
        cpu0, load0 = cpu(), os.getloadavg()[0]
        t0 = time.perf_counter()
        summary = run_limit(
            scene, Path(folder) / "limit", angles, executor="local", workers=args.workers, loading=args.load
        )
        wall = time.perf_counter() - t0
        used = cpu() - cpu0
    load = os.getloadavg()[0]
    critical = summary["critical_angle_deg"]
    errors = sum(1 for r in summary["directions"] if r["status"] != "ok")
    print(
        f"{args.fibres} {args.law} fibres, {args.load} load, {len(angles)} directions ({errors} not ok), "
        f"{args.workers} workers, load average {load0:.1f} -> {load:.1f}: {wall:.1f} s wall, "
        f"{used:.1f} s CPU; preload and drag {preload:.2f} s CPU, one whole direction (90 deg) {per_direction:.2f} s "
        f"CPU; largest tension {summary['largest_tensile_force'] * 1e6:.3f} uN, critical angle "
        + ("none" if critical is None else f"{critical:.1f} deg")
    )


def each(data: dict, angles: list[float], load: str) -> None:
    """Each direction's pull after one preload (kept between them, as a sweep worker keeps it): its cost and
    what it gave."""
    total = 0.0
    for beta in angles:
        pull = {"move": "pull", "angle_deg": beta, "control": "force", "until": "detached", "max_travel": SLIDE,
                "loading": load}  # fmt: skip
        scene = scene_from_dict({**data, "path": {**data["path"], "steps": [*data["path"]["steps"], pull]},
                                 "output": {"events": "none"}})  # fmt: skip
        t0 = time.process_time()
        report = simulate(scene).summary["protocol"]["cycles"][0]["steps"][-1]
        used = time.process_time() - t0
        total += used
        failure = report.get("failure") or {}
        largest = (failure.get("largest") or {}).get("load")
        print(
            f"{beta:5.0f} deg: {used:6.2f} s CPU, {report['trials']:7d} trials, {report['committed_steps']:5d} steps "
            f"({report.get('unbalanced_steps', 0)} in cascades), {report['jumps']:4d} jumps, "
            f"{failure.get('how', report['ended'])}, largest load "
            + ("none" if largest is None else f"{largest * 1e6:.4f} uN"),
            flush=True,
        )
    print(f"each direction in one process: {total:.1f} s CPU in all")


def cpu() -> float:
    """CPU time of this process and of its finished children (the sweep's workers), s."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


if __name__ == "__main__":
    main()
