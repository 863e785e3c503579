"""Binding the compiled engine to a scene's kernels, so that numba can cache it on disk.

numba caches a compiled function by its source file, and a function that takes
other compiled functions as arguments is keyed on those function objects,
which differ in every process: such a cache is never hit. So the engine's
rules (:mod:`fibrillar.engine.compiled.rules`, :mod:`fibrillar.engine.compiled.steps`) call the
kernels as module globals, and this module writes a copy of the two template
files per combination of kernels, with their ``# BIND`` lines importing the
real ones. numba then compiles calls it can inline, and caches each copy beside
it; a new process finds the copy and its cache and starts at once.

A compiled run of anything but a bundled law on a bundled analytic surface binds its law and surface as
:class:`fibrillar.engine.compiled.indirect.Through`: the copy calls every law's and every surface's functions
through the part's buffer (``through_code``), and a scene's effects through a thunk of their own
(``EFFECTS_THROUGH``), so one copy per fibre model and scheme serves every law, surface and set of effects, and a
new part costs only its thunks (:mod:`fibrillar.engine.compiled.thunks`, whose ``bind`` decides). A bundled law on a
bundled analytic surface is bound by name, the laws and the surfaces through their unions
(:mod:`fibrillar.engine.compiled.union`), inlined; so are the parts where the rules run as Python. Every binding
defines ``k_surface_at`` (the height and the slope at one x), which a union chooses once for both.

The copies live in ``$FIBRILLAR_CACHE_DIR`` (default ``~/.cache/fibrillar``,
or ``$XDG_CACHE_HOME/fibrillar``), one pair per combination, named by a hash of
the templates and of each kernel's code and module file, so that a changed
template or kernel gets a fresh copy and never a stale cache.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import marshal
import os
import re
import sys
import tempfile
from pathlib import Path
from types import CodeType, ModuleType
from typing import Any, NamedTuple

import numba
import numpy as np

from fibrillar.engine.compiled import bound
from fibrillar.physics.kernels import no_local_bounds

_TEMPLATES = Path(__file__).resolve().parent
_BOUND: dict[str, ModuleType] = {}


#: appended to the copy's imports: a plugin's law kernel that returns NaN or inf from finite arguments is
#: stopped where its output enters the rules, with a KernelFault naming the kernel and its arguments
#: (fibrillar.plugins.faults); the driver then finds the step and the fibre. A non-finite argument is not
#: the law's doing: it passes, and the fibre's non-finite force stops the run at the step's end. One
#: comparison per call. Raising an exception that carries values needs numba's runtime (NRT), which the
#: rules are compiled without (rules._jit) and which a function called from them inherits unless it asks
#: for it: so these ask (_nrt=True), and are inlined by LLVM (forceinline), not by numba, which would put
#: the raise into the rules themselves
CHECKED = """
from fibrillar.plugins.faults import KernelFault as _KernelFault


@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=True)
def _checked_k_hold_margin(p, normal, tangential, peel):
    m = _unchecked_k_hold_margin(p, normal, tangential, peel)
    if not math.isfinite(m) and math.isfinite(normal + tangential + peel):
        raise _KernelFault("hold_margin", m, normal, tangential, peel)
    return m


@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=True)
def _checked_k_slide_floor(p, peel):
    f = _unchecked_k_slide_floor(p, peel)
    if not math.isfinite(f) and math.isfinite(peel):
        raise _KernelFault("slide_floor", f, peel)
    return f


@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=True)
def _checked_k_shear_limits(p, normal, peel):
    lower, upper = _unchecked_k_shear_limits(p, normal, peel)
    if not math.isfinite(lower + upper) and math.isfinite(normal + peel):
        raise _KernelFault("shear_limits", lower if not math.isfinite(lower) else upper, normal, peel)
    return lower, upper
"""

#: the law as the rules call it: ``p`` is rules.fibre_law's (law params, S, i). These take no reference count
#: (_nrt=False: S passes through them), the checked kernels above only floats and the law's record. With no
#: effect that scales the law, the law's own kernels, as they are
AS_IS = """

@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_hold_margin(p, normal, tangential, peel):
    return _checked_k_hold_margin({law}, normal, tangential, peel)


@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_slide_floor(p, peel):
    return _checked_k_slide_floor({law}, peel)


@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_shear_limits(p, normal, peel):
    return _checked_k_shear_limits({law}, normal, peel)
