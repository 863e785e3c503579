"""Plugin code that fails inside a run: caught where its output enters the engine, and named.

A tip law or a surface is a plugin's code. Every value it hands the engine
must be finite (``docs/extending.md`` section 1): a NaN margin compares false
with everything, so a tip whose law returns NaN would hold for ever and the run
would report adhesion no envelope allows. fibrillar.testing therefore calls the
scene's law and surface through :class:`CheckedLaw` and :class:`CheckedSurface`,
which turn an exception or a non-finite output into a :class:`PluginFault`
(one vectorised ``isfinite`` per call); the compiled engine checks each law
kernel's output where the rules receive it (:mod:`fibrillar.engine.compiled.build`) and
raises :class:`KernelFault`. The engine then finds the step and the fibre
(docs/model.md 9.12) and stops with a :class:`fibrillar.engine.numerics.SimulationError`
that names them and the plugin.
"""

from __future__ import annotations

import math

import numpy as np

from fibrillar.physics.laws import Contact


class KernelFault(FloatingPointError):
    """A law kernel returned NaN or inf inside the compiled engine; ``args[0]`` names the kernel."""


class PluginFault(Exception):
    """A law's or a surface's method raised, or returned a non-finite value, during a run.

    ``part`` is the object (law or surface), ``method`` its method's name,
    ``inputs`` the arguments of the first bad element (by name), ``error`` the
    exception it raised (None if it returned a non-finite value).
    """

    def __init__(
        self,
        part: object,
        method: str,
        inputs: dict[str, float],
        error: BaseException | None = None,
        value: float = float("nan"),
    ) -> None:
        self.part, self.method, self.inputs, self.error, self.value = part, method, inputs, error, value
        super().__init__(self.describe())

    def describe(self) -> str:
        what = describe_part(self.part)
        if self.error is not None:
            return f"{what} raised {type(self.error).__name__}: {self.error} in {self.method}"
        return f"{what} returned {self.value} from {_call(self.method, self.inputs)}"


def _call(method: str, inputs: dict[str, float]) -> str:
    return f"{method}({', '.join(f'{k}={v:.6g}' for k, v in inputs.items())})"


def describe_part(part: object) -> str:
    """``tip law 'jkr' of plugin 'jkr' (from fibrillar-jkr 0.1.0)``: the kind, its name and where it comes from."""
    from fibrillar.plugins.registry import get_registry

    registry = get_registry()
    for table, what in (("laws", "tip law"), ("surfaces", "surface"), ("paths", "load path")):
        for name, entry in getattr(registry, table).items():
            if entry.cls is type(part):
                return f"{what} {name!r} of plugin {entry.plugin!r} (from {entry.distribution})"
    from fibrillar.physics.laws import TipContactLaw
    from fibrillar.physics.surface import Surface

    cls = type(part)
    what = "tip law" if isinstance(part, TipContactLaw) else "surface" if isinstance(part, Surface) else "part"
    return f"{what} {getattr(part, 'name', cls.__name__)!r} ({cls.__module__}.{cls.__qualname__})"


def _finite(value) -> bool:
    """True if every element is finite: one reduction (a sum of finite numbers of a law's or a surface's size
    cannot overflow, and a NaN or an inf anywhere makes it NaN or inf)."""
    return math.isfinite(np.add.reduce(value, axis=None)) or bool(np.isfinite(value).all())


def _fault(part, method: str, names: tuple[str, ...], args: tuple, out) -> PluginFault | None:
    """The PluginFault for the first non-finite output (``out``: a value or a tuple of them) of
    ``method(*args)`` whose arguments are finite, or None: a NaN in, NaN out is not the plugin's doing (a
    fibre's non-finite force stops the run at the step's end, naming it)."""
    for value in out if isinstance(out, tuple) else (out,):
        shape = np.broadcast_shapes(*(np.shape(a) for a in args), np.shape(value))
        bad = ~np.isfinite(np.broadcast_to(value, shape))
        for a in args:
            bad &= np.isfinite(np.broadcast_to(a, shape))
        first = np.flatnonzero(bad)
        if first.size:
            k = int(first[0])
            inputs = {n: float(np.broadcast_to(a, shape).flat[k]) for n, a in zip(names, args, strict=True)}
            return PluginFault(part, method, inputs, value=float(np.broadcast_to(value, shape).flat[k]))
    return None


def _raise(fault: PluginFault | None) -> None:
    if fault is not None:
        raise fault


class CheckedLaw:
    """The scene's tip law as check_law calls it: every margin, floor and limit checked finite.

    Everything else (``name``, ``params``, ``kernel()``, ...) is the law's own.
    """

    def __init__(self, law) -> None:
        self.law = law
        self._margin, self._floor, self._limits = law.hold_margin, law.slide_floor, law.shear_limits

    def __getattr__(self, name):
        return getattr(self.law, name)

    def hold_margin(self, normal, tangential, peel_angle):
        try:
            m = self._margin(normal, tangential, peel_angle)
        except Exception as exc:
            raise PluginFault(self.law, "hold_margin", {}, exc) from exc
        if not _finite(m):
            _raise(
                _fault(
                    self.law, "hold_margin", ("normal", "tangential", "peel_angle"), (normal, tangential, peel_angle), m
                )
            )
        return m

    def slide_floor(self, peel_angle):
        try:
            f = self._floor(peel_angle)
        except Exception as exc:
            raise PluginFault(self.law, "slide_floor", {}, exc) from exc
        if not _finite(f):
            _raise(_fault(self.law, "slide_floor", ("peel_angle",), (peel_angle,), f))
        return f

    def shear_limits(self, normal, peel_angle):
        try:
            lower, upper = self._limits(normal, peel_angle)
        except Exception as exc:
            raise PluginFault(self.law, "shear_limits", {}, exc) from exc
        if not (_finite(lower) and _finite(upper)):
            _raise(_fault(self.law, "shear_limits", ("normal", "peel_angle"), (normal, peel_angle), (lower, upper)))
        return lower, upper

    def classify(self, normal, tangential, peel_angle):
        """TipContactLaw.classify through the checked margin and floor (the rule the compiled engine uses too)."""
        normal = np.asarray(normal, dtype=float)
        inside = self.hold_margin(normal, tangential, peel_angle) >= 0
        detach = normal < self.slide_floor(peel_angle)
        return np.where(inside, Contact.HOLD, np.where(detach, Contact.DETACH, Contact.SLIDE)).astype(np.int8)


class CheckedSurface:
    """The scene's surface as check_law calls it: every height and angle checked finite."""

    def __init__(self, surface) -> None:
        self.surface = surface
        self._height, self._slope, self._angle = surface.height, surface.slope, surface.local_angle

    def __getattr__(self, name):
        return getattr(self.surface, name)

    def _checked(self, method: str, call, x):
        try:
            out = call(x)
        except Exception as exc:
            raise PluginFault(self.surface, method, {}, exc) from exc
        if not _finite(out):
            _raise(_fault(self.surface, method, ("x",), (x,), out))
        return out

    def height(self, x):
        return self._checked("height", self._height, x)

    def slope(self, x):
        return self._checked("slope", self._slope, x)

    def local_angle(self, x):
        return self._checked("local_angle", self._angle, x)
