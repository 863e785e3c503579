"""Spatula fibre tips: Kendall thin-film peeling, Gillies & Fearing (2014), section 4.2.

Kendall (1975) gives the force that peels an elastic strip of width b,
thickness d and modulus E, with adhesion energy W, at peel angle alpha (eq. 4.3)::

    F(alpha) = b d E (cos a - 1 + sqrt((1 - cos a)^2 + 2W/(dE)))

Near alpha = 180 deg that form subtracts nearly equal numbers. Multiplying by
the conjugate gives the exact, stable form used here (docs/model.md §4, Kendall)::

    F(alpha) = 2 W b / (c + sqrt(c^2 + 2W/(dE))),   c = 1 - cos a = 2 sin^2(a/2)

so that F(0) = F_max = sqrt(2 W b^2 d E) and F(pi) ~ W b / 2.

Modelling choices (``docs/model.md``):

* **Peel angle.** ``peel_angle = "force"`` (default) takes alpha as the
  direction of the tip force itself, ``atan2(-F_n, F_t)``: a strip with no
  bending stiffness aligns with the force that pulls it, and the envelope is
  then the closed curve (F sin a, F cos a) of Fig. 3, continuous at F_n = 0.
  ``peel_angle = "shaft"`` is the paper's literal reading, alpha = theta_current
  - theta_local; its envelope jumps at F_n = 0 (docs/model.md §4, Kendall).
  The two agree for a stretched fibre with no torsional force.
* **Compression.** The paper says only that a compressed spatula slides.
  With ``compression_shear = "peel"`` (default) a compressed tip holds while
  ``-(F(pi) + mu_c F_n) <= F_t <= F_max + mu_c F_n``: the tensile envelope's
  own limits at F_n = 0, so the envelope stays continuous. ``"max"`` uses
  ``|F_t| <= F_max + mu_c F_n`` in both directions (a jump on the reverse
  side). ``mu_c`` (``compression_friction_coefficient``) adds an optional
  Coulomb term, 0 by default: a 10 nm strip gains no contact area by being
  pushed. A tip leaving the envelope in compression slides; in tension, it peels.
"""

from __future__ import annotations

import math
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from fibrillar import Boundary, FibreConfig, KindParams, TipContactLaw, hookimpl, scalar, scene_number

__all__ = ["Kendall", "KendallParams", "KendallConstants", "kendall_peel_force", "kendall_peel_force_printed"]


def kendall_peel_force(
    alpha: ArrayLike, work_of_adhesion: float, width: float, thickness: float, youngs_modulus: float
) -> NDArray[np.float64]:
    """Kendall's peel force F(alpha), N, in the rationalised form (eq. 4.3, stable).

    Finite for every finite alpha; ``hypot`` keeps the root free of overflow.
    """
    alpha = np.asarray(alpha, dtype=float)
    c = 2.0 * np.sin(0.5 * alpha) ** 2  # = 1 - cos(alpha), without cancellation
    strain = 2.0 * work_of_adhesion / (thickness * youngs_modulus)
    return 2.0 * work_of_adhesion * width / (c + np.hypot(c, math.sqrt(strain)))


def kendall_peel_force_printed(
    alpha: ArrayLike, work_of_adhesion: float, width: float, thickness: float, youngs_modulus: float
) -> NDArray[np.float64]:
    """Eq. 4.3 exactly as printed; loses digits as alpha approaches 180 deg. For comparison only."""
    alpha = np.asarray(alpha, dtype=float)
    cos = np.cos(alpha)
    bde = width * thickness * youngs_modulus
    return bde * (cos - 1 + np.sqrt(cos**2 - 2 * cos + 1 + 2 * work_of_adhesion / (thickness * youngs_modulus)))


class KendallParams(KindParams):
    """Parameters of a spatula (Kendall peel) tip; defaults from Table 1."""

    work_of_adhesion: float = Field(
        0.03, ge=1e-6, le=10, description="adhesion energy per area W (the paper's R), J/m^2"
    )
    width: float = Field(200e-9, ge=1e-10, le=1e-3, description="spatula width b, m")
    thickness: float = Field(10e-9, ge=1e-10, le=1e-3, description="spatula thickness d, m")
    youngs_modulus: float | None = Field(
        None, ge=1e3, le=1e13, description="strip modulus E, Pa; defaults to [fibre] youngs_modulus"
    )
    peel_angle: Literal["force", "shaft"] = Field(
        "force", description="alpha from the tip force's direction ('force') or the shaft ('shaft', the paper's text)"
    )
    compression_shear: Literal["peel", "max"] = Field(
        "peel", description="shear limits in compression: the envelope's own at F_n = 0 ('peel') or +-F_max ('max')"
    )
    compression_friction_coefficient: float = Field(
        0.0, ge=0, le=10, description="mu_c, extra shear limit per newton of compression (dimensionless)"
    )

    @classmethod
    def inherit(cls, table: dict[str, Any], scene: dict[str, Any]) -> dict[str, Any]:
        modulus = scene_number(scene, "fibre", "youngs_modulus")
        if "youngs_modulus" not in table and modulus is not None:
            table = {**table, "youngs_modulus": modulus}
        return table


