"""Fibres: the pseudo-rigid-body model of section 2, vectorised over an array.

Geometry (eq. 5.2): a fibre hangs from its root on the rigid backing, and its
tip sits at ``root - L (cos theta, sin theta)``, so ``theta`` is the angle
of the shaft from tip to root, measured from +x (90 deg is vertical).

Energy of one fibre (section 2; Howell 2001)::

    U = U_a(L) + 1/2 K_t (theta - theta0)^2,   U_a = 1/2 K_a (L - L0)^2

with ``K_t = pi phi E I / L0`` (eq. 2.1), ``K_a = pi r^2 E / L0`` (eq. 2.2),
``I = pi r^4 / 4``. The force the fibre exerts on the surface through its tip
is ``-grad_tip U``::

    f = F_A (cos theta, sin theta) + F_tor (-sin theta, cos theta)
    F_A = dU_a/dL,   F_tor = K_t (theta - theta0) / L

This is eq. 2.3 with the torsional sign corrected (docs/model.md §2): y points
from the surface towards the backing, so ``f_y > 0`` pulls the surface
(tension) and ``f_y < 0`` presses it.

Buckling (section 5) caps axial compression at the Euler load
``F_E = pi^2 E I / (k L0)^2``: beyond ``L0 - F_E/K_a`` the fibre shortens at
constant force, and ``U_a`` continues linearly so that the force is still
exactly ``-grad U``.

The tip force is written once, on scalars (:mod:`fibrillar.physics.scalar`): ``tip_state(p, i, tip_x, tip_y)``
of the model's per-fibre rows ``p`` (its constants: :data:`fibrillar.physics.kernels.FIBRE_COLUMNS`, then the
model's own), which the engine's rules read too. The class derives from it the compiled kernel the engine runs
and the array methods ``tip_state``, ``tip_force``, ``angle`` and ``length``; the energy and its Hessian, which
the engine does not call, are numpy methods, and the tests check the force against them (``-grad U``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

from fibrillar.physics import scalar as sc
from fibrillar.physics.kernels import FIBRE_COLUMNS, K_A, K_T, REST_ANGLE, REST_LENGTH, ROOT_X, ROOT_Y, FibreKernel
from fibrillar.physics.scalar import scalar

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fibrillar.physics.params import FibreConfig

    #: the fibres a method computes for: a slice (all by default), an index, an index array or a mask
    Index: TypeAlias = slice | int | NDArray[np.integer[Any]] | NDArray[np.bool_]


def second_moment_of_area(radius: float) -> float:
    """I = pi r^4 / 4 of a circular cross-section, m^4."""
    return math.pi * radius**4 / 4


def torsional_stiffness(fibre: FibreConfig, rest_length: ArrayLike) -> NDArray[np.float64]:
    """K_t = pi phi E I / L0 (eq. 2.1), N m / rad."""
    return (
        math.pi
        * fibre.radius_factor
        * fibre.youngs_modulus
        * second_moment_of_area(fibre.radius)
        / np.asarray(rest_length)
    )


def axial_stiffness(fibre: FibreConfig, rest_length: ArrayLike) -> NDArray[np.float64]:
    """K_a = pi r^2 E / L0 (eq. 2.2), N/m."""
    return math.pi * fibre.radius**2 * fibre.youngs_modulus / np.asarray(rest_length)


def euler_buckling_load(fibre: FibreConfig, rest_length: ArrayLike) -> NDArray[np.float64]:
    """F_E = pi^2 E I / (k L0)^2 (section 5), N."""
    k_l = fibre.buckling_factor * np.asarray(rest_length)
    return math.pi**2 * fibre.youngs_modulus * second_moment_of_area(fibre.radius) / k_l**2


# -- the axial spring: one slot, two components -------------------------------


@dataclass(frozen=True)
class HookeanAxial:
    """U_a = 1/2 K_a (L - L0)^2: the axial spring with buckling switched off."""

    stiffness: NDArray[np.float64]
    rest_length: NDArray[np.float64]

    def force(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.float64]:
        """F_A = dU_a/dL, N (> 0 in tension)."""
        return self.stiffness[idx] * (length - self.rest_length[idx])

    def energy(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.float64]:
        return 0.5 * self.stiffness[idx] * (length - self.rest_length[idx]) ** 2

    def stiffness_at(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.float64]:
        """d^2 U_a / dL^2, N/m."""
        return np.broadcast_to(self.stiffness[idx], np.shape(length)).astype(float)

    def buckled(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.bool_]:
        return np.zeros(np.shape(length), dtype=bool)


@dataclass(frozen=True)
class EulerCappedAxial(HookeanAxial):
    """Hookean until the compression reaches F_E, then constant force F_E (section 5)."""

    euler_load: NDArray[np.float64]

    def _onset(self, idx: Index) -> NDArray[np.float64]:
        """Extension L - L0 at which buckling begins (< 0)."""
        return -self.euler_load[idx] / self.stiffness[idx]

    def buckled(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.bool_]:
        return (length - self.rest_length[idx]) < self._onset(idx)

    def force(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.float64]:
        return np.maximum(super().force(length, idx), -self.euler_load[idx])

    def stiffness_at(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.float64]:
        return np.where(self.buckled(length, idx), 0.0, super().stiffness_at(length, idx))

    def energy(self, length: NDArray[np.float64], idx: Index = slice(None)) -> NDArray[np.float64]:
        extension = length - self.rest_length[idx]
        f_e, k = self.euler_load[idx], self.stiffness[idx]
        linear = -f_e * extension - 0.5 * f_e**2 / k  # continues 1/2 k e^2 with slope -F_E
        return np.where(extension < self._onset(idx), linear, 0.5 * k * extension**2)


# -- fibres -------------------------------------------------------------------


class Fibre(sc.ScalarPart, ABC):
    """N fibres on a rigid backing, each with a rest shape, an energy and a tip force.

    Every method takes tip coordinates for the fibres selected by ``idx``
    (default: all) and returns one value per selected fibre. The simulator
    uses all of them: the angle for the peel angle and swing-back (eq. 5.2),
    the rest length for retraction, ``buckled`` for buckling events and the
    stiffness for Newton steps.

    A model written on scalars writes ``tip_state(p, i, tip_x, tip_y) -> (f_x, f_y, theta, length)`` as a
    ``@scalar`` function of its per-fibre rows ``p`` (``Constants = np.ndarray``; :meth:`constants` returns
    them, one row per fibre starting with :data:`fibrillar.physics.kernels.FIBRE_COLUMNS`), and gets its
    kernel and its array ``tip_state`` from it.
    """

    CONTRACT = {"tip_state": sc.Contract("iff", 4)}
    REQUIRED = ("tip_state",)
    PART = "fibre model"
    SECTION = "section 7"

    root_x: NDArray[np.float64]
    root_y: NDArray[np.float64]
    rest_length: NDArray[np.float64]
    rest_angle: NDArray[np.float64]

    @property
    def count(self) -> int:
        return len(self.root_x)

    @abstractmethod
    def rest_tips(self, idx: Index = slice(None)) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Tip positions with no load, m."""

    def tip_at(
        self, angle: ArrayLike, length: ArrayLike | None = None, idx: Index = slice(None)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Tip of a straight shaft at ``angle`` (rad) and ``length`` (m; default L0): eq. 5.2.

        Detachment retracts a tip to ``tip_at(theta_current)`` and swing-back
        sweeps ``tip_at(theta)`` from there to theta0.
        """
        length = self.rest_length[idx] if length is None else np.asarray(length, dtype=float)
        angle = np.asarray(angle, dtype=float)
        return self.root_x[idx] - length * np.cos(angle), self.root_y[idx] - length * np.sin(angle)

    @abstractmethod
    def length(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        """L_current, m."""

    @abstractmethod
    def angle(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        """theta_current, rad."""

    @abstractmethod
    def energy(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        """Strain energy U, J."""

    @abstractmethod
    def tip_force(
        self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Force the fibre exerts on the surface through its tip, ``-grad_tip U``, N."""

    @abstractmethod
    def tip_stiffness(
        self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Hessian of U in the tip position, (k_xx, k_xy, k_yy), N/m."""

    def tip_state(
        self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(f_x, f_y, theta_current, L_current): :meth:`tip_force`, :meth:`angle` and :meth:`length` together, as
        the engine calls them."""
        fx, fy = self.tip_force(tip_x, tip_y, idx)
        return fx, fy, self.angle(tip_x, tip_y, idx), self.length(tip_x, tip_y, idx)

    def _broadcast(self, name: str, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> Any:
        # the array form of a scalar tip_state(p, i, tip_x, tip_y): the rows idx selects, and the tips, broadcast
        rows = np.arange(self.count)[idx]
        state = super()._broadcast(name, rows, tip_x, tip_y)
        if np.any(state[3] == 0):
            bad = np.flatnonzero(np.atleast_1d(state[3] == 0))
            raise ValueError(f"tip coincides with the root for fibre(s) {bad.tolist()} of the selection")
        return state

    def buckled(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.bool_]:
        """True where the axial compression sits at a buckling limit; never, by default."""
        return np.zeros(np.shape(np.asarray(tip_x)), dtype=bool)

    def kernel(self) -> FibreKernel | None:
        """This model's tip force as a compiled scalar function, or None (the model cannot run).

        A model written on scalars gets it from its ``tip_state`` (compiled by numba; None, with a warning saying
        why, if numba cannot compile it), with its rows as the params. Another may return a hand-written
        :class:`fibrillar.physics.kernels.FibreKernel`, whose params rows start with
        :data:`fibrillar.physics.kernels.FIBRE_COLUMNS`; the default is None.
        """
        found = self._compiled_kernel()
        if found is None:
            return None
        compiled, rows = found
        return FibreKernel(compiled["tip_state"], rows)


class PseudoRigidFibre(Fibre):
    """Torsional spring at the root and axial spring along the shaft (section 2)."""

    #: its constants are its per-fibre rows (:meth:`constants`)
    Constants = np.ndarray

    def __init__(
        self,
        root_x: ArrayLike,
        root_y: ArrayLike,
        rest_length: ArrayLike,
        rest_angle: ArrayLike,
        fibre: FibreConfig,
        buckling: bool = True,
    ) -> None:
        self.root_x, self.root_y, self.rest_length, self.rest_angle = (
            np.array(a, dtype=float, ndmin=1) for a in np.broadcast_arrays(root_x, root_y, rest_length, rest_angle)
        )
        if np.any(self.rest_length <= 0):
            raise ValueError("every rest length must be positive")
        self.config = fibre
        self.torsional_stiffness = torsional_stiffness(fibre, self.rest_length)
        stiffness = axial_stiffness(fibre, self.rest_length)
        self.euler_load = euler_buckling_load(fibre, self.rest_length)
        self.axial = (
            EulerCappedAxial(stiffness, self.rest_length, self.euler_load)
            if buckling
            else HookeanAxial(stiffness, self.rest_length)
        )
        self._cos0, self._sin0 = np.cos(self.rest_angle), np.sin(self.rest_angle)

    @property
    def axial_stiffness(self) -> NDArray[np.float64]:
        return self.axial.stiffness

    def rest_tips(self, idx: Index = slice(None)) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return (
            self.root_x[idx] - self.rest_length[idx] * self._cos0[idx],
            self.root_y[idx] - self.rest_length[idx] * self._sin0[idx],
        )

    def shaft(
        self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(L, cos theta, sin theta) of the shaft from tip to root."""
        dx = self.root_x[idx] - np.asarray(tip_x, dtype=float)
        dy = self.root_y[idx] - np.asarray(tip_y, dtype=float)
        length = np.hypot(dx, dy)
        if not length.all():
            bad = np.flatnonzero(np.atleast_1d(length == 0))
            raise ValueError(f"tip coincides with the root for fibre(s) {bad.tolist()} of the selection")
        return length, dx / length, dy / length

    def rotation(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        """theta - theta0 in (-pi, pi], rad: atan2 of the shaft in the rest frame.

        Measuring from the rest direction keeps the angle continuous for any
        deflection short of folding the fibre back on itself, and exact at rest.
        """
        _, c, s = self.shaft(tip_x, tip_y, idx)
        return self._turn(c, s, idx)

    def angle(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        """theta_current, rad (section 2, with atan2: docs/model.md §2)."""
        return self.tip_state(tip_x, tip_y, idx)[2]

    def length(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        """L_current, m."""
        return self.tip_state(tip_x, tip_y, idx)[3]

    def energy(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        length, c, s = self.shaft(tip_x, tip_y, idx)
        return self.axial.energy(length, idx) + 0.5 * self.torsional_stiffness[idx] * self._turn(c, s, idx) ** 2

    def axial_force(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.float64]:
        """F_A, N (> 0 in tension; capped at -F_E in compression when buckling is on)."""
        return self.axial.force(self.length(tip_x, tip_y, idx), idx)

    def buckled(self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)) -> NDArray[np.bool_]:
        """True where the axial compression sits at the Euler limit."""
        return self.axial.buckled(self.length(tip_x, tip_y, idx), idx)

    def tip_force(
        self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        fx, fy, _, _ = self.tip_state(tip_x, tip_y, idx)
        return fx, fy

    @scalar
    def tip_state(p: NDArray[np.float64], i: int, tip_x: float, tip_y: float) -> tuple[float, float, float, float]:
        """(f_x, f_y, theta_current, L_current) of fibre i (row i of the rows p).

        f = F_A (cos theta, sin theta) + F_tor (-sin theta, cos theta), F_tor = K_t (theta - theta0) / L
        (eq. 2.3, sign corrected: docs/model.md §2); F_A = K_a (L - L0) (eq. 2.2), capped at -F_E (section 5).
        A tip on its root gives L = 0 and a force of NaN (the array form raises ValueError).
        """
        dx = p[i, ROOT_X] - tip_x
        dy = p[i, ROOT_Y] - tip_y
        length = math.hypot(dx, dy)
        c = dx / length
        s = dy / length
        c0, s0 = p[i, _COS0], p[i, _SIN0]
        turn = math.atan2(s * c0 - c * s0, c * c0 + s * s0)  # theta - theta0 in the rest frame (docs/model.md §2)
        f_axial = max(p[i, K_A] * (length - p[i, REST_LENGTH]), -p[i, _EULER_LOAD])  # max(x, -inf) = x: no buckling
        f_tor = p[i, K_T] * turn / length
        return f_axial * c - f_tor * s, f_axial * s + f_tor * c, p[i, REST_ANGLE] + turn, length

    def tip_stiffness(
        self, tip_x: ArrayLike, tip_y: ArrayLike, idx: Index = slice(None)
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Hessian of U in the tip position, (k_xx, k_xy, k_yy), N/m; ``d f / d tip = -H``.

        In the polar frame of the shaft (e_r along root - tip, e_t normal to it),
        with U_L = F_A, U_LL = K_a (0 while buckled), U_theta = K_t (theta - theta0):

            H = U_LL e_r e_r' - (U_theta / L^2)(e_r e_t' + e_t e_r') + (K_t / L^2 + F_A / L) e_t e_t'

        For Newton steps when the simulator places a sliding tip.
        """
        length, c, s = self.shaft(tip_x, tip_y, idx)
        turn = self._turn(c, s, idx)
        k_t = self.torsional_stiffness[idx]
        rr = self.axial.stiffness_at(length, idx)
        rt = -k_t * turn / length**2
        tt = k_t / length**2 + self.axial.force(length, idx) / length
        # e_r = (c, s), e_t = (-s, c)
        k_xx = rr * c * c - 2 * rt * c * s + tt * s * s
        k_xy = rr * c * s + rt * (c * c - s * s) - tt * c * s
        k_yy = rr * s * s + 2 * rt * c * s + tt * c * c
        return k_xx, k_xy, k_yy

    def _turn(self, c: NDArray[np.float64], s: NDArray[np.float64], idx: Index) -> NDArray[np.float64]:
        """theta - theta0 from the shaft direction (cos, sin), in the rest frame."""
        c0, s0 = self._cos0[idx], self._sin0[idx]
        return np.arctan2(s * c0 - c * s0, c * c0 + s * s0)

    def constants(self) -> NDArray[np.float64]:
        """The rows, one per fibre: :data:`~fibrillar.physics.kernels.FIBRE_COLUMNS` then cos theta0, sin theta0, F_E.

        F_E is inf and the onset -inf when buckling is off; a subclass with another axial spring has none
        (it must write its own tip_state and constants).
        """
        if type(self.axial) is EulerCappedAxial:
            euler_load = self.axial.euler_load
            onset = self.axial._onset(slice(None))  # -F_E / K_a (section 5)
        elif type(self.axial) is HookeanAxial:
            euler_load = np.full(self.count, math.inf)
            onset = np.full(self.count, -math.inf)
        else:
            raise NotImplementedError(f"{type(self).__name__}: an axial spring of its own needs its own tip_state")
        columns = (
            self.root_x,
            self.root_y,
            self.rest_length,
            self.rest_angle,
            self.torsional_stiffness,
            self.axial.stiffness,
            onset,
            self._cos0,
            self._sin0,
            euler_load,
        )
        return np.ascontiguousarray(np.column_stack(columns), dtype=np.float64)

    def kernel(self) -> FibreKernel | None:
        """The compiled tip_state with the rows as its params; None for another axial spring (see constants)."""
        if type(self.axial) not in (EulerCappedAxial, HookeanAxial):
            return None
        return super().kernel()


# PseudoRigidFibre's columns after FIBRE_COLUMNS
_COS0, _SIN0, _EULER_LOAD = range(len(FIBRE_COLUMNS), len(FIBRE_COLUMNS) + 3)
