"""The fibrillar command, run as a user runs it."""

from pathlib import Path

import pytest

from fibrillar.cli import main
from strategies.command import fibrillar

ROOT = Path(__file__).resolve().parents[1]


def run(*args, cwd=None):
    return fibrillar(*args, cwd=cwd)


def test_laws_lists_distribution_class_and_parameters(capsys):
    assert main(["laws"]) == 0
    out = capsys.readouterr().out
    assert "jkr\n    distribution: fibrillar-jkr 0.1.0\n    class: fibrillar_jkr.JKR" in out
    assert "kendall\n    distribution: fibrillar-kendall" in out
    assert "work_of_adhesion = 0.03" in out and "tip_radius = 1.5e-07" in out and "width = 2e-07" in out
    assert "youngs_modulus = 1000000000.0 (inherited from the scene)" in out


def test_validate_prints_the_resolved_scene(capsys):
    assert main(["validate", str(ROOT / "examples" / "fig5-kendall.toml")]) == 0
    out = capsys.readouterr().out
    assert 'law = "kendall"' in out and "youngs_modulus = 1000000000.0" in out and "count = 250" in out


def test_validate_refuses_bad_input_with_status_2_and_no_traceback(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text("[array]\ncont = 250\npitch = nan\n[tip]\nlaw = 'jkrr'\n")
    result = run("validate", str(scene))
    assert result.returncode == 2
    assert "Traceback" not in result.stderr and result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert f"{scene}: array.cont: unknown key; did you mean 'count'? (got 250)" in lines
    assert f"{scene}: array.pitch: must be a finite number (got nan)" in lines
    assert any(line.startswith(f"{scene}: tip.law: unknown tip law 'jkrr'") for line in lines)


def test_validate_toml_syntax_error(tmp_path):
    scene = tmp_path / "broken.toml"
    scene.write_text("[array\ncount = 3\n")
    result = run("validate", str(scene))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.startswith(f"{scene}: line 1, column ")


def test_validate_missing_file(tmp_path):
    result = run("validate", str(tmp_path / "absent.toml"))
    assert result.returncode == 2 and "cannot read the file" in result.stderr and "Traceback" not in result.stderr


def test_envelope_draws_fig_3(tmp_path, capsys):
    out = tmp_path / "fig" / "envelope.png"
    assert main(["envelope", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = capsys.readouterr().out
    assert "jkr: pull-off F_JKR = 21.21 nN" in text
    assert "kendall: zero-angle peel F_max = 154.9 nN" in text


def test_envelope_of_a_scene(tmp_path):
    out = tmp_path / "scene.png"
    assert main(["envelope", "--scene", str(ROOT / "examples" / "fig5-jkr.toml"), "-o", str(out)]) == 0
    assert out.exists()


def test_envelope_unknown_law_is_a_clean_error(tmp_path):
    result = run("envelope", "--law", "jrk", "-o", str(tmp_path / "x.png"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "unknown tip law 'jrk'" in result.stderr and "did you mean 'jkr'?" in result.stderr


@pytest.mark.parametrize("args", [[], ["frobnicate"]])
def test_usage_errors_exit_2(args):
    result = run(*args)
    assert result.returncode == 2 and "usage: fibrillar" in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--max-compression", "-10"], "must be a finite number above 0"),
        (["--max-compression", "0"], "must be a finite number above 0"),
        (["--max-compression", "nan"], "must be a finite number above 0"),
        (["--max-compression", "inf"], "must be a finite number above 0"),
        (["--peel-angle-deg", "nan"], "must be finite"),
        (["--law", "jkr", "--scene", "x.toml"], "not allowed with argument"),
        (["-o", "figure.xyz"], "the file name must end in one of"),
        (["-o", "."], "the file name must end in one of"),
    ],
)
def test_envelope_bad_arguments_exit_2_without_traceback(tmp_path, args, message):
    result = run("envelope", *args, cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert message in result.stderr


def test_envelope_of_a_shaft_reading_scene_uses_its_angle(tmp_path):
    scene = tmp_path / "shaft.toml"
    scene.write_text('[array]\nangle_deg = 60\n[tip]\nlaw = "kendall"\npeel_angle = "shaft"\n')
    assert main(["envelope", "--scene", str(scene), "-o", str(tmp_path / "shaft.png")]) == 0
    assert main(["envelope", "--scene", str(scene), "--peel-angle-deg", "30", "-o", str(tmp_path / "s30.png")]) == 0


def test_envelope_of_a_law_without_full_defaults(tmp_path, monkeypatch, registry, capsys):
    from pydantic import Field

    from fibrillar.scene.models import KindParams

    class NeedsRadius(KindParams):
        radius: float = Field(description="m")

    monkeypatch.setattr(registry.law("jkr"), "Params", NeedsRadius)
    assert main(["envelope", "--law", "jkr", "-o", str(tmp_path / "x.png")]) == 2
    assert "law 'jkr' has no default for every parameter" in capsys.readouterr().err


def test_envelope_unwritable_target(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = run("envelope", "-o", str(blocker / "sub" / "env.png"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "cannot write" in result.stderr


def test_envelope_writes_other_formats(tmp_path):
    assert main(["envelope", "-o", str(tmp_path / "env.svg")]) == 0
    assert (tmp_path / "env.svg").read_text().lstrip().startswith("<?xml")
    assert not list(tmp_path.glob(".*.tmp"))


# -- the smaller things a user trips on (issue 8, section 4) -------------------------------


@pytest.mark.parametrize("command", [[], ["run"], ["laws"], ["validate"], ["envelope"]])
def test_help_is_plain_text(command):
    result = run(*command, "--help")
    assert result.returncode == 0 and "usage: fibrillar" in result.stdout
    for markup in ("``", ":class:", ":func:", ":mod:", ":meth:", "`"):
        assert markup not in result.stdout, (markup, result.stdout)


def test_a_diagnostic_warning_names_the_section_of_the_model_it_points_to():
    from fibrillar import simulate
    from fibrillar.cli import DIAGNOSTIC_SECTIONS, format_summary
    from fibrillar.scene.files import scene_from_dict

    headings = [line[4:] for line in (ROOT / "docs" / "model.md").read_text().splitlines() if line.startswith("### ")]
    for key, section in DIAGNOSTIC_SECTIONS.items():
        assert any(h.startswith(section) for h in headings), (key, section)  # the section exists, by that name
    summary = dict(simulate(scene_from_dict({"array": {"count": 1}})).summary)
    summary["diagnostics"] = {"event_budget_hits": 3, "slid_off": 0, "pressed_at_start": 0}
    text = format_summary(summary)
    assert "warning: event_budget_hits 3 (see docs/model.md, 9.6 Detachment and swing-back)" in text
    assert "continuous scheme on the compiled engine" in text.splitlines()[0]  # which engine ran


def test_a_duplicate_key_is_named(tmp_path):
    scene = tmp_path / "twice.toml"
    scene.write_text("[array]\ncount = 3\npitch = 3e-6\ncount = 4\n")
    result = run("validate", str(scene))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip() == (
        f"{scene}: line 4, column 10: TOML syntax error: duplicate key array.count (first set on line 2)"
    )
    scene.write_text("[array]\ncount = 3\n[tip]\nlaw = 'jkr'\n[array]\npitch = 3e-6\n")
    assert "table [array] declared twice" in run("validate", str(scene)).stderr


def test_faults_are_listed_in_file_order(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text(
        "seed = -1\n[path]\nindentation = -1e-6\n[tip]\nlaw = 'jkr'\ntip_radius = 0\n[array]\ncount = 0\n"
        "pitch = -1\n[fibre]\nradius = 0\n"
    )
    result = run("validate", str(scene))
    assert result.returncode == 2
    keys = [line.split(": ")[1] for line in result.stderr.strip().splitlines()]
    assert keys == ["seed", "path.indentation", "tip.tip_radius", "array.count", "array.pitch", "fibre.radius"]


def test_a_reader_that_goes_away_ends_the_command_quietly():
    """`fibrillar laws | head -1` closed the pipe under the command's output: a BrokenPipeError traceback."""
    import subprocess
    import sys

    command = [sys.executable, "-c", "from fibrillar.cli import entry; entry()", "laws"]
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as process:
        assert process.stdout is not None and process.stderr is not None
        process.stdout.close()  # the reader gone before the command writes: every write fails (EPIPE)
        stderr = process.stderr.read().decode()
        process.wait()
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr, stderr
