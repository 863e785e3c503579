"""One compiled engine for the bundled tip laws: their kernels chosen at run time by a kind code.

A bound engine (:mod:`fibrillar.engine.compiled.build`) compiles the rules once per combination of kernels,
and that compilation is most of a first run's time. The tip laws that ship with fibrillar (the bundled JKR and
Kendall plugins) are few and known, so on a given surface they share one engine: the law's roles (hold margin,
slide floor, shear limits) are bound to generated *union* kernels that call member ``k`` of the union for the
kind code ``k`` the law's params carry (``build.union_code``); a scene's law is a member if its kernel has the
same functions and params of the same numba type. A law from any other package gets its own engine as before
(:func:`fibrillar.engine.compiled.build.engine_steps`). The surfaces can be bound the same way (``ROLES``); that
is off, because it slowed runs (see ``ROLES``).

The union is built from the members' kernel objects (``kernel()``), whatever their params type: a record
held in an array of one, or a float64 array. What the members are is this module's choice
(:func:`bundled_laws`, :func:`bundled_surfaces`): the bundled plugins' laws, the core's analytic surfaces,
each made from a part built with its own constructor and default parameters.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

#: the packages whose tip laws ship with fibrillar (README: the install command): their laws are members of
#: the law union; a law from any other package gets its own engine
BUNDLED_LAW_PACKAGES = ("fibrillar_jkr", "fibrillar_kendall")


class KernelUnion(NamedTuple):
    """Kernels of one role (``"law"`` or ``"surface"``) bound into one engine, member ``k`` called for kind ``k``.

    ``members``: the kernel objects (LawKernel or SurfaceKernel); their params are references, from which the
    union takes the numba type a scene's params must have. The union's params are ``(k, slots)``: one slot per
    distinct numba type of the members' params (every surface's is a float64 array: one slot), member k's own
    params in its slot (``slot[k]``), a placeholder of that type in the others. Few slots keep the params small:
    every rule takes them, and a large aggregate passed through every call multiplies the code LLVM compiles."""

    role: str
    members: tuple[Any, ...]
    packed: tuple[Any, ...]  # each member's reference params, packed as the rules take them (driver._packed)

    @property
    def slot(self) -> tuple[int, ...]:
        """Each member's slot: the index of its params' numba type among the members' distinct ones."""
        import numba

        types: list[Any] = []
        for p in self.packed:
            if numba.typeof(p) not in types:
                types.append(numba.typeof(p))
        return tuple(types.index(numba.typeof(p)) for p in self.packed)

    def kind_of(self, kernel: Any, packed: Any) -> int | None:
        """The member ``kernel`` is (the same functions, params of the same numba type), or None."""
        import numba

        for k, member in enumerate(self.members):
            if _functions(member) == _functions(kernel) and numba.typeof(packed) == numba.typeof(self.packed[k]):
                return k
        return None

    def params(self, kind: int, packed: Any) -> tuple[int, tuple[Any, ...]]:
        """The union's params for member ``kind`` with its own (packed) params: (kind, the slots)."""
        slot = self.slot
        placeholders = {slot[k]: p for k, p in reversed(list(enumerate(self.packed)))}  # each slot's first member's
        return (kind, tuple(packed if j == slot[kind] else placeholders[j] for j in range(len(placeholders))))


#: a kernel's functions, by role (the kernel object's fields that are compiled functions)
LAW_FUNCTIONS = ("hold_margin", "slide_floor", "shear_limits")
SURFACE_FUNCTIONS = ("height", "slope", "bounds")


def _functions(kernel: Any) -> tuple[Any, ...]:
    """A kernel's functions as written (a compiled function's Python source function): two kernels with the
    same are the same member, whichever dispatcher object compiled them."""
    from fibrillar.physics.kernels import no_local_bounds

    names = LAW_FUNCTIONS if hasattr(kernel, "hold_margin") else SURFACE_FUNCTIONS
    found = ((getattr(kernel, name, None) or no_local_bounds) for name in names)
    return tuple(getattr(f, "py_func", f) for f in found)


