"""The bundled tip laws and analytic surfaces inlined into one engine, each chosen at run time by a kind code.

Every part can reach the compiled rules through function pointers (:mod:`fibrillar.engine.compiled.indirect`:
one compilation of the rules for every law and surface), but a call through a pointer cannot be inlined, and
on the cheapest surfaces that costs a run 11-13 % (docs/performance.md, "One compilation of the rules for every
law and surface"). So the common case keeps its inlined engine: a bundled law (JKR, Kendall) on a bundled
analytic surface (sphere, sinusoid, flat) runs on one copy of the rules whose law roles (hold margin, slide floor,
shear limits) and surface roles (height, slope, bounds, and both of the first at one x) are generated *union*
kernels that call member ``k`` of the union for the kind code ``k`` the part's params carry
(``build.union_code``); a scene's law or surface is a member if its kernel has the same functions and params of
the same numba type. Six combinations, one compilation. Every other scene (a sampled profile, a plugin's law
or surface) runs on the one engine of function pointers (:func:`fibrillar.engine.compiled.thunks.bind` decides).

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
    (docs/performance.md, "Compilation"); such a profile runs on the engine of pointers."""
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
