"""fibrillar accuracy: the ladder, the reference, the table and the figure."""

from __future__ import annotations

import csv

import pytest

from fibrillar.cli import main
from fibrillar.scene.files import scene_from_dict
from fibrillar.studies.accuracy import METRICS, REFINE, ladder, run_accuracy

SCENE = {
    "array": {"count": 3},
    "tip": {"law": "kendall"},
    "surface": {"kind": "sinusoid", "amplitude": 1e-6, "wavelength": 8e-6},
    "path": {"load_distance": 3e-6, "drag_distance": 3e-6, "unload_distance": 3e-6},
    "numerics": {"step": 5e-8},
}


def test_the_ladder_has_each_scheme_and_engine_and_marks_the_scenes_step(tmp_path):
    scene = scene_from_dict(SCENE)
    configs = ladder(scene, quick=True)
    assert {c.curve for c in configs} == {"continuous, compiled", "paper, compiled"}
    assert all(c.spacing == pytest.approx(c.step / 2) for c in configs if c.scheme == "paper")
    folder = run_accuracy(scene, tmp_path / "acc", fibres=2, quick=True)
    with (folder / "accuracy.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(configs) + 1
    reference = rows[0]
    assert reference["reference"] == "True" and float(reference["step"]) == pytest.approx(5e-8 / REFINE)
    assert all(float(reference[f"error_{m}"]) == 0.0 for m in METRICS)
    assert sum(r["default"] == "True" for r in rows) == 2  # the scene's step, once per curve
    by = {(r["scheme"], r["engine"], float(r["step"])): r for r in rows[1:]}
    for row in by.values():
        assert float(row["wall_time_s"]) > 0
    assert (folder / "accuracy.png").stat().st_size > 10_000


def test_the_command_writes_both_files_and_refuses_bad_input(tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text(
        '[array]\ncount = 2\n[tip]\nlaw = "jkr"\n[surface]\nkind = "flat"\n[path]\nload_distance = 3e-6\n'
        "drag_distance = 2e-6\nunload_distance = 3e-6\n[numerics]\nstep = 1e-7\n"
    )
    assert main(["accuracy", str(path), "-o", str(tmp_path / "a"), "--quick", "-q"]) == 0
    assert (tmp_path / "a" / "accuracy.csv").exists() and (tmp_path / "a" / "accuracy.png").exists()
    assert main(["accuracy", str(path), "-o", str(tmp_path / "b"), "--fibres", "0"]) == 2
    assert "--fibres" in capsys.readouterr().err
