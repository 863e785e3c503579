"""How often the rules call each of a scene's parts' functions: what a call through a function pointer costs
a run (docs/performance.md, "One compilation of the rules for every law and surface").

    python benchmarks/part_calls.py examples/fig5-jkr.toml --count 25

The rules run as Python (``[numerics] engine = "python"``), with the bound copy's kernel names wrapped by
counters; the counts scale with the fibres.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
import tomllib

from fibrillar import scene_from_dict
from fibrillar.engine.compiled.driver import Simulator
from fibrillar.scene.assembly import assemble

KERNELS = ("k_height", "k_slope", "k_bounds", "k_hold_margin", "k_slide_floor", "k_shear_limits", "k_tip_state")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--count", type=int, default=25, help="fibres (default 25)")
    args = parser.parse_args()
    with open(args.scene, "rb") as fh:
        data = tomllib.load(fh)
    data.setdefault("array", {})["count"] = args.count
    data.setdefault("numerics", {})["engine"] = "python"
    simulator = Simulator(assemble(scene_from_dict(data)))
    rules = sys.modules[simulator.steps.r.__name__]
    counts: collections.Counter[str] = collections.Counter()

    def counted(name: str):  # type: ignore[no-untyped-def]
        function = getattr(rules, name)

        def call(*a):  # type: ignore[no-untyped-def]
            counts[name] += 1
            return function(*a)

        return call

    for name in KERNELS:
        setattr(rules, name, counted(name))
    started = time.perf_counter()
    simulator.run()
    print(f"{args.count} fibres, {time.perf_counter() - started:.1f} s as Python")
    for name in KERNELS:
        print(f"  {name:16s} {counts[name]:>10,d}")


if __name__ == "__main__":
    main()
