"""The wear effect on its analytic limit: one vertical JKR fibre pressed onto a flat and pulled off k times
pulls off at (1 - f)^k F_JKR the k-th time (k = 0, 1, ...), F_JKR = 3/2 pi R W (JKR 1971), to the root
finder's tolerance; with the effect off, the run is today's, bit for bit.

Run from the plugin's folder with fibrillar installed (``pip install -e . && pytest tests``), or from
fibrillar's own suite, which collects this file (tests/test_effects.py)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from fibrillar_wear import Wear

from fibrillar import Cause, scene_from_dict
from fibrillar.engine.numerics import FORCE_TOL, S_TOL_STEPS
from fibrillar.engine.select import Simulator
from fibrillar.plugins.registry import Entry, build_registry
from fibrillar.scene.assembly import assemble

SCENE = Path(__file__).resolve().parents[1] / "scene.toml"


@pytest.fixture(scope="module")
def registry():
    """The installed plugins, and this one whether or not it is installed."""
    built = build_registry()
    built.effects["wear"] = Entry("wear", Wear, "wear", "fibrillar-wear 0.1.0")
    return built


def run(registry, data):
    parts = assemble(scene_from_dict(data, registry=registry), registry)
    engine = Simulator(parts)
    return engine, engine.run()


def scene(**wear):
    data = tomllib.loads(SCENE.read_text())
    if wear:
        data["effects"]["wear"].update(wear)
    return data


def test_the_kth_pull_off_is_at_a_fraction_1_minus_f_to_the_k_of_f_jkr(registry):
    data = scene()
    engine, result = run(registry, data)
    s = engine.scene
    f, cycles = data["effects"]["wear"]["fraction"], s.path.repeat
    f_jkr = 1.5 * math.pi * s.tip.tip_radius * s.tip.work_of_adhesion
    events = result.events
    pull_offs = events[events["cause"] == int(Cause.ADHESION_LIMIT)]
    assert len(pull_offs) == cycles
    # the normal force on a flat is -f_y; the pull-off is located in s to s_tol and in force to FORCE_TOL, so
    # the force just past it is off the limit by at most K_a s_tol + FORCE_TOL
    k_a = float(engine.fibres.axial_stiffness[0])
    tolerance = k_a * s.numerics.step * S_TOL_STEPS + FORCE_TOL
    expected = f_jkr * (1 - f) ** np.arange(cycles)
    assert np.abs(pull_offs["force_y"] - expected).max() <= tolerance
    assert tolerance < 1e-4 * expected.min()  # a test of the law, not of a loose tolerance
    state = engine.effect_state()["wear"]
    assert state["detachments"].tolist() == [cycles]
    assert state["adhesion"][0] == pytest.approx((1 - f) ** cycles, rel=1e-12)
    assert result.summary["effects"]["wear"]["detachments"]["max"] == cycles


def test_no_wear_is_the_scene_without_the_effect_bit_for_bit(registry):
    """fraction = 0 keeps every law scale at 1, and the scene without [effects.wear] runs the rules as they are:
    the same events and trace, to the bit."""
    worn = scene(fraction=0.0)
    plain = scene()
    del plain["effects"]
    (_, a), (_, b) = run(registry, worn), run(registry, plain)
    assert np.array_equal(a.events, b.events)
    for name in ("normal_force", "shear_force", "peak_tension_in_step"):
        assert np.array_equal(getattr(a.trace, name), getattr(b.trace, name))
    assert "effects" not in b.summary


def test_bad_parameters_are_refused_at_the_key(registry):
    from fibrillar.scene.files import SceneError, parse_scene

    text = SCENE.read_text().replace("fraction = 0.2", "fraction = 1.5")
    with pytest.raises(SceneError, match=r"effects\.wear\.fraction: must be at most 0\.99 \(got 1\.5\)"):
        parse_scene(text, registry=registry)
