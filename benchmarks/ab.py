"""Two checkouts side by side: each scene warm, in a fresh process per round, the trees alternating.

    git worktree add --detach ../base COMMIT
    python benchmarks/ab.py --base ../base examples/fig5-kendall.toml examples/sinusoid-kendall.toml --rounds 4

Each round runs every scene once on each tree (this checkout, as installed, and ``--base``, through ``PYTHONPATH``
to its ``src`` and its bundled plugins' sources, with an engine cache of its own), in alternating order, and prints
the best wall time of ``--repeat`` runs after a warm-up run. On a shared machine a single pair of figures means
little: read the rounds side by side (docs/performance.md).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_TIMED = r"""
import sys, time, tomllib
from pathlib import Path
from fibrillar.engine.select import simulate
from fibrillar.scene.files import scene_from_dict
path = Path(sys.argv[1])
scene = scene_from_dict(tomllib.loads(path.read_text()), base_dir=str(path.parent))
simulate(scene)  # the engine compiled or loaded, the caches warm
best = float("inf")
for _ in range(int(sys.argv[2])):
    started = time.perf_counter()
    simulate(scene)
    best = min(best, time.perf_counter() - started)
print(best)
"""


def environment(base: Path | None, cache: Path, threads: str | None) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # an install writes bytecode
    if base is not None:
        paths = [base / "src", *sorted((base / "plugins").glob("*/src"))]
        env["PYTHONPATH"] = os.pathsep.join(str(p) for p in paths)
        env["FIBRILLAR_CACHE_DIR"] = str(cache)
    if threads:
        env["FIBRILLAR_THREADS"] = threads
    return env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="+")
    parser.add_argument("--base", type=Path, required=True, help="the other checkout (a git worktree)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=3, help="timed runs per process (the best is kept)")
    parser.add_argument("--threads", help="FIBRILLAR_THREADS for both")
    args = parser.parse_args()
    cache = Path(tempfile.gettempdir()) / f"fibrillar-ab-{args.base.resolve().name}"
    trees = {
        "this": environment(None, cache, args.threads),
        "base": environment(args.base.resolve(), cache, args.threads),
    }
    times: dict[tuple[str, str], list[float]] = {}
    for round_ in range(args.rounds):
        for scene in args.scenes:
            for name in ("this", "base") if round_ % 2 == 0 else ("base", "this"):
                argv = [sys.executable, "-c", _TIMED, str(Path(scene).resolve()), str(args.repeat)]
                done = subprocess.run(argv, env=trees[name], capture_output=True, text=True, check=True)
                times.setdefault((scene, name), []).append(float(done.stdout.split()[-1]))
    print(f"best of {args.repeat} warm runs, s, {args.rounds} rounds; base = {args.base}")
    print("| scene | base | this |\n| --- | ---: | ---: |")
    for scene in args.scenes:
        cells = [", ".join(f"{t:.3f}" for t in times[(scene, name)]) for name in ("base", "this")]
        print(f"| {Path(scene).name} | {cells[0]} | {cells[1]} |")


if __name__ == "__main__":
    main()
