"""Compiled scalar kernels: how a tip law, a surface or a fibre model reaches the compiled engine.

The compiled engine (:mod:`fibrillar.engine.compiled.driver`) advances each fibre
from event to event in numba-compiled code. It calls the physics through
scalar functions compiled with ``numba.njit``, each taking the part's parameters
first. A part provides them from its ``kernel()`` method:

* :meth:`fibrillar.physics.laws.TipContactLaw.kernel` returns a :class:`LawKernel`,
* :meth:`fibrillar.physics.surface.Surface.kernel` returns a :class:`SurfaceKernel`,
* :meth:`fibrillar.physics.fibre.Fibre.kernel` returns a :class:`FibreKernel`.

A part written on scalars (:mod:`fibrillar.physics.scalar`: the bundled laws, surfaces and fibre model) gets its
kernel without writing one: its ``@scalar`` functions compiled by numba (``cache=True``, so a later run starts
at once), with its constants as the params (a numpy record of them, or their NamedTuple where they hold arrays,
or a fibre model's per-fibre rows). A part whose ``kernel()`` returns ``None`` (one of numpy methods) still runs:
the engine's rules then run as Python and call its numpy methods on scalars (:func:`method_hold_margin` and the
others below), 100-1000 times slower. A part may still hand-write its kernel, module-level ``numba.njit``
functions on a float64 parameter array; they must compute what its numpy methods compute and compute with
scalars: the engine's rules run without numba's reference counting, which a kernel inherits, and which making an
array needs.

Signatures (all floats are float64; ``p`` is the kernel's ``params``)::

    LawKernel.hold_margin(p, normal, tangential, peel_angle) -> margin
    LawKernel.slide_floor(p, peel_angle) -> floor
    LawKernel.shear_limits(p, normal, peel_angle) -> (lower, upper)

    SurfaceKernel.height(p, x) -> h(x)          # NaN outside the domain
    SurfaceKernel.slope(p, x) -> dh/dx          # NaN outside the domain
    SurfaceKernel.height_min, height_max, slope_max   # optional bounds of h and |h'| (floats)
    SurfaceKernel.bounds(p, a, b) -> (h_lo, h_hi, steep)  # optional: the same bounds over a <= x <= b

    FibreKernel.tip_state(p, i, tip_x, tip_y) -> (f_x, f_y, theta, length)

with the conventions of :mod:`fibrillar.physics.laws`, :mod:`fibrillar.physics.surface` and
:mod:`fibrillar.physics.fibre`. ``FibreKernel.params`` is a 2-D array, one row per
fibre; ``i`` selects the row. Its first columns are fixed
(:data:`FIBRE_COLUMNS`), because the engine needs them for the geometry of
swing-back and side contact; a model may append its own after them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

#: the leading columns of every FibreKernel.params row: root (x, y), rest length L0 and angle theta0,
#: torsional stiffness K_t, axial stiffness K_a, and the extension L - L0 at buckling onset
#: (-F_E / K_a; -inf where the fibre does not buckle)
FIBRE_COLUMNS = ("root_x", "root_y", "rest_length", "rest_angle", "torsional_stiffness", "axial_stiffness", "onset")
ROOT_X, ROOT_Y, REST_LENGTH, REST_ANGLE, K_T, K_A, ONSET = range(len(FIBRE_COLUMNS))


class LawKernel(NamedTuple):
    """A tip law's envelope as compiled scalar functions (see the module docstring)."""

    hold_margin: Callable[..., Any]
    slide_floor: Callable[..., Any]
    shear_limits: Callable[..., Any]
    #: a float64 array (a hand-written kernel), or the record of the constants of a law written on scalars
    #: (the NamedTuple itself under NUMBA_DISABLE_JIT)
    params: NDArray[np.float64] | np.void | tuple[Any, ...] | Any  # Any: the law itself, for the rules as Python


