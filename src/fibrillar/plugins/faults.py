"""Plugin code that fails inside a run: caught where its output enters the engine, and named.

A tip law or a surface is a plugin's code. Every value it hands the engine
must be finite (``docs/extending.md`` section 1): a NaN margin compares false
with everything, so a tip whose law returns NaN would hold for ever and the run
would report adhesion no envelope allows. The numpy engine therefore calls the
scene's law and surface through :class:`CheckedLaw` and :class:`CheckedSurface`,
which turn an exception or a non-finite output into a :class:`PluginFault`
(one vectorised ``isfinite`` per call); the compiled engine checks each law
kernel's output where the rules receive it (:mod:`fibrillar.engine.compiled.build`) and
raises :class:`KernelFault`. The engine then finds the step and the fibre
(docs/model.md 9.12) and stops with a :class:`fibrillar.engine.numerics.SimulationError`
that names them and the plugin.
"""

from __future__ import annotations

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
    return bool(np.isfinite(value).all())


def _checked(part, method: str, names: tuple[str, ...], args: tuple, call):
    """``call(*args)``, each output checked finite; a failure is a PluginFault naming the first bad element."""
    try:
        out = call(*args)
    except PluginFault:
        raise
    except Exception as exc:
        raise PluginFault(part, method, {}, exc) from exc
    parts = out if isinstance(out, tuple) else (out,)
    for value in parts:
        if not _finite(value):
            shape = np.broadcast_shapes(*(np.shape(a) for a in args), np.shape(value))
            full = np.broadcast_to(value, shape)
            bad = int(np.flatnonzero(~np.isfinite(full))[0])
            inputs = {n: float(np.broadcast_to(a, shape).flat[bad]) for n, a in zip(names, args, strict=True)}
            raise PluginFault(part, method, inputs, value=float(full.flat[bad]))
    return out


class CheckedLaw:
    """The scene's tip law as the numpy engine calls it: every margin, floor and limit checked finite.

    Everything else (``name``, ``params``, ``kernel()``, ...) is the law's own.
    """

    def __init__(self, law) -> None:
        self.law = law

    def __getattr__(self, name):
        return getattr(self.law, name)

    def hold_margin(self, normal, tangential, peel_angle):
        return _checked(
            self.law, "hold_margin", ("normal", "tangential", "peel_angle"), (normal, tangential, peel_angle),
            self.law.hold_margin,
        )  # fmt: skip

    def slide_floor(self, peel_angle):
        return _checked(self.law, "slide_floor", ("peel_angle",), (peel_angle,), self.law.slide_floor)

    def shear_limits(self, normal, peel_angle):
        return _checked(self.law, "shear_limits", ("normal", "peel_angle"), (normal, peel_angle), self.law.shear_limits)

    def classify(self, normal, tangential, peel_angle):
        """TipContactLaw.classify through the checked margin and floor (the rule the compiled engine uses too)."""
        normal = np.asarray(normal, dtype=float)
        inside = self.hold_margin(normal, tangential, peel_angle) >= 0
        detach = normal < self.slide_floor(peel_angle)
        return np.where(inside, Contact.HOLD, np.where(detach, Contact.DETACH, Contact.SLIDE)).astype(np.int8)


class CheckedSurface:
    """The scene's surface as the numpy engine calls it: every height and slope checked finite."""

    def __init__(self, surface) -> None:
        self.surface = surface

    def __getattr__(self, name):
        return getattr(self.surface, name)

    def height(self, x):
        return _checked(self.surface, "height", ("x",), (x,), self.surface.height)

    def slope(self, x):
        return _checked(self.surface, "slope", ("x",), (x,), self.surface.slope)

    def local_angle(self, x):
        return _checked(self.surface, "local_angle", ("x",), (x,), self.surface.local_angle)
