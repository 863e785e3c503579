"""What a located event costs: kernel evaluations and root-finding trials per event, counted on the rules as Python.

    NUMBA_DISABLE_JIT=1 python benchmarks/peel_cost.py                      # 3 fibres of fig5-kendall (~30 s)
    NUMBA_DISABLE_JIT=1 python benchmarks/peel_cost.py --scene examples/sinusoid-kendall.toml --fibres 2

A spatula peels and re-engages every ~2 nm of drag, so a spatula run's time is that of its peel cycles (two
located events each: the peel, found by the held tip's search, and the re-engagement, by the swing-back's).
With ``NUMBA_DISABLE_JIT=1`` the bound rules run as Python (docs/model.md 9.12a), so cProfile counts every call
of the fibre's ``tip_state`` and the law's ``hold_margin``; the searches are counted by wrapping
``illinois.start`` and ``illinois.update`` (each trial is one update), grouped by the rule that searches.
The counts do not depend on the machine; the run is ~1000 times slower than compiled, so a few fibres only.
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import pstats
import sys
import tomllib
from pathlib import Path

import numpy as np

from fibrillar.engine.compiled import illinois as il
from fibrillar.engine.select import simulate
from fibrillar.physics.scalar import jit_disabled
from fibrillar.scene.files import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]
COUNTED = ("tip_state", "hold_margin", "slide_floor", "shear_limits", "tip_at", "_swing_tip_gap")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", type=Path, default=ROOT / "examples" / "fig5-kendall.toml")
    parser.add_argument("--fibres", type=int, default=3)
    args = parser.parse_args()
    if not jit_disabled():
        sys.exit("run with NUMBA_DISABLE_JIT=1: the counts need the rules as Python")
    data = tomllib.loads(args.scene.read_text())
    data.setdefault("array", {})["count"] = args.fibres
    scene = scene_from_dict(data)

    searches: list[tuple[str, int]] = []  # (the rule that searched, its trials)
    start, update = il.start, il.update

    def counted_start(a, b, fa, fb):
        searches.append((sys._getframe(1).f_code.co_name, 0))
        return start(a, b, fa, fb)

    def counted_update(st, x, fx, ftol, either_side):
        name, trials = searches[-1]
        searches[-1] = (name, trials + 1)
        return update(st, x, fx, ftol, either_side)

    il.start, il.update = counted_start, counted_update
    profile = cProfile.Profile()
    try:
        profile.enable()
        result = simulate(scene)
        profile.disable()
    finally:
        il.start, il.update = start, update
    events = sum(result.summary["transitions"].values())
    print(f"{args.scene.name}, {args.fibres} fibres: {events:,} events {result.summary['transitions']}\n")
    calls: collections.Counter[str] = collections.Counter()
    for (_, _, name), (_, ncalls, *_) in pstats.Stats(profile).stats.items():  # type: ignore[attr-defined]
        calls[name] += ncalls
    print("| function | calls | per event |")
    print("| --- | ---: | ---: |")
    for name in COUNTED:
        print(f"| `{name}` | {calls[name]:,} | {calls[name] / events:.3f} |")
    print("\n| search (rule) | searches | trials | trials per search | per event |")
    print("| --- | ---: | ---: | ---: | ---: |")
    by_rule: dict[str, list[int]] = collections.defaultdict(list)
    for name, trials in searches:
        by_rule[name].append(trials)
    for name, trials in sorted(by_rule.items()):
        t = np.array(trials)
        print(f"| {name} | {t.size:,} | {t.sum():,} | {t.mean():.2f} | {t.sum() / events:.3f} |")


if __name__ == "__main__":
    main()
