"""A tip law written once, on scalars (fibrillar.physics.scalar): its array forms, its compiled kernel, a
law numba cannot compile, and the rules of writing one."""

import logging
import math
from typing import NamedTuple

import numpy as np
import pytest

from fibrillar import Boundary, KindParams, Simulator, TipContactLaw, scalar, scene_from_dict
from fibrillar.physics.laws import ScalarMethod, compile_problem
from fibrillar.physics.scalar import record_of
from fibrillar.plugins.registry import Entry, build_registry
from fibrillar.scene.assembly import assemble
from fibrillar_jkr import JKR


class WedgeConstants(NamedTuple):
    pull_off: float
    mu: float
    symmetric: bool


@scalar
def _wedge_limit(c, normal):
    """A module-level helper, called from the scalar functions (compiled where they are)."""
    return c.mu * (max(normal, -c.pull_off) + c.pull_off)


class Wedge(TipContactLaw):
    """A friction wedge with its apex at pull-off, written on scalars."""

    name = "wedge"
    Params = KindParams
    Constants = WedgeConstants

    def constants(self):
        return WedgeConstants(2e-8, 0.3, True)

    @scalar
    def hold_margin(c, normal, tangential, peel_angle):
        return min(normal + c.pull_off, _wedge_limit(c, normal) - abs(tangential))

    @scalar
    def slide_floor(c, peel_angle):
        return -c.pull_off

    @scalar
    def shear_limits(c, normal, peel_angle):
        limit = _wedge_limit(c, normal)
        return (-limit if c.symmetric else 0.0), limit

    def boundary(self, peel_angle=0.0, max_compression=None, points=400):
        edge = np.linspace(-2e-8, 2e-8, 50)
        lower, upper = self.shear_limits(edge, peel_angle)
        return Boundary(np.concatenate([edge, edge[::-1]]), np.concatenate([lower, upper[::-1]]), np.ones(100, bool))


def test_on_the_class_the_scalar_function_on_an_instance_its_array_form():
    law = Wedge(KindParams(), None)
    c = law.constants()
    assert Wedge.hold_margin(c, 1e-9, 2e-9, 0.3) == pytest.approx(min(2.1e-8, 0.3 * 2.1e-8 - 2e-9), rel=1e-14)
    assert isinstance(vars(Wedge)["hold_margin"], ScalarMethod) and Wedge.on_scalars
    normal = np.linspace(-3e-8, 3e-8, 12).reshape(3, 4)
    margin = law.hold_margin(normal, 1e-9, np.zeros((1, 4)))
    assert margin.shape == (3, 4) and margin.dtype == np.float64
    expected = [[Wedge.hold_margin(c, float(n), 1e-9, 0.0) for n in row] for row in normal]
    np.testing.assert_array_equal(margin, expected)
    lower, upper = law.shear_limits(normal, 0.0)
    np.testing.assert_array_equal(upper, [[_wedge_limit(c, float(n)) for n in row] for row in normal])
    np.testing.assert_array_equal(lower, -upper)
    assert np.ndim(law.slide_floor(0.5)) == 0 and float(law.slide_floor(0.5)) == -2e-8


def test_the_kernel_is_the_compiled_scalar_functions_with_the_constants_as_a_record():
    law = Wedge(KindParams(), None)
    kernel = law.kernel()
    assert kernel.params.dtype.names == ("pull_off", "mu", "symmetric") and kernel.params["symmetric"]
    assert kernel.hold_margin(kernel.params, 1e-9, 2e-9, 0.3) == Wedge.hold_margin(law.constants(), 1e-9, 2e-9, 0.3)
    assert kernel.shear_limits(kernel.params, 5e-9, 0.0) == Wedge.shear_limits(law.constants(), 5e-9, 0.0)
    assert compile_problem(Wedge, record_of(law.constants())) == ""


class Uncompilable(Wedge):
    """A margin that makes an array at every call, which the engine's rules (compiled without numba's
    reference counting) cannot call."""

    name = "uncompilable"

    @scalar
    def hold_margin(c, normal, tangential, peel_angle):
        shifted = normal + c.pull_off
        return min(shifted, np.array([c.mu, 0.0]).max() * shifted - abs(tangential))


def test_a_law_numba_cannot_compile_still_runs_and_says_why(caplog):
    law = Uncompilable(KindParams(), None)
    with caplog.at_level(logging.WARNING, logger="fibrillar"):
        assert law.kernel() is None
    [record] = [r for r in caplog.records if "uncompilable" in r.getMessage()]
    message = record.getMessage()
    assert "numba cannot compile hold_margin" in message and "the engine's rules run as Python with it" in message
    assert "\n" not in message  # one line
    # its array forms are the Python functions, element by element
    assert float(law.hold_margin(1e-9, 2e-9, 0.0)) == Uncompilable.hold_margin(law.constants(), 1e-9, 2e-9, 0.0)


