"""`fibrillar run` and the Python API: the output contract, the [output] table, observers, errors,
the paper's scheme and side contact."""

import csv
import json
import math

import numpy as np
import pytest

from fibrillar import Cause, Mode, Simulator, hookimpl, simulate
from fibrillar.cli import main
from fibrillar.engine.events import EVENT_DTYPE, replay
from fibrillar.engine.numerics import SimulationError
from fibrillar.result import TRACE_COLUMNS
from fibrillar.scene.files import dump_scene, scene_from_dict

#: a short load-drag-pull on a flat: every fibre touches, slides, and is pulled off
SHORT_PATH = {
    "indentation": 2e-6,
    "load_distance": 10e-6,
    "approach_angle_deg": 60.0,
    "drag_distance": 3e-6,
    "unload_distance": 6e-6,
}
SUMMARY_KEYS = {
    "max_adhesion",
    "shear_at_max_adhesion",
    "max_shear",
    "mean_normal_drag",
    "mean_shear_drag",
    "pulloff_angle_deg",
    "steps",
    "transitions",
    "wall_time_s",
    "scene",
}


def scene(law="jkr", count=6, **tables):
    data = {
        "array": {"count": count},
        "tip": {"law": law},
        "surface": {"kind": "flat"},
        "path": dict(SHORT_PATH),
        "numerics": {"step": 2e-8},
    }
    for table, values in tables.items():
        data.setdefault(table, {}).update(values) if isinstance(values, dict) else data.__setitem__(table, values)
    return scene_from_dict(data)


def write_scene(tmp_path, sc, name="scene.toml"):
    path = tmp_path / name
    path.write_text(dump_scene(sc))
    return path


@pytest.fixture(scope="module")
def jkr_run():
    return simulate(scene())


# -- the four files ------------------------------------------------------------


