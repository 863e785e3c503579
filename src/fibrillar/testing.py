"""The tip-law contract as property tests, for a plugin author's own test suite.

A law's author checks a new law in one line::

    from fibrillar.testing import check_law

    def test_my_law_keeps_the_contract():
        check_law(MyLaw)            # or an instance: check_law(MyLaw(params, fibre))

Given a class, :func:`check_law` draws its parameters (and the fibre's) with
hypothesis from the ranges their own ``Params`` declare, not only the defaults;
given an instance, it checks that instance. For each law it checks what the
engine relies on (``docs/extending.md``; ``fibrillar.physics.laws``):

* **finite outputs**: ``hold_margin``, ``slide_floor`` and ``shear_limits`` are
  finite for any force and angle, without overflow, underflow or division by
  zero, broadcast to their inputs' shape, with ``lower <= upper``;
* **the origin holds** at every peel angle;
* **the margin's sign agrees with the boundary**: zero on every real point of
  ``boundary()``, HOLD just inside it, outside it SLIDE at or above the slide
  floor and DETACH below;
* **the shear limits lie on the boundary**, from the slide floor up;
* **one crossing along every ray from the origin**: once a ray leaves the hold
  region it never comes back (the region is star-shaped about the origin, which
  the engine's root finding along a path and the checks above assume);
* **the margin is continuous** (a jump of the envelope itself at F_n = 0, where
  a law's tensile and compressive rules meet with different limits, as the
  Kendall law's shaft reading does, is allowed there and only there);
* for a law with a ``work_of_adhesion`` parameter, **the hold region shrinks as
  it falls**: every force a weaker interface holds, a stronger one holds too.

Forces are drawn on the law's own scale (its boundary's extent), so a law of
piconewtons and one of millinewtons are tested alike. A failure is an
``AssertionError`` naming the property; hypothesis shows the law and the point.

A surface's author checks a new surface kind the same way, :func:`check_surface` (``check_surface(MySurface)``
or an instance): that it compiles, and its compiled form computes what its scalar form computes and its array
methods what its compiled form computes; that it is finite inside its domain and NaN outside it (the array
methods raising ``SurfaceDomainError`` there); that its bounds, global and over a stretch, hold; and that its
slope is its height's derivative.
"""

from __future__ import annotations

import contextlib
import math
import typing
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

try:
    from hypothesis import HealthCheck, assume, given, note, settings
    from hypothesis import strategies as st
except ImportError as exc:  # a plugin author's environment: say what to install
    raise ImportError(
        "fibrillar.testing needs hypothesis: pip install 'fibrillar[testing]' (docs/extending.md, section 6)"
    ) from exc

from fibrillar.physics.laws import Contact, TipContactLaw, compile_problem
from fibrillar.physics.scalar import record_of
from fibrillar.plugins.faults import CheckedLaw, PluginFault
from fibrillar.plugins.registry import _check_defaults
from fibrillar.scene.models import FibreConfig

if TYPE_CHECKING:
    from numpy.typing import NDArray
    from pydantic import BaseModel
    from pydantic.fields import FieldInfo

    from fibrillar.physics.laws import Boundary
    from fibrillar.physics.surface import Surface

#: a law as the properties call it: itself, or wrapped in the finiteness checks
Law: TypeAlias = "TipContactLaw | CheckedLaw"

__all__ = ["check_law", "check_surface", "params_strategy", "laws_of"]

#: relative distance inside and outside the boundary at which a point must be judged HOLD and not HOLD
EPS = 1e-6
#: |margin| allowed on a real boundary point, as a fraction of the law's force scale (rounding)
ON_BOUNDARY = 1e-12
#: forces below this fraction of the scale are taken as zero (no physical meaning; clear of underflow)
TINY = 1e-12
#: a parameter whose range starts at 0 is drawn as 0 or from this fraction of its upper bound up
ZERO_DECADES_BELOW = 1e-4


# -- drawing parameters from a model's own ranges ------------------------------------


def _bounds(field: FieldInfo) -> tuple[float | None, float | None, bool, bool]:
    """(lower, upper, lower exclusive, upper exclusive) of a pydantic field's range."""
    lo = hi = None
    lo_open = hi_open = False
    for m in field.metadata:
        for name, is_lower, is_open in (
            ("ge", True, False),
            ("gt", True, True),
            ("le", False, False),
            ("lt", False, True),
        ):
            value = getattr(m, name, None)
            if value is None:
                continue
            if is_lower:
                lo, lo_open = float(value), is_open
            else:
                hi, hi_open = float(value), is_open
    return lo, hi, lo_open, hi_open


def _floats(name: str, field: FieldInfo) -> st.SearchStrategy[float]:
    lo, hi, lo_open, hi_open = _bounds(field)
    default = field.default if isinstance(field.default, int | float) and not isinstance(field.default, bool) else None
    if lo is None or hi is None:
        if default is None or default <= 0:
            raise TypeError(
                f"check_law cannot draw {name!r}: give the field a range (ge/gt and le/lt) or a positive default"
            )
        lo = default / 1e3 if lo is None else lo
        hi = default * 1e3 if hi is None else hi
    if hi_open:
        hi = math.nextafter(hi, -math.inf)
    if lo == 0 and hi > 0:
        # a quantity whose range starts at zero is zero or physical, within a few decades of its top: a
        # friction coefficient of 1e-300 is neither (the project's own strategies draw them so)
        above = _decades(ZERO_DECADES_BELOW * hi, hi)
        return above if lo_open else st.one_of(st.just(0.0), above)
    if lo_open:
        lo = math.nextafter(lo, math.inf)
    if lo > 0 and hi / lo > 1e3:  # a range over decades: uniform in the logarithm
        return _decades(lo, hi)
    return st.floats(lo, hi, allow_subnormal=False)


