"""Measured accuracy of the foundation's closed forms (the numbers in docs/validation.md).

Run: python benchmarks/accuracy.py

1. force = -grad U: the largest relative gap between the analytic tip force and
   central differences of the energy, over random fibres and deflections.
2. Kendall eq. 4.3: the relative error of the printed form against the stable one,
   for Table 1 values and for the stiffest strip a scene allows.
3. The sampled surface: the observed order of convergence to the analytic sinusoid as e halves.
"""

from __future__ import annotations

import math

import numpy as np

from fibrillar.physics.fibre import PseudoRigidFibre
from fibrillar.physics.surface import Sinusoid, SinusoidParams
from fibrillar.scene.models import FibreConfig


def force_vs_energy(samples: int = 2000) -> float:
    rng = np.random.default_rng(0)
    n = samples
    fibres = PseudoRigidFibre(
        np.zeros(n), np.zeros(n), rng.uniform(10e-6, 30e-6, n), rng.uniform(0.5, 2.6, n), FibreConfig()
    )
    x0, y0 = fibres.rest_tips()
    x, y = x0 + rng.uniform(-2e-6, 2e-6, n), y0 + rng.uniform(-2e-6, 2e-6, n)
    h = 1e-12
    fx, fy = fibres.tip_force(x, y)
    gx = (fibres.energy(x + h, y) - fibres.energy(x - h, y)) / (2 * h)
    gy = (fibres.energy(x, y + h) - fibres.energy(x, y - h)) / (2 * h)
    return float(np.max(np.hypot(fx + gx, fy + gy) / np.hypot(fx, fy)))


def kendall_printed_error() -> list[tuple[str, float, float]]:
    import fibrillar_kendall as module

    rows = []
    for label, args in (("Table 1", (0.03, 200e-9, 10e-9, 1e9)), ("stiffest allowed", (1e-6, 200e-9, 1e-3, 1e13))):
        alpha = np.linspace(0, math.pi, 10_001)
        stable = module.kendall_peel_force(alpha, *args)
        printed = module.kendall_peel_force_printed(alpha, *args)
        rel = np.abs(printed - stable) / stable
        rows.append((label, float(rel[alpha <= math.pi / 2].max()), float(rel.max())))
    return rows


def sampled_convergence() -> tuple[list[float], float]:
    exact = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=5e-6))
    x = np.linspace(-4e-6, 4e-6, 4001)
    errors = []
    for e in (80e-9, 40e-9, 20e-9, 10e-9, 5e-9):
        errors.append(np.abs(exact.sampled(-5e-6, 5e-6, e).height(x) - exact.height(x)).max())
    errors = np.array(errors)
    return list(np.log2(errors[:-1] / errors[1:])), float(errors[-1])


def main() -> None:
    print(f"force = -grad U, largest relative gap to central differences: {force_vs_energy():.1e}")
    for label, low, high in kendall_printed_error():
        print(f"Kendall eq. 4.3 as printed vs stable ({label}): {low:.1e} up to 90 deg, {high:.1e} up to 180 deg")
    rates, finest = sampled_convergence()
    print("sampled sinusoid (A 2 um, lambda 5 um), order as e halves 80 -> 5 nm:", " ".join(f"{r:.2f}" for r in rates))
    print(f"sampled sinusoid, largest height error at e = 5 nm: {finest:.2g} m")


if __name__ == "__main__":
    main()
