"""fibrillar fit: a measured trace read and checked, and scene keys fitted back to it by least squares."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fibrillar import load_scene, simulate
from fibrillar.cli import main
from fibrillar.scene.files import scene_from_dict
from fibrillar.studies.fit import FitError, Measured, fit_trace, parameters, read_trace
from fibrillar.studies.sweep import apply

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "fit"
TRUTH = {"tip.work_of_adhesion": 0.05, "tip.friction_coefficient": 0.35}
VARY = ["--vary", "tip.work_of_adhesion=0.005:0.5", "--vary", "tip.friction_coefficient=0.02:2"]
BENCH = ["--time", "time_s", "--speed", "10", "--length-unit", "um", "--normal", "Fz_uN", "--shear", "Fx_uN",
         "--force-unit", "uN", "--flip-normal"]  # fmt: skip


def test_the_example_trace_is_what_its_script_makes(tmp_path):
    import shutil

    for name in ("scene.toml", "make_trace.py"):
        shutil.copy(EXAMPLE / name, tmp_path / name)
    subprocess.run([sys.executable, str(tmp_path / "make_trace.py")], check=True)
    assert (tmp_path / "trace.csv").read_text() == (EXAMPLE / "trace.csv").read_text()


def test_a_trace_fibrillar_made_is_fitted_back_within_its_uncertainty(tmp_path, capsys):
    """The example: the scene's trace at known values, 30 nN of noise, time at 10 um/s, in uN, tension
    positive. Starting from the law's defaults (0.03, 0.2), the fit finds both values within two of its
    standard errors, with a residual at the noise."""
    out = tmp_path / "fit"
    assert (
        main(["fit", str(EXAMPLE / "scene.toml"), str(EXAMPLE / "trace.csv"), *BENCH, *VARY, "-o", str(out), "-q"]) == 0
    )
    report = json.loads((out / "fit.json").read_text())
    for key, truth in TRUTH.items():
        assert abs(report["best"][key] - truth) <= 2 * report["stderr"][key], (key, report["best"], report["stderr"])
        assert 0 < report["stderr"][key] < 0.01 * truth
    assert report["residual"]["verdict"] == "good"
    assert 0.8 < report["residual"]["rms_over_noise"] < 1.2
    assert report["noise_N"]["normal"] == pytest.approx(30e-9, rel=0.15)
    assert report["identifiable"]
    corr = report["correlation"]["tip.work_of_adhesion"]["tip.friction_coefficient"]
    assert -1 < corr < 1 and report["correlation"]["tip.work_of_adhesion"]["tip.work_of_adhesion"] == pytest.approx(1)
    assert report["runs"] <= 200 and not report["budget_spent"]
    # fit.csv: every evaluation, one row each, the runs counted up to the report's
    rows = (out / "fit.csv").read_text().splitlines()
    assert rows[0] == "evaluation,purpose,tip.work_of_adhesion,tip.friction_coefficient,cost,rms,runs"
    assert len(rows) - 1 == report["evaluations"] and int(rows[-1].split(",")[-1]) == report["runs"]
    assert (out / "fit.png").stat().st_size > 10_000
    # the fitted scene runs, and holds the best values
    fitted = load_scene(out / "fitted.toml")
    assert fitted.tip.work_of_adhesion == report["best"]["tip.work_of_adhesion"]
    assert fitted.output.events == "all"  # the base scene's own [output], not the fit's runs' (counts only)
    assert main(["run", str(out / "fitted.toml"), "-o", str(tmp_path / "run"), "-q", "--no-plot"]) == 0
    printed = capsys.readouterr().out
    assert "tip.work_of_adhesion = 0.05" in printed and "(good" in printed

    # run again: every evaluation is read back from the folder, none simulated, the same answer
    again = fit_trace(
        EXAMPLE / "scene.toml",
        read_trace(
            EXAMPLE / "trace.csv",
            position=None,
            time="time_s",
            speed=10,
            length_unit="um",
            normal="Fz_uN",
            shear="Fx_uN",
            force_unit="uN",
            flip_normal=True,
        ),  # fmt: skip
        [v for v in VARY if v != "--vary"],
        out,
        plot=False,
    )
    assert again["runs"] == 0 and again["best"] == report["best"]


def test_a_trace_of_the_other_tip_law_is_reported_as_a_poor_fit(tmp_path):
    """Spatula (Kendall) tips' trace, fitted by the JKR law: no JKR values describe it, and the fit says
    so (rms residual well above the 1.5 noise sd that the criterion allows) instead of a false fit."""
    base = load_scene(EXAMPLE / "scene.toml").model_dump(mode="json")
    kendall = apply(base, "tip", {"law": "kendall"})
    trace = simulate(scene_from_dict(kendall)).trace
    rng = np.random.default_rng(11)
    noise = 30e-9
    measured = Measured(
        "kendall",
        trace.path_position.copy(),
        trace.normal_force + rng.normal(0, noise, len(trace)),
        trace.shear_force + rng.normal(0, noise, len(trace)),
    )
    report = fit_trace(EXAMPLE / "scene.toml", measured, [v for v in VARY if v != "--vary"], tmp_path, plot=False)
    assert report["residual"]["verdict"] == "poor"
    assert report["residual"]["rms_over_noise"] > 3
    assert report["residual"]["relative"] > 0.2


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, message",
    [
        ("path_position,normal_force,shear_force\n0,1,1\n1e-9,x,1\n", ":3: normal_force: not a number (got 'x')"),
        ("path_position,normal_force,shear_force\n0,1,1\n1e-9,nan,1\n", ":3: normal_force: not finite (got 'nan')"),
        ("path_position,normal_force,shear_force\n0,1,1\n1e-9,1\n", ":3: 2 cells, the header has 3"),
        ("# bench\npath_position,normal_force,shear_force\n0,1,1\n0,1,1\n", ":4: path_position: must increase"),
        ("s,normal_force,shear_force\n0,1,1\n", ":1: no position column 'path_position' (columns: s, normal_force"),
        (
            "path_position,normal,shear_force\n0,1,1\n",
            "no normal column 'normal_force' (columns: path_position, normal, shear_force); did you mean 'normal'?",
        ),  # fmt: skip
        ("", "empty"),
    ],
)
def test_a_bad_trace_file_exits_2_naming_the_line(tmp_path, capsys, text, message):
    rows = "".join(f"{k * 1e-9},0,0\n" for k in range(2, 20))  # enough samples after the faulty ones
    trace = write(tmp_path / "t.csv", text + (rows if text else ""))
    assert main(["fit", str(EXAMPLE / "scene.toml"), str(trace), "--vary", "tip.work_of_adhesion", "-o",
                 str(tmp_path / "o")]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert f"{trace}" in err
    assert not (tmp_path / "o").exists()


def test_time_and_units_and_signs(tmp_path):
    trace = write(tmp_path / "t.csv", "t,Fn,Fs\n" + "".join(f"{k},{k * 2},{-k}\n" for k in range(12)))
    m = read_trace(trace, time="t", speed=5.0, length_unit="um", normal="Fn", shear="Fs", force_unit="mN",
                   time_unit="ms", flip_normal=True, flip_shear=True)  # fmt: skip
    assert m.path_position == pytest.approx(np.arange(12) * 5e-6 * 1e-3)
    assert m.normal_force == pytest.approx(-np.arange(12) * 2e-3)
    assert m.shear_force == pytest.approx(np.arange(12) * 1e-3)
    with pytest.raises(FitError, match="needs a speed"):
        read_trace(trace, time="t", normal="Fn", shear="Fs")


def test_a_trace_needs_a_position_or_a_time_column(tmp_path):
    """With neither, the reader says so (it went on with None as the column's name)."""
    trace = write(tmp_path / "t.csv", "t,Fn,Fs\n" + "".join(f"{k},{k * 2},{-k}\n" for k in range(12)))
    with pytest.raises(FitError, match="name the path position's column"):
        read_trace(trace, position=None, normal="Fn", shear="Fs")


def test_the_varied_keys_are_checked_against_the_scene():
    scene = load_scene(EXAMPLE / "scene.toml")
    (w,) = parameters(scene, ["tip.work_of_adhesion"])
    assert (w.lo, w.hi, w.start) == (1e-6, 10.0, 0.03) and w.log  # the Field's own range by default
    (angle,) = parameters(scene, ["array.angle_deg=30:90"])
    assert (angle.lo, angle.hi, angle.start) == (30.0, 90.0, 51.0)
    (phase,) = parameters(load_scene(ROOT / "examples" / "sinusoid-kendall.toml"), ["surface.phase_deg"])
    assert not phase.log and phase.to_u(phase.from_u(0.25)) == pytest.approx(0.25)
    (open_,) = parameters(scene, ["array.angle_deg"])  # gt 0, lt 180: moved inside
    assert 0 < open_.lo < 1e-300 and open_.hi < 180
    with pytest.raises(FitError) as info:
        parameters(scene, ["tip.work_of_adhesion=0:1", "array.count", "tip.law", "array.nope", "effects.sliding",
                           "tip.friction_coefficient", "tip.friction_coefficient=0.1:0.2", "tip.radius=1:x"])  # fmt: skip
    lines = info.value.lines
    assert "--vary tip.work_of_adhesion=0:1: outside the key's own range 1e-06 to 10" in lines
    assert "--vary array.count: an integer key cannot be fitted by least squares (only real numbers)" in lines
    assert any(line.startswith("--vary tip.law: 'str' key") for line in lines)
    assert "--vary array.nope: unknown key" in lines
    assert any(line.startswith("--vary effects.sliding:") for line in lines)
    assert "--vary tip.friction_coefficient: given twice" in lines
    assert "--vary 'tip.radius=1:x': the range must be LO:HI, two numbers" in lines
    assert len(lines) == 7


@pytest.mark.parametrize("option, message", [(["--points", "3"], "points must be an integer of at least 10"),
                                             (["--fd-step", "0.9"], "fd_step must be above 0 and at most 0.5")])  # fmt: skip
def test_bad_numerics_are_refused(tmp_path, capsys, option, message):
    assert main(["fit", str(EXAMPLE / "scene.toml"), str(EXAMPLE / "trace.csv"), *BENCH, *VARY, *option, "-o",
                 str(tmp_path / "o")]) == 2  # fmt: skip
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_bad_range_is_refused_before_anything_runs(tmp_path, capsys):
    assert main(["fit", str(EXAMPLE / "scene.toml"), str(EXAMPLE / "trace.csv"), *BENCH, "--vary",
                 "tip.work_of_adhesion=1:x", "-o", str(tmp_path / "o")]) == 2  # fmt: skip
    assert "the range must be LO:HI, two numbers" in capsys.readouterr().err


def test_seeds_are_averaged_and_the_budget_is_kept(tmp_path, capsys):
    measured = read_trace(EXAMPLE / "trace.csv", position=None, time="time_s", speed=10, length_unit="um",
                          normal="Fz_uN", shear="Fx_uN", force_unit="uN", flip_normal=True)  # fmt: skip
    report = fit_trace(EXAMPLE / "scene.toml", measured, ["tip.work_of_adhesion=0.005:0.5"], tmp_path / "a",
                       seeds=[1, 2], max_runs=6, plot=False)  # fmt: skip
    assert report["seeds"] == [1, 2]
    assert report["runs"] == 2 * (report["evaluations"] - report["stored_evaluations"])
    assert report["budget_spent"] and report["runs"] <= 6 + 2 * 2  # the optimum's Jacobian comes after the budget
    out = tmp_path / "b"
    code = main(["fit", str(EXAMPLE / "scene.toml"), str(EXAMPLE / "trace.csv"), *BENCH, "--vary",
                 "tip.work_of_adhesion=0.005:0.5", "--max-runs", "2", "-o", str(out), "-q"])  # fmt: skip
    assert code == 0
    assert "the fit stopped at --max-runs 2 before converging" in capsys.readouterr().err