def _decades(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Uniform in the logarithm from lo to hi (> 0), both ends included."""
    inner = st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(max(10.0**e, lo), hi))
    return st.one_of(st.sampled_from([lo, hi]), inner)


def _field_strategy(name: str, field: FieldInfo, annotation: Any = None) -> st.SearchStrategy[Any]:
    annotation = field.annotation if annotation is None else annotation
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is typing.Literal:
        return st.sampled_from(args)
    if type(None) in args:  # optional: None (the scene fills it in) or a value
        (inner,) = [a for a in args if a is not type(None)]
        return st.one_of(st.none(), _field_strategy(name, field, inner))
    if annotation is bool:
        return st.booleans()
    if annotation is float:
        return _floats(name, field)
    if annotation is int:
        lo, hi, lo_open, hi_open = _bounds(field)
        lo = None if lo is None else math.floor(lo) + (1 if lo_open else 0)
        hi = None if hi is None else math.ceil(hi) - (1 if hi_open else 0)
        return st.integers(lo, hi)
    if not field.is_required():
        return st.just(field.get_default(call_default_factory=True))
    raise TypeError(f"check_law cannot draw {name!r} ({annotation!r}): give it a default")


def params_strategy(model: type[BaseModel]) -> st.SearchStrategy[dict[str, Any]]:
    """Tables (dicts) for the pydantic ``model``, each field drawn from its own range (over decades where
    the range spans them), its type's values, or its default."""
    return st.fixed_dictionaries({name: _field_strategy(name, f) for name, f in model.model_fields.items()})


@st.composite
def laws_of(draw: st.DrawFn, cls: type[TipContactLaw], fibre: FibreConfig | None = None) -> TipContactLaw:
    """Instances of the law ``cls`` with parameters (and, unless given, the fibre's) drawn from their ranges;
    combinations the models refuse are rejected."""
    from pydantic import ValidationError

    if fibre is None:
        try:
            fibre = FibreConfig.model_validate(draw(params_strategy(FibreConfig)))
        except ValidationError:
            assume(False)
    table = draw(params_strategy(cls.Params))
    try:
        params = cls.Params.model_validate(cls.Params.inherit(table, {"fibre": fibre.model_dump()}))
    except ValidationError:
        assume(False)
    return cls(params, fibre)


# -- the contract ----------------------------------------------------------------------------


def check_law(
    law: type[TipContactLaw] | TipContactLaw,
    *,
    max_examples: int | None = None,
    fibre: FibreConfig | None = None,
    hypothesis_settings: settings | None = None,
) -> None:
    """Run the tip-law contract (the module docstring) on ``law``: a :class:`TipContactLaw` subclass, whose
    parameters are drawn from its ``Params`` ranges, or an instance, checked as it is.

    ``max_examples`` defaults to that of ``hypothesis_settings`` (default: the hypothesis profile in force);
    ``fibre`` fixes the fibre (default: drawn from :class:`fibrillar.FibreConfig`'s ranges). Raises
    ``AssertionError`` for the simplest failure hypothesis finds, naming the property.
    """
    if isinstance(law, type):
        if not issubclass(law, TipContactLaw):
            raise TypeError(f"check_law takes a TipContactLaw subclass or instance, got {law!r}")
        # the defaults first: a default outside its own range is refused by every command (the registry
        # leaves such a law out), so it breaks the contract before any drawn parameter is tried
        problem = _check_defaults(law, law.Params)
        assert problem is None, f"the defaults keep their own fields' ranges: {problem}"
        laws = laws_of(law, fibre)
        cls = law
    elif isinstance(law, TipContactLaw):
        laws = st.just(law)
        cls = type(law)
    else:
        raise TypeError(f"check_law takes a TipContactLaw subclass or instance, got {law!r}")
    weakens = "work_of_adhesion" in cls.Params.model_fields
    base = hypothesis_settings or settings()
    options: dict[str, Any] = dict(
        deadline=None,
        report_multiple_bugs=False,  # the simplest failure, one at a time
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )

    @settings(base, max_examples=max_examples or base.max_examples, **options)
    @given(law=laws, data=st.data())
    def contract(law: TipContactLaw, data: st.DataObject) -> None:
        note(f"law: {type(law).__name__}({law.params!r}), fibre {law.fibre!r}")
        plain = law
        # every output the properties below ask for is checked finite, as the engine checks a kernel's output in a run
        checked = CheckedLaw(law)
        with np.errstate(all="raise"):
            with _property("the boundary has an extent"):
                scale = _scale(checked)
            if plain.on_scalars:
                with _property("the compiled form computes what the Python form computes"):
                    _compiled_agrees(plain, scale, data)
            peel = data.draw(st.floats(0.0, math.pi).map(_flush), label="peel_angle")
            with _property("finite outputs"):
                _finite_outputs(checked, scale, data)
            with _property("the origin holds"):
                _origin_holds(checked)
            with _property("the margin's sign agrees with the boundary"):
                _boundary_agrees(checked, scale, peel)
            with _property("the shear limits lie on the boundary"):
                _limits_on_boundary(checked, scale, peel, data)
            with _property("one crossing along every ray from the origin"):
                _one_crossing_per_ray(checked, scale, peel, data)
            with _property("the margin is continuous"):
                _continuous(checked, scale, peel, data)
            if weakens:
                with _property("the hold region shrinks as the work of adhesion falls"):
                    _weaker_holds_less(checked, scale, peel, data)

    # one example database entry per law, not one for every call of check_law (hypothesis's own hook, as its
    # pytest plugin uses for parametrized tests)
    inner = contract.hypothesis.inner_test  # type: ignore[attr-defined]  # given's own attribute
    inner._hypothesis_internal_add_digest = f"{cls.__module__}.{cls.__qualname__}".encode()
    contract()


@contextlib.contextmanager
def _property(name: str) -> Iterator[None]:
    """Fail as an AssertionError naming the property: a floating-point error (overflow, division by zero,
    an invalid operation such as one that makes a NaN, under ``np.errstate(all="raise")``) or an assertion
    inside it, rather than as a bare FloatingPointError from deep inside the law."""
    try:
        yield
    except AssertionError as exc:
        raise AssertionError(f"{name}: {exc}") from exc
    except PluginFault as exc:  # a non-finite output, or an error the law raised (CheckedLaw)
        raise AssertionError(f"{name}: {exc}") from exc
    except (ArithmeticError, ValueError) as exc:  # FloatingPointError; math's domain errors (ValueError)
        raise AssertionError(f"{name}: the law's arithmetic failed: {type(exc).__name__}: {exc}") from exc


#: |compiled - Python| allowed, as a fraction of the law's force scale: the two run the same operations, but
#: numba's math functions (libm, LLVM) and CPython's may differ in the last bit
AGREE = 1e-12


def _compiled_agrees(law: TipContactLaw, scale: float, data: st.DataObject) -> None:
    """A law written on scalars compiles (numba), and its compiled functions, with the constants in a record,
    give what the same functions give run as Python, with the constants as the NamedTuple."""
    constants = law.constants()
    kernel = law.kernel()
    assert kernel is not None, compile_problem(type(law), record_of(constants))
    py, p = type(law).scalar_functions, kernel.params
    n = data.draw(_fractions(), label="normal/scale (compiled)") * scale
    t = data.draw(_fractions(), label="tangential/scale (compiled)") * scale
    peel = data.draw(st.floats(-1e3, 1e3).map(_flush), label="peel angle (compiled)")
    pairs = [
        ("hold_margin", kernel.hold_margin(p, n, t, peel), py["hold_margin"](constants, n, t, peel)),
        ("slide_floor", kernel.slide_floor(p, peel), py["slide_floor"](constants, peel)),
        *zip(("shear_limits lower", "shear_limits upper"), kernel.shear_limits(p, n, peel),
             py["shear_limits"](constants, n, peel), strict=True),
    ]  # fmt: skip
    for what, compiled, python in pairs:
        assert abs(compiled - python) <= AGREE * scale or (math.isnan(compiled) and math.isnan(python)), (
            f"{what} compiled gives {compiled!r}, as Python {python!r}, at normal {n!r}, tangential {t!r}, "
            f"peel {peel!r}"
        )
    # the engine calls the compiled functions through the law's thunks (fibrillar.engine.compiled.indirect):
    # the same machine code, so the same bits
    from fibrillar.engine.compiled import thunks

    buf = thunks.buffer(kernel, "law")
    through = [
        *thunks.call(buf, "law", "hold_margin", n, t, peel),
        *thunks.call(buf, "law", "slide_floor", peel),
        *thunks.call(buf, "law", "shear_limits", n, peel),
    ]
    for (what, compiled, _), called in zip(pairs, through, strict=True):
        assert called == compiled or (math.isnan(called) and math.isnan(compiled)), (
            f"{what} through the engine's thunk gives {called!r}, compiled {compiled!r}, at normal {n!r}, "
            f"tangential {t!r}, peel {peel!r}"
        )


def _scale(law: Law) -> float:
    """The law's force scale: the largest force on its boundary (default cut), N."""
    b = law.boundary(peel_angle=0.9)
    scale = float(np.max(np.hypot(b.normal, b.tangential)))
    assert math.isfinite(scale) and scale > 0, f"boundary() has no extent (largest force {scale!r} N)"
    return scale


def _flush(x: float) -> float:
    """Zero below TINY: the engine's forces and angles are differences of numbers of their own scale, so they
    are 0 or above ~1e-16 of it; anything smaller only tests underflow (the project's own strategies do this)."""
    return 0.0 if abs(x) < TINY else x


def _fractions(size: int | None = None) -> st.SearchStrategy[Any]:
    one = st.floats(-2.0, 2.0).map(_flush)
    return one if size is None else st.lists(one, min_size=size, max_size=size).map(np.array)


def _finite_outputs(law: Law, scale: float, data: st.DataObject) -> None:
    n, t = (
        data.draw(_fractions(5), label="normal/scale") * scale,
        data.draw(_fractions(5), label="tangential/scale") * scale,
    )
    angle = np.array(data.draw(st.lists(st.floats(-1e3, 1e3), min_size=5, max_size=5), label="peel angles"))
    angle = np.where(np.abs(angle) < TINY, 0.0, angle)
    margin = np.asarray(law.hold_margin(n, t, angle))
    floor = np.asarray(law.slide_floor(angle))
    lower, upper = (np.asarray(v) for v in law.shear_limits(n, angle))
    for what, value in (("hold_margin", margin), ("slide_floor", floor), ("shear_limits lower", lower),
                        ("shear_limits upper", upper)):  # fmt: skip
        assert value.shape == (5,), f"{what} of arrays of shape (5,) has shape {value.shape}"
        assert np.all(np.isfinite(value)), f"{what} is not finite: {value} at normal {n}, tangential {t}, peel {angle}"
    assert np.all(lower <= upper), f"shear_limits lower > upper: {lower} > {upper} at normal {n}, peel {angle}"
    kinds = law.classify(n, t, angle)
    assert np.all(np.isin(kinds, [Contact.HOLD, Contact.SLIDE, Contact.DETACH])), f"classify gave {kinds}"
    outside = kinds != Contact.HOLD
    assert np.array_equal((kinds == Contact.DETACH)[outside], (n < floor)[outside]), (
        "outside the hold region a tip must detach below the slide floor and slide at or above it"
    )
    one = law.hold_margin(float(n[0]), float(t[0]), float(angle[0]))  # scalars in, a finite scalar out
    assert np.ndim(one) == 0, f"hold_margin of scalars has shape {np.shape(one)}"
    assert math.isfinite(float(one)), f"hold_margin is not finite: {one} at ({n[0]}, {t[0]}), peel {angle[0]}"


def _origin_holds(law: Law) -> None:
    for peel in np.linspace(0.0, math.pi, 7):
        assert law.classify(0.0, 0.0, peel) == Contact.HOLD, f"the origin (no force) does not hold at peel {peel}"


def jumps_at_zero_normal(law: Law, peel: float) -> bool:
    """Whether the envelope jumps at F_n = 0: the tensile side, just below it, holds otherwise than the
    compressive side's shear limits there say (as the Kendall law's shaft reading does; docs/model.md 4)."""
    lower, upper = (float(v) for v in law.shear_limits(0.0, peel))
    tiny = 1e-9 * max(abs(lower), abs(upper), 1e-300)
    t = np.array([upper * (1 - 1e-9), lower * (1 - 1e-9), upper * (1 + 1e-9), lower * (1 + 1e-9)])
    tensile = law.hold_margin(np.full(4, -tiny), t, peel) >= 0
    return bool(np.any(tensile != np.array([True, True, False, False])))


def _boundary_agrees(law: Law, scale: float, peel: float) -> None:
    b = law.boundary(peel_angle=peel, points=800)
    n, t = b.normal[b.real], b.tangential[b.real]
    assert n.size, "boundary() has no real point"
    margin = law.hold_margin(n, t, peel)
    worst = int(np.argmax(np.abs(margin)))
    assert np.all(np.abs(margin) <= ON_BOUNDARY * scale), (
        f"hold_margin is {margin[worst]:.3g} N on the real boundary point ({n[worst]:.6g}, {t[worst]:.6g}) N, "
        f"not 0 (peel {peel})"
    )
    # along its ray a point leaves the region only where the boundary crosses the ray: not at the origin, nor
    # on an edge that lies along the ray (a law with mu = 0 holds only on the segment F_t = 0; an envelope's
    # jump at F_n = 0 runs along the F_t axis)
    keep = (np.hypot(n, t) > TINY * scale) & ~_on_radial_edge(b)[b.real]
    n, t = n[keep], t[keep]
    inner = law.classify(n * (1 - EPS), t * (1 - EPS), peel)
    bad = np.flatnonzero(inner != Contact.HOLD)
    assert bad.size == 0, (
        f"just inside the boundary point ({n[bad[0]]:.6g}, {t[bad[0]]:.6g}) N is not HOLD (peel {peel})"
    )
    outer = law.classify(n * (1 + EPS), t * (1 + EPS), peel)
    bad = np.flatnonzero(outer == Contact.HOLD)
    assert bad.size == 0, f"just outside the boundary point ({n[bad[0]]:.6g}, {t[bad[0]]:.6g}) N is HOLD (peel {peel})"
    expected = np.where(n * (1 + EPS) < law.slide_floor(np.full(n.size, peel)), Contact.DETACH, Contact.SLIDE)
    bad = np.flatnonzero(outer != expected)
    assert bad.size == 0, (
        f"just outside ({n[bad[0]]:.6g}, {t[bad[0]]:.6g}) N: {Contact(outer[bad[0]]).name}, but the slide floor "
        f"says {Contact(expected[bad[0]]).name}"
    )


def _on_radial_edge(b: Boundary) -> NDArray[np.bool_]:
    """For each point of the closed polygon ``b``: whether an edge at it points at the origin."""
    n, t = b.normal, b.tangential
    en, et = np.roll(n, -1) - n, np.roll(t, -1) - t  # the edge from each point to the next
    length = np.hypot(en, et)
    radial = (np.abs(n * et - t * en) <= 1e-9 * np.hypot(n, t) * length) & (length > 0)
    return radial | np.roll(radial, 1)


def _limits_on_boundary(law: Law, scale: float, peel: float, data: st.DataObject) -> None:
    floor = float(law.slide_floor(peel))
    cut = float(np.max(law.boundary(peel_angle=peel).normal))
    fraction = data.draw(st.floats(1e-6, 1.0), label="normal above the floor (fraction to the cut)")
    normal = floor + fraction * (cut - floor)
    lower, upper = (float(v) for v in law.shear_limits(normal, peel))
    for limit, inward, which in ((upper, -1.0, "upper"), (lower, 1.0, "lower")):
        span = max(abs(limit), 1e-3 * scale)
        if upper - lower > 2 * EPS * span:  # a region with width in F_t here (mu = 0 has none)
            inside = law.hold_margin(normal, limit + inward * EPS * span, peel)
            assert inside > 0, (
                f"just inside the {which} shear limit {limit:.6g} N at normal {normal:.6g} N the margin is {inside:.3g}"
            )
        outside = law.classify(normal, limit - inward * EPS * span, peel)
        assert outside == Contact.SLIDE, (
            f"just outside the {which} shear limit {limit:.6g} N at normal {normal:.6g} N (above the floor "
            f"{floor:.6g} N) a tip must slide, got {Contact(int(outside)).name}"
        )


def _one_crossing_per_ray(law: Law, scale: float, peel: float, data: st.DataObject) -> None:
    phi = data.draw(st.floats(0.0, 2 * math.pi), label="ray direction")
    r = scale * np.linspace(0.0, 3.0, 1201)[1:]
    n, t = r * _flush(math.cos(phi)), r * _flush(math.sin(phi))
    held = law.hold_margin(n, t, peel) >= 0
    back = np.flatnonzero(~held[:-1] & held[1:])
    assert back.size == 0, (
        f"along the ray at {math.degrees(phi):.6g} deg from +F_n the hold region is left and entered again, "
        f"at |F| = {r[back[0] + 1]:.6g} N (peel {peel}): it is not star-shaped about the origin"
    )


def _continuous(law: Law, scale: float, peel: float, data: st.DataObject) -> None:
    """Along segments, the largest jumps between neighbours are bisected: a continuous margin's shrink."""
    for _ in range(3):
        p = data.draw(_fractions(2), label="segment start/scale") * scale
        q = data.draw(_fractions(2), label="segment end/scale") * scale
        _continuous_along(law, scale, peel, p, q)


def _continuous_along(law: Law, scale: float, peel: float, p: NDArray[np.float64], q: NDArray[np.float64]) -> None:
    s = np.linspace(0.0, 1.0, 1001)
    m = law.hold_margin(p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), peel)
    jump_line = jumps_at_zero_normal(law, peel)
    k = np.argsort(-np.abs(np.diff(m)))[:3]
    a, b = s[k], s[k + 1]
    for _ in range(45):  # the three largest jumps bisected side by side: each keeps the half with the larger change
        c = 0.5 * (a + b)
        at = np.concatenate([a, c, b])  # one flat call of 9 points, as a law's methods are asked everywhere else
        ma, mc, mb = np.reshape(law.hold_margin(p[0] + at * (q[0] - p[0]), p[1] + at * (q[1] - p[1]), peel), (3, -1))
        left = np.abs(mc - ma) >= np.abs(mb - mc)
        a, b = np.where(left, a, c), np.where(left, c, b)
    for sa, sb in zip(a.tolist(), b.tolist(), strict=True):
        na, nb = p[0] + sa * (q[0] - p[0]), p[0] + sb * (q[0] - p[0])
        ma, mb = law.hold_margin(np.array([na, nb]), p[1] + np.array([sa, sb]) * (q[1] - p[1]), peel)
        if abs(mb - ma) <= 1e-6 * scale:
            continue
        if jump_line and (na <= 0 <= nb or nb <= 0 <= na or min(abs(na), abs(nb)) <= 1e-9 * scale):
            continue  # the envelope's own jump at F_n = 0 (and where it meets the origin)
        ta = p[1] + sa * (q[1] - p[1])
        raise AssertionError(
            f"hold_margin jumps by {mb - ma:.3g} N at ({na:.9g}, {ta:.9g}) N (peel {peel}): it is not continuous"
        )


