"""Benchmark of the per-step building blocks: what one evaluation costs for a whole array.

Run: python benchmarks/core.py [--count 250] [--repeat 7]

Reports the best-of-repeat time per call (microseconds) of the vectorised
fibre force, the local-frame transform, each law's classification, and the
analytic surfaces, for N fibres. The simulator (next issue) calls these a few
times per step, so they bound its speed from below.
"""

from __future__ import annotations

import argparse
import platform
import timeit

import numpy as np

from fibrillar.physics.array import build_fibres
from fibrillar.physics.laws import local_components
from fibrillar.physics.surface import Sinusoid, SinusoidParams, Sphere, SphereParams
from fibrillar.plugins.registry import get_registry
from fibrillar.scene.models import ArrayConfig, FibreConfig


def best_us(fn, repeat: int) -> float:
    timer = timeit.Timer(fn)
    number, _ = timer.autorange()
    return min(timer.repeat(repeat=repeat, number=number)) / number * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=250)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()

    array = ArrayConfig(count=args.count)
    fibre = FibreConfig()
    fibres = build_fibres(array, fibre, np.random.default_rng(1))
    x0, y0 = fibres.rest_tips()
    rng = np.random.default_rng(2)
    x, y = x0 + rng.normal(0, 1e-6, args.count), y0 + rng.normal(0, 1e-6, args.count)
    fx, fy = fibres.tip_force(x, y)
    slope_angle = rng.uniform(-0.3, 0.3, args.count)
    normal, tangential = local_components(fx, fy, slope_angle)
    peel = fibres.angle(x, y) - slope_angle
    sphere, sinusoid = Sphere(SphereParams()), Sinusoid(SinusoidParams())

    rows = [
        ("fibre tip_force", lambda: fibres.tip_force(x, y)),
        ("fibre energy", lambda: fibres.energy(x, y)),
        ("fibre tip_stiffness", lambda: fibres.tip_stiffness(x, y)),
        ("local_components", lambda: local_components(fx, fy, slope_angle)),
        ("sphere height + slope", lambda: (sphere.height(x), sphere.slope(x))),
        ("sinusoid height + slope", lambda: (sinusoid.height(x), sinusoid.slope(x))),
    ]
    registry = get_registry()
    for name, entry in sorted(registry.laws.items()):
        law = entry.cls.with_defaults(fibre)
        rows.append((f"{name} classify", lambda law=law: law.classify(normal, tangential, peel)))
        rows.append((f"{name} hold_margin", lambda law=law: law.hold_margin(normal, tangential, peel)))

    print(
        f"# {args.count} fibres, best of {args.repeat}; numpy {np.__version__}, "
        f"Python {platform.python_version()}, {platform.machine()}"
    )
    print(f"{'operation':28s} {'us/call':>9s} {'ns/fibre':>9s}")
    for label, fn in rows:
        us = best_us(fn, args.repeat)
        print(f"{label:28s} {us:9.1f} {us * 1e3 / args.count:9.1f}")


if __name__ == "__main__":
    main()