"""

#: ... and where an effect scales the law of fibre i by a = S[i, LAW_SCALE] (docs/model.md 9.19): the envelope
#: a law(F / a) in force, margin a m(n / a, t / a), floor a f, limits a (l(n / a), u(n / a)); a = 1 is exact
SCALED = """

@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_hold_margin(p, normal, tangential, peel):
    a = p[1][p[2], LAW_SCALE]
    return a * _checked_k_hold_margin({law}, normal / a, tangential / a, peel)


@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_slide_floor(p, peel):
    return p[1][p[2], LAW_SCALE] * _checked_k_slide_floor({law}, peel)


@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_shear_limits(p, normal, peel):
    a = p[1][p[2], LAW_SCALE]
    lower, upper = _checked_k_shear_limits({law}, normal / a, peel)
    return a * lower, a * upper
"""


def law_params(params) -> str:
    """How the copy's law calls read the law's own parameters from rules.fibre_law's ``p``: a law's record
    (fibrillar.physics.scalar; the NamedTuple under NUMBA_DISABLE_JIT) is held in an array of one
    (driver._packed), a float64 array as it is."""
    return "p[0][0]" if isinstance(params, np.void | tuple) else "p[0]"


#: a role's functions as the copy calls them: (the kernel object's field, the name the copy calls it by, its
#: arguments after ``p``)
ROLE_CALLS = {
    "law": (
        ("hold_margin", "_unchecked_k_hold_margin", "normal, tangential, peel"),
        ("slide_floor", "_unchecked_k_slide_floor", "peel"),
        ("shear_limits", "_unchecked_k_shear_limits", "normal, peel"),
    ),
    "surface": (("height", "k_height", "x"), ("slope", "k_slope", "x"), ("bounds", "k_bounds", "a, b")),
}


def through_code(role: str) -> str:
    """The copy's kernels of a role called through the part's buffer (fibrillar.engine.compiled.indirect): each
    calls the thunk in its slot, with the buffer the rules pass where they pass a bound kernel's params."""
    from fibrillar.engine.compiled import indirect

    lines = []
    pairs = zip(ROLE_CALLS[role], indirect.ROLES[role], strict=True)
    for slot, ((field, name, args), (slot_name, nargs, nout)) in enumerate(pairs):
        if field != slot_name:
            raise RuntimeError(f"the {role}'s functions are called in one order: {field} is not {slot_name}")
        lines += ["", "", '@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)']
        lines.append(f"def {name}(u, {args}):")
        lines.append(f"    return _indirect.{indirect.call_name(nargs, nout)}(u, {slot}, {args})")
    return "\n".join(lines) + "\n"


def union_code(union) -> str:
    """The copy's kernels of a union's role (fibrillar.engine.compiled.union): each calls member k of the union,
    imported as ``_<role>_<k>_<field>``, with its own params, for the kind code k its params ``u`` carry
    (``u = (k, slots)``; KernelUnion.params). A member's params are read as the bound copy of that member alone
    reads them (a law's record from its array of one)."""
    slot, role = union.slot, union.role
    owns = [f"u[1][{slot[k]}]" + ("[0]" if role == "law" and law_params(m.params) == "p[0][0]" else "")
            for k, m in enumerate(union.members)]  # fmt: skip

    def chosen(signature: str, returned) -> list[str]:  # a kernel that returns member k's ``returned(k)`` for kind k
        lines = ["", "", '@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)']
        lines += [f"def {signature}:", "    kind = u[0]"]
        for k in range(len(owns) - 1):
            lines += [f"    if kind == {k}:", f"        return {returned(k)}"]
        return [*lines, f"    return {returned(len(owns) - 1)}"]

    lines = []
    for field, name, args in ROLE_CALLS[role]:
        lines += chosen(f"{name}(u, {args})", lambda k, f=field, a=args: f"_{role}_{k}_{f}({owns[k]}, {a})")
    if role == "surface":  # the height and the slope at one x, chosen once (rules.tip_at asks for both)
        both = lambda k: f"_surface_{k}_height({owns[k]}, x), _surface_{k}_slope({owns[k]}, x)"  # noqa: E731
        lines += chosen("k_surface_at(u, x)", both)
    return "\n".join(lines) + "\n"


#: the height and the slope at one x, where the surface is one kernel or called through its buffer
SURFACE_AT = """

@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_surface_at(u, x):
    return k_height(u, x), k_slope(u, x)
"""