def _weaker_holds_less(law: CheckedLaw, scale: float, peel: float, data: st.DataObject) -> None:
    from pydantic import ValidationError

    w = law.params.work_of_adhesion
    factor = data.draw(st.floats(0.01, 0.99), label="work of adhesion factor")
    try:
        params = type(law.params).model_validate({**law.params.model_dump(), "work_of_adhesion": w * factor})
    except ValidationError:
        return  # below the field's range
    weaker = CheckedLaw(type(law.law)(params, law.fibre))
    b = weaker.boundary(peel_angle=peel, points=400)
    n = np.concatenate([b.normal[b.real] * (1 - EPS), data.draw(_fractions(20), label="normal/scale") * scale])
    t = np.concatenate([b.tangential[b.real] * (1 - EPS), data.draw(_fractions(20), label="tangential/scale") * scale])
    held = weaker.classify(n, t, peel) == Contact.HOLD
    lost = np.flatnonzero(held & (law.classify(n, t, peel) != Contact.HOLD))
    assert lost.size == 0, (
        f"with work_of_adhesion {w * factor:.6g} the tip holds ({n[lost[0]]:.6g}, {t[lost[0]]:.6g}) N, with {w:.6g} "
        f"it does not: the hold region must shrink as the work of adhesion falls (peel {peel})"
    )


