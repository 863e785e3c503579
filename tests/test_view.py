"""The fibrillar_array hook: a read-only view of every fibre at each step's end, for observers that ask."""

import numpy as np
import pytest

from fibrillar import Mode, hookimpl, simulate
from fibrillar.scene.files import scene_from_dict


class Snapshots:
    def __init__(self):
        self.views = {}
        self.positions = {}

    @hookimpl
    def fibrillar_array(self, step, path_position, array):
        self.views[step] = array
        self.positions[step] = path_position


def scene(engine, **surface):
    return scene_from_dict(
        {
            "array": {"count": 6},
            "tip": {"law": "jkr"},
            "surface": {"kind": "sinusoid", "amplitude": 2e-6, "wavelength": 10e-6, **surface},
            "path": {
                "indentation": 2e-6,
                "load_distance": 8e-6,
                "approach_angle_deg": 60.0,
                "drag_distance": 4e-6,
                "unload_distance": 6e-6,
            },
            "numerics": {"step": 2e-8, "engine": engine},
        }
    )


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_the_view_is_the_array_the_trace_sums(engine):
    snap = Snapshots()
    result = simulate(scene(engine), observers=[snap])
    assert result.summary["engine"] == engine
    trace = result.trace
    assert sorted(snap.views) == list(range(len(trace)))
    for k, view in snap.views.items():
        assert not view.flags.writeable
        assert snap.positions[k] == trace.path_position[k]
        assert np.array_equal(np.bincount(view["mode"], minlength=5), trace.modes[k])
        assert -view["force_y"].sum() == pytest.approx(trace.normal_force[k], rel=1e-12, abs=1e-20)
        free = view["mode"] == Mode.NONE
        assert np.all(view["force_x"][free] == 0) and np.all(view["force_y"][free] == 0)
    # held tips sit on the surface: the tip's height is the surface's under it
    from fibrillar.scene.assembly import assemble

    parts = assemble(result_scene := scene(engine))
    assert result_scene.numerics.engine == engine
    for k in range(0, len(trace), 97):
        view = snap.views[k]
        held = (view["mode"] == Mode.STABLE) | (view["mode"] == Mode.SLIDING)
        if held.any():
            h = parts.surface_height(view["tip_x"][held], trace.path_position[k])
            assert np.allclose(view["tip_y"][held], h, rtol=0, atol=1e-15)


def test_the_rules_compiled_and_as_python_give_the_same_view():
    views = {}
    for engine in ("compiled", "python"):
        snap = Snapshots()
        simulate(scene(engine), observers=[snap])
        views[engine] = snap.views
    for k in views["python"]:
        a, b = views["compiled"][k], views["python"][k]
        assert np.array_equal(a["mode"], b["mode"])
        # the same decisions; the values to the root finder's tolerance (numba's and Python's math functions
        # may differ in the last bit, and a located event then sits elsewhere within it)
        for name in ("tip_x", "tip_y", "theta", "force_x", "force_y"):
            assert np.allclose(a[name], b[name], rtol=1e-6, atol=1e-15), (k, name)
