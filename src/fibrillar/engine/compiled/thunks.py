"""A part's compiled functions as C-callable thunks, and the buffer the rules call them through.

:mod:`fibrillar.engine.compiled.indirect` says why and how (one compiled rule set for every law and surface).
Here a kernel (a LawKernel or SurfaceKernel) becomes its thunks: a generated module, one ``numba.cfunc`` per
function of its role, written to the cache folder under a name that hashes the template, each function's code
and module file (build's fingerprint) and the params' numba type, so that numba caches the thunks on disk and a
changed part gets fresh ones. :func:`buffer` returns the part's buffer: the thunks' addresses and its params.
"""

from __future__ import annotations

import hashlib
from typing import Any, NamedTuple

import numba
import numpy as np

from fibrillar.engine.compiled import bound, build, indirect
from fibrillar.engine.compiled.cache import THUNKS_LINE
from fibrillar.physics.kernels import no_local_bounds

#: one thunk: read the params back (``_read``; ``[0]``: a law's record is held in an array of one), call the
#: part's function, write its outputs
THUNK = """

@numba.cfunc(indirect.thunk_signature({nargs}), cache=True, error_model="numpy", _nrt=False)
def {name}(p, {args}, out):
    {outs} = _{name}(_read(p){access}, {args})
{puts}
"""

HEAD = """{line} {described}
import numba

from fibrillar.engine.compiled import indirect
from fibrillar.engine.compiled.bound import {imports}

_read = indirect.reader(_params_type)
"""

#: the thunk modules loaded in this process, by key
_LOADED: dict[str, Any] = {}


def held(params: Any) -> Any:
    """The params as the buffer holds them: a record in an array of one (numba passes a lone record by a pointer
    into memory it may not own), anything else as it is."""
    return np.array([params]) if isinstance(params, np.void) else params


def _functions(kernel: Any, role: str) -> list[tuple[str, Any, int, int]]:
    """(name, compiled function, float arguments, outputs) of ``kernel``'s role, in slot order."""
    found = []
    for name, nargs, nout in indirect.ROLES[role]:
        fn = getattr(kernel, name, None) or (no_local_bounds if name == "bounds" else None)
        if fn is None:
            raise TypeError(f"the {role} kernel has no {name}")
        found.append((name, fn, nargs, nout))
    return found


def _generated(template: str, described: str, imports: dict[str, Any], identity: bytes) -> Any:
    """The generated thunks module of ``template`` (its ``{line}``, ``{described}`` and ``{imports}`` filled in),
    loaded in this process or from the cache folder, numba's machine code with it. Its name hashes the template,
    every fibrillar module it imports and ``identity`` (what the imported parts are: their functions'
    fingerprints, their params' type), so a changed part gets a fresh module. ``imports``: what it imports from
    fibrillar.engine.compiled.bound, each object as ``_<name>``."""
    digest = hashlib.sha256(template.encode() + identity)
    for path in build.imported_sources(template):
        digest.update(path.read_bytes())
    key = digest.hexdigest()[:20]
    module = _LOADED.get(key)
    if module is None:
        names = []
        for name, obj in imports.items():
            setattr(bound, _attr(name, key), obj)
            names.append(f"{_attr(name, key)} as _{name}")
        text = template.replace("{line}", THUNKS_LINE, 1).replace("{described}", described, 1)
        text = text.replace("{imports}", ", ".join(names), 1)
        directory = build.cache_dir() / "thunks"
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"fibrillar_thunks_{key}.py"
        build._write(path, text)
        module = _LOADED[key] = build._load(f"fibrillar_thunks_{key}", path)
    return module


def thunks(kernel: Any, role: str) -> tuple[int, ...]:
    """The addresses of ``kernel``'s thunks for ``role`` ("law" or "surface"), in slot order: compiled, or loaded
    from the disk cache."""
    params = held(kernel.params)
    functions = _functions(kernel, role)
    ptype = numba.typeof(params)
    access = "[0]" if isinstance(kernel.params, np.void) else ""
    body = ""
    for name, _, nargs, nout in functions:
        args = ", ".join(f"a{k}" for k in range(nargs))
        outs = ", ".join(f"r{k}" for k in range(nout))
        puts = "\n".join(f"    indirect.put(out, {k}, r{k})" for k in range(nout))
        body += THUNK.format(name=name, nargs=nargs, args=args, outs=outs, puts=puts, access=access)
    identity = str(ptype).encode() + b"".join(name.encode() + build._fingerprint(fn) for name, fn, _, _ in functions)
    described = ", ".join(f"{name}={build._qualname(fn)}" for name, fn, _, _ in functions)
    imports = {"params_type": ptype, **{name: fn for name, fn, _, _ in functions}}
    module = _generated(HEAD + body, described, imports, identity)
    return tuple(int(getattr(module, name).address) for name, _, _, _ in functions)


def _attr(name: str, key: str) -> str:
    return f"thunk_{name}_{key}"


def buffer(kernel: Any, role: str) -> np.ndarray:
    """``kernel``'s buffer for ``role``: its thunks' addresses and its params, as the rules take them."""
    return indirect.pack(thunks(kernel, role), held(kernel.params))