class SurfaceKernel(NamedTuple):
    """A surface's profile as compiled scalar functions (see the module docstring).

    ``height_min <= height(p, x) <= height_max`` and ``|height(p, a) - height(p, b)| <= slope_max |a - b|``
    for every x, a, b in the domain, as computed (rounding included): optional bounds, by which the
    engine skips sampling a shaft that provably clears the surface (docs/model.md 9.3). Leave them
    infinite unless they are proven: a bound that is wrong is a missed side contact.

    ``bounds(p, a, b)``, optional, states them over the stretch ``a <= x <= b`` only (a rough profile's
    global bounds are set by its highest crest and steepest segment, far from most shafts): for every x,
    x' in the stretch and in the domain, ``h_lo <= height(p, x) <= h_hi`` and ``|height(p, x) -
    height(p, x')| <= steep |x - x'|``, as computed; ``(-inf, inf, inf)`` where it knows nothing (the
    default, :func:`no_local_bounds`). The engine uses the tighter of these and the global ones.
    """

    height: Callable[..., Any]
    slope: Callable[..., Any]
    #: a float64 array (a hand-written kernel), the record of a surface's constants, or their NamedTuple where
    #: they hold arrays (always the NamedTuple under NUMBA_DISABLE_JIT, and the surface itself for its methods)
    params: NDArray[np.float64] | np.void | tuple[Any, ...] | Any
    height_min: float = -math.inf
    height_max: float = math.inf
    slope_max: float = math.inf
    bounds: Any = None


class FibreKernel(NamedTuple):
    """A fibre model's tip force as a compiled scalar function (see the module docstring)."""

    tip_state: Callable[..., Any]
    params: NDArray[np.float64]


def as_params(*values: float) -> NDArray[np.float64]:
    """A kernel's parameter array (contiguous float64, as the compiled engine wants it)."""
    return np.ascontiguousarray(np.array(values, dtype=np.float64))


@njit(cache=True)
def no_local_bounds(p: Any, a: float, b: float) -> tuple[float, float, float]:
    """SurfaceKernel.bounds of a surface that states none over a stretch: (-inf, inf, inf)."""
    return -math.inf, math.inf, math.inf


# -- the uncompiled forms: the rules run as Python (``[numerics] engine = "python"``) -----------------
# A part numba cannot compile, or written with numpy methods only, still runs: the engine's rules run as
# Python and call these, which call the part's own methods on scalars. ``p`` is then the part itself.


def method_hold_margin(law: Any, normal: float, tangential: float, peel_angle: float) -> float:
    """A numpy-method law's ``hold_margin`` on scalars."""
    return float(law.hold_margin(normal, tangential, peel_angle))


def method_slide_floor(law: Any, peel_angle: float) -> float:
    """A numpy-method law's ``slide_floor`` on scalars."""
    return float(law.slide_floor(peel_angle))


def method_shear_limits(law: Any, normal: float, peel_angle: float) -> tuple[float, float]:
    """A numpy-method law's ``shear_limits`` on scalars."""
    lower, upper = law.shear_limits(normal, peel_angle)
    return float(lower), float(upper)


def method_height(surface: Any, x: float) -> float:
    """A numpy-method surface's ``height`` on scalars; NaN outside its domain, as a kernel's."""
    if not bool(surface.contains(x)):
        return math.nan
    return float(surface.height(x))


def method_slope(surface: Any, x: float) -> float:
    """A numpy-method surface's ``slope`` on scalars; NaN outside its domain, as a kernel's."""
    if not bool(surface.contains(x)):
        return math.nan
    return float(surface.slope(x))


def uncompiled(kernel: Any) -> Any:
    """A compiled kernel's functions as the Python they were written in (``py_func``), for the rules run as Python."""
    fields = kernel._asdict()
    for name, value in fields.items():
        if callable(value) and hasattr(value, "py_func"):
            fields[name] = value.py_func
    return type(kernel)(**fields)
