"""Rough surfaces on the compiled engine: a self-affine profile against a sinusoid of the same rms slope.

    python benchmarks/surfaces.py              # 250 fibres, both tips, 3 realisations (~2 min)
    python benchmarks/surfaces.py --repeat 3
    python benchmarks/surfaces.py --bounds     # what the kernel's bounds and the side-contact sampling buy
    python benchmarks/surfaces.py --local      # the bounds over each shaft's stretch against the global ones

The self-affine profile is the issue's: rms height 1 um, H = 0.8, cut-offs 0.5 and 50 um (spacing
62.5 nm). The sinusoid has its rms slope and its rms height (A/2 = sqrt(2) h_rms, lambda =
2 pi h_rms / rms slope). Times are warm (each scene has run once, so compilation is not counted),
the best of ``--repeat``, events not kept (``[output] events = "none"``), in wall time and in this
process's CPU time. Prints a Markdown table for docs/performance.md.
"""

from __future__ import annotations

import argparse
import math
import platform
import time

import numba
import numpy as np

from fibrillar.engine.select import simulate
from fibrillar.physics import roughness as R
from fibrillar.scene.files import scene_from_dict
from fibrillar.scene.rough import SelfAffine

SELF_AFFINE = {"kind": "self_affine", "rms_height": 1e-6, "hurst": 0.8, "short_cutoff": 0.5e-6, "long_cutoff": 50e-6}
TIPS = {"jkr": {"law": "jkr"}, "kendall": {"law": "kendall"}}


def timed(data: dict, repeat: int) -> tuple[float, float, dict]:
    scene = scene_from_dict(data)
    simulate(scene)  # warm
    wall, cpu, summary = math.inf, math.inf, {}
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        summary = simulate(scene).summary
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu, summary


def scene(tip: str, surface: dict, seed: int, **extra) -> dict:
    return {"seed": seed, "tip": TIPS[tip], "surface": surface, "output": {"events": "none"}, **extra}


def bounds(repeat: int, quick: bool = False) -> None:
    """The JKR self-affine scene (seed 1) with the kernel's bounds removed or replaced, and with side contact
    sampled at multiples of the short cut-off: where its time goes. The replaced bounds are NOT proven (a
    wrong bound can miss a side contact): they show what a tighter, local bound would buy, nothing else."""
    from fibrillar.scene import rough

    data = scene("jkr", SELF_AFFINE, 1)
    kernel, feature = rough.PeriodicSampled.kernel, rough.SelfAffine.feature_length
    print("\n| JKR, self-affine, seed 1 | CPU (s) | max adhesion (nN) |")
    print("| --- | ---: | ---: |")
    cases = [
        ("the proven bounds, global and over each shaft's stretch", {}, 1),
        ("the global bounds only (steepest segment 1.36)", {"bounds": None}, 1),
        ("no slope bound", {"slope_max": math.inf}, 1),
        ("no bounds", {"slope_max": math.inf, "height_min": -math.inf, "height_max": math.inf}, 1),
        ("slope bound 0.5 (NOT proven)", {"slope_max": 0.5}, 1),
        ("side contact sampled at 2 x the short cut-off", {}, 2),
        ("side contact sampled at 4 x the short cut-off", {}, 4),
    ]
    if quick:  # the first two: what the local bounds buy
        cases = cases[:2]
    try:
        for label, change, factor in cases:
            rough.PeriodicSampled.kernel = lambda self, c=change: kernel(self)._replace(**c)
            rough.SelfAffine.feature_length = property(lambda self, f=factor: f * self.params.short_cutoff)
            _, cpu, summary = timed(data, repeat)
            print(f"| {label} | {cpu:.3f} | {summary['max_adhesion'] * 1e9:.2f} |", flush=True)
    finally:
        rough.PeriodicSampled.kernel, rough.SelfAffine.feature_length = kernel, feature


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--side-contact-off", action="store_true", help="also time every scene without side contact")
    parser.add_argument("--bounds", action="store_true", help="only the experiment on the bounds (see bounds())")
    parser.add_argument("--local", action="store_true", help="--bounds' first two cases: what the local bounds buy")
    args = parser.parse_args()
    print(f"# numpy {np.__version__}, numba {numba.__version__}, Python {platform.python_version()}")
    if args.bounds or args.local:
        bounds(args.repeat, quick=args.local)
        return
    print("\n| tip | surface | seed | events | wall (s) | CPU (s) | ratio to the sinusoid |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for tip in TIPS:
        for seed in args.seeds:
            params = scene_from_dict(scene(tip, SELF_AFFINE, seed)).surface
            line = SelfAffine(params).line
            slope = R.rms_slope(line.y[:-1], line.spacing, periodic=True)
            wavelength = 2 * math.pi * params.rms_height / slope
            wave = {"kind": "sinusoid", "amplitude": 2 * math.sqrt(2) * params.rms_height, "wavelength": wavelength}
            variants = [({}, "")]
            if args.side_contact_off:
                variants.append(({"effects": {"side_contact": False}}, ", side contact off"))
            for extra, label in variants:
                t_w, c_w, s_w = timed(scene(tip, wave, seed, **extra), args.repeat)
                t_s, c_s, s_s = timed(scene(tip, SELF_AFFINE, seed, **extra), args.repeat)
                for name, t, c, s, ratio in (
                    (f"sinusoid, lambda {wavelength * 1e6:.3g} um{label}", t_w, c_w, s_w, ""),
                    (f"self-affine (rms slope {slope:.3f}){label}", t_s, c_s, s_s, f"{c_s / c_w:.2f}x (CPU)"),
                ):
                    events = sum(s["transitions"].values())
                    print(f"| {tip} | {name} | {seed} | {events:,} | {t:.3f} | {c:.3f} | {ratio} |", flush=True)


if __name__ == "__main__":
    main()
