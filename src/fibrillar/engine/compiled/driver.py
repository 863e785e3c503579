"""The driver: the :class:`Simulator` that runs the rules over a scene, and the one place they are run from.

It runs the rules of :mod:`fibrillar.engine.compiled.rules` (one fibre at a time, either scheme) through
the scalar kernels of the scene's tip law, surface and fibres (:mod:`fibrillar.physics.kernels`), for a
whole path (:meth:`Simulator.run`) or a trial step at a time (:meth:`Simulator.trial`, for a controlled
path), and locates a kernel's fault to a step and a fibre. Python runs once per chunk of steps, to hand
each step's events to the observers and to report progress; nothing runs in Python per event or per
fibre, unless a part does not compile and the rules run as Python (``[numerics] engine = "python"``).

The first run of a copy of the rules compiles it (about 40 s of CPU, said on stderr: one for the bundled laws on
the bundled analytic surfaces, one shared by every other scene, docs/model.md 10); numba keeps the machine code on disk
(:mod:`fibrillar.engine.compiled.build`), so later runs, in any process, start at once.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import itertools
import logging
import math
import os
import sys
import time
import weakref
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from numba.core.dispatcher import Dispatcher

from fibrillar.engine import numerics
from fibrillar.engine.compiled import indirect, native
from fibrillar.engine.compiled import record as rec
from fibrillar.engine.compiled import rules as r
from fibrillar.engine.compiled.build import effect_slots, engine_steps, is_cached
from fibrillar.engine.compiled.scratch import memo_layout
from fibrillar.engine.compiled.thunks import bind, effects_address, effects_thunk
from fibrillar.engine.events import EVENT_DTYPE
from fibrillar.engine.hooks import make_hooks, release_observers, with_event_log
from fibrillar.engine.numerics import SimulationError, pressed_at_start
from fibrillar.engine.observers import EventLog
from fibrillar.engine.stepping import ArrayForce, array_force
from fibrillar.engine.view import as_view, wants_view
from fibrillar.physics.control import ControlError
from fibrillar.physics.effect import compile_problem
from fibrillar.physics.kernels import uncompiled
from fibrillar.physics.modes import Cause, Mode
from fibrillar.plugins.faults import KernelFault, describe_part
from fibrillar.result import Result, Trace

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from fibrillar.physics.surface import SampledSurface
    from fibrillar.scene.assembly import SceneParts


#: the engine's name in summary.json ("python" where the rules ran uncompiled)
NAME = "compiled"
#: the transition counts, by (mode before, mode after, cause)
COUNTS_SHAPE = (len(Mode), len(Mode), len(Cause))

logger = logging.getLogger("fibrillar")

#: the fewest fibres a thread takes: below that a chunk of steps costs more to share out than it saves
MIN_PER_THREAD = 16
#: the most fibre-steps in a chunk of steps: the threads keep each step's end force and mode of every fibre
#: (24 bytes each, about 100 MB at this many)
CHUNK_CELLS = 4_000_000


@dataclasses.dataclass
class _Chunk:
    """A chunk of steps k0 .. k1 - 1 set going on the threads (Simulator._launch): the state it started from, the
    threads' futures, which of the two sets of event buffers they write, and what each step leaves for its record
    (each thread's counters and events per step, every fibre's end force and mode per step)."""

    k0: int
    k1: int
    start: np.ndarray
    futures: list[concurrent.futures.Future[tuple[int, int, int, np.ndarray]]]
    which: int
    counters: np.ndarray
    ends: np.ndarray
    f_all: np.ndarray
    m_all: np.ndarray


def threads() -> int:
    """How many threads a run's steps use: ``$FIBRILLAR_THREADS`` if set (1: one), else the cores this process
    may run on. The results do not depend on it (steps.py); a sweep's and the test suite's worker processes set
    it to 1, since they share the cores among themselves already."""
    value = os.environ.get("FIBRILLAR_THREADS", "").strip()
    if value:
        if not (value.isdigit() and int(value) >= 1):
            raise SimulationError(f"$FIBRILLAR_THREADS must be a whole number of threads, at least 1 (got {value!r})")
        return int(value)
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


@functools.cache
def _pool(n: int) -> concurrent.futures.ThreadPoolExecutor:
    """The ``n`` threads the runs of this process share (steps.advance_steps releases the GIL)."""
    return concurrent.futures.ThreadPoolExecutor(max_workers=n, thread_name_prefix="fibrillar-steps")


#: the event rows' leading columns are EVENT_DTYPE's fields, in order (as_events)
assert r.EVENT_COLUMNS[: len(EVENT_DTYPE.names)] == EVENT_DTYPE.names  # type: ignore[arg-type]  # a structured dtype


@numba.njit(cache=True)
def as_events(rows: NDArray[np.float64], out: NDArray[np.void]) -> None:
    """The event rows (rules.EVENT_COLUMNS, floats) into ``out``, an array of EVENT_DTYPE: ten times
    faster than numpy's column by column casts, which cost 0.1 s in a spatula run's 1.8 M events."""
    for j in range(rows.shape[0]):
        e = out[j]
        e["step"] = np.int64(rows[j, r.E_STEP])
        e["order"] = np.int64(rows[j, r.E_ORDER])
        e["fibre"] = np.int32(rows[j, r.E_FIBRE])
        e["path_position"] = rows[j, r.E_S]
        e["before"] = np.int8(rows[j, r.E_BEFORE])
        e["after"] = np.int8(rows[j, r.E_AFTER])
        e["cause"] = np.int8(rows[j, r.E_CAUSE])
        e["tip_x"] = rows[j, r.E_TX]
        e["tip_y"] = rows[j, r.E_TY]
        e["force_x"] = rows[j, r.E_FX]
        e["force_y"] = rows[j, r.E_FY]


def _packed(params: Any, law: bool = False) -> Any:
    """A kernel's parameters as the rules take them: a part's record of named constants as it is
    (fibrillar.physics.scalar), or a float64 array, contiguous. A law's record is held in an array of one
    (``law``): rules.fibre_law puts the law's parameters in a tuple, which numba cannot hold a record in
    (build.law_params reads it back)."""
    if isinstance(params, np.void):
        return np.array([params]) if law else params
    if isinstance(params, tuple) and law:  # the rules as Python: the law's NamedTuple itself, in a tuple of one
        return (params,)
    if not isinstance(params, np.ndarray | list):  # the rules as Python: a NamedTuple, or a part called through
        return params  # its own methods
    return np.ascontiguousarray(params, dtype=float)


class MissingKernel(LookupError):
    """A part of the scene has no compiled kernel (``kernel()`` returned None)."""


def kernels_of(parts: SceneParts) -> tuple[Any, Any, Any]:
    """(fibre, law, surface) kernels of a scene's parts, or MissingKernel naming the first part without one."""
    found: list[Any] = []
    for what, part in (("fibre model", parts.fibres), ("tip law", parts.law), ("surface", parts.surface)):
        kernel = part.kernel() if hasattr(part, "kernel") else None
        if kernel is None:
            name = getattr(part, "name", type(part).__name__)
            raise MissingKernel(f"the {what} {name!r} ({type(part).__name__}) has no compiled kernel")
        found.append(kernel)
    return found[0], found[1], found[2]


