"""What a backing free to turn costs (docs/performance.md): examples/protocols/gimbal.toml, fixed and free.

    python benchmarks/gimbal.py
    python benchmarks/gimbal.py --fibres 250

Runs the example (identical vertical JKR fibres on a backing tilted by 0.5 deg, pressed to 1 uN under
force control, then pulled off) with ``rotation = "fixed"`` and ``"free"``, warm, and prints each run's CPU
time (best of ``--repeat``), its trials and committed steps, and its pull-off force.
"""

from __future__ import annotations

import argparse
import copy
import time
import tomllib
from pathlib import Path

from fibrillar.engine.select import simulate
from fibrillar.scene.files import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fibres", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    data = tomllib.loads((ROOT / "examples" / "protocols" / "gimbal.toml").read_text())
    data["array"]["count"] = args.fibres
    data["output"] = {"events": "none"}
    for rotation in ("fixed", "free"):
        scene = copy.deepcopy(data)
        scene["path"]["rotation"] = rotation
        if rotation == "fixed":
            scene["path"].pop("pivot", None)
        scene = scene_from_dict(scene)
        simulate(scene)  # compiled (or loaded) before timing
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.process_time()
            result = simulate(scene)
            best = min(best, time.process_time() - t0)
        print(
            f"{args.fibres} fibres, rotation = {rotation!r}: {best:.3f} s CPU, {result.summary['protocol']['trials']} "
            f"trials, {result.summary['steps']} steps, pull-off {result.summary['max_adhesion'] * 1e9:.1f} nN"
        )


if __name__ == "__main__":
    main()
