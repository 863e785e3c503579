"""What ``fibrillar run`` costs a user once the engine is cached: the whole process, and where its time goes.

    python benchmarks/startup.py                      # examples/fig5-jkr.toml: whole process x 10, breakdown x 3
    python benchmarks/startup.py --repeat 20 --scene examples/fig5-kendall.toml
    python benchmarks/startup.py --python OTHER/bin/python   # another install (a base checkout, a user's venv)

The whole process is ``fibrillar run SCENE -o DIR --overwrite --quiet`` (``python -c`` running what the
``fibrillar`` script runs) in a fresh process, its output discarded; each is timed by wall clock and by its
CPU time (user + system of the child, ``resource.getrusage``), which a shared machine does not inflate as it
does the wall time. ``PYTHONDONTWRITEBYTECODE`` is removed from the children's environment (an install
compiles its modules' bytecode; without it every module is compiled from source at every start, which cost
0.45 s of CPU here: ``--keep-env`` keeps it). The first run fills the engine cache (``$FIBRILLAR_CACHE_DIR``,
as set: use your own) and is not counted. The breakdown runs the same steps as ``fibrillar run`` one by one in
a fresh process and reads ``time.process_time`` between them: importing the command, reading the scene,
building the simulator (assembling the scene, binding the engine, loading the parts' and the engine's machine
code), simulating, and writing the folder (the summary, the trace, the event log, the figure). Every figure is
printed with the load average beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: what the ``fibrillar`` console script runs
_SCRIPT = """
import sys
try:
    from fibrillar.console import entry
except ImportError:  # before the console module (a base checkout)
    try:
        from fibrillar.cli import entry
    except ImportError:  # before the console script ended the process at once
        from fibrillar.cli import main
        entry = lambda: sys.exit(main())
entry()
"""

#: the steps of fibrillar run (cli._run), timed one by one in a fresh process
_BREAKDOWN = """
import gc, json, os, sys, time
try:  # the process set up as the console script sets it up (fibrillar.console), where it does
    from fibrillar import console
    os.environ.setdefault("OPENBLAS_THREAD_TIMEOUT", console.BLAS_THREAD_TIMEOUT)
    gc.disable()
    console._held = True
except ImportError:  # a base checkout
    console = None
t = [time.process_time()]
import fibrillar.cli
t.append(time.process_time())
from pathlib import Path
from fibrillar.engine.observers import default_observers
from fibrillar.engine.select import Simulator
from fibrillar.outdir import RunFolder
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import load_scene
scene = load_scene(Path(sys.argv[1]))
t.append(time.process_time())
parts = assemble(scene)
simulator = Simulator(parts, observers=default_observers(scene))
if console is not None:  # fibrillar run ends its start-up as the run starts
    console.started()
t.append(time.process_time())
result = simulator.run()
t.append(time.process_time())
with RunFolder(sys.argv[2], overwrite=True) as folder:
    names = result.write_files(folder.path, plot=False)
    t.append(time.process_time())
    if sys.argv[3] == "plot":
        from fibrillar.figures import ldp_figure, save
        t.append(time.process_time())
        save(ldp_figure(result), folder.path / "ldp.png")
    else:
        t.append(time.process_time())
    t.append(time.process_time())
    folder.commit()
t.append(time.process_time())
modules = sorted(m for m in sys.modules if m.split(".")[0] in ("matplotlib", "scipy", "pydantic", "numba"))
tops = sorted({m.split(".")[0] for m in modules})
print(json.dumps({"t": t, "modules": tops}))
"""

STAGES = (
    "import fibrillar.cli",
    "read the scene",
    "assemble, bind and load the engine",
    "simulate",
    "summary, trace, event log",
    "import matplotlib (figures)",
    "draw and save ldp.png",
    "manifest",
)


def load() -> str:
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def child(argv: list[str], env: dict) -> tuple[float, float, str]:
    """(wall, CPU user + system, stdout) of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}):\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default=str(ROOT / "examples" / "fig5-jkr.toml"))
    parser.add_argument("--repeat", type=int, default=10, help="whole-process runs (default 10)")
    parser.add_argument("--breakdown", type=int, default=3, help="breakdown runs (default 3; the best is shown)")
    parser.add_argument("--python", default=sys.executable, help="the Python of the install to time")
    parser.add_argument("--no-plot", action="store_true", help="fibrillar run --no-plot (no ldp.png)")
    parser.add_argument("--keep-env", action="store_true", help="keep PYTHONDONTWRITEBYTECODE if it is set")
    args = parser.parse_args()
    env = dict(os.environ)
    if not args.keep_env:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
    out = Path(tempfile.mkdtemp(prefix="fibrillar-startup-")) / "run"
    run = [args.python, "-c", _SCRIPT, "run", args.scene, "-o", str(out), "--overwrite", "--quiet"]
    if args.no_plot:
        run.append("--no-plot")
    child(run, env)  # fills the engine cache if it is empty (not counted)
    print(f"# {args.python}: fibrillar run {Path(args.scene).name}, cache warm ({env.get('FIBRILLAR_CACHE_DIR', '~')})")
    variants = [("whole process", run)]
    if not args.no_plot:  # the run's own process, which the figure's process (fibrillar.plotting) overlaps
        variants.append(("--no-plot", [*run, "--no-plot"]))
    for label, argv in variants:
        walls, cpus, loads = [], [], []
        for _ in range(args.repeat):
            wall, cpu, _ = child(argv, env)
            walls.append(wall)
            cpus.append(cpu)
            loads.append(os.getloadavg()[0])
        walls.sort()
        cpus.sort()
        middle = len(walls) // 2
        spread = f"{min(loads):.1f}-{max(loads):.1f}"
        print(f"{label}, {args.repeat} runs: wall min {walls[0]:.3f} median {walls[middle]:.3f} s; CPU (its children "
              f"included) min {cpus[0]:.3f} median {cpus[middle]:.3f} s; load average {spread}")  # fmt: skip
    best: list[float] | None = None
    modules: list[str] = []
    for _ in range(args.breakdown):
        plot = "no" if args.no_plot else "plot"
        _, _, stdout = child([args.python, "-c", _BREAKDOWN, args.scene, str(out), plot], env)
        found = json.loads(stdout.strip().splitlines()[-1])
        t = found["t"]
        spans = [b - a for a, b in zip(t, t[1:], strict=False)]
        if best is None or sum(spans) < sum(best):
            best, modules = spans, found["modules"]
    assert best is not None
    print(f"\nbreakdown (CPU s of one process, the best of {args.breakdown}; load average now {load()}):\n")
    print("| stage | CPU (s) |")
    print("| --- | ---: |")
    for stage, span in zip(STAGES, best, strict=True):
        print(f"| {stage} | {span:.3f} |")
    print(f"| **total** | **{sum(best):.3f}** |")
    print(f"\npackages imported: {', '.join(modules)}")


if __name__ == "__main__":
    main()