def python_kernels_of(parts: SceneParts) -> tuple[Any, Any, Any]:
    """(fibre, law, surface) kernels for the rules run as Python: each part's uncompiled form (a law's
    ``python_kernel()``, a surface's); the fibre model must provide a kernel."""
    fibre = parts.fibres.kernel() if hasattr(parts.fibres, "kernel") else None
    if fibre is None:
        raise MissingKernel(f"the fibre model {type(parts.fibres).__name__} has no kernel (docs/extending.md)")
    return uncompiled(fibre), parts.law.python_kernel(), parts.surface.python_kernel()


def choose_kernels(parts: SceneParts) -> tuple[tuple[Any, Any, Any], bool]:
    """(the kernels, True if the rules run as Python) for a scene's parts and its ``[numerics] engine``:
    'compiled' needs every part compiled (MissingKernel otherwise), 'python' runs every part uncompiled,
    'auto' compiles wherever it can, and says on the log why it cannot."""
    engine = parts.scene.numerics.engine
    if engine == "python":
        return python_kernels_of(parts), True
    try:
        return kernels_of(parts), False
    except MissingKernel as exc:
        if engine == "compiled":
            raise
        law = parts.law
        on_scalars = getattr(law, "on_scalars", False)
        if any(_said_why(part) for part in (law, parts.surface)):
            pass  # numba could not compile a part's scalar functions: the part said why, once (physics/scalar.py)
        elif not on_scalars and law.kernel() is None:  # a law of numpy methods
            logger.warning(
                "%s: the engine's rules run as Python with it, 100-1000 times slower; write its envelope on "
                "scalars (@fibrillar.scalar functions, docs/extending.md section 2) for compiled speed",
                exc,
            )
        else:
            logger.warning(
                "%s: the engine's rules run as Python with it, 100-1000 times slower (docs/extending.md)", exc
            )
        return python_kernels_of(parts), True


def _said_why(part: Any) -> bool:
    """True for a part written on scalars that numba could not compile: it warned once, saying why."""
    return bool(getattr(part, "on_scalars", False)) and part.kernel() is None and part._scalar_state[2] is None


def paper_grid(parts: SceneParts, step: float) -> SampledSurface:
    """The surface sampled every ``surface_spacing`` (e, section 3) over every surface-frame x a fibre can reach
    along the path: what the paper's scheme sees (docs/model.md 9.13)."""
    fibres, path = parts.fibres, parts.path
    reach = float(np.max(fibres.rest_length)) * 1.5
    ox, _ = path.offset(path.positions(step))
    lo = float(np.min(fibres.root_x)) - reach - float(np.max(ox))
    hi = float(np.max(fibres.root_x)) + reach - float(np.min(ox))
    d_lo, d_hi = parts.surface.domain
    spacing = parts.scene.numerics.surface_spacing
    lo, hi = max(lo, d_lo + spacing), min(hi, d_hi - spacing)
    return parts.surface.sampled(lo, hi, spacing)


#: the parts' functions the rules call, by the name a traceback shows them under (_raised_in)
_LAW_FUNCTIONS = ("hold_margin", "slide_floor", "shear_limits")
_SURFACE_FUNCTIONS = ("height", "slope")


def _raised_in(exc: BaseException) -> str | None:
    """The innermost law or surface function in ``exc``'s traceback (the rules run as Python), or None."""
    found, tb = None, exc.__traceback__
    while tb is not None:
        name = tb.tb_frame.f_code.co_name.removeprefix("method_")
        if name in _LAW_FUNCTIONS + _SURFACE_FUNCTIONS:
            found = name
        tb = tb.tb_next
    return found


def _kernel_fault(exc: Exception, parts: SceneParts, python: bool = False) -> str:
    """What went wrong in a kernel, naming the plugin: a law kernel's non-finite output, or what a kernel raised."""
    compiled = "" if python else "compiled "
    if isinstance(exc, KernelFault):
        method, value, *inputs = exc.args
        names = {"hold_margin": ("normal", "tangential", "peel_angle"), "slide_floor": ("peel_angle",),
                 "shear_limits": ("normal", "peel_angle")}[method]  # fmt: skip
        shown = ", ".join(f"{n}={v:.6g}" for n, v in zip(names, inputs, strict=True))
        called = method if python else f"its compiled {method}"
        return f"{describe_part(parts.law)} returned {value} from {called}({shown})"
    where = _raised_in(exc) if python else None
    if where in _LAW_FUNCTIONS:
        return f"{describe_part(parts.law)} raised {type(exc).__name__}: {exc} in {where}"
    if where in _SURFACE_FUNCTIONS:
        return f"{describe_part(parts.surface)} raised {type(exc).__name__}: {exc} in {where}"
    kernels = f"{describe_part(parts.law)}, {describe_part(parts.surface)} or the fibre model"
    return f"a {compiled}kernel ({kernels}) raised {type(exc).__name__}: {exc}"