# -- the surface contract ----------------------------------------------------------------------


def check_surface(
    surface: type[Surface] | Surface | st.SearchStrategy[Surface],
    *,
    max_examples: int | None = None,
    points: Callable[[Surface], st.SearchStrategy[float]] | None = None,
    hypothesis_settings: settings | None = None,
) -> None:
    """Run the surface contract on ``surface``: a :class:`fibrillar.Surface` subclass, built as ``cls(params)``
    from parameters drawn from its ``Params`` ranges; an instance, checked as it is (a sampled or measured
    profile, whose samples no parameter gives); or a hypothesis strategy of instances.

    At points x drawn inside its domain, at its edges and beyond them (and from ``points(surface)``, where
    given: a kind's own places, its samples say), on the surface's own scale (its :attr:`feature_length`, or
    its domain):

    * **it compiles**: a surface written on scalars gets a kernel (``Surface.kernel``), or the reason numba
      gives is the failure; one of numpy methods has none and runs as Python (the properties below that need
      a kernel are then skipped);
    * **the compiled form computes what the scalar form computes** (run as Python, the constants as the
      NamedTuple), to 1e-12 of the height scale, for ``height``, ``slope`` and ``bounds``;
    * **the array methods are the compiled form** inside the domain, and raise ``SurfaceDomainError`` outside;
    * **finite inside the domain, NaN outside**;
    * **the global bounds hold** (``global_bounds``: ``height_min <= h <= height_max``, ``|h(a) - h(b)| <=
      slope_max |a - b|``, to rounding) and **the bounds over a stretch hold** (``bounds(c, a, b)``, for every
      x, x' in the stretch), no looser than the global ones;
    * **the slope is the height's derivative**: a secant over a short stretch lies between the slopes at its
      ends (a straight-segment profile's kink included).

    Raises ``AssertionError`` for the simplest failure hypothesis finds, naming the property.
    """
    from fibrillar.physics.surface import Surface

    if isinstance(surface, type):
        if not issubclass(surface, Surface):
            raise TypeError(f"check_surface takes a Surface subclass or instance, got {surface!r}")
        problem = _check_defaults(surface, surface.Params)
        assert problem is None, f"the defaults keep their own fields' ranges: {problem}"
        surfaces = surfaces_of(surface)
    elif isinstance(surface, Surface):
        surfaces = st.just(surface)
    elif isinstance(surface, st.SearchStrategy):
        surfaces = surface
    else:
        raise TypeError(f"check_surface takes a Surface subclass, instance or strategy, got {surface!r}")
    base = hypothesis_settings or settings()
    options: dict[str, Any] = dict(
        deadline=None,
        report_multiple_bugs=False,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )

    @settings(base, max_examples=max_examples or base.max_examples, **options)
    @given(surface=surfaces, data=st.data())
    def contract(surface: Surface, data: st.DataObject) -> None:
        note(f"surface: {type(surface).__name__}({surface.params!r})")
        with np.errstate(all="raise"):
            form = _SurfaceForms(surface)
            extra = points(surface) if points is not None else st.nothing()
            x = data.draw(st.one_of(_surface_points(surface), extra), label="x")
            with _property("it compiles"):
                assert form.kernel is not None or not surface.on_scalars, form.problem
            if form.kernel is not None:
                with _property("the compiled form computes what the scalar form computes"):
                    form.compiled_agrees(x)
            with _property("the array methods are the compiled form, and refuse a point outside the domain"):
                form.methods_agree(x)
            with _property("finite inside the domain, NaN outside"):
                form.nan_outside(x)
            apart = data.draw(st.floats(-1.0, 1.0).map(_flush), label="b - a, in features")
            b = x + apart * form.scale * data.draw(_decades(1e-9, 200.0), label="stretch scale")
            with _property("the global bounds hold"):
                form.global_bounds_hold(x, b)
            if form.has_local_bounds:
                inner = data.draw(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=6), label="inner points")
                with _property("the bounds over a stretch hold"):
                    form.local_bounds_hold(min(x, b), max(x, b), inner)
            with _property("the slope is the height's derivative"):
                form.derivative(x)

    inner_test = contract.hypothesis.inner_test  # type: ignore[attr-defined]  # given's own attribute
    if not isinstance(surface, st.SearchStrategy):
        cls = surface if isinstance(surface, type) else type(surface)
        inner_test._hypothesis_internal_add_digest = f"{cls.__module__}.{cls.__qualname__}".encode()
    contract()


