"""A controlled path (fibrillar.ControlledPath) drives the compiled engine through trial steps: the example
controller of examples/plugins/fibrillar-touchdown, on the analytic limit of identical vertical JKR fibres."""

import importlib
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from fibrillar import ControlledPath, Phase, scene_from_dict
from fibrillar.engine.compiled.driver import MissingKernel, Simulator
from fibrillar.plugins.registry import Entry, build_registry
from fibrillar.scene.assembly import assemble

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "plugins" / "fibrillar-touchdown"


def _import_touchdown():
    sys.path.insert(0, str(EXAMPLE / "src"))
    try:
        return importlib.import_module("fibrillar_touchdown")
    finally:
        sys.path.pop(0)


touchdown = _import_touchdown()


@pytest.fixture(scope="module")
def registry():
    built = build_registry()
    built.paths["touchdown"] = Entry("touchdown", touchdown.TouchDown, "touchdown", "fibrillar-touchdown 0.1.0")
    return built


def run(registry, scene):
    return Simulator(assemble(scene, registry)).run()


def test_identical_vertical_jkr_fibres_press_to_the_force_then_let_go_at_n_f_jkr(registry):
    data = tomllib.loads((EXAMPLE / "scene.toml").read_text())
    scene = scene_from_dict(data, registry=registry)
    result = run(registry, scene)
    trace, summary = result.trace, result.summary
    press = scene.path.press_force
    load = trace.phase == Phase.LOAD
    # it turned round at the first step whose force reached the target
    turn = int(np.flatnonzero(load)[-1])
    assert trace.normal_force[turn] >= press > trace.normal_force[turn - 1]
    assert (trace.phase[turn + 1 :] == Phase.UNLOAD).all()
    # the surface went straight up, then straight down, a step at a time
    dy = np.diff(trace.surface_y)
    assert np.allclose(dy[:turn], scene.path.step) and np.allclose(dy[turn:], -scene.path.step)
    # identical tips let go together, at N F_JKR (JKR 1971: F_JKR = 3/2 pi R W)
    tip = scene.tip
    f_jkr = 1.5 * math.pi * tip.tip_radius * tip.work_of_adhesion
    assert summary["max_adhesion"] == pytest.approx(scene.array.count * f_jkr, rel=1e-6)
    # every tip touched once and pulled off once, and the run ended with none attached
    assert summary["transitions"]["0->1"] == scene.array.count
    assert trace.normal_force[-1] == 0.0 and (trace.modes[-1][1:] == 0).all()
    assert summary["engine"] == "compiled"


def test_a_controlled_path_runs_with_the_continuous_scheme_only(registry):
    data = tomllib.loads((EXAMPLE / "scene.toml").read_text())
    data["numerics"] = {"scheme": "paper"}
    scene = scene_from_dict(data, registry=registry)
    with pytest.raises(MissingKernel, match="controlled path: it runs with the continuous scheme only"):
        Simulator(assemble(scene, registry))


def test_a_controlled_path_is_a_load_path_that_sits_at_its_start():
    assert issubclass(touchdown.TouchDown, ControlledPath) and touchdown.TouchDown.controlled
