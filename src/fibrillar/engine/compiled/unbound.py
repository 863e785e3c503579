"""Placeholders for the kernels of the template modules :mod:`fibrillar.engine.compiled.rules` and ``steps``.

The templates import these so that they can be read, imported and checked on
their own; :mod:`fibrillar.engine.compiled.build` runs copies bound to a scene's real
kernels. Calling a placeholder is an error.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def k_tip_state(p, i, tip_x, tip_y):
    raise RuntimeError("unbound fibre kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0, 0.0, 0.0, 0.0


@numba.njit(cache=True)
def k_hold_margin(p, normal, tangential, peel):
    raise RuntimeError("unbound law kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0


@numba.njit(cache=True)
def k_slide_floor(p, peel):
    raise RuntimeError("unbound law kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0


@numba.njit(cache=True)
def k_shear_limits(p, normal, peel):
    raise RuntimeError("unbound law kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0, 0.0


@numba.njit(cache=True)
def k_height(p, x):
    raise RuntimeError("unbound surface kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0


@numba.njit(cache=True)
def k_slope(p, x):
    raise RuntimeError("unbound surface kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0


@numba.njit(cache=True)
def k_surface_at(p, x):
    raise RuntimeError("unbound surface kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0, 0.0


@numba.njit(cache=True)
def k_bounds(p, a, b):
    raise RuntimeError("unbound surface kernel: run the engine through fibrillar.engine.compiled.build")
    return 0.0, 0.0, 0.0


@numba.njit(cache=True, forceinline=True)
def k_effects_transition(C, S, i, before, after, cause):
    """No effects: a transition changes nothing else (build.py binds the scene's effects here)."""
    return None