@st.composite
def surfaces_of(draw: st.DrawFn, cls: type[Surface]) -> Surface:
    """Instances of the surface kind ``cls`` with parameters drawn from their ranges; combinations the model
    refuses are rejected."""
    from pydantic import ValidationError

    table = draw(params_strategy(cls.Params))
    try:
        params = cls.Params.model_validate(cls.Params.inherit(table, {}))
    except ValidationError:
        assume(False)
    return cls(params)


def _surface_points(surface: Surface) -> st.SearchStrategy[float]:
    """x inside the domain (within a thousand features of its middle), at its edges (an ulp either side) and
    beyond them, and anywhere a scene reaches (a metre)."""
    lo, hi = surface.domain
    scale = _SurfaceForms.scale_of(surface)
    finite = math.isfinite(lo) and math.isfinite(hi)
    mid = 0.5 * (lo + hi) if finite else 0.0
    half = 0.5 * (hi - lo) if finite else 1e3 * scale
    inside = st.floats(-1.0, 1.0).map(lambda f: _flush(mid + f * half))
    kinds = [inside, st.floats(-1.0, 1.0).map(_flush)]
    edges = [e for e in (lo, hi) if math.isfinite(e)]
    if edges:
        beyond = st.floats(0.0, 10.0).map(lambda f: f * max(half, scale))

        def near(args: tuple[float, int, float]) -> float:
            edge, ulps, far = args
            x = edge
            for _ in range(abs(ulps)):
                x = math.nextafter(x, math.copysign(math.inf, ulps))
            return x + math.copysign(far, ulps) if far else x

        kinds.append(st.tuples(st.sampled_from(edges), st.integers(-3, 3), st.just(0.0)).map(near))
        kinds.append(st.tuples(st.sampled_from(edges), st.sampled_from([-1, 1]), beyond).map(near))
    return st.one_of(kinds)


