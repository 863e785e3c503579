"""What accuracy costs in time: the simulator's speed and its error against a refined reference.

    python benchmarks/simulator.py            # speed of the examples + accuracy/cost table (~15 min)
    python benchmarks/simulator.py --quick    # fewer fibres and steps (~3 min)

Prints Markdown tables for docs/performance.md. Speed is the wall time of
``simulate`` (assembly included, files not written) on this machine; the error
is relative to the continuous scheme at the finest step, for the same scene.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from fibrillar.engine.select import simulate
from fibrillar.scene.files import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]


def load(name: str) -> dict:
    return tomllib.loads((ROOT / "examples" / name).read_text())


def run(data: dict) -> tuple[dict, float]:
    started = time.perf_counter()
    result = simulate(scene_from_dict(data))
    return result.summary, time.perf_counter() - started


def speed(quick: bool) -> None:
    print("\n### Speed of the example scenes (250 fibres, the full 60 um path at 10 nm: 6000 steps)\n")
    print("| scene | law | wall time (s) | events | events per second |")
    print("| --- | --- | ---: | ---: | ---: |")
    names = ["fig5-jkr.toml", "fig5-kendall.toml"] + ([] if quick else ["sinusoid-kendall.toml"])
    for name in names:
        data = load(name)
        summary, wall = run(data)
        events = sum(summary["transitions"].values())
        print(f"| {name} | {data['tip']['law']} | {wall:.1f} | {events} | {events / wall:,.0f} |")
        sys.stdout.flush()


def accuracy(quick: bool) -> None:
    count = 30 if quick else 100
    print(f"\n### Accuracy against cost ({count} fibres of the Fig. 5 scenes, sphere, theta0 = 51 deg, Delta = 2 um)\n")
    print("Error: |value - reference| / |reference|, reference = continuous scheme at 1.25 nm.\n")
    print("| law | scheme | i (nm) | e (nm) | wall (s) | max adhesion (nN) | error | mean normal, drag (nN) | error |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    continuous = [40e-9, 20e-9, 10e-9, 5e-9] if quick else [80e-9, 40e-9, 20e-9, 10e-9, 5e-9, 2.5e-9]
    paper = [(10e-9, 5e-9), (5e-9, 2.5e-9)] if quick else [(10e-9, 5e-9), (5e-9, 2.5e-9), (2.5e-9, 1.25e-9)]
    for law in ("jkr", "kendall"):
        data = load(f"fig5-{law}.toml")
        data["array"]["count"] = count
        data["numerics"] = {"step": 1.25e-9}
        ref, ref_wall = run(data)
        rows = [("continuous", 1.25e-9, None, ref, ref_wall)]
        for step in continuous:
            data["numerics"] = {"step": step}
            rows.append(("continuous", step, None, *run(data)))
        for step, spacing in paper:
            data["numerics"] = {"scheme": "paper", "step": step, "surface_spacing": spacing}
            rows.append(("paper", step, spacing, *run(data)))
        for scheme, step, spacing, summary, wall in rows:
            cells = []
            for key in ("max_adhesion", "mean_normal_drag"):
                value, reference = summary[key], ref[key]
                cells += [f"{value * 1e9:.2f}", f"{abs(value - reference) / abs(reference):.1e}"]
            e = "" if spacing is None else f"{spacing * 1e9:g}"
            print(f"| {law} | {scheme} | {step * 1e9:g} | {e} | {wall:.1f} | " + " | ".join(cells) + " |")
            sys.stdout.flush()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer fibres and steps")
    args = parser.parse_args()
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}, {platform.processor()}")
    speed(args.quick)
    accuracy(args.quick)


if __name__ == "__main__":
    main()