def test_a_scene_with_a_law_numba_cannot_compile_runs_its_rules_as_python(caplog):
    """The same rules, uncompiled, with the law's scalar functions as written: the same result as a law that
    computes the same margin and compiles, run as Python too (``engine = "python"``: no compilation in the test;
    the rules compiled and as Python agree, tests/test_view.py)."""

    class Registered(Uncompilable):
        name = "uncompilable_registered"

    class Compiles(Wedge):
        name = "wedge_registered"

    registry = build_registry()
    registry.laws["uncompilable_registered"] = Entry("uncompilable_registered", Registered, "test", "tests 0")
    registry.laws["wedge_registered"] = Entry("wedge_registered", Compiles, "test", "tests 0")
    results = {}
    for law in ("uncompilable_registered", "wedge_registered"):
        scene = scene_from_dict(
            {"array": {"count": 3}, "tip": {"law": law}, "surface": {"kind": "flat"}, "path": {"drag_distance": 1e-6}}
            | ({} if law == "uncompilable_registered" else {"numerics": {"engine": "python"}}),
            registry=registry,
        )
        with caplog.at_level(logging.WARNING, logger="fibrillar"):
            results[law] = Simulator(assemble(scene, registry)).run()
    python, compiled = results["uncompilable_registered"], results["wedge_registered"]
    assert python.summary["engine"] == compiled.summary["engine"] == "python"  # the first as 'auto' decided
    assert python.summary["max_adhesion"] > 0.0
    for key in ("max_adhesion", "mean_normal_drag", "mean_shear_drag", "transitions"):
        assert python.summary[key] == pytest.approx(compiled.summary[key], rel=1e-12), key
    assert any("numba cannot compile hold_margin" in r.getMessage() for r in caplog.records)


def test_all_three_on_scalars_or_none():
    with pytest.raises(TypeError, match="write all of hold_margin, slide_floor, shear_limits as @scalar"):

        class Half(TipContactLaw):  # noqa: F841
            name = "half"
            Params = KindParams
            Constants = WedgeConstants

            @scalar
            def hold_margin(c, normal, tangential, peel_angle):
                return 0.0

            def slide_floor(self, peel_angle):
                return np.zeros(np.shape(peel_angle))

            def shear_limits(self, normal, peel_angle):
                return np.zeros(np.shape(normal)), np.zeros(np.shape(normal))

            def boundary(self, peel_angle=0.0, max_compression=None, points=400):
                raise AssertionError


def test_a_law_on_scalars_declares_its_constants():
    with pytest.raises(TypeError, match="declares Constants, a NamedTuple"):

        class NoConstants(Wedge):  # noqa: F841
            Constants = None


class Doubled(JKR):
    """A subclass that overrides the margin with a numpy method: that override is what runs."""

    def hold_margin(self, normal, tangential, peel_angle):
        return 2.0 * super().hold_margin(normal, tangential, peel_angle)


def test_a_numpy_override_of_a_scalar_law_is_what_runs():
    law = Doubled.with_defaults()
    assert not Doubled.on_scalars and law.kernel() is None  # not JKR's compiled margin, which it replaced
    plain = JKR.with_defaults()
    assert float(law.hold_margin(1e-9, 0.0, 0.0)) == 2.0 * float(plain.hold_margin(1e-9, 0.0, 0.0))


def test_math_functions_and_bools_compile():
    class Round(Wedge):
        name = "round"

        @scalar
        def hold_margin(c, normal, tangential, peel_angle):
            return c.pull_off - math.hypot(normal, tangential) if c.symmetric else 0.0

    law = Round(KindParams(), None)
    kernel = law.kernel()
    assert kernel is not None
    assert kernel.hold_margin(kernel.params, 3e-9, 4e-9, 0.0) == pytest.approx(2e-8 - 5e-9, rel=1e-15)


_EFFECT_MODULE = """
from typing import NamedTuple
from fibrillar import Effect, KindParams, scalar


class K(NamedTuple):
    rate: float


class Counting(Effect):  # its law_scale is the base class's (fibrillar.physics.effect._unit_scale)
    name = "counting"
    Constants = K
    state = {"count": 0.0}

    @scalar
    def on_transition(c, state, before, after, cause):
        state[0] += c.rate
"""

_CHECK = """
import sys
sys.path.insert(0, sys.argv[1])
from importlib import import_module
from fibrillar.physics.effect import compile_problem
print("problem:", repr(compile_problem(import_module(sys.argv[2]).Counting)))
"""


def test_a_function_a_part_inherits_is_not_cached_for_another_modules_constants(tmp_path):
    """An effect's default law_scale compiled for one module's constants (a NamedTuple) was cached on disk with a
    reference to that module: once it could not be imported (renamed, or a script's), every later effect that used
    the default failed to compile (`No module named ...`) and ran as Python, 100-1000 times slower, in every later
    process. Two effects in two modules, each in a process of its own, on a fresh numba cache: both compile."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    for name in ("first_effect", "second_effect"):
        folder = tmp_path / name
        folder.mkdir()
        (folder / f"{name}.py").write_text(_EFFECT_MODULE)
        run = subprocess.run([sys.executable, "-c", _CHECK, str(folder), name], env=env, capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        assert "problem: ''" in run.stdout, (name, run.stdout, run.stderr)