#: the effects' thunk: a scene's effects at a change of mode (indirect.call_effects), C and the fibre's row of S as
#: arrays over the pointers it is given (numba.carray: NRT on, which the hooks, compiled without it, never use)
EFFECTS = """{line} {described}
import numba

from fibrillar.engine.compiled import indirect
from fibrillar.engine.compiled.bound import {imports}


@numba.cfunc(indirect.EFFECTS_SIGNATURE, cache=True, error_model="numpy")
def transition(c, row, before, after, cause, out):
    C = numba.carray(c, {constants})
    S = numba.carray(row, {columns})
{calls}
    indirect.put(out, 0, a)
"""


def effects_thunk(slots: tuple[Any, ...], columns: int, constants: int) -> int:
    """The address of the thunk that calls the effects of ``slots`` (build.EffectSlot) at a change of mode, on a
    state of ``columns`` columns and constants of ``constants`` values: what ``C[rules.EFFECTS]`` holds (its
    bits) for the copy of the rules that calls every set of effects through it (build.EFFECTS_THROUGH). The
    effects' calls are the inlined copy's (build.effect_calls), so the same arithmetic."""
    lines, _ = build.effect_calls(slots, "S[{a}:{b}]")
    template = EFFECTS.replace("{constants}", str(constants)).replace("{columns}", str(columns))
    template = template.replace("{calls}", "\n".join(lines))
    identity = b""
    for j, slot in enumerate(slots):
        identity += build._fingerprint(slot.cls.on_transition) + build._fingerprint(slot.cls.law_scale)
        kind = slot.cls.Constants
        identity += f"{j}{kind.__module__}.{kind.__qualname__}{kind._fields}".encode()
    imports = {
        f"effect_{j}_{part}": getattr(slot.cls, part) for j, slot in enumerate(slots) for part in build.EFFECT_PARTS
    }
    described = "effects=" + "+".join(f"{s.cls.__module__}.{s.cls.__qualname__}" for s in slots)
    return int(_generated(template, described, imports, identity).transition.address)


def effects_address(address: int) -> float:
    """A thunk's address as ``C[rules.EFFECTS]`` holds it: its 64 bits read as a float (a tiny positive number
    never used as one; the float array copies them unchanged)."""
    return float(np.array([address], dtype=np.int64).view(np.float64)[0])


class Bound(NamedTuple):
    """A scene's law and surface as the engine is bound to them (``build.engine_steps`` takes a kernel, a
    KernelUnion or :class:`indirect.Through`), and their params as the bound rules take them (a part's buffer
    keeps the params it points into alive: indirect.pack)."""

    law: Any
    surface: Any
    law_params: Any
    surface_params: Any


def bind(law_kernel: Any, surface_kernel: Any, python: bool, effects: bool = False) -> Bound:
    """The scene's law and surface as the rules take them. Compiled: a bundled law on a bundled analytic surface
    inlined into the bundled parts' copy of the rules, each chosen by its kind code (fibrillar.engine.compiled.union:
    the fastest runs); every other scene through the parts' buffers, on the one copy of the rules that serves every
    law and surface (a new part costs its thunks' compilation, not the rules'). Where the rules run as Python
    (``python``, or everything under NUMBA_DISABLE_JIT), each part's own functions. A scene with ``effects`` runs
    on the engine of pointers whatever its law and surface, which calls its effects through their thunk too
    (effects_thunk): one compilation serves every set of effects (a new effect costs its thunk's)."""
    from fibrillar.engine.compiled.driver import _packed
    from fibrillar.engine.compiled.union import unions
    from fibrillar.physics.scalar import jit_disabled

    lp, sp = _packed(law_kernel.params, law=True), _packed(surface_kernel.params)
    if python or jit_disabled():
        return Bound(law_kernel, surface_kernel, lp, sp)
    found = None if effects else unions()
    if found is not None:
        law_union, surface_union = found
        kind, surface_kind = law_union.kind_of(law_kernel, lp), surface_union.kind_of(surface_kernel, sp)
        if kind is not None and surface_kind is not None:
            return Bound(law_union, surface_union, law_union.params(kind, lp), surface_union.params(surface_kind, sp))
    return Bound(indirect.Through("law"), indirect.Through("surface"), buffer(law_kernel, "law"),
                 buffer(surface_kernel, "surface"))  # fmt: skip


def call(buf: np.ndarray, role: str, name: str, *args: float) -> tuple[float, ...]:
    """The thunk ``name`` of a part's buffer called from Python (ctypes) as the rules call it: its outputs. What
    ``fibrillar.testing.check_law`` and ``check_surface`` hold equal to the part's compiled functions."""
    import ctypes

    slots = {f: (k, nargs, nout) for k, (f, nargs, nout) in enumerate(indirect.ROLES[role])}
    slot, nargs, nout = slots[name]
    if len(args) != nargs:
        raise TypeError(f"{role} {name} takes {nargs} floats, got {len(args)}")
    c_type = ctypes.CFUNCTYPE(None, ctypes.c_void_p, *[ctypes.c_double] * nargs, ctypes.POINTER(ctypes.c_double))
    out = (ctypes.c_double * nout)()
    params = buf.ctypes.data + 8 * indirect.HEADER
    c_type(int(buf[slot]))(params, *(float(a) for a in args), out)
    return tuple(out)