class KendallConstants(NamedTuple):
    """What the Kendall envelope's scalar functions read."""

    numerator: float  #: 2 W b, N (the peel force's numerator)
    root_strain: float  #: sqrt(2 W / (d E)), dimensionless
    f_max: float  #: F(0) = sqrt(2 W b^2 d E), N
    reverse_limit: float  #: the compressive limit against the lean: F(pi) ("peel") or F_max ("max"), N
    mu_c: float  #: extra shear limit per newton of compression
    by_force: bool  #: alpha from the tip force's direction (peel_angle = "force"), else the shaft's


@scalar
def scalar_peel_force(c: KendallConstants, alpha: float) -> float:
    """F(alpha) = 2 W b / (c + sqrt(c^2 + 2W/(dE))), c = 2 sin^2(alpha/2) (eq. 4.3, stable form)."""
    return peel_force_at(c, 2.0 * math.sin(0.5 * alpha) ** 2)


@scalar
def peel_force_at(c: KendallConstants, one_minus_cos: float) -> float:
    """F(alpha) = 2 W b / (c + sqrt(c^2 + 2W/(dE))) from c = 1 - cos(alpha) in [0, 2] (eq. 4.3, stable form;
    c^2 + 2W/(dE) neither overflows nor underflows for any valid parameters, so no hypot is needed)."""
    return c.numerator / (one_minus_cos + math.sqrt(one_minus_cos * one_minus_cos + c.root_strain * c.root_strain))


@scalar
def one_minus_cos_of_force(normal: float, tangential: float, size: float) -> float:
    """1 - cos(alpha) of the force's own peel angle alpha = atan2(-F_n, F_t), from the force (F_n, F_t) and its
    size |F| = hypot(F_n, F_t) > 0, with no angle (docs/model.md §4, Kendall): cos(alpha) = F_t / |F| and
    sin(alpha) = -F_n / |F|, so 1 - cos(alpha) = sin^2(alpha) / (1 + cos(alpha)) where F_t > 0 (no cancellation
    near alpha = 0) and (|F| - F_t) / |F| = 1 - F_t / |F| elsewhere (no cancellation where F_t <= 0)."""
    cos = tangential / size
    if cos > 0:
        sin = normal / size
        return sin * sin / (1.0 + cos)
    return 1.0 - cos


@scalar
def compressive_limits(c: KendallConstants, normal: float) -> tuple[float, float]:
    """-(F_rev + mu_c max(F_n, 0)), F_max + mu_c max(F_n, 0): the compressive limits (docs/model.md §4, Kendall)."""
    compression = max(normal, 0.0)
    return -(c.reverse_limit + c.mu_c * compression), c.f_max + c.mu_c * compression