class EffectSlot(NamedTuple):
    """Where one of a scene's effects lives in the compiled engine: its class, its first state column in S and
    how many, its first constant in C and how many (fibrillar.physics.effect)."""

    cls: Any  # a fibrillar.physics.effect.Effect subclass
    state: int
    width: int
    constants: int
    count: int  # type: ignore[assignment]  # the field's name, over tuple.count


def effect_slots(classes, state_start: int, constants_start: int) -> tuple[EffectSlot, ...]:
    """The slots of ``classes``, in order: their state columns from ``state_start`` (after the rules' own,
    rules.STATE_COLUMNS), their constants from ``constants_start`` (after rules.CONSTANTS)."""
    slots = []
    for cls in classes:
        width, count = len(cls.state), len(cls.Constants._fields)
        slots.append(EffectSlot(cls, state_start, width, constants_start, count))
        state_start, constants_start = state_start + width, constants_start + count
    return tuple(slots)


def effect_calls(slots: tuple[EffectSlot, ...], row: str) -> tuple[list[str], bool]:
    """The lines that call each effect's on_transition on its own constants (rebuilt from ``C`` as its NamedTuple) and
    state (``row``: how the fibre's row of S is sliced from column a to b), then set ``a``, the law scale, the
    product of the effects' own (each effect's parts imported as _effect_<j>_<part>); and whether any effect scales
    the law. The same lines in the copy (_effects_code) and in the effects' thunk (thunks.effects_thunk), so the
    same arithmetic."""
    lines, scales = [], []
    for j, slot in enumerate(slots):
        args = ", ".join(f"C[{slot.constants + m}]" for m in range(slot.count))
        lines += [
            f"    c{j} = _effect_{j}_Constants({args})",
            f"    s{j} = " + row.format(a=slot.state, b=slot.state + slot.width),
            f"    _effect_{j}_on_transition(c{j}, s{j}, before, after, cause)",
        ]
        if slot.cls.scales_law():
            scales.append(f" * _effect_{j}_law_scale(c{j}, s{j})")
    lines.append("    a = 1.0" + "".join(scales))
    return lines, bool(scales)


def _effects_code(slots: tuple[EffectSlot, ...]) -> str:
    """The copy's k_effects_transition (rules.transition calls it after every change of mode): effect_calls, and
    the law scale written where an effect scales the law."""
    head = '\n\n@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)\n'
    lines = [head + "def k_effects_transition(C, S, i, before, after, cause):"]
    if not slots:
        lines.append("    return None")
        return "\n".join(lines) + "\n"
    calls, scales = effect_calls(slots, "S[i, {a}:{b}]")
    lines += calls if scales else calls[:-1]
    if scales:  # a scale worn below LAW_SCALE_MIN is held there (rules.LAW_SCALE_MIN; docs/model.md 9.19)
        lines.append("    S[i, LAW_SCALE] = LAW_SCALE_MIN if 0.0 < a < LAW_SCALE_MIN else a")
    return "\n".join(lines) + "\n"


#: the copy's k_effects_transition where the scene's effects are called through their thunk (whatever they are:
#: thunks.effects_thunk; the engine of pointers, with or without effects): the law scale it returns is the fibre's
#: from then on, held at LAW_SCALE_MIN as _effects_code holds it (a set that scales nothing returns 1, the scale it
#: starts with). A scene without effects holds 0 in C[EFFECTS] (no address: nothing to call; its bits are tested)
EFFECTS_THROUGH = """

@numba.njit(cache=True, error_model="numpy", forceinline=True, _nrt=False)
def k_effects_transition(C, S, i, before, after, cause):
    if _indirect.has_thunk(C, EFFECTS):
        a = _indirect.call_effects(C, EFFECTS, S, i, before, after, cause)
        S[i, LAW_SCALE] = LAW_SCALE_MIN if 0.0 < a < LAW_SCALE_MIN else a
"""


#: an effect's parts the copy imports (its hooks and its constants' NamedTuple), by their attribute of the class
EFFECT_PARTS = ("on_transition", "law_scale", "Constants")


#: the first line of a bound rules copy starts with this, then names the kernels it binds (fibrillar cache)
KERNELS_LINE = "# fibrillar compiled engine; kernels:"


def _qualname(dispatcher) -> str:
    func = getattr(dispatcher, "py_func", dispatcher)
    return f"{func.__module__}.{func.__qualname__}"


