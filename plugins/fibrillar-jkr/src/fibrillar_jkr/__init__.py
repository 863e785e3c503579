"""Hemispherical fibre tips: the linearised JKR envelope of Gillies & Fearing (2014), section 4.1.

The JKR contact area (Johnson, Kendall & Roberts 1971; eq. 4.1) is
linearised about zero load, and the interfacial shear strength times that
area gives the friction limit (Schubert et al. 2008; eq. 4.2)::

    |F_t| <= mu (F_o + F_n),      F_o   = 9/2 pi R_t W     (adhesive offset)
    F_n   >= -F_JKR,              F_JKR = 3/2 pi R_t W     (pull-off, JKR 1971)

with ``F_n`` compressive-positive. F_o is where the tangent of the JKR area at
zero load meets A = 0: with ``a^3 = (R/K)(P + 3 pi W R + sqrt(6 pi W R P + (3 pi W R)^2))``,
``A'(0)/A(0) = 2 / (9 pi W R)``, so ``A ~ F_o + P`` with F_o = 3 F_JKR. The
ratio F_o / F_JKR is a parameter (``adhesive_offset_ratio``) so that other readings
can be run: 2 is LAMMPS' granular JKR, 1 closes the friction wedge at pull-off.
Only these linearised limits are used, so
neither the Poisson ratio nor the tip modulus enters (docs/model.md §4, JKR). A tip
whose force leaves the region slides if ``F_n >= -F_JKR`` and detaches
otherwise.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydantic import Field

from fibrillar import Boundary, FibreConfig, KindParams, TipContactLaw, hookimpl, scalar

__all__ = ["JKR", "JKRParams", "JKRConstants", "jkr_pull_off_force", "jkr_adhesive_offset"]


def jkr_pull_off_force(tip_radius: float, work_of_adhesion: float) -> float:
    """F_JKR = 3/2 pi R_t W (JKR 1971; section 4.1), N."""
    return 1.5 * math.pi * tip_radius * work_of_adhesion


def jkr_adhesive_offset(tip_radius: float, work_of_adhesion: float, ratio: float = 3.0) -> float:
    """F_o = ratio F_JKR, the zero-load adhesive term of eq. 4.2 (ratio 3: 9/2 pi R_t W), N."""
    return ratio * jkr_pull_off_force(tip_radius, work_of_adhesion)


class JKRParams(KindParams):
    """Parameters of a hemispherical (JKR) tip; defaults from Table 1 and section 4.1."""

    work_of_adhesion: float = Field(0.03, ge=1e-6, le=10, description="work of adhesion W_ad, J/m^2")
    tip_radius: float = Field(150e-9, ge=1e-9, le=1e-3, description="hemispherical tip radius R_t, m")
    friction_coefficient: float = Field(
        0.2, ge=0, le=10, description="mu = tau dA_t/dF_n at zero load, eq. 4.2 (dimensionless)"
    )
    adhesive_offset_ratio: float = Field(
        3.0,
        ge=1,
        le=100,
        description="F_o / F_JKR in the friction limit mu (F_o + F_n), dimensionless: 3 is the tangent of the "
        "JKR area at zero load (eq. 4.2), 2 LAMMPS' granular JKR, 1 a wedge closing at pull-off",
    )


class JKRConstants(NamedTuple):
    """What the JKR envelope's scalar functions read: F_JKR and F_o (N) and mu."""

    pull_off: float
    adhesive_offset: float
    mu: float


class JKR(TipContactLaw):
    """Truncated friction wedge: pull-off at F_JKR, friction mu (F_o + F_n)."""

    name = "jkr"
    Params = JKRParams
    Constants = JKRConstants

    def __init__(self, params: JKRParams, fibre: FibreConfig) -> None:
        super().__init__(params, fibre)
        self.pull_off = jkr_pull_off_force(params.tip_radius, params.work_of_adhesion)
        self.adhesive_offset = jkr_adhesive_offset(
            params.tip_radius, params.work_of_adhesion, params.adhesive_offset_ratio
        )
        self.mu = params.friction_coefficient

    def constants(self) -> JKRConstants:
        return JKRConstants(self.pull_off, self.adhesive_offset, self.mu)

    @scalar
    def hold_margin(c: JKRConstants, normal: float, tangential: float, peel_angle: float) -> float:
        """min(F_n + F_JKR, mu (F_o + F_n) - |F_t|): pull-off (JKR 1971) and friction (eq. 4.2)."""
        friction = c.mu * (c.adhesive_offset + normal) - abs(tangential)
        return min(normal + c.pull_off, friction)

    @scalar
    def slide_floor(c: JKRConstants, peel_angle: float) -> float:
        """-F_JKR (section 4.1)."""
        return -c.pull_off

    @scalar
    def shear_limits(c: JKRConstants, normal: float, peel_angle: float) -> tuple[float, float]:
        """-+ mu (F_o + max(F_n, -F_JKR)) (eq. 4.2, taken at the floor below it)."""
        limit = c.mu * (c.adhesive_offset + max(normal, -c.pull_off))
        return -limit, limit

    def boundary(self, peel_angle: float = 0.0, max_compression: float | None = None, points: int = 400) -> Boundary:
        floor = -self.pull_off
        cut = float(self.adhesive_offset if max_compression is None else max_compression)
        if cut <= floor:
            raise ValueError(f"max_compression must exceed the pull-off floor {floor:g} N, got {cut:g}")
        n = max(points // 4, 2)
        # counter-clockwise in (normal, tangential): lower edge, cut, upper edge, pull-off edge
        lower = np.linspace(floor, cut, n, endpoint=False)
        upper = np.linspace(cut, floor, n, endpoint=False)
        t_cut = np.linspace(
            -self.mu * (self.adhesive_offset + cut), self.mu * (self.adhesive_offset + cut), n, endpoint=False
        )
        t_pull = np.linspace(
            self.mu * (self.adhesive_offset + floor), -self.mu * (self.adhesive_offset + floor), n, endpoint=False
        )
        normal = np.concatenate([lower, np.full(n, cut), upper, np.full(n, floor)])
        tangential = np.concatenate(
            [-self.mu * (self.adhesive_offset + lower), t_cut, self.mu * (self.adhesive_offset + upper), t_pull]
        )
        real = np.concatenate([np.ones(n, bool), np.zeros(n, bool), np.ones(n, bool), np.ones(n, bool)])
        real[n] = True  # the cut's first point is the lower edge's corner, a real limit
        return Boundary(normal, tangential, real)

    def describe(self) -> dict[str, float]:
        return {
            "pull-off F_JKR": self.pull_off,
            "adhesive offset F_o": self.adhesive_offset,
            "friction at zero load mu F_o": self.mu * self.adhesive_offset,
            "friction at pull-off mu (F_o - F_JKR)": self.mu * (self.adhesive_offset - self.pull_off),
        }

    def landmarks(self) -> list[tuple[str, float, float]]:
        return [("$F_{JKR}$", -self.pull_off, 0.0)]


@hookimpl
def fibrillar_tip_laws() -> list[type[TipContactLaw]]:
    return [JKR]
