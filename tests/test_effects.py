"""Effects as parts (fibrillar.physics.effect): selected by [effects.<name>] tables, registered by the
fibrillar_effects hook, bound into the compiled rules; the example of examples/plugins/fibrillar-wear on its
analytic limit (its own tests, collected here), and the errors a scene or a plugin gets."""

import importlib
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pluggy
import pytest

from fibrillar import Effect, KindParams, hookimpl, scalar
from fibrillar.cli import main
from fibrillar.engine.compiled import build
from fibrillar.engine.compiled import rules as r
from fibrillar.plugins import hookspecs
from fibrillar.plugins.hookspecs import OBSERVER_HOOKS
from fibrillar.plugins.registry import Entry, Registry, _collect
from fibrillar.scene.files import SceneError, scene_from_dict

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "plugins" / "fibrillar-wear"


def _import(name, folder):
    sys.path.insert(0, str(folder))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.pop(0)


wear = _import("fibrillar_wear", EXAMPLE / "src")
example_tests = _import("test_wear", EXAMPLE / "tests")
# the example's own tests, run by this suite too
registry = example_tests.registry
test_the_kth_pull_off_is_at_a_fraction_1_minus_f_to_the_k_of_f_jkr = (
    example_tests.test_the_kth_pull_off_is_at_a_fraction_1_minus_f_to_the_k_of_f_jkr
)
test_no_wear_is_the_scene_without_the_effect_bit_for_bit = (
    example_tests.test_no_wear_is_the_scene_without_the_effect_bit_for_bit
)
test_bad_parameters_are_refused_at_the_key = example_tests.test_bad_parameters_are_refused_at_the_key

FLAT = {"array": {"count": 2}, "surface": {"kind": "flat"}}


def test_a_scene_selects_an_effect_by_its_table(registry):
    scene = scene_from_dict({**FLAT, "effects": {"wear": {"fraction": 0.3}}}, registry=registry)
    assert list(scene.effects.selected()) == ["wear"] and scene.effects.wear.fraction == 0.3
    assert scene.effects.sliding  # the core switches stay where they were
    assert scene_from_dict(FLAT, registry=registry).effects.selected() == {}


def test_an_unknown_effect_is_refused_naming_the_registered_ones(registry):
    with pytest.raises(SceneError) as caught:
        scene_from_dict({**FLAT, "effects": {"weer": {"fraction": 0.3}}}, registry=registry)
    assert str(caught.value).endswith(
        "effects.weer: unknown effect 'weer' (registered: wear); did you mean 'wear'? (got a table)"
    )


def test_the_command_line_exits_2_with_file_key_and_reason(tmp_path, capsys):
    scene = tmp_path / "dirty.toml"
    scene.write_text("[surface]\nkind = 'flat'\n[effects.dirt]\nfraction = 0.1\n")
    assert main(["validate", str(scene)]) == 2
    err = capsys.readouterr().err
    assert f"{scene}: effects.dirt: unknown effect 'dirt'" in err and "Traceback" not in err


def test_an_effect_runs_with_the_continuous_scheme_only(registry):
    with pytest.raises(SceneError, match=r"numerics\.scheme: the effect 'wear' .* runs with the continuous scheme"):
        scene_from_dict({**FLAT, "numerics": {"scheme": "paper"}, "effects": {"wear": {}}}, registry=registry)


class _Counts(Effect):
    """Counts every transition; does not touch the law."""

    name = "counts"
    state = {"transitions": 0.0}

    @scalar
    def on_transition(c, state, before, after, cause):
        state[0] += 1.0


class _NotScalar(Effect):
    name = "plain"

    def on_transition(c, state, before, after, cause):  # not @scalar: numba would not know it
        pass


class _Clash(_Counts):
    name = "sliding"


def test_the_registry_refuses_an_effect_that_breaks_the_contract():
    class Plugin:
        @hookimpl
        def fibrillar_effects(self):
            return [_Counts, _NotScalar, _Clash, object]

    manager = pluggy.PluginManager(hookspecs.PROJECT)
    manager.add_hookspecs(hookspecs)
    plugin = Plugin()
    manager.register(plugin, name="mine")
    built = Registry(manager)
    _collect(built, {plugin: ("mine", "mine 1.0")})
    assert list(built.effects) == ["counts"]
    reasons = " | ".join(p.reason for p in built.problems)
    assert "_NotScalar.on_transition must be a @fibrillar.scalar function" in reasons
    assert "'sliding' is one of the core switches of [effects]" in reasons
    assert "is not a subclass of fibrillar.physics.effect.Effect" in reasons


