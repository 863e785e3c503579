"""The cost of effects written as parts (fibrillar.physics.effect) on the compiled engine.

    python benchmarks/effects.py [--repeat 5]

For fig5-jkr and fig5-kendall: the scene as it is (no effect: the law's calls bound as they were), with the
wear effect of examples/plugins/fibrillar-wear at f = 0 (every law call scaled by the fibre's law scale, 1:
the same physics, bit for bit), and with f = 0.1. Then an effect numba cannot compile (its rules run in
Python) against the same effect compiled, on fig5-jkr with 10 fibres. Times are warm (each case has run
once before it is timed), the best of --repeat, wall and this process's CPU time. Prints Markdown for
docs/performance.md.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from fibrillar import scalar
from fibrillar.engine.select import Simulator
from fibrillar.plugins.registry import Entry, build_registry
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples" / "plugins" / "fibrillar-wear" / "src"))
from fibrillar_wear import Wear  # noqa: E402


class Uncompiled(Wear):
    """The wear effect with an on_transition numba cannot compile without reference counting (a list)."""

    name = "uncompiled"

    @scalar
    def on_transition(c, state, before, after, cause):
        changed = [before, after]
        if cause == 2.0 and len(changed) == 2:
            state[0] += 1.0
            state[1] *= c.kept


def registry():
    built = build_registry()
    for cls in (Wear, Uncompiled):
        built.effects[cls.name] = Entry(cls.name, cls, "benchmarks", "benchmarks")
    return built


def load(name: str, **tables) -> dict:
    data = tomllib.loads((ROOT / "examples" / name).read_text())
    for table, values in tables.items():
        data.setdefault(table, {}).update(values)
    return data


def timed(reg, data: dict, repeat: int) -> tuple[float, float, object]:
    parts = assemble(scene_from_dict(data, registry=reg), reg)
    engine = Simulator(parts)
    result = engine.run()  # warm: compile, or load from the disk cache
    wall, cpu = float("inf"), float("inf")
    for _ in range(repeat):
        started, c0 = time.perf_counter(), time.process_time()
        result = engine.run()
        wall, cpu = min(wall, time.perf_counter() - started), min(cpu, time.process_time() - c0)
    return wall, cpu, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per case (the best is shown)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)
    reg = registry()
    print("\n### Effects as parts: the cost of a per-fibre law scale (warm, best of", args.repeat, ")\n")
    print("| scene | effects | wall (s) | CPU (s) | CPU vs none | events as with none |")
    print("| --- | --- | ---: | ---: | ---: | --- |")
    for scene in ("fig5-jkr.toml", "fig5-kendall.toml"):
        base = None
        for label, effects in (("none", {}), ("wear, f = 0", {"wear": {"fraction": 0.0}}),
                               ("wear, f = 0.1", {"wear": {"fraction": 0.1}})):  # fmt: skip
            data = load(scene)
            if effects:
                data["effects"] = {**data.get("effects", {}), **effects}
            wall, cpu, result = timed(reg, data, args.repeat)
            if base is None:
                base = (cpu, result.events)
            same = "yes" if np.array_equal(result.events, base[1]) else "no"
            print(f"| {scene} | {label} | {wall:.3f} | {cpu:.3f} | {cpu / base[0]:.3f} | {same} |")
            sys.stdout.flush()
    print("\n### An effect numba cannot compile: the rules in Python (fig5-jkr, 10 fibres, warm)\n")
    print("| effect | wall (s) | CPU (s) | slower |")
    print("| --- | ---: | ---: | ---: |")
    fast = None
    for name in ("wear", "uncompiled"):
        data = load("fig5-jkr.toml", array={"count": 10})
        data["effects"] = {**data.get("effects", {}), name: {"fraction": 0.1}}
        wall, cpu, _ = timed(reg, data, 1 if name == "uncompiled" else args.repeat)
        fast = fast or cpu
        print(f"| {name} ({'Python' if name == 'uncompiled' else 'compiled'}) | {wall:.3f} | {cpu:.3f} | "
              f"{cpu / fast:.0f}x |")  # fmt: skip
        sys.stdout.flush()


if __name__ == "__main__":
    main()