class Kendall(TipContactLaw):
    """Peel envelope F(alpha) in tension; shear limits in compression."""

    name = "kendall"
    Params = KendallParams
    Constants = KendallConstants

    def __init__(self, params: KendallParams, fibre: FibreConfig) -> None:
        super().__init__(params, fibre)
        modulus = params.youngs_modulus if params.youngs_modulus is not None else fibre.youngs_modulus
        self._args = (params.work_of_adhesion, params.width, params.thickness, modulus)
        self.f_max = float(kendall_peel_force(0.0, *self._args))  # = sqrt(2 W b^2 d E), to the last bit of F(0)
        self.f_reverse = float(kendall_peel_force(math.pi, *self._args))
        self.mu_c = params.compression_friction_coefficient
        self._by_force = params.peel_angle == "force"
        self._reverse_limit = self.f_reverse if params.compression_shear == "peel" else self.f_max

    def constants(self) -> KendallConstants:
        work, width, thickness, modulus = self._args
        return KendallConstants(
            2.0 * work * width,  # the numerator of kendall_peel_force, in its order of operations
            math.sqrt(2.0 * work / (thickness * modulus)),
            self.f_max,
            self._reverse_limit,
            self.mu_c,
            self._by_force,
        )

    def peel_force(self, alpha: ArrayLike) -> NDArray[np.float64]:
        """F(alpha), N (eq. 4.3, stable form), on arrays."""
        return kendall_peel_force(alpha, *self._args)

    @scalar
    def hold_margin(c: KendallConstants, normal: float, tangential: float, peel_angle: float) -> float:
        """F(alpha) - |F| in tension (eq. 4.3), the distance to the shear limits in compression.

        In tension, with alpha from the force, the shear limits at F_n = 0 never bind inside the peel curve
        (F(a)|cos a| <= F(pi) and F(a) cos a <= F_max), so taking them too leaves the envelope unchanged and
        makes the margin itself continuous across F_n = 0."""
        lower, upper = compressive_limits(c, normal)
        slide = min(upper - tangential, tangential - lower)
        if not normal < 0:  # compressed: the shear limits only (the peel force is not needed)
            return slide
        size = math.hypot(normal, tangential)
        if not c.by_force:
            return scalar_peel_force(c, peel_angle) - size
        # alpha = atan2(-F_n, F_t), the force's direction: F(alpha) from 1 - cos(alpha) with no angle computed
        return min(peel_force_at(c, one_minus_cos_of_force(normal, tangential, size)) - size, slide)

    @scalar
    def slide_floor(c: KendallConstants, peel_angle: float) -> float:
        """0: a tensile tip outside the envelope peels, a compressed one slides (section 4.2)."""
        return 0.0

    @scalar
    def shear_limits(c: KendallConstants, normal: float, peel_angle: float) -> tuple[float, float]:
        """The compressive limits (docs/model.md §4, Kendall); the peel angle does not enter."""
        return compressive_limits(c, normal)

    def boundary(self, peel_angle: float = 0.0, max_compression: float | None = None, points: int = 400) -> Boundary:
        cut = float(self.f_max if max_compression is None else max_compression)
        if cut <= 0:
            raise ValueError(f"max_compression must be positive, got {cut:g}")
        n = max(points // 4, 2)
        phi = np.linspace(0.0, math.pi, 2 * n)
        radius = self.peel_force(phi) if self._by_force else np.full_like(phi, self.peel_force(peel_angle))
        lower_n = np.linspace(0.0, cut, n // 2, endpoint=False)
        upper_n = lower_n[::-1] + cut / (n // 2)  # from the cut back towards F_n = 0
        lo0, up0 = self.shear_limits(0.0, peel_angle)
        lo_cut, up_cut = self.shear_limits(cut, peel_angle)
        # tensile curve (0, F_max side) -> (0, reverse side), down to the compressive edges
        arc = np.ones(len(phi), dtype=bool)
        # the arc's ends lie on F_n = 0; they are limits only where the envelope does not jump there
        # (no absolute tolerance: numpy's default 1e-8 N would call every limit of a small tip equal)
        arc[0] = np.isclose(radius[0], up0, rtol=1e-12, atol=0.0)
        arc[-1] = np.isclose(radius[-1], -lo0, rtol=1e-12, atol=0.0)
        parts: list[tuple[NDArray[np.float64], NDArray[np.float64], ArrayLike]] = [
            (-radius * np.sin(phi), radius * np.cos(phi), arc),
            # where the tensile limit and the compressive one differ at F_n = 0, the envelope
            # jumps; that segment bounds the region but the margin is not zero on it
            (np.zeros(n // 2), np.linspace(-radius[-1], lo0, n // 2, endpoint=False), False),
            (lower_n, self.shear_limits(lower_n, peel_angle)[0], True),
            (np.full(n // 2, cut), np.linspace(lo_cut, up_cut, n // 2, endpoint=False), False),
            (upper_n, self.shear_limits(upper_n, peel_angle)[1], True),
            (np.zeros(n // 2), np.linspace(up0, radius[0], n // 2), False),
        ]
        normal = np.concatenate([p[0] for p in parts])
        tangential = np.concatenate([p[1] for p in parts])
        real = np.concatenate([np.broadcast_to(p[2], len(p[0])) for p in parts])
        real[sum(len(p[0]) for p in parts[:3])] = True  # the cut's first point is the lower edge's corner
        return Boundary(normal, tangential, real)

    def describe(self) -> dict[str, float]:
        alpha = np.linspace(0.0, math.pi / 2, 200_001)
        normal_part = self.peel_force(alpha) * np.sin(alpha)
        best = int(np.argmax(normal_part))
        return {
            "zero-angle peel F_max": self.f_max,
            "peel at 90 deg F(pi/2)": float(self.peel_force(math.pi / 2)),
            "peel at 180 deg F(pi)": self.f_reverse,
            f"largest normal component max F sin(alpha), at alpha = {math.degrees(alpha[best]):.1f} deg": float(
                normal_part[best]
            ),
        }

    def landmarks(self) -> list[tuple[str, float, float]]:
        return [("$F_{max}$", 0.0, self.f_max)]


@hookimpl
def fibrillar_tip_laws() -> list[type[TipContactLaw]]:
    return [Kendall]