def test_an_effect_that_leaves_the_law_alone_binds_the_law_as_it_is():
    """Where the effects are bound into the copy (the rules as Python), only an effect that writes law_scale makes
    the law calls read the fibre's scale (build.SCALED). (Compiled, every set of effects runs through its thunk on
    a copy whose law calls read the scale, exactly 1 where nothing scales it.)"""
    assert not _Counts.scales_law() and wear.Wear.scales_law()
    slots = build.effect_slots([_Counts, wear.Wear], len(r.STATE_COLUMNS), len(r.CONSTANTS))
    assert [(s.state, s.width, s.constants, s.count) for s in slots] == [
        (len(r.STATE_COLUMNS), 1, len(r.CONSTANTS), 0),
        (len(r.STATE_COLUMNS) + 1, 2, len(r.CONSTANTS), 1),
    ]
    code = build._effects_code(slots)
    assert "_effect_0_on_transition(c0, s0" in code and "_effect_1_law_scale" in code
    assert "_effect_0_law_scale" not in code
    assert "LAW_SCALE" not in build._effects_code(slots[:1])


def test_the_effect_hook_is_no_observer_hook():
    assert "fibrillar_effects" not in OBSERVER_HOOKS


class _ProbeParams(KindParams):
    start_scale: float = 1.0
    wear_out: bool = False


class _ProbeConstants(NamedTuple):
    start_scale: float
    wear_out: float


class _Probe(Effect):
    """Counts every transition of its fibre (state[0]) and scales the law by ``start_scale`` (state[1] = 1); with
    ``wear_out``, the scale turns -1 at the first detachment (an effect's bug). One effect for the two tests that
    run an effect of their own (each set of effects compiles a thunk, about a second; the rules are compiled
    once for every set)."""

    name = "probe"
    Params = _ProbeParams
    Constants = _ProbeConstants
    state = {"transitions": 0.0, "scale": 1.0}

    def constants(self):
        return _ProbeConstants(self.params.start_scale, float(self.params.wear_out))

    @scalar
    def on_transition(c, state, before, after, cause):
        state[0] += 1.0
        if c.wear_out == 1.0 and cause == 2.0:
            state[1] = -1.0

    @scalar
    def law_scale(c, state):
        return state[1] if state[1] < 0.0 else c.start_scale * state[1]


def _probed(registry, table):
    """The wear example's scene with the probe effect's ``table`` instead of wear, on the compiled engine."""
    from fibrillar.engine.select import Simulator
    from fibrillar.scene.assembly import assemble

    data = example_tests.scene()
    data["effects"] = {"probe": table}
    return Simulator(assemble(scene_from_dict(data, registry=registry), registry))


@pytest.fixture
def probe(registry):
    from fibrillar.scene.models import scene_model

    registry.effects["probe"] = Entry("probe", _Probe, "tests", "tests")
    scene_model.cache_clear()
    yield
    del registry.effects["probe"]
    scene_model.cache_clear()


def test_a_counting_effect_sees_every_transition(registry, probe):
    """on_transition is called once per change of mode, from rules.transition (markers are not transitions)."""
    engine = _probed(registry, {})
    result = engine.run()
    changes = sum(v for k, v in result.summary["transitions"].items() if "->" in k)
    assert engine.effect_state()["probe"]["transitions"].tolist() == [changes] and changes > 0
    assert engine.effect_state()["probe"]["scale"].tolist() == [1.0]  # the law as it is: a scale of 1, exact


def test_every_set_of_effects_runs_on_one_compiled_engine_through_a_thunk_of_its_own(registry, probe):
    """Compiled, a scene's effects are called through their thunk (thunks.effects_thunk; its address held in
    C[rules.EFFECTS]) on the engine of pointers, so a new effect compiles its thunk, not the rules: the wear
    example, the probe and a rough profile with no effect share one copy of the rules, each effect with its own
    thunk; a scene without effects holds 0 there. The thunk gives the same run as the effects inlined into rules run as Python, bit for bit."""
    from fibrillar.engine.compiled import rules as r

    worn, probed = _simulator(registry, example_tests.scene()), _probed(registry, {})
    assert worn.steps is probed.steps
    assert "effects=any (through its thunk)" in Path(worn.steps.r.__file__).read_text().splitlines()[0]
    addresses = [int(np.array([s.constants[r.EFFECTS]]).view(np.int64)[0]) for s in (worn, probed)]
    assert addresses[0] != addresses[1] and min(addresses) > 0
    plain = example_tests.scene()
    del plain["effects"]
    assert _simulator(registry, plain).constants[r.EFFECTS] == 0.0  # the flat's inlined copy: no effects there
    rough = {"array": {"count": 2}, "surface": {"kind": "self_affine", "rms_height": 1e-6}}
    rough_sim = _simulator(registry, rough)  # a sampled profile, no effects: the same engine of pointers
    assert rough_sim.steps is worn.steps and rough_sim.constants[r.EFFECTS] == 0.0
    as_python = example_tests.scene()
    as_python["numerics"] = {**as_python.get("numerics", {}), "engine": "python"}
    python = _simulator(registry, as_python)
    assert python.name == "python" and python.steps is not worn.steps
    a, b = worn.run(), python.run()
    for name in ("path_position", "normal_force", "shear_force", "peak_tension_in_step", "modes"):
        assert np.array_equal(getattr(a.trace, name), getattr(b.trace, name)), name
    for column in ("detachments", "adhesion"):
        assert worn.effect_state()["wear"][column].tolist() == python.effect_state()["wear"][column].tolist()
    assert worn.effect_state()["wear"]["detachments"].tolist() == [5.0]


