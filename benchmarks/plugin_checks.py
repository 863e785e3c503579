"""What the numpy engine's plugin checks cost (fibrillar.plugins.faults): fig5-jkr on the numpy engine,
with its law and surface checks on and off alternately in one process, CPU time (the machine is shared:
wall time moves by more than the checks do).

    python benchmarks/plugin_checks.py              # 250 fibres, six pairs
    python benchmarks/plugin_checks.py --fibres 40 --pairs 3
"""

from __future__ import annotations

import argparse
import time
import tomllib
from pathlib import Path

import fibrillar.engine.numpy_engine as numpy_engine
from fibrillar import scene_from_dict, simulate

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fibres", type=int, default=250)
    parser.add_argument("--pairs", type=int, default=6)
    args = parser.parse_args()
    data = tomllib.loads((ROOT / "examples" / "fig5-jkr.toml").read_text())
    data["numerics"] = {"engine": "numpy"}
    data.setdefault("array", {})["count"] = args.fibres
    scene = scene_from_dict(data)
    checked = numpy_engine.CheckedLaw, numpy_engine.CheckedSurface

    def run(on: bool) -> tuple[float, dict]:
        numpy_engine.CheckedLaw, numpy_engine.CheckedSurface = checked if on else (lambda x: x, lambda x: x)
        started = time.process_time()
        summary = simulate(scene).summary
        return time.process_time() - started, summary["transitions"]

    run(True)  # warm
    on, off = [], []
    for _ in range(args.pairs):
        t_off, a = run(False)
        t_on, b = run(True)
        assert a == b, "the checks changed the run"
        off.append(t_off)
        on.append(t_on)
        print(f"unchecked {t_off:.3f} s   checked {t_on:.3f} s", flush=True)
    print(f"best: unchecked {min(off):.3f} s, checked {min(on):.3f} s, +{100 * (min(on) / min(off) - 1):.1f} %")


if __name__ == "__main__":
    main()