def bundled_laws() -> tuple[Any, ...]:
    """The kernels of the bundled plugins' tip laws (with their defaults), in the registry's order. A law written
    on scalars gets its functions compiled on first call, not here (TipContactLaw.kernel compiles them at once):
    a run whose engine loads from the disk cache never calls the laws it does not use, and so never loads them."""
    import numba

    from fibrillar.physics import scalar as sc
    from fibrillar.physics.kernels import LawKernel
    from fibrillar.plugins.registry import get_registry

    kernels = []
    for entry in get_registry().laws.values():
        if entry.cls.__module__.split(".")[0] not in BUNDLED_LAW_PACKAGES:
            continue
        cls: Any = entry.cls  # a TipContactLaw subclass (the registry's laws)
        law = cls.with_defaults()
        if getattr(law, "on_scalars", False):  # as TipContactLaw.kernel compiles them (physics/laws.py)
            options: dict[str, Any] = {"cache": True, "error_model": "numpy", "_nrt": False}
            hold, floor, limits = (numba.njit(**options)(law.scalar_functions[name]) for name in LAW_FUNCTIONS)
            kernels.append(LawKernel(hold, floor, limits, sc.record_of(law.constants())))
        elif (kernel := law.kernel()) is not None:
            kernels.append(kernel)
    return tuple(kernels)


def bundled_surfaces() -> tuple[Any, ...]:
    """The core's analytic surfaces' kernels: a sphere, a sinusoid and a flat, each from a part built with its
    defaults. A sampled profile (measured, self-affine, the paper's scheme's grid) is no member: its kernels
    search for the segment under x, and LLVM inlines that search at every call of the surface in the rules,
    member by member, which made the one engine's first compilation four times a lone combination's
    (docs/performance.md, "Compilation"); such a profile keeps an engine of its own, shared by the laws."""
    from fibrillar.physics.surface import Flat, FlatParams, Sinusoid, SinusoidParams, Sphere, SphereParams

    parts = (Sphere(SphereParams()), Sinusoid(SinusoidParams()), Flat(FlatParams()))
    return tuple(part.kernel() for part in parts)


@functools.cache
def unions() -> tuple[KernelUnion, KernelUnion] | None:
    """The law union and the surface union (built once per process), or None under NUMBA_DISABLE_JIT (the rules
    then run as Python, each scene with its own kernels)."""
    from fibrillar.engine.compiled.driver import _packed
    from fibrillar.physics.scalar import jit_disabled

    if jit_disabled():
        return None
    laws, surfaces = bundled_laws(), bundled_surfaces()
    if not laws or not surfaces:
        return None
    return (
        KernelUnion("law", laws, tuple(_packed(k.params, law=True) for k in laws)),
        KernelUnion("surface", surfaces, tuple(_packed(k.params) for k in surfaces)),
    )


#: the roles bound through their union. The analytic surfaces' union compiles as cheaply as the laws' (one
#: engine for all six combinations: 35.6 s of CPU, against 37.4 s for one combination before), but it made
#: sinusoid-kendall's warm run 8-11 % slower (the three surfaces' code at every call of the surface in the
#: rules), over the 3 % a change may cost a run; the laws' union costs none that can be measured (docs/
#: performance.md, "One engine for the bundled laws"). So each surface has its engine, shared by the laws
ROLES = ("law",)


class Bound(NamedTuple):
    """A scene's law and surface as the engine is bound to them: each its own kernel, or the union it is a
    member of (``build.engine_steps`` takes either), and its params as the bound rules take them."""

    law: Any
    surface: Any
    law_params: Any
    surface_params: Any


def bind(law_kernel: Any, surface_kernel: Any, python: bool) -> Bound:
    """The scene's law and surface kernels bound through the bundled unions where they are members (not where
    the rules run as Python: those call each part's own functions)."""
    from fibrillar.engine.compiled.driver import _packed

    law, surface = law_kernel, surface_kernel
    lp, sp = _packed(law_kernel.params, law=True), _packed(surface_kernel.params)
    found = None if python else unions()
    if found is not None:
        law_union, surface_union = found
        kind = law_union.kind_of(law_kernel, lp) if "law" in ROLES else None
        if kind is not None:
            law, lp = law_union, law_union.params(kind, lp)
        kind = surface_union.kind_of(surface_kernel, sp) if "surface" in ROLES else None
        if kind is not None:
            surface, sp = surface_union, surface_union.params(kind, sp)
    return Bound(law, surface, lp, sp)