class Simulator:
    """Runs one scene along its load path: every fibre advanced by the rules of
    :mod:`fibrillar.engine.compiled.rules` (compiled, or run as Python), the events handed to the observers."""

    def __init__(self, parts: SceneParts, observers: Iterable[object] = ()) -> None:
        self.parts = parts
        self.scene = scene = parts.scene
        self.fibres = parts.fibres
        self.path = parts.path
        self.paper = scene.numerics.scheme == "paper"
        #: events are located inside their step (the continuous scheme), or carry the step's end (the paper's)
        self.located = not self.paper
        if self.paper and getattr(self.path, "controlled", False):
            raise MissingKernel(
                f"the load path {self.path.name!r} is a controlled path: it runs with the continuous scheme only"
            )
        (self.fibre_kernel, self.law_kernel, self.surface_kernel), self.python = choose_kernels(parts)
        # the scene's effects (fibrillar.physics.effect): their state after the rules' own columns of S, their
        # constants after the run's own in C
        self.effects = tuple(parts.effects)
        if self.effects and self.paper:
            names = ", ".join(repr(e.name) for e in self.effects)
            raise MissingKernel(f"the effect {names} runs with the continuous scheme only")
        self.slots = effect_slots([type(e) for e in self.effects], len(r.STATE_COLUMNS), len(r.CONSTANTS))
        # an effect numba cannot compile runs, with the rules, as Python (its reason warned once: compile_problem)
        self.python = self.python or any(compile_problem(type(e)) for e in self.effects)  # type: ignore[arg-type]
        self.name = "python" if self.python else NAME
        # what a part's code can raise inside the rules: compiled, a KernelFault or an arithmetic error; as
        # Python, anything (a plugin's own bug), which is then named with the function it came from
        self._faults = (Exception,) if self.python else (KernelFault, ArithmeticError)
        surface = parts.surface
        feature = surface.feature_length
        self.grid = np.zeros(2)  # the paper's scheme's sample positions (a dummy for the continuous scheme)
        if self.paper:  # the rules see the surface sampled every e (docs/model.md 9.13)
            sampled = paper_grid(parts, scene.numerics.step)
            self.grid = np.ascontiguousarray(sampled.x, dtype=float)
            kernel = sampled.kernel()
            self.surface_kernel = uncompiled(kernel) if self.python else kernel
        # compiled, every law and surface share one engine: their functions called through their buffers (thunks.py);
        # so do a scene's effects, through their thunk (its address in C[r.EFFECTS]; 0 where there are none)
        self._bound = bind(self.law_kernel, self.surface_kernel, self.python, effects=bool(self.effects))
        through = isinstance(self._bound.law, indirect.Through)
        bound_effects = indirect.Through("effects") if through else self.slots
        self.steps = engine_steps(
            self.fibre_kernel, self._bound.law, self._bound.surface, bound_effects, python=self.python, paper=self.paper
        )
        observers, self.log = with_event_log(scene, observers)
        self.hooks = make_hooks(observers)
        # pluggy's manager is a reference cycle (its hook callers hold its bound methods), so what it holds, the
        # event log's rows among them (112 MB in a spatula run), would outlive the run and its result until the
        # cyclic collector next ran (a sweep's next run then took fresh memory beside it): let go with this object
        weakref.finalize(self, release_observers, self.hooks)
        self.count = self.fibres.count
        self.step = scene.numerics.step
        effects = scene.effects
        rest_length = np.asarray(self.fibres.rest_length, dtype=float)
        # side contact samples the shaft at these fractions of its length (docs/model.md 9.7)
        longest = float(rest_length.max())
        most = numerics.SHAFT_SAMPLES_MAX
        samples = 16 if feature is None else int(np.clip(math.ceil(16 * longest / feature), 16, most))
        self.frac = np.linspace(0.02, 1.0, samples + 1)
        spacing = numerics.SWEEP_SPACING
        constants = {
            "lean": 1.0 if math.cos(math.radians(scene.array.angle_deg)) >= 0 else -1.0,
            "s_tol": self.step * numerics.S_TOL_STEPS,
            "u_tol": numerics.U_TOL,
            "sweep_spacing": spacing if feature is None else min(spacing, feature / 64),
            # the paper's scheme checks a swing-back's shaft against the sampled profile's feature, e
            "feature_length": float(self.grid[1] - self.grid[0])
            if self.paper
            else (0.0 if feature is None else float(feature)),
            "max_rest_length": float(rest_length.max()),
            "sliding": float(effects.sliding),
            "buckling": float(effects.buckling),
            "side_contact": float(effects.side_contact),
            "reattachment": float(effects.reattachment),
            "concave": float(surface.concave),
            "event_budget": float(numerics.event_budget(self.step)),
            "force_tol": numerics.FORCE_TOL,
            "gap_tol": numerics.GAP_TOL,
            "stick_tol": numerics.STICK_TOL,
            "height_min": float(self.surface_kernel.height_min),
            "height_max": float(self.surface_kernel.height_max),
            "slope_max": float(self.surface_kernel.slope_max),
            "slide_scan": float(numerics.SLIDE_SCAN),
            "paper": float(self.paper),
            "side_memo": float(self._memo_column() if effects.side_contact else -1),
            "effects": 0.0,  # set below where the effects are called through their thunk
        }
        self.constants = np.array([constants[k] for k in r.CONSTANTS] + self._effect_constants(), dtype=np.float64)
        if through and self.effects:
            columns = len(r.STATE_COLUMNS) + sum(slot.width for slot in self.slots)
            address = effects_thunk(self.slots, columns, len(self.constants))
            self.constants[r.EFFECTS] = effects_address(address)

    @property
    def rule_params(self) -> tuple[Any, Any, Any]:
        """(FP, LP, SP): the fibre's, the law's and the surface's params as the bound rules take them (compiled: the
        law's and the surface's buffers, fibrillar.engine.compiled.indirect)."""
        return _packed(self.fibre_kernel.params), self._bound.law_params, self._bound.surface_params

    def _advance_at(self, FP: Any, LP: Any, SP: Any, S: np.ndarray, band: np.ndarray) -> Any:
        """steps.advance_fibres's address for the step loop (native.address: the loop calls it through it, so that
        the loop's machine code holds none of the rules). Found once: every call of this simulator passes arguments
        of the same numba types (its own arrays, made alike: C-contiguous float64 state, events and constants,
        int64 counters, the same parts' params)."""
        at = getattr(self, "_advance_address", None)
        if at is None:
            ev, cnt = np.zeros((1, len(r.EVENT_COLUMNS))), np.zeros(r.N_COUNTERS, dtype=np.int64)
            seg, sa, sb, i0 = (0.0,) * 5, 0.0, 0.0, np.int64(0)  # a segment, a step's ends and a fibre range
            args = (FP, LP, SP, S, self.constants, seg, self.frac, self.grid, band, ev, cnt, sa, sb, i0, i0)
            self._advance_address = at = native.address(self.steps.advance_fibres, args)
        return at

    def _fibre_ranges(self) -> list[tuple[int, int]]:
        """The fibres each thread takes through a chunk of steps (steps.advance_steps): contiguous ranges of at
        least MIN_PER_THREAD fibres, one per thread of :func:`threads`; one range (one thread, the step loop alone)
        where the rules run as Python."""
        if not isinstance(self.steps.run_steps, Dispatcher):
            return [(0, self.count)]
        n = max(1, min(threads(), self.count // MIN_PER_THREAD))
        edges = [round(j * self.count / n) for j in range(n + 1)]
        return list(itertools.pairwise(edges))

    def _launch(
        self, ranges: list[tuple[int, int]], params: tuple[Any, Any, Any], S: np.ndarray, band: np.ndarray,
        positions: np.ndarray, ox: np.ndarray, oy: np.ndarray, k0: int, k1: int,
    ) -> _Chunk:  # fmt: skip
        """Steps k0 .. k1 - 1 (k0 >= 1) set going with each range of fibres on a thread of its own
        (steps.advance_steps, without the GIL); :meth:`_record` waits for them and records them. The threads take
        the chunk while this thread records the one before (steps.py, "a chunk of steps on several threads")."""
        FP, LP, SP = params
        steps, n_steps = self.steps, k1 - k0
        at = self._advance_at(FP, LP, SP, S, band)
        f_all = np.empty((n_steps, self.count), dtype=np.complex128)
        m_all = np.empty((n_steps, self.count))
        # two sets of the threads' event buffers, (thread, row, column), taken in turn: the chunk being recorded
        # reads one while the threads write the other
        sets = getattr(self, "_thread_events", None)
        if sets is None or sets[0].shape[0] != len(ranges):  # the first chunk, or a run with another thread count
            sets = self._thread_events = [np.zeros((len(ranges), 1024, len(r.EVENT_COLUMNS))) for _ in range(2)]
        self._turn = which = 1 - getattr(self, "_turn", 1)
        if sets[which].shape[1] < sets[1 - which].shape[1]:  # the other set grew (_advanced): this one is made
            sets[which] = np.empty(sets[1 - which].shape)  # as large at once, not by its threads' doublings
        evs = sets[which]
        counters = np.zeros((len(ranges), r.N_COUNTERS), dtype=np.int64)
        ends = np.zeros((len(ranges), n_steps), dtype=np.int64)

        def part(t: int) -> tuple[int, int, int, np.ndarray]:
            lo, hi = ranges[t]
            return steps.advance_steps(
                FP, LP, SP, S, self.constants, self.frac, self.grid, band, positions, ox, oy, k0, k1, lo, hi,
                evs[t], counters[t], ends[t], f_all, m_all, at,
            )  # fmt: skip

        start = S[:, : self._memo_column()].copy()  # before the threads move it (its state, not side contact's memo)
        pool = _pool(threads())
        futures = [pool.submit(part, t) for t in range(len(ranges))]
        return _Chunk(k0, k1, start, futures, which, counters, ends, f_all, m_all)

    def _advanced(self, chunk: _Chunk) -> bool:
        """Wait for a chunk's threads; False where any range stopped (a kernel's error, a non-finite force, an
        overflow): nothing of it is recorded, and only S changed. Else the threads' events are in
        ``self._thread_events[chunk.which]``, grown to the largest thread's buffer where any grew."""
        concurrent.futures.wait(chunk.futures)
        if any(f.exception() is not None for f in chunk.futures):
            return False
        results = [f.result() for f in chunk.futures]
        if any(st for st, _, _, _ in results):
            return False
        evs = self._thread_events[chunk.which]
        rows = max(ev_t.shape[0] for _, _, _, ev_t in results)
        if rows > evs.shape[1]:  # a thread grew its buffer (advance_range): the set made anew, the events kept
            grown = np.empty((evs.shape[0], rows, evs.shape[2]))
            for t, (_, _, _, ev_t) in enumerate(results):
                m = int(chunk.ends[t, -1])
                grown[t, :m] = ev_t[:m]
            self._thread_events[chunk.which] = grown
        return True

    def _record(
        self, chunk: _Chunk, positions: np.ndarray, f_prev: np.ndarray, ev: np.ndarray, cnt: np.ndarray,
        counts: np.ndarray, keep: bool, kept: np.ndarray, out: np.ndarray, modes: np.ndarray, sign: float,
    ) -> tuple[int, int, int, np.ndarray, np.ndarray, int]:  # fmt: skip
        """A chunk the threads advanced (:meth:`_advanced`), recorded in one pass: what run_steps returns, the same
        bit for bit (steps.finish_steps: each step's events merged in the fibres' order, numbered on, recorded)."""
        for c in (r.BUDGET_HITS, r.SLID_OFF, r.PAPER_OSCILLATIONS):
            cnt[c] += chunk.counters[:, c].sum()
        rows = int(chunk.ends[:, -1].sum())  # the chunk's events
        if keep and kept.shape[0] < rows:  # room for them made here at once, not by finish_step's doublings (a
            kept = np.empty((max(rows, 2 * kept.shape[0]), kept.shape[1]))  # spatula run's chunk: 450 k rows)
        ev, kept, n_kept = self.steps.finish_steps(
            chunk.k0, chunk.k1 - chunk.k0, positions, self._thread_events[chunk.which], chunk.ends, ev, cnt, f_prev,
            chunk.f_all, chunk.m_all, sign, counts, keep, kept, out, modes, self.constants[r.PAPER] == 0.0,
        )  # fmt: skip
        return 0, chunk.k1, -1, ev, kept, n_kept

    def _band(self, FP: np.ndarray) -> np.ndarray:
        """The free fibres' slope bands (steps.slope_band) of the fibre params ``FP``, made once per FP (a trial
        whose backing turns brings new ones)."""
        made = getattr(self, "_bands", None)
        if made is None or made[0] is not FP:
            self._bands = made = (FP, self.steps.slope_band(FP[:, r.REST_ANGLE]))
        return made[1]

    def _effect_constants(self) -> list[float]:
        """Every effect's constants, in slot order, as floats (finite: else the effect's fault, named)."""
        values: list[float] = []
        for effect in self.effects:
            c: Any = effect.constants()
            if not isinstance(c, effect.Constants):
                raise TypeError(f"effect {effect.name!r}: constants() must return its Constants, got {c!r}")
            named: Any = c  # a NamedTuple (isinstance narrowed it to object for the type checker)
            for field, value in zip(named._fields, named, strict=True):
                if not (isinstance(value, int | float) and math.isfinite(value)):
                    raise ValueError(f"effect {effect.name!r}: constant {field} = {value!r} is not a finite number")
                values.append(float(value))
        return values

    def _effect_view(self, slot: Any, S: np.ndarray) -> np.ndarray:
        return S[:, slot.state : slot.state + slot.width]

    def _memo_column(self) -> int:
        """The first of the columns of S, after the state's and the effects' own, in which each fibre keeps side
        contact's memo of its shaft's clearance from step to step (rules.carry_memo)."""
        return len(r.STATE_COLUMNS) + sum(slot.width for slot in self.slots)

    def _state_width(self) -> int:
        """The columns of S: the state's, the effects', and side contact's memo where it is on."""
        return self._memo_column() + (memo_layout(self.frac.size)[4] if self.constants[r.SIDE_MEMO] >= 0 else 0)

    def _initial_state(self) -> np.ndarray:
        f = self.fibres
        S = np.zeros((self.count, self._state_width()))
        if self.constants[r.SIDE_MEMO] >= 0:
            S[:, int(self.constants[r.SIDE_MEMO])] = np.nan  # each fibre's memo holds nothing yet
        S[:, r.THETA] = f.rest_angle
        S[:, r.RC] = f.rest_length
        S[:, r.AWAY] = np.where(np.cos(f.rest_angle) >= 0, -1.0, 1.0)  # side contact turns this way
        S[:, r.REST_X], S[:, r.REST_Y] = f.rest_tips()
        S[:, r.MEMO_SA] = S[:, r.SURFACE_U] = np.nan  # nothing remembered yet
        S[:, r.LAW_SCALE] = 1.0
        for slot in self.slots:  # each effect's declared initial state, and the law scale it starts with
            self._effect_view(slot, S)[:] = np.asarray(list(slot.cls.state.values()), dtype=np.float64)
        pairs = zip(self.effects, self.slots, strict=True)
        scaling = [(effect.constants(), slot) for effect, slot in pairs if slot.cls.scales_law()]
        for i in range(self.count) if scaling else ():
            scale = 1.0
            for c, slot in scaling:  # as the compiled k_effects_transition multiplies them (build._effects_code)
                scale = scale * float(slot.cls.law_scale(c, S[i, slot.state : slot.state + slot.width]))
            S[i, r.LAW_SCALE] = r.LAW_SCALE_MIN if 0.0 < scale < r.LAW_SCALE_MIN else scale
        self._check_law_scale(S, 0)
        return S

    def _check_law_scale(self, S: np.ndarray, step: int) -> None:
        """Stop the run where an effect gave a fibre a law scale that is not a positive finite number (an effect's
        fault: the law would be flipped or NaN), naming the step, the fibre and the effects that scale the law."""
        if not any(slot.cls.scales_law() for slot in self.slots):
            return
        scale = S[:, r.LAW_SCALE]
        bad = np.flatnonzero(~(np.isfinite(scale) & (scale > 0)))
        if bad.size:
            names = ", ".join(repr(e.name) for e, s in zip(self.effects, self.slots, strict=True) if s.cls.scales_law())
            i = int(bad[0])
            raise SimulationError(
                f"by step {step}: fibre {i}'s law scale is {float(scale[i])!r}: the effect {names} must return a "
                "positive, finite law_scale (docs/extending.md, 'Adding an effect')"
            )

    def _effect_summary(self, S: np.ndarray) -> dict:
        """Each effect's state at the run's end, per column: mean, min, max over the fibres (summary.json)."""
        return {
            effect.name: {
                column: {"mean": float(values.mean()), "min": float(values.min()), "max": float(values.max())}
                for column, values in zip(slot.cls.state, self._effect_view(slot, S).T, strict=True)
            }
            for effect, slot in zip(self.effects, self.slots, strict=True)
        }

    def effect_state(self, S: np.ndarray | None = None) -> dict[str, dict[str, np.ndarray]]:
        """Each effect's state per fibre, by effect and column, of ``S`` (default: at the end of the last run, or
        as committed by trial steps)."""
        if S is None:
            S = self.final_state if hasattr(self, "final_state") else self._state[0]
        return {
            effect.name: {c: v.copy() for c, v in zip(slot.cls.state, self._effect_view(slot, S).T, strict=True)}
            for effect, slot in zip(self.effects, self.slots, strict=True)
        }

    def _wants_events(self) -> bool:
        """True unless the only listener is an event log that keeps nothing (then rows are not kept)."""
        for impl in self.hooks.hook.fibrillar_events.get_hookimpls():
            if not (isinstance(impl.plugin, EventLog) and not impl.plugin.keep):
                return True
        return False

    def run(self, progress: Callable[[float], None] | None = None) -> Result:
        self.log.restart()  # a second run of this Simulator returns its own events, not both runs'
        if getattr(self.path, "controlled", False):
            return self._run_controlled(progress)
        if not is_cached(self.steps):
            print("fibrillar: compiling the engine for this fibre, law and surface (once; cached on disk) ...",
                  file=sys.stderr, flush=True)  # fmt: skip
        started = time.perf_counter()
        positions = np.ascontiguousarray(self.path.positions(self.step), dtype=float)
        ox, oy = (np.ascontiguousarray(v, dtype=float) for v in self.path.offset(positions))
        n_rows = len(positions)
        S = self._initial_state()
        rest_x, rest_y = S[:, r.REST_X], S[:, r.REST_Y]
        pressed = pressed_at_start(rest_y - self.parts.surface_height(rest_x, positions[0]))
        FP, LP, SP = self.rule_params
        band = self._band(FP)
        ev = np.zeros((1024, len(r.EVENT_COLUMNS)))
        kept = np.zeros((1024, len(r.EVENT_COLUMNS)))
        cnt = np.zeros(r.N_COUNTERS, dtype=np.int64)
        counts = np.zeros(COUNTS_SHAPE, dtype=np.int64)
        out = np.zeros((n_rows, rec.OUT_COLUMNS))
        modes = np.zeros((n_rows, 5), dtype=np.int64)
        f_prev = np.zeros(self.count, dtype=np.complex128)
        keep = self._wants_events()
        sign = float(self.path.drag_direction)
        self.hooks.hook.fibrillar_run_started(scene=self.scene, fibres=self.fibres)
        view = wants_view(self.hooks)
        columns = np.empty((self.count, 6))
        ranges = self._fibre_ranges()
        # the view is taken at every step's end; else chunks of a twentieth of the path (a call from Python to each
        # thread costs its arguments' typing, about 0.1 ms), whatever the thread count (the law-scale check and the
        # progress are taken at a chunk's end, so the same chunks name the same step), at most CHUNK_CELLS fibre-steps
        chunk = 1 if view else max(1, min((n_rows - 1) // 20, CHUNK_CELLS // self.count))
        threaded = not view and len(ranges) > 1
        ahead: _Chunk | None = None  # the chunk the threads are taking while this thread records the one before
        k = 0
        try:
            while k < n_rows:
                k1 = min(n_rows, k + (1 if k == 0 else chunk))
                done = None
                if k > 0 and threaded:
                    job = ahead or self._launch(ranges, (FP, LP, SP), S, band, positions, ox, oy, k, k1)
                    ahead = None
                    if self._advanced(job):
                        if k1 < n_rows:  # the next chunk set going, recorded at the next round
                            k2 = min(n_rows, k1 + chunk)
                            ahead = self._launch(ranges, (FP, LP, SP), S, band, positions, ox, oy, k1, k2)
                        state = S if ahead is None else ahead.start  # the state at this chunk's end
                        done = self._record(job, positions, f_prev, ev, cnt, counts, keep, kept, out, modes, sign)
                    else:  # a range stopped (an error, a non-finite force): the chunk again on one thread
                        S[:, : job.start.shape[1]] = job.start  # its memo, valid as it is, kept (rules.carry_memo)
                try:
                    if done is None:
                        state, start = S, (S.copy(), f_prev.copy())
                        done = self.steps.run_steps(
                            FP, LP, SP, S, self.constants, self.frac, self.grid, band, positions, ox, oy, k, k1,
                            f_prev, ev, cnt, counts, keep, kept, out, modes, sign,
                            self._advance_at(FP, LP, SP, S, band),
                        )  # fmt: skip
                    status, k_end, fibre, ev, kept, n_kept = done
                except self._faults as exc:  # a plugin's kernel: NaN or inf, or an error it raised
                    raise self._located(exc, k, k1, start, positions, ox, oy, (FP, LP, SP), sign) from exc
                self._check_law_scale(state, k_end)
                if keep:
                    self._deliver(kept[:n_kept], k, k_end)
                if status:
                    self._non_finite(k_end, positions[k_end], S, fibre, status)
                if not keep and self._logs_only() is None:  # an event log keeps nothing of a step with none
                    for step in range(k, k_end):
                        self.hooks.hook.fibrillar_events(step=step, events=np.empty(0, dtype=EVENT_DTYPE))
                if view:  # chunks of one step: the state is that of step k_end - 1's end
                    last = k_end - 1
                    steps = self.steps
                    steps.array_view(FP, SP, S, self.constants, steps.step_segment(positions, ox, oy, last),
                                     positions[last], columns)  # fmt: skip
                    self.hooks.hook.fibrillar_array(
                        step=last, path_position=float(positions[last]), array=as_view(columns)
                    )
                k = k_end
                if progress is not None:
                    progress(k / n_rows)
        finally:
            if ahead is not None:  # stopped while the threads took the next chunk: they finish before S is read
                concurrent.futures.wait(ahead.futures)
        phases = np.asarray(self.path.phase(positions), dtype=np.int8)
        trace = trace_from_arrays(positions, ox, oy, phases, self.path.drag_direction, out, modes)
        return self._result(trace, counts, S, cnt, pressed, started)

    def _result(
        self, trace: Trace, counts: NDArray[np.int64], S: NDArray[np.float64], cnt: NDArray[np.int64], pressed: int,
        started: float, extra: dict[str, Any] | None = None,
    ) -> Result:  # fmt: skip
        """The run's result from its trace, transition counts, final state and counters; observers told.
        ``extra``: tables a controlled path adds to the summary (``ControlledPath.summary_tables``)."""
        tally = {(int(b), int(a), int(c)): int(counts[b, a, c]) for b, a, c in zip(*np.nonzero(counts), strict=True)}
        result = Result.build(
            self.scene,
            trace,
            tally,
            initial_modes=np.zeros(self.count, dtype=np.int8),
            final_modes=S[:, r.MODE].astype(np.int8),
            wall_time=time.perf_counter() - started,
            diagnostics={
                "event_budget_hits": int(cnt[r.BUDGET_HITS]),
                "slid_off": int(cnt[r.SLID_OFF]),
                **({"paper_oscillations": int(cnt[r.PAPER_OSCILLATIONS])} if self.paper else {}),
                "pressed_at_start": pressed,
            },
            engine=self.name,
            law=self.parts.law,
        )
        result.summary.update(extra or {})
        if self.effects:  # the effects' state at the end (a run without effects keeps today's summary)
            result.summary["effects"] = self._effect_summary(S)
        self.final_state = S
        self.hooks.hook.fibrillar_run_finished(result=result)
        return result.with_log(self.log)

    # -- trial steps (fibrillar.engine.stepping) ----------------------------------
    # The committed state and a scratch copy of it are allocated once, in start(): a trial copies the
    # committed state into the scratch (np.copyto, no allocation) and advances it; commit() swaps the two.
    # So a trial costs what a step of run() costs, whatever drives it (a force-controlled path tries
    # several positions for each one it keeps).

    def start(self, s0: float | None = None, x0: float | None = None, y0: float | None = None) -> ArrayForce:
        """The array at rest with the surface origin at (x0, y0) (default: the path's first position and its
        offset), the tips that touch there attached; committed as step 0."""
        if s0 is None:
            s0 = float(self.path.positions(self.step)[0])
        if x0 is None or y0 is None:
            x0, y0 = (float(v) for v in self.path.offset(s0))
        self._params = self.rule_params
        self.counts = np.zeros(COUNTS_SHAPE, dtype=np.int64)
        self.log.restart()  # the events of this start's steps only (run() restarts it too)
        S = self._initial_state()
        self._state = (S, np.zeros(r.N_COUNTERS, dtype=np.int64), np.zeros(self.count, complex))
        self._scratch = tuple(a.copy() for a in self._state)
        self._trial_counts = np.zeros_like(self.counts)
        self._out, self._modes = np.zeros((2, rec.OUT_COLUMNS)), np.zeros((2, 5), dtype=np.int64)
        self._ev = np.zeros((1024, len(r.EVENT_COLUMNS)))
        self._kept = np.zeros((1024, len(r.EVENT_COLUMNS)))
        self._segment = np.zeros((3, 2))  # the trial's chord: path positions, surface x, surface y
        self._committed = (-1, s0, x0, y0)
        self._pending: tuple[int, float, float, float, int, int, Any] | None = None
        self._rows: list[tuple] = []  # each committed step: (s, x, y, phase, out row, modes row)
        self._view = wants_view(self.hooks)
        force = self._trial_step(s0, x0, y0, 0)
        self.commit()
        return force

    def trial(self, s: float, x: float, y: float, fibres: Any = None) -> ArrayForce:
        """The array's force with the surface origin moved from the committed position straight to
        world (x, y), m, at path position ``s`` > the committed one. Keep it (:meth:`commit`) or not
        (:meth:`back`, or another trial). ``fibres``: the fibres as a backing that turns carries them in this
        trial (their roots and rest angles; docs/model.md 9.16), kept with the step; default as committed."""
        _, sa, _, _ = self._committed
        if not s > sa:
            raise ValueError(f"a trial step must move forward along the path: s = {s!r} <= {sa!r}")
        return self._trial_step(float(s), float(x), float(y), 1, fibres)

    def _trial_step(self, s: float, x: float, y: float, k: int, fibres: Any = None) -> ArrayForce:
        """Step k (0: the start, 1: a trial) of the chord from the committed position to (s, x, y), from a copy
        of the committed state into the scratch buffers (with ``fibres``, on their roots and rest tips)."""
        step, sa, xa, ya = self._committed
        S, cnt, f_prev = self._scratch
        # the state's columns, not side contact's memo: a memo is valid wherever it came from (rules.carry_memo),
        # and it is a column per sample of the shaft (367 for a paper fibre), which a trial would copy for nothing
        w = self._memo_column()
        np.copyto(S[:, :w], self._state[0][:, :w])
        for scratch, state in zip(self._scratch[1:], self._state[1:], strict=True):
            np.copyto(scratch, state)
        FP, LP, SP = self._params
        if fibres is not None:  # the backing turned: its roots, rest angles and the free tips' rest positions
            FP = _packed(fibres.kernel().params)
            S[:, r.REST_X], S[:, r.REST_Y] = fibres.rest_tips()
        self._trial_counts.fill(0)
        self._modes[k].fill(0)  # finish_step counts the fibres in each mode into it
        positions, ox, oy = self._segment[0, :], self._segment[1, :], self._segment[2, :]
        positions[:], ox[:], oy[:] = (sa, s), (xa, x), (ya, y)
        if k == 0:
            positions, ox, oy = positions[1:], ox[1:], oy[1:]
        sign = float(self.path.drag_direction)
        start = (self._state[0], self._state[2])  # the committed state and forces: the step's start, untouched
        try:
            status, _, fibre, self._ev, self._kept, n_kept = self.steps.run_steps(
                FP, LP, SP, S, self.constants, self.frac, self.grid, self._band(FP), positions, ox, oy, k, k + 1,
                f_prev, self._ev, cnt, self._trial_counts, True, self._kept, self._out, self._modes, sign,
                self._advance_at(FP, LP, SP, S, self._band(FP)),
            )  # fmt: skip
        except self._faults as exc:
            raise self._located(exc, k, k + 1, start, positions, ox, oy, (FP, LP, SP), sign, step + 1) from exc
        if status:
            self._non_finite(step + 1, positions[k], S, fibre, status)
        self._check_law_scale(S, step + 1)
        self._pending = (step + 1, s, x, y, n_kept, k, FP)
        total = complex(self._out[k, rec.O_TOTAL_X], self._out[k, rec.O_TOTAL_Y])
        return array_force(total, self.path.drag_direction, int(self._out[k, rec.O_EVENTS]))

    def commit(self, phase: int | None = None) -> None:
        """Keep the last trial: its events reach the observers, later trials start from it, and it becomes a
        sample of the run's trace, in ``phase`` (default: the path's phase at its position)."""
        if self._pending is None:
            raise RuntimeError("commit() needs a trial() to keep")
        step, s, x, y, n_kept, k, FP = self._pending
        self._params = (FP, *self._params[1:])
        self._state, self._scratch = self._scratch, self._state  # type: ignore[assignment]  # the same arrays
        self.counts += self._trial_counts
        logs = self._logs_only()
        if logs is None or (n_kept and any(log.keep for log in logs)):  # a log that keeps none takes nothing
            events = self._events(self._kept[:n_kept])
            events["step"] = step
            if logs is None:
                self.hooks.hook.fibrillar_events(step=step, events=events)
            else:
                for log in logs:
                    log.fibrillar_events(step=step, events=events)
        if phase is None:
            phase = int(np.asarray(self.path.phase(s)))
        self._rows.append((s, x, y, int(phase), self._out[k].copy(), self._modes[k].copy()))
        if self._view:
            columns = np.empty((self.count, 6))
            segment = self.steps.step_segment(np.array([s]), np.array([x]), np.array([y]), 0)
            FP, _, SP = self._params
            self.steps.array_view(FP, SP, self._state[0], self.constants, segment, s, columns)
            self.hooks.hook.fibrillar_array(step=step, path_position=float(s), array=as_view(columns))
        self._committed, self._pending = (step, s, x, y), None

    def back(self) -> None:
        """Forget the last trial: the array is again as committed."""
        self._pending = None

    # -- the committed state kept and taken up again (a controller that forks: fibrillar limit's directions) --

    def save(self) -> Any:
        """A copy of everything committed (the fibres' state, counters, counts, the trace's rows), to
        :meth:`restore` in this engine or another one of the same scene; None while a trial is pending, or if
        an observer would miss the steps a restore skips (it listens to events, or watches the array)."""
        if self._pending is not None or self._view or self._wants_events():
            return None
        saved = (tuple(a.copy() for a in self._state), self.counts.copy(), self._committed, list(self._rows))
        return (*saved, self._params[0])

    def restore(self, saved: Any) -> None:
        """The array as :meth:`save` kept it: later trials go on from there, as if this engine had committed
        those steps itself (the same forces, events and trace)."""
        state, counts, committed, rows, fibre_params = saved
        for mine, kept in zip(self._state, state, strict=True):
            np.copyto(mine, kept)
        np.copyto(self.counts, counts)
        self._committed, self._pending, self._rows = committed, None, list(rows)
        self._params = (fibre_params, *self._params[1:])

    def tip_forces(self) -> np.ndarray:
        """Each fibre's tip (x, y) and force on the surface (f_x, f_y), world m and N, one row per fibre, at the
        end of the pending trial, or of the last committed step (a backing's moment, docs/model.md 9.16)."""
        pending = self._pending
        if pending is not None:
            _, s, x, y, _, _, FP = pending
            S = self._scratch[0]
        else:
            _, s, x, y = self._committed
            FP, S = self._params[0], self._state[0]
        columns = np.empty((self.count, 6))
        segment = self.steps.step_segment(np.array([s]), np.array([x]), np.array([y]), 0)
        self.steps.array_view(FP, self._params[2], S, self.constants, segment, s, columns)
        return columns[:, [1, 2, 4, 5]]

    # -- a controlled path: the array driven through trial steps (fibrillar.physics.control) ----------

    def _run_controlled(self, progress: Callable[[float], None] | None) -> Result:
        """Run a :class:`fibrillar.physics.control.ControlledPath`: it drives the array by trial steps from the
        start, each committed step a sample of the trace; then the same result as :meth:`run` gives."""
        if not is_cached(self.steps):
            print("fibrillar: compiling the engine for this fibre, law and surface (once; cached on disk) ...",
                  file=sys.stderr, flush=True)  # fmt: skip
        started = time.perf_counter()
        self.hooks.hook.fibrillar_run_started(scene=self.scene, fibres=self.fibres)
        path: Any = self.path  # a fibrillar.physics.control.ControlledPath
        x0, y0 = (float(v) for v in path.start())
        rest_x, rest_y = self.fibres.rest_tips()
        pressed = pressed_at_start(rest_y - self.parts.surface_height(rest_x, 0.0))
        force = self.start(0.0, x0, y0)
        try:
            path.drive(self, force, progress)
        except ControlError as exc:  # the controller's own stop (fibrillar.physics.control), as any run's
            raise SimulationError(str(exc)) from exc
        rows = self._rows
        positions = np.array([row[0] for row in rows])
        out = np.array([row[4] for row in rows])
        modes = np.array([row[5] for row in rows])
        trace = trace_from_arrays(
            positions, np.array([row[1] for row in rows]), np.array([row[2] for row in rows]),
            np.array([row[3] for row in rows], dtype=np.int8), self.path.drag_direction, out, modes,
        )  # fmt: skip
        extra = path.summary_tables()
        return self._result(trace, self.counts, self._state[0], self._state[1], pressed, started, extra)

    def trial_knots(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pending trial's total force at its knots: (s, before, after), ``s`` the path position of each
        event that moves a force (ascending), ``before`` and ``after`` the array's force just before and just
        after it, rows (normal_force, shear_force) with the trace's signs; ``before`` has one more row, the
        trial's end. Each fibre's force is a straight line between its events (docs/model.md 9.9), so these
        are exact to second order in the chord; a controller finds the tops of a sawtooth from them (9.16).
        Empty, the end's force alone, where nothing is pending or the events are not located (the paper's
        scheme)."""
        if self._pending is None:
            return np.empty(0), np.empty((0, 2)), np.empty((0, 2))
        _, s, _, _, n_kept, _, _ = self._pending
        _, sa, _, _ = self._committed
        kept = self._kept[:n_kept] if self.constants[r.PAPER] == 0.0 else self._kept[:0]
        where, left, right = rec.chord_knots(kept, sa, s, self._state[2], self._scratch[2])
        d = float(self.path.drag_direction)

        def signed(total: np.ndarray) -> np.ndarray:
            # as stepping.array_force: world sums of the fibres' forces to the trace's signs
            return np.column_stack((0.0 - total.imag, 0.0 - d * total.real))

        return where, signed(left), signed(right)

    def mode_counts(self) -> np.ndarray:
        """How many fibres are in each mode (index: :class:`fibrillar.physics.modes.Mode`) at the end of the
        pending trial, or of the last committed step if none is pending."""
        if self._pending is not None:
            return self._modes[self._pending[5]].copy()
        return self._rows[-1][5].copy()

    @property
    def modes(self) -> np.ndarray:
        """Each fibre's mode, as committed."""
        return self._state[0][:, r.MODE].astype(np.int8)

    def _located(
        self, exc: Exception, k0: int, k1: int, start: tuple[Any, Any], positions: NDArray[np.float64],
        ox: NDArray[np.float64], oy: NDArray[np.float64], params: tuple[Any, Any, Any], sign: float,
        first: int | None = None,
    ) -> Exception:  # fmt: skip
        """The error for a kernel's fault in steps k0 .. k1 - 1 of ``positions``, naming the step and the fibre:
        the steps are replayed one by one from ``start`` (the state and forces before k0), then the faulting
        step with halves of the fibres made passive (they cannot change what the others do, docs/model.md
        9.12a), until one fibre is left that reproduces it. ``first`` numbers step k0 (default k0). An error
        that no replay reproduces is returned as it was."""
        FP, LP, SP = params
        S, f_prev = (a.copy() for a in start)

        def faults(
            S: Any, f_prev: Any, k: int
        ) -> Exception | None:  # the error of step k from state S, or None (S is advanced)
            try:
                self.steps.run_steps(
                    FP, LP, SP, S, self.constants, self.frac, self.grid, self._band(FP), positions, ox, oy, k, k + 1,
                    f_prev,
                    np.zeros((1024, len(r.EVENT_COLUMNS))), np.zeros(r.N_COUNTERS, dtype=np.int64),
                    np.zeros(COUNTS_SHAPE, dtype=np.int64), False, np.zeros((1, len(r.EVENT_COLUMNS))),
                    np.zeros((positions.size, rec.OUT_COLUMNS)), np.zeros((positions.size, 5), dtype=np.int64), sign,
                    self._advance_at(FP, LP, SP, S, self._band(FP)),
                )  # fmt: skip
            except self._faults as again:
                return again
            return None

        for k in range(k0, k1):
            at_start = (S.copy(), f_prev.copy())
            if faults(S, f_prev, k) is not None:
                break
        else:
            return exc

        # the step with only ``fibres`` active: (error or None, the state it ended in)
        def alone(fibres: Any) -> tuple[Exception | None, Any]:
            trial, f_trial = (a.copy() for a in at_start)
            off = np.ones(self.count, dtype=bool)
            off[fibres] = False
            # set aside through the rules' one writer of a mode; their events go to a scratch buffer
            scratch, scratch_cnt = np.zeros((self.count, len(r.EVENT_COLUMNS))), np.zeros(r.N_COUNTERS, np.int64)
            for i in np.flatnonzero(off):
                self.steps.r.set_aside(trial, self.constants, scratch, scratch_cnt, i, float(positions[k]))
            return faults(trial, f_trial, k), trial

        candidates = np.flatnonzero(at_start[0][:, r.PASSIVE] == 0.0)
        while candidates.size > 1:
            half = candidates[: candidates.size // 2]
            candidates = half if alone(half)[0] is not None else candidates[candidates.size // 2 :]
        again, trial = alone(candidates) if candidates.size else (None, None)
        where = f"step {k - k0 + (k0 if first is None else first)} (path position {positions[k]:.6g} m)"
        if again is None:
            return SimulationError(f"{where}: {_kernel_fault(exc, self.parts, self.python)}")
        i = int(candidates[0])
        mode = int(trial[i, r.MODE])  # type: ignore[index]  # not None where again is not None
        fault = _kernel_fault(again, self.parts, self.python)
        return SimulationError(f"{where}: fibre {i} in mode {mode} ({Mode(mode).name.lower()}): {fault}")

    def _non_finite(self, step: int, s: float, S: np.ndarray, fibre: int, status: int = 1) -> None:
        """Stop the run at a step's failed status (run_steps): a non-finite force (1), or (2) more events
        than the event buffer was sized for (an engine bug: rules.EVENTS_PER_ROUND)."""
        mode = int(S[fibre, r.MODE])
        what = (
            "has a non-finite force"
            if status == 1
            else f"raised more events than the buffer holds (rules.EVENTS_PER_ROUND = {r.EVENTS_PER_ROUND} per "
            "round is too few: please report this scene)"
        )
        raise SimulationError(
            f"step {step} (path position {s:.6g} m): fibre {fibre} in mode {mode} ({Mode(mode).name.lower()}) {what}"
        )

    @staticmethod
    def _events(rows: np.ndarray) -> np.ndarray:
        """Event rows as the structured array the observers know."""
        events = np.empty(len(rows), dtype=EVENT_DTYPE)
        as_events(rows, events)
        return events

    def _logs_only(self) -> list[EventLog] | None:
        """The event logs, if they are all the observers of the events (a run's usual case), else None. A log
        keeps rows, in the order it is handed them, whatever their step: so it can take a chunk of steps' events
        in one call, which spares a hook call per step (6,000 in a Fig. 5 run, about a tenth of fig5-jkr's time:
        docs/performance.md). Asked per chunk and per committed step, not once: an observer may be registered on
        ``hooks`` after the Simulator is made (tests/test_simulator.py's probe is)."""
        plugins = [impl.plugin for impl in self.hooks.hook.fibrillar_events.get_hookimpls()]
        logs = [plugin for plugin in plugins if type(plugin) is EventLog]
        return logs if len(logs) == len(plugins) else None

    def _deliver(self, rows: np.ndarray, k0: int, k1: int) -> None:
        """Each step's events, as the structured array the observers know, once per step (to the event logs
        alone: once per chunk of steps, _logs_only)."""
        logs = self._logs_only()
        if logs is not None and len(logs) == 1 and logs[0].keeps_all:  # written into the log itself
            as_events(rows, logs[0].reserve(len(rows)))
            logs[0].kept(len(rows))
            return
        events = self._events(rows)
        if logs is not None:
            for log in logs:
                log.fibrillar_events(step=k0, events=events)
            return
        bounds = np.searchsorted(events["step"], np.arange(k0, k1 + 1))
        for step in range(k0, k1):
            self.hooks.hook.fibrillar_events(step=step, events=events[bounds[step - k0] : bounds[step - k0 + 1]])


def trace_from_arrays(
    positions: NDArray, ox: NDArray, oy: NDArray, phases: NDArray, sign: float, out: NDArray, modes: NDArray
) -> Trace:
    """The trace from the compiled engine's per-step outputs (:mod:`fibrillar.engine.compiled.record`) at
    path positions with the surface origin at (ox, oy) in ``phases``, ``sign`` the drag direction, with the
    same signs and columns as :class:`TraceBuilder` gives."""
    n = len(positions)
    normal_integral = -out[:, rec.O_INT_Y]
    shear_integral = -sign * out[:, rec.O_INT_X]
    normal_integral[0] = shear_integral[0] = 0.0
    return Trace(
        step=np.arange(n, dtype=np.int64),
        phase=np.asarray(phases, dtype=np.int8),
        path_position=np.asarray(positions, dtype=float),
        surface_x=np.asarray(ox, dtype=float),
        surface_y=np.asarray(oy, dtype=float),
        normal_force=0.0 - out[:, rec.O_TOTAL_Y],  # 0.0 - x: no -0.0 in the files
        shear_force=0.0 - sign * out[:, rec.O_TOTAL_X],
        peak_tension_in_step=out[:, rec.O_PEAK_Y].copy(),
        shear_at_peak=-sign * out[:, rec.O_PEAK_X],
        max_shear_in_step=out[:, rec.O_MAX_SHEAR].copy(),
        normal_integral=normal_integral,
        shear_integral=shear_integral,
        modes=np.asarray(modes, dtype=np.int64),
        events_in_step=out[:, rec.O_EVENTS].astype(np.int64),
    )


#: the name this class had while a second, vectorised engine existed
CompiledEngine = Simulator