def _simulator(registry, data):
    from fibrillar.engine.select import Simulator
    from fibrillar.scene.assembly import assemble

    return Simulator(assemble(scene_from_dict(data, registry=registry), registry))


def test_an_effect_params_default_to_the_base():
    assert _Counts.Params is KindParams and _Counts(KindParams()).constants() == ()


class _Listy(Effect):
    """The wear effect, but its on_transition makes a list, which the compiled rules cannot (no NRT)."""

    name = "listy"
    state = {"changes": 0.0, "adhesion": 1.0}

    @scalar
    def on_transition(c, state, before, after, cause):
        history = [before, after]
        state[0] += len(history) / 2
        if cause == 2.0:
            state[1] *= 0.8

    @scalar
    def law_scale(c, state):
        return state[1]


def test_an_effect_numba_cannot_compile_runs_in_python_with_a_warning(registry, caplog):
    from fibrillar.engine.select import Simulator
    from fibrillar.physics.effect import compile_problem
    from fibrillar.scene.assembly import assemble
    from fibrillar.scene.models import scene_model

    registry.effects["listy"] = Entry("listy", _Listy, "tests", "tests")
    scene_model.cache_clear()
    try:
        runs = {}
        for name in ("wear", "listy"):
            data = example_tests.scene()
            data["effects"] = {name: {"fraction": 0.2} if name == "wear" else {}}
            parts = assemble(scene_from_dict(data, registry=registry), registry)
            with caplog.at_level("WARNING", logger="fibrillar"):
                engine = Simulator(parts)
            runs[name] = (engine, engine.run())
    finally:
        del registry.effects["listy"]
        scene_model.cache_clear()
    assert compile_problem(_Listy).startswith("numba cannot compile on_transition")
    assert "effect 'listy': numba cannot compile on_transition" in caplog.text and "run as Python" in caplog.text
    assert not hasattr(runs["listy"][0].steps.run_steps, "signatures")  # the rules of that copy are Python
    # the same physics, compiled or not
    assert np.array_equal(runs["wear"][1].events, runs["listy"][1].events)
    assert (
        runs["listy"][0].effect_state()["listy"]["adhesion"][0] == runs["wear"][0].effect_state()["wear"]["adhesion"][0]
    )


def test_a_worn_out_scale_is_held_at_the_least_and_a_negative_one_stops_the_run(registry, probe):
    """A law scale that starts below the least one (1e-300) is held there, and one that turns negative at the
    first detachment (an effect's bug) stops the run, naming the fibre and the effect."""
    from fibrillar import SimulationError

    engine = _probed(registry, {"start_scale": 1e-300, "wear_out": True})
    assert engine._initial_state()[0, r.LAW_SCALE] == r.LAW_SCALE_MIN  # 1e-300 would underflow a division
    with pytest.raises(SimulationError, match=r"fibre 0's law scale is -1.0: the effect 'probe' must return"):
        engine.run()


def test_whether_the_run_holds_an_effects_thunk_is_read_from_its_bits():
    """C[EFFECTS] holds the thunk's address as a float's bits, a denormal, which a process with denormals-are-zero
    would compare equal to 0.0: indirect.has_thunk tests the bits. -0.0 (the sign bit alone) is no address, but
    only a test of the bits tells it from 0.0."""
    import numba

    from fibrillar.engine.compiled import indirect

    @numba.njit
    def holds(C):
        return indirect.has_thunk(C, 0)

    C = np.zeros(1)
    assert not holds(C)
    for bits in (1, 0x00007F0012345678, -(1 << 63)):  # the least denormal, an address, -0.0
        C.view(np.int64)[0] = bits
        assert holds(C), hex(bits)