class _SurfaceForms:
    """A surface's three forms at a point: its compiled kernel, its scalar functions run as Python, its array
    methods; and what the properties of check_surface compare."""

    def __init__(self, surface: Surface) -> None:
        from fibrillar.physics.kernels import method_height, method_slope

        self.surface = surface
        self.kernel = surface.kernel()
        self.problem = ""
        if surface.on_scalars and self.kernel is None:
            from fibrillar.physics.scalar import compiled_problem

            constants, params, _ = surface._scalar_state
            self.problem = compiled_problem(type(surface), surface.scalar_functions, surface.CONTRACT, params)
        kernel = self.kernel
        if kernel is not None:
            from fibrillar.engine.compiled import thunks

            self.p = kernel.params
            self.buffer = thunks.buffer(kernel, "surface")  # as the engine calls it
            self.height: Callable[[float], float] = lambda x: kernel.height(self.p, x)
            self.slope: Callable[[float], float] = lambda x: kernel.slope(self.p, x)
            bounds = (kernel.height_min, kernel.height_max, kernel.slope_max)
        else:  # numpy methods: on scalars, NaN outside the domain
            self.height = lambda x: method_height(surface, x)
            self.slope = lambda x: method_slope(surface, x)
            bounds = surface.global_bounds()
        self.height_min, self.height_max, self.slope_max = (float(v) for v in bounds)
        self.has_local_bounds = self.kernel is not None and self.kernel.bounds is not None
        self.scale = self.scale_of(surface)
        #: a few ulps of the largest height: the rounding the bounds allow
        sizes = [abs(v) for v in (self.height_min, self.height_max, self.height(self._inner())) if math.isfinite(v)]
        self.ulps = 4 * float(np.spacing(max([*sizes, 1e-300])))

    @staticmethod
    def scale_of(surface: Surface) -> float:
        """The length the surface changes shape over (its feature length, or a tenth of a finite domain, or a
        fibre's 10 um), m."""
        lo, hi = surface.domain
        if surface.feature_length:
            return float(surface.feature_length)
        if math.isfinite(hi - lo):
            return 0.1 * (hi - lo)
        return 1e-5

    def _inner(self) -> float:
        lo, hi = self.surface.domain
        return 0.5 * (lo + hi) if math.isfinite(hi - lo) else 0.0

    def compiled_agrees(self, x: float) -> None:
        from fibrillar.engine.compiled import thunks

        if not self.surface.on_scalars:
            return  # a hand-written kernel: its numpy methods are the reference (methods_agree)
        c = self.surface.constants()
        fn = self.surface.scalar_functions
        for name, compiled in (("height", self.height(x)), ("slope", self.slope(x))):
            python = fn[name](c, x)
            assert _agree(compiled, python, self.height_scale if name == "height" else self.slope_scale(x)), (
                f"{name} compiled gives {compiled!r}, as Python {python!r}, at x = {x!r} m"
            )
            # the engine calls it through the surface's thunk (fibrillar.engine.compiled.indirect): the same bits
            (called,) = thunks.call(self.buffer, "surface", name, x)
            assert called == compiled or (math.isnan(called) and math.isnan(compiled)), (
                f"{name} through the engine's thunk gives {called!r}, compiled {compiled!r}, at x = {x!r} m"
            )

    @property
    def height_scale(self) -> float:
        return (
            max(abs(self.height_min), abs(self.height_max), self.ulps)
            if math.isfinite(self.height_max - self.height_min)
            else max(abs(self.height(self._inner())), self.ulps)
        )

    def slope_scale(self, x: float) -> float:
        slope = self.slope(x)
        return max(abs(slope) if math.isfinite(slope) else 0.0, 1e-300)

    def methods_agree(self, x: float) -> None:
        from fibrillar.physics.surface import SurfaceDomainError

        surface = self.surface
        if bool(surface.contains(x)):
            for name, got, want in (("height", surface.height(x), self.height(x)),
                                    ("slope", surface.slope(x), self.slope(x))):  # fmt: skip
                scale = self.height_scale if name == "height" else self.slope_scale(x)
                exact = self.surface.on_scalars  # derived from the compiled form: the same machine code
                assert (float(got) == want) if exact else _agree(float(got), want, scale), (
                    f"the array method {name} gives {float(got)!r} at x = {x!r} m, the kernel {want!r}"
                )
            xs = np.array([x, x, x])  # and on arrays, one value per element
            assert np.shape(surface.height(xs)) == (3,) and np.shape(surface.slope(xs)) == (3,)
        else:
            for name in ("height", "slope"):
                try:
                    getattr(surface, name)(x)
                except SurfaceDomainError:
                    continue
                raise AssertionError(f"the array method {name} at x = {x!r} m, outside the domain, did not raise")

    def nan_outside(self, x: float) -> None:
        h, s = self.height(x), self.slope(x)
        if bool(self.surface.contains(x)):
            assert math.isfinite(h) and math.isfinite(s), f"height {h!r} and slope {s!r} at x = {x!r} m, in the domain"
        else:
            assert math.isnan(h) and math.isnan(s), f"height {h!r} and slope {s!r} at x = {x!r} m, outside the domain"

    def global_bounds_hold(self, a: float, b: float) -> None:
        ha, hb = self.height(a), self.height(b)
        for x, h in ((a, ha), (b, hb)):
            if not math.isnan(h):
                assert self.height_min <= h <= self.height_max, (
                    f"height {h!r} at x = {x!r} m is outside the global bounds "
                    f"[{self.height_min!r}, {self.height_max!r}]"
                )
        for x in (a, b):
            slope = self.slope(x)
            assert not abs(slope) > self.slope_max * (1 + AGREE), (
                f"the slope {slope!r} at x = {x!r} m is steeper than slope_max {self.slope_max!r}"
            )
        if self.slope_max < math.inf and not (math.isnan(ha) or math.isnan(hb)):
            # and the rounding of the positions inside the functions (a sinusoid's phase x / lambda: an ulp or so
            # of x, which moves h by slope_max ulps of x)
            moved = self.slope_max * 4 * float(np.spacing(max(abs(a), abs(b), 1e-200)))
            assert abs(ha - hb) <= self.slope_max * abs(a - b) + self.ulps + moved, (
                f"|h({a!r}) - h({b!r})| = {abs(ha - hb)!r} m exceeds slope_max {self.slope_max!r} times |a - b|"
            )

    def local_bounds_hold(self, a: float, b: float, inner: list[float]) -> None:
        assert self.kernel is not None
        lo, hi, steep = self.kernel.bounds(self.p, a, b)
        if self.surface.on_scalars:
            python = self.surface.scalar_functions["bounds"](self.surface.constants(), a, b)
            for what, got, want in zip(("low", "high", "steep"), (lo, hi, steep), python, strict=True):
                assert got == want or _agree(got, want, self.height_scale), (
                    f"bounds over [{a!r}, {b!r}] m: {what} compiled {got!r}, as Python {want!r}"
                )
        xs = [a, b, *(a + f * (b - a) for f in inner)]
        hs = [self.height(x) for x in xs]
        if lo == -math.inf:  # nothing known: say nothing else either
            assert (hi, steep) == (math.inf, math.inf), f"bounds over [{a!r}, {b!r}] m: ({lo}, {hi}, {steep})"
            return
        assert self.height_min <= lo <= hi <= self.height_max and steep <= self.slope_max, (
            f"bounds over [{a!r}, {b!r}] m ({lo!r}, {hi!r}, {steep!r}) are looser than the global ones "
            f"({self.height_min!r}, {self.height_max!r}, {self.slope_max!r})"
        )
        for x, h in zip(xs, hs, strict=True):
            if math.isnan(h):
                continue
            assert lo - self.ulps <= h <= hi + self.ulps, f"height {h!r} at x = {x!r} m is outside [{lo!r}, {hi!r}]"
            slope = self.slope(x)
            assert not abs(slope) > steep * (1 + AGREE), (
                f"the slope {slope!r} at x = {x!r} m is steeper than the stretch's bound {steep!r}"
            )
            for x2, h2 in zip(xs, hs, strict=True):
                if not math.isnan(h2):
                    assert abs(h - h2) <= steep * abs(x - x2) + self.ulps, (
                        f"|h({x!r}) - h({x2!r})| = {abs(h - h2)!r} m exceeds steep {steep!r} times their distance"
                    )

    def derivative(self, x: float) -> None:
        if abs(x - self._inner()) > 100 * self.scale:  # far out, the positions' rounding swamps a short secant
            return
        delta = 1e-7 * self.scale
        a, b = x - delta, x + delta
        if not (bool(self.surface.contains(a)) and bool(self.surface.contains(b))):
            return
        ha, hb = self.height(a), self.height(b)
        secant = (hb - ha) / (b - a)
        slopes = [self.slope(v) for v in (a, x, b)]
        size = max(abs(v) for v in slopes)
        heights = 8 * float(np.spacing(max(abs(ha), abs(hb), 1e-300)))
        rounding = (heights + 16 * size * float(np.spacing(max(abs(x), delta)))) / (b - a)
        tol = 1e-6 * size + rounding
        assert min(slopes) - tol <= secant <= max(slopes) + tol, (
            f"the secant of the height over [{a!r}, {b!r}] m is {secant!r}, the slope there {slopes!r}"
        )


def _agree(got: float, want: float, scale: float) -> bool:
    """Equal to AGREE of ``scale`` (numba's math functions and CPython's may differ in the last bit), or both NaN."""
    if math.isnan(got) or math.isnan(want):
        return math.isnan(got) and math.isnan(want)
    if math.isinf(got) or math.isinf(want):
        return got == want
    return abs(got - want) <= AGREE * max(scale, abs(want))