def test_run_writes_the_files_to_contract(tmp_path, capsys):
    path = write_scene(tmp_path, scene())
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q"]) == 0
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["max_adhesion"] >= 0
    assert summary["scene"]["tip"]["law"] == "jkr"
    with open(out / "trace.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == TRACE_COLUMNS
    assert len(rows) == summary["steps"] + 1
    assert {r["phase"] for r in rows} == {"load", "drag", "unload"}
    assert all(sum(int(r[f"mode{m}"]) for m in range(5)) == 6 for r in rows)
    # the summary's maximum adhesion is the largest peak in any step
    assert max(float(r["peak_tension_in_step"]) for r in rows) == pytest.approx(summary["max_adhesion"], rel=1e-12)
    events = np.load(out / "events.npz")
    assert len(events["fibre"]) == sum(summary["transitions"].values())
    assert sum(int(r["events_in_step"]) for r in rows) == len(events["fibre"])
    assert set(events["cause_names"][events["cause"]]) <= {str(c) for c in Cause}
    assert set(json.loads((out / "run.json").read_text())["files"]) == {p.name for p in out.iterdir()} - {"run.json"}
    assert (out / "ldp.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    assert "max adhesion" in printed and "summary.json" in printed


def test_signs_of_the_trace(jkr_run):
    """Loading presses (normal > 0, compressive); pulling off is tensile (< 0); the JKR drag shear resists."""
    t = jkr_run.trace
    load, unload = t.phase == 0, t.phase == 2
    assert t.normal_force[load].max() > 0
    assert t.normal_force[unload].min() < 0
    assert jkr_run.summary["mean_shear_drag"] > 0
    assert -t.normal_force.min() <= jkr_run.summary["max_adhesion"] * (1 + 1e-12)


def test_pulloff_angle_is_that_of_the_force_at_max_adhesion(jkr_run):
    s = jkr_run.summary
    assert s["pulloff_angle_deg"] == pytest.approx(
        math.degrees(math.atan(s["max_adhesion"] / abs(s["shear_at_max_adhesion"]))), rel=1e-12
    )


def test_pulloff_angle_is_null_without_meaningful_adhesion(jkr_run):
    """Issue 8: 7e-13 N of tension was reported with a pull-off angle of 61.6 deg. Adhesion below 1 % of what
    one tip can carry (F_JKR = 21.2 nN here) is none, and has no angle (docs/model.md 9.9)."""
    import dataclasses

    from fibrillar.result import Result
    from fibrillar_jkr import JKR

    law = JKR.with_defaults()
    sc = jkr_run.summary["scene"]
    for peak, angle in [(7e-13, None), (0.009 * law.pull_off, None), (0.011 * law.pull_off, "defined")]:
        trace = dataclasses.replace(
            jkr_run.trace, peak_tension_in_step=np.minimum(jkr_run.trace.peak_tension_in_step, peak)
        )
        summary = Result.build(
            scene_from_dict(sc), trace, {}, initial_modes=[], final_modes=[0], wall_time=0.0, diagnostics={}, law=law
        ).summary
        assert summary["max_adhesion"] == pytest.approx(peak, rel=1e-12)
        assert (summary["pulloff_angle_deg"] is None) == (angle is None), peak


def test_tips_pressed_into_the_surface_at_the_start_are_diagnosed(tmp_path, capsys):
    """Issue 8: with no indentation and a 1 um load leg the sphere starts above the lowest rest tips: they are
    in contact from s = 0, pressed on at once (and buckled) rather than by the path. The run says so."""
    from fibrillar.scene.assembly import assemble

    sc = scene_from_dict(
        {
            "array": {"count": 20},
            "path": {"indentation": 0.0, "load_distance": 1e-6},
            "numerics": {"step": 1e-6},
        }
    )
    parts = assemble(sc)
    x, y = parts.fibres.rest_tips()
    inside = np.flatnonzero(y < parts.surface_height(x, 0.0))
    assert inside.size > 0
    result = simulate(sc)
    assert result.summary["diagnostics"]["pressed_at_start"] == inside.size
    first = result.events[result.events["step"] == 0]
    assert set(first["fibre"][first["cause"] == Cause.TIP_TOUCHED].tolist()) == set(inside.tolist())
    onsets = result.events[result.events["cause"] == Cause.BUCKLING_ONSET]
    assert (onsets["path_position"] == 0.0).any()  # buckled before the surface has moved
    path = write_scene(tmp_path, sc)
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q", "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert f"pressed_at_start {inside.size} (see docs/model.md, 9.3 First contact)" in out


def test_no_drag_gives_null_drag_means():
    result = simulate(scene(path={"drag_distance": 0.0}))
    assert result.summary["mean_normal_drag"] is None and result.summary["mean_shear_drag"] is None
    assert not np.any(result.trace.phase == 1)  # no drag rows: load, then unload


# -- the [output] table ----------------------------------------------------------


def test_output_filters_keep_what_they_say_and_counts_stay_whole(jkr_run):
    some = simulate(scene(output={"fibres": [2, 4], "kinds": ["1->2", "adhesion_limit"]}))
    ev = some.events
    assert ev.size > 0
    assert set(ev["fibre"].tolist()) <= {2, 4}
    transitions = {(int(b), int(a)) for b, a in zip(ev["before"], ev["after"], strict=True)}
    assert transitions <= {(1, 2), (1, 3), (2, 3)}
    assert some.summary["transitions"] == jkr_run.summary["transitions"]
    none = simulate(scene(output={"events": "none"}))
    assert none.events.size == 0 and none.summary["transitions"] == jkr_run.summary["transitions"]


def test_npz_and_jsonl_logs_hold_the_same_events(tmp_path):
    for fmt in ("npz", "jsonl"):
        path = write_scene(tmp_path, scene(output={"format": fmt}))
        assert main(["run", str(path), "-o", str(tmp_path / fmt), "-q", "--no-plot"]) == 0
    columns = np.load(tmp_path / "npz" / "events.npz")
    lines = (tmp_path / "jsonl" / "events.jsonl").read_text().splitlines()
    assert set(columns.files) == {*EVENT_DTYPE.names, "cause_names", "mode_names"}
    assert len(columns["fibre"]) == len(lines)
    assert [json.loads(line)["path_position"] for line in lines] == columns["path_position"].tolist()


def test_output_table_errors(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[output]\nkinds = ["peeled"]\n')
    assert main(["run", str(bad), "-o", str(tmp_path / "out")]) == 2
    assert "output.kinds: unknown event kind 'peeled'" in capsys.readouterr().err
    bad.write_text("[array]\ncount = 3\n[output]\nfibres = [0, 7]\n")
    assert main(["run", str(bad), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "output.fibres: fibre index 7 does not exist" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_run_refuses_a_file_as_output_folder(tmp_path, capsys):
    path = write_scene(tmp_path, scene(count=1))
    blocker = tmp_path / "taken"
    blocker.write_text("")
    assert main(["run", str(path), "-o", str(blocker)]) == 2
    assert "not a folder" in capsys.readouterr().err


# -- events and observers ----------------------------------------------------------


class Recorder:
    def __init__(self):
        self.started = self.finished = 0
        self.steps = []
        self.rows = []

    @hookimpl
    def fibrillar_run_started(self, scene, fibres):
        self.started += 1

    @hookimpl
    def fibrillar_events(self, step, events):
        self.steps.append(step)
        self.rows.append(events.copy())

    @hookimpl
    def fibrillar_run_finished(self, result):
        self.finished += 1


def test_an_observer_sees_every_event_once_in_order(jkr_run):
    rec = Recorder()
    result = simulate(scene(), observers=[rec])
    assert rec.started == rec.finished == 1
    assert rec.steps == list(range(result.summary["steps"] + 1))
    seen = np.concatenate(rec.rows)
    assert np.array_equal(seen, result.events)
    order = np.lexsort((seen["order"], seen["path_position"]))
    assert np.array_equal(order, np.arange(seen.size))  # by path position, then counter
    assert np.all(np.diff(seen["order"][np.argsort(seen["order"])]) == 1)


def test_events_carry_located_positions_inside_their_steps(jkr_run):
    t, ev = jkr_run.trace, jkr_run.events
    lo, hi = t.path_position[np.maximum(ev["step"] - 1, 0)], t.path_position[ev["step"]]
    assert np.all((ev["path_position"] >= lo) & (ev["path_position"] <= hi))
    inside = (ev["path_position"] > lo) & (ev["path_position"] < hi)
    assert inside.mean() > 0.5  # most events fall strictly between samples: they are located


def test_replay_refuses_a_broken_log(jkr_run):
    broken = jkr_run.events.copy()
    broken["before"][0] = Mode.SLIDING
    with pytest.raises(ValueError, match="mode"):
        replay(jkr_run.initial_modes, broken)


# -- a NaN never reaches a result ------------------------------------------------


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_a_non_finite_force_stops_the_run_naming_step_fibre_and_mode(engine, monkeypatch, tmp_path, capsys):
    """The fibre's force turns NaN once pressed (an axial stiffness of NaN): the run stops at that step, naming
    the fibre and its mode, and does not blame the tip law that was handed the NaN."""
    from fibrillar.physics.fibre import PseudoRigidFibre
    from fibrillar.physics.kernels import K_A

    real_kernel = PseudoRigidFibre.kernel

    def poisoned(self):  # the same compiled kernels (no new compilation), an axial stiffness of NaN
        kernel = real_kernel(self)
        params = kernel.params.copy()
        params[:, K_A] = np.nan
        return kernel._replace(params=params)

    monkeypatch.setattr(PseudoRigidFibre, "kernel", poisoned)
    shape = {"angle_deg": 90.0, "length_spread": 0.0, "angle_spread_deg": 0.0}
    sc = scene(count=1, array=shape, numerics={"engine": engine})
    with np.errstate(invalid="ignore"), pytest.raises(SimulationError, match=r"step \d+ .*fibre \d+ in mode 1") as info:
        simulate(sc)
    assert "non-finite force" in str(info.value) and "tip law" not in str(info.value)
    path = write_scene(tmp_path, sc)
    with np.errstate(invalid="ignore"):
        assert main(["run", str(path), "-o", str(tmp_path / "out"), "-q"]) == 1
    err = capsys.readouterr().err
    assert "non-finite force" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "summary.json").exists()


# -- the paper's discrete scheme ------------------------------------------------------


def test_paper_scheme_runs_bounded_and_misses_the_peak_between_samples():
    """A vertical JKR fibre pulled straight off: the continuous scheme finds F_JKR; the paper's scheme,
    summing only at step ends, reports at most the last sample before pull-off."""
    from fibrillar_jkr import jkr_pull_off_force

    f_jkr = jkr_pull_off_force(150e-9, 0.03)
    single = {"angle_deg": 90.0, "length_spread": 0.0, "angle_spread_deg": 0.0}
    path = {"approach_angle_deg": 90.0, "unload_angle_deg": 90.0, "drag_distance": 0.0, "load_distance": 4e-6}
    cont = simulate(scene(count=1, array=single, path=path, numerics={"step": 1e-7}))
    paper = simulate(scene(count=1, array=single, path=path, numerics={"step": 1e-7, "scheme": "paper"}))
    assert cont.summary["max_adhesion"] == pytest.approx(f_jkr, rel=1e-6)
    assert paper.summary["max_adhesion"] < f_jkr
    assert "paper_oscillations" in paper.summary["diagnostics"]
    for r in (cont, paper):
        assert np.all(np.isfinite(r.trace.normal_force))
        assert np.array_equal(replay(r.initial_modes, r.events), r.final_modes)


def test_paper_scheme_puts_tips_on_the_grid():
    """Every held or sliding tip sits on a sample of the e-spaced grid, at every step (docs/model.md 9.13)."""
    from fibrillar.scene.assembly import assemble

    sim_scene = scene(count=3, numerics={"scheme": "paper", "step": 2e-8, "surface_spacing": 5e-9})
    sim = Simulator(assemble(sim_scene))
    grid = sim.grid
    seen = []

    class Check:
        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            held = (array["mode"] == 1) | (array["mode"] == 2)
            ox, _ = sim.path.offset(path_position)
            u = array["tip_x"][held] - ox  # the tip in the surface's frame
            nearest = grid[np.clip(np.rint((u - grid[0]) / (grid[1] - grid[0])).astype(int), 0, grid.size - 1)]
            seen.append((int(held.sum()), bool(np.allclose(u, nearest, rtol=0, atol=1e-15))))

    sim.hooks.register(Check())
    sim.run()
    assert sum(n for n, _ in seen) > 0 and all(ok for _, ok in seen)


# -- side contact (mode 4) -----------------------------------------------------------------


STEEP = {"kind": "sinusoid", "amplitude": 4e-6, "wavelength": 4e-6}


@pytest.fixture(scope="module")
def steep_run():
    return simulate(scene(count=8, array={"angle_deg": 35.0}, surface=STEEP, path={"drag_distance": 6e-6}))


def test_shafts_touch_a_steep_sinusoid(steep_run):
    t = steep_run.trace
    assert t.modes[:, Mode.SIDE].max() > 0
    ev = steep_run.events
    assert np.any(ev["after"] == Mode.SIDE) and np.any((ev["before"] == Mode.SIDE) & (ev["after"] == Mode.STABLE))
    assert np.array_equal(replay(steep_run.initial_modes, ev), steep_run.final_modes)


def test_side_contact_pushes_along_the_surface_normal():
    """The force of a shaft in side contact presses into the surface along its normal, with the magnitude of
    the torsional spring's work, K_t |theta - theta0| / r_c (9.7): so r_c = K_t |theta - theta0| / |f| puts
    the contact point on the shaft, and the force is normal to the surface there."""
    from fibrillar.physics.laws import local_components
    from fibrillar.scene.assembly import assemble

    parts = assemble(scene(count=8, array={"angle_deg": 35.0}, surface=STEEP, path={"drag_distance": 6e-6}))
    sim = Simulator(parts)
    f = parts.fibres
    checked = []

    class Check:
        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            side = np.flatnonzero(array["mode"] == Mode.SIDE)
            if side.size == 0:
                return
            fx, fy, th = array["force_x"][side], array["force_y"][side], array["theta"][side]
            r_c = f.torsional_stiffness[side] * np.abs(th - f.rest_angle[side]) / np.hypot(fx, fy)
            x = f.root_x[side] - r_c * np.cos(th)
            ox, _ = parts.path.offset(path_position)
            n, t = local_components(fx, fy, parts.surface.local_angle(x - ox))
            assert np.all(r_c <= f.rest_length[side] * (1 + 1e-12))
            checked.append(bool(np.all(n >= 0) and np.allclose(t, 0, atol=1e-12 * np.hypot(fx, fy).max())))

    sim.hooks.register(Check())
    sim.run()
    assert checked and all(checked)


def test_side_contact_off_means_no_mode_4():
    result = simulate(
        scene(count=8, array={"angle_deg": 35.0}, surface=STEEP, path={"drag_distance": 6e-6},
              effects={"side_contact": False})
    )  # fmt: skip
    assert result.trace.modes[:, Mode.SIDE].max() == 0
    assert not np.any(result.events["after"] == Mode.SIDE)


def test_an_installed_plugin_observes_every_run(monkeypatch):
    """A plugin module with an observer hook, loaded like any entry point, is called by every run."""
    import types

    import fibrillar.plugins.registry as plugins

    module = types.ModuleType("fibrillar_counter")
    module.steps = 0

    @hookimpl
    def fibrillar_events(step, events):
        module.steps += 1

    module.fibrillar_events = fibrillar_events
    registry = plugins.build_registry()
    registry.manager.register(module, name="counter")
    monkeypatch.setattr(plugins, "get_registry", lambda: registry)
    result = simulate(scene(count=1))
    assert module.steps == result.summary["steps"] + 1


def test_debug_logging_reports_each_event(caplog):
    import logging

    with caplog.at_level(logging.DEBUG, logger="fibrillar.engine.events"):
        result = simulate(scene(count=2))
    lines = [r.getMessage() for r in caplog.records if r.name == "fibrillar.engine.events"]
    assert len(lines) == result.events.size
    assert any("tip_touched" in line for line in lines)