def cache_dir() -> Path:
    """Where the bound copies and numba's cache of them are kept."""
    explicit = os.environ.get("FIBRILLAR_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "fibrillar"


def _fingerprint(dispatcher) -> bytes:
    """What identifies a kernel's compiled code: its bytecode and constants, and its module file's contents (as
    numba 0.68's own cache index does: not the file's path or time, so that an engine compiled in one
    install is found by another with the same sources)."""
    func = getattr(dispatcher, "py_func", dispatcher)  # a plain function under NUMBA_DISABLE_JIT
    parts = [func.__module__.encode(), func.__qualname__.encode(), marshal.dumps(_pathless(func.__code__))]
    module = sys.modules.get(func.__module__)
    path = getattr(module, "__file__", None)
    if path and os.path.exists(path):
        st = os.stat(path)
        parts.append(_file_digest(path, st.st_mtime_ns, st.st_size))
    return b"\0".join(parts)


def _pathless(code: CodeType) -> CodeType:
    """``code`` and the code objects it holds without the file name (an install's path) they were compiled from."""
    consts = tuple(_pathless(c) if isinstance(c, CodeType) else c for c in code.co_consts)
    return code.replace(co_filename="", co_consts=consts)


@functools.cache
def _file_digest(path: str, mtime_ns: int, size: int) -> bytes:
    """The sha256 of a file's contents, read once per state of the file (its time and size are the cache's key)."""
    return hashlib.sha256(Path(path).read_bytes()).digest()


#: an import statement at the start of a line: ``from M import a, b`` (or a parenthesised list, over lines) and
#: ``import M, N as O`` (imported_names)
_IMPORT = re.compile(r"^[ \t]*(?:from[ \t]+([\w.]+)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)|import[ \t]+([^\n]*))", re.M)


def imported_names(text: str) -> list[str]:
    """Every module (``from M import ...``: M, and M.name for each name) that the source ``text`` imports at the
    start of a line, the ``import`` statements inside functions included; relative imports are left out. What
    ``ast`` finds in the package's sources (tests/test_build.py checks it on the templates), in a tenth of the
    time: this runs at every start of a run (the cache key), and parsing the modules cost 0.05-0.1 s of it."""
    names: list[str] = []
    for match in _IMPORT.finditer(text):
        module, listed, plain = match.groups()
        if module is not None:
            listed = re.sub(r"#[^\n]*", "", listed).strip("() \t\n")
            names.append(module)
            names += [f"{module}.{n.split()[0]}" for n in listed.split(",") if n.strip()]
        else:
            names += [n.split()[0] for n in plain.split("#")[0].split(",") if n.strip()]
    return names


@functools.cache
def imported_sources(text: str) -> tuple[Path, ...]:
    """The files of every ``fibrillar`` module that the source ``text`` imports, directly or through
    those modules' own imports, in a fixed order (the package's ``__init__`` files are not followed).
    Found once per process (the installed files do not change under it)."""
    found: dict[str, Path] = {}
    pending = [text]
    while pending:
        for name in imported_names(pending.pop()):
            if not name.startswith("fibrillar.") or name in found:
                continue
            spec = importlib.util.find_spec(name) if _is_module(name) else None
            if spec is None or not spec.origin or not spec.origin.endswith(".py"):
                continue
            path = Path(spec.origin)
            if path.name == "__init__.py":
                continue
            found[name] = path
            pending.append(path.read_text())
    return tuple(found[name] for name in sorted(found))


def _is_module(name: str) -> bool:
    """True if ``name`` is an importable module (not a name defined in one)."""
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically, unless it holds it already (then its mtime, and so
    numba's cache of it, stays)."""
    if path.exists() and path.read_text() == text:
        return
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _load(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load the generated module {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


#: the copy's decorators where its rules run in Python (``python``): each returns the function as it is
AS_PYTHON = """
def _as_python(*args, **kwargs):
    return lambda function: function
"""


def engine_steps(
    fibre_kernel,
    law_kernel,
    surface_kernel,
    effects: tuple[EffectSlot, ...] | Any = (),
    python: bool = False,
    paper: bool = False,
) -> ModuleType:
    """The :mod:`fibrillar.engine.compiled.steps` module bound to these kernels and effects (built, or found on disk); a
    law or surface kernel may be :class:`~fibrillar.engine.compiled.indirect.Through` (any part of the role, called
    through its buffer), and so may ``effects`` (any set of effects, called through their thunk, whose address the
    run's constants hold: thunks.effects_thunk). ``python``: the rules of the copy run as Python, not compiled,
    calling the kernels as they are given (a part or an effect numba cannot compile, ``[numerics] engine =
    "python"``). ``paper``: the step loop runs the paper's scheme (``steps.advance_fibres`` calling
    ``rules.paper_advance``)."""
    from fibrillar.engine.compiled.indirect import Through
    from fibrillar.engine.compiled.union import KernelUnion

    # what the copy imports: (the name it calls it by, the function, the role it is described under)
    imported: list[tuple[str, Any, str]] = [("k_tip_state", fibre_kernel.tip_state, "tip_state")]
    calls = ""
    through = []
    for kernel, role in ((law_kernel, "law"), (surface_kernel, "surface")):
        fields = ROLE_CALLS[role]
        if isinstance(kernel, Through):  # any part of the role, its functions called through its buffer
            calls += through_code(role)
            through.append(role)
        elif isinstance(kernel, KernelUnion):  # every member's functions, and the kernels that choose among them
            for field, _, _ in fields:
                for k, member in enumerate(kernel.members):
                    imported.append((f"_{role}_{k}_{field}", _function(member, field), field))
            calls += union_code(kernel)
        else:
            imported += [(name, _function(kernel, field), field) for field, name, _ in fields]
        if role == "surface" and not isinstance(kernel, KernelUnion):
            calls += SURFACE_AT
    rules_text = (_TEMPLATES / "rules.py").read_text()
    steps_text = (_TEMPLATES / "steps.py").read_text()
    law_access = "p[0]" if isinstance(law_kernel, KernelUnion | Through) else law_params(law_kernel.params)
    effects_through = isinstance(effects, Through)
    if effects_through:  # any effects, through their thunk: the law read at the fibre's scale, 1 where none scales
        through.append("effects")
        law_calls, effects_code, effects = SCALED.replace("{law}", law_access), EFFECTS_THROUGH, ()
    else:
        scaled = any(slot.cls.scales_law() for slot in effects)
        law_calls, effects_code = (SCALED if scaled else AS_IS).replace("{law}", law_access), _effects_code(effects)
    if through:
        calls = "from fibrillar.engine.compiled import indirect as _indirect\n" + calls
    digest = hashlib.sha256(rules_text.encode() + steps_text.encode() + CHECKED.encode() + calls.encode())
    digest.update(law_calls.encode() + effects_code.encode() + (AS_PYTHON.encode() if python else b""))
    # what the copies import is compiled into their cache too (functions, and constants such as the mode
    # codes), and numba does not notice when it changes: so every module they reach is part of the key
    for path in imported_sources(rules_text + steps_text + calls):
        digest.update(path.read_bytes())
    for name, f, _ in imported:
        digest.update(name.encode() + _fingerprint(f))
    for slot in effects:  # the effects' hooks, and their constants' NamedTuple (its module file's state)
        digest.update(_fingerprint(slot.cls.on_transition) + _fingerprint(slot.cls.law_scale))
        constants = slot.cls.Constants
        digest.update(f"{constants.__module__}.{constants.__qualname__}{constants._fields}".encode())
    # the two schemes share the copy of the rules (the paper's scheme differs in the step loop's copy alone:
    # _scheme), so numba compiles the rules once for both, and the paper's step loop then costs its own levels
    rules_key = digest.hexdigest()[:20]
    key = hashlib.sha256(f"{rules_key}:paper".encode()).hexdigest()[:20] if paper else rules_key
    if key in _BOUND:
        return _BOUND[key]
    # the kernels reach the copies through fibrillar.engine.compiled.bound, under names unique to this key
    names = []
    for name, f, _ in imported:
        attr = f"{name.lstrip('_')}_{rules_key}"
        setattr(bound, attr, f)
        names.append(f"{attr} as {name}")
    directory = cache_dir() / "engines"
    directory.mkdir(parents=True, exist_ok=True)
    rules_name, steps_name = f"fibrillar_rules_{rules_key}", f"fibrillar_steps_{key}"
    for j, slot in enumerate(effects):
        for part in EFFECT_PARTS:
            attr = f"effect_{j}_{part}_{rules_key}"
            setattr(bound, attr, getattr(slot.cls, part))
            names.append(f"{attr} as _effect_{j}_{part}")
    binding = (
        f"from fibrillar.engine.compiled.bound import {', '.join(names)}\n{CHECKED}{calls}{law_calls}{effects_code}"
    )
    by_role: dict[str, list[str]] = {}
    for _, f, role in imported:
        by_role.setdefault(role, []).append(_qualname(f))
    for role in through:
        by_role[role] = ["any (through its thunk)" if role == "effects" else "any (through its buffer)"]
    described = ", ".join(f"{role}={'|'.join(fs)}" for role, fs in by_role.items())
    if effects:
        described += ", effects=" + "+".join(f"{s.cls.__module__}.{s.cls.__qualname__}" for s in effects)
    rules_copy = _bind(rules_text, "from fibrillar.engine.compiled.unbound import", binding)
    rules_copy = f"{KERNELS_LINE} {described}\n{rules_copy}"
    steps_copy = _bind(steps_text, "from fibrillar.engine.compiled import rules as r", f"import {rules_name} as r")
    if paper:  # the step loop's copy says what it binds too (fibrillar cache), since its rules' copy has another key
        steps_copy = f"{KERNELS_LINE} {described}, scheme=paper\n" + _scheme(steps_copy)
    if python:
        rules_copy, steps_copy = (_uncompiled(text) for text in (rules_copy, steps_copy))
    _write(directory / f"{rules_name}.py", rules_copy)
    _write(directory / f"{steps_name}.py", steps_copy)
    jit_was = getattr(numba.config, "DISABLE_JIT")  # noqa: B009  (numba.config's attributes are set at import)
    setattr(numba.config, "DISABLE_JIT", jit_was or python)  # noqa: B010  read by numba's decorators as the copies run
    try:
        if rules_name not in sys.modules:  # the other scheme's step loop loaded it: its compiled rules are shared
            _load(rules_name, directory / f"{rules_name}.py")
        steps = _load(steps_name, directory / f"{steps_name}.py")
    finally:
        setattr(numba.config, "DISABLE_JIT", jit_was)  # noqa: B010
    _BOUND[key] = steps
    return steps


def _scheme(steps_text: str) -> str:
    """The step loop's copy calling the paper's scheme's rule (steps.PAPER_ADVANCE) where the template calls the
    continuous scheme's (steps.ADVANCE), once."""
    from fibrillar.engine.compiled import steps

    if steps_text.count(steps.ADVANCE) != 2:  # the call, and the constant naming it
        raise RuntimeError("the step loop's template calls the scheme's rule once (steps.ADVANCE)")
    head, sep, call = steps_text.rpartition(steps.ADVANCE)
    return head + steps.PAPER_ADVANCE + call


def _function(kernel: Any, field: str) -> Any:
    """A kernel's function ``field``; a surface's optional bounds default to :func:`no_local_bounds`."""
    return getattr(kernel, field, None) or (no_local_bounds if field == "bounds" else None)


def _uncompiled(text: str) -> str:
    """A bound copy whose own functions run as Python: every ``numba.njit(...)`` of it made ``_as_python(...)``."""
    head, sep, rest = text.partition("\nimport numba\n")
    if not sep:
        raise RuntimeError("a bound copy imports numba on a line of its own")
    return head + sep + AS_PYTHON + rest.replace("numba.njit(", "_as_python(")


def _bind(text: str, starts: str, replacement: str) -> str:
    """``text`` with its one import marked ``# BIND`` that starts with ``starts`` replaced (a one-line
    import, or a parenthesised one through its closing line)."""
    lines = text.splitlines(keepends=True)
    hits = [i for i, line in enumerate(lines) if line.startswith(starts) and "# BIND" in line]
    if len(hits) != 1:
        raise RuntimeError(f"template has {len(hits)} imports to bind starting {starts!r}")
    first = last = hits[0]
    if lines[first].split("#")[0].rstrip().endswith("("):
        while lines[last].strip() != ")":
            last += 1
    lines[first : last + 1] = [f"{replacement}  # bound by fibrillar.engine.compiled.build\n"]
    return "".join(lines)


def is_cached(steps: ModuleType) -> bool:
    """True if the bound engine is compiled in this process already or will load from numba's disk cache: its step
    loop and the fibres' loop, which the step loop calls through its address (native.py), each cached on its own."""
    return all(_function_cached(steps, name) for name in ("run_steps", "advance_fibres"))


def _function_cached(steps: ModuleType, name: str) -> bool:
    run = getattr(steps, name)
    if not hasattr(run, "signatures") or run.signatures:  # a plain function under NUMBA_DISABLE_JIT, or compiled
        return True
    cache = getattr(run, "_cache", None)
    index = getattr(cache, "_cache_path", None)
    if not index:
        return False
    return any(Path(index).glob(f"{Path(steps.__file__ or '').stem}.{name}-*.nbi"))
