"""A pad (docs/model.md 9.18): rows over the lines of a 2-D topography, run as a resumable sweep, totals summed."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fibrillar import scene_from_dict
from fibrillar.scene.files import SceneError
from fibrillar.scene.rough import SelfAffine
from fibrillar.studies.pad import check_pad, pad_sweep, row_seed, run_pad, write_lines

ROOT = Path(__file__).resolve().parents[1]
PATH = {"indentation": 1e-6, "load_distance": 8e-6, "approach_angle_deg": 60.0, "drag_distance": 2e-6,
        "unload_distance": 6e-6}  # fmt: skip
MAP = {"kind": "self_affine", "dimensions": 2, "rms_height": 0.5e-6, "short_cutoff": 1e-6, "long_cutoff": 20e-6,
       "width": 60e-6}  # fmt: skip


def _pad(rows=3, count=4, surface=MAP, **array):
    return scene_from_dict(
        {
            "seed": 2,
            "array": {"count": count, "rows": rows, "row_pitch": 3e-6, **array},
            "tip": {"law": "jkr"},
            "surface": surface,
            "path": PATH,
        }  # fmt: skip
    )


def _trace(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in ("normal_force", "shear_force", "mode1")}


def test_pad_totals_are_the_rows_sums_and_it_resumes(tmp_path):
    scene = _pad()
    summary = run_pad(scene, tmp_path / "pad", executor="serial")
    assert summary["complete"] and summary["rows"] == 3 and summary["fibres"] == 12
    total = _trace(tmp_path / "pad" / "trace.csv")
    sweep = pad_sweep(scene, tmp_path / "pad", surface_table=table_for(scene, tmp_path))
    rows = [_trace(tmp_path / "pad" / "rows" / "runs" / p.key / "trace.csv") for p in sweep.points]
    for k in total:
        assert np.allclose(total[k], sum(r[k] for r in rows), rtol=1e-12, atol=0)
    row_summaries = [json.loads((tmp_path / "pad" / "rows" / "runs" / p.key / "summary.json").read_text())
                     for p in sweep.points]  # fmt: skip
    assert summary["mean_normal_drag"] == pytest.approx(sum(s["mean_normal_drag"] for s in row_summaries))
    assert summary["max_adhesion"] == pytest.approx(max(0.0, -np.min(total["normal_force"])))
    assert summary["max_adhesion"] <= summary["max_adhesion_bound"] + 1e-18
    assert summary["max_adhesion"] <= summary["row_max_adhesion_sum"] + 1e-18
    # each row its own line and its own fibres
    lines = [np.load(tmp_path / "pad" / "lines" / f"row-{j:06d}.npy") for j in range(3)]
    assert not np.array_equal(lines[0], lines[1])
    assert len({p.seed for p in sweep.points}) == 3 and sweep.points[0].seed == row_seed(2, 0)
    assert (tmp_path / "pad" / "pad.png").stat().st_size > 10_000
    with open(tmp_path / "pad" / "rows.csv", newline="") as f:
        assert [r["status"] for r in csv.DictReader(f)] == ["ok"] * 3
    again = run_pad(scene, tmp_path / "pad", executor="serial")
    assert again["counts"]["skipped"] == 3 and again["counts"]["ok"] == 0
    assert again["max_adhesion"] == summary["max_adhesion"]


def table_for(scene, tmp_path):
    return write_lines(scene, tmp_path / "pad" / "lines")


def test_a_rows_line_is_the_maps_line_under_it(tmp_path):
    """Row j's profile is the line y = j row_pitch of the same map a one-row scene with line_y = y draws."""
    scene = _pad()
    write_lines(scene, tmp_path / "lines")
    for j in range(3):
        alone = scene_from_dict({"array": {"count": 4}, "path": PATH, "surface": {**MAP, "seed": 2, "line_y": 3e-6 * j,
                                 "length": scene.surface.length}})  # fmt: skip
        line = SelfAffine(alone.surface).line.y
        saved = np.load(tmp_path / "lines" / f"row-{j:06d}.npy")
        n = line.size - 1
        assert np.allclose(saved[:n], line[:n], rtol=0, atol=1e-15)


def test_pad_on_a_1d_surface_puts_every_row_on_it(tmp_path):
    scene = _pad(surface={"kind": "sinusoid", "amplitude": 1e-6, "wavelength": 10e-6})
    assert write_lines(scene, tmp_path / "lines") is None
    sweep = pad_sweep(scene, tmp_path)
    assert all(p.scene.surface == sweep.points[0].scene.surface for p in sweep.points)


def test_pad_on_a_measured_map(tmp_path):
    x = np.arange(0, 400e-6, 0.25e-6)
    heights = np.array([0.3e-6 * np.sin(x / (2e-6 + 1e-6 * k)) for k in range(4)])
    np.save(tmp_path / "map.npy", heights)
    surface = {"kind": "measured", "file": str(tmp_path / "map.npy"), "spacing": 0.25e-6, "row_spacing": 3e-6}
    scene = _pad(rows=3, surface=surface)
    summary = run_pad(scene, tmp_path / "pad", executor="serial")
    assert summary["complete"]
    assert np.allclose(np.load(tmp_path / "pad" / "lines" / "row-000002.npy"), heights[2])
    with pytest.raises(SceneError, match="array.rows: the last row"):
        check_pad(_pad(rows=5, surface=surface))


def test_bad_pads_are_refused():
    with pytest.raises(SceneError, match="beyond the map's periodic width"):
        check_pad(_pad(rows=30))
    with pytest.raises(SceneError, match="indentation_reference"):
        check_pad(scene_from_dict({"array": {"count": 2, "rows": 2}, "surface": MAP, "path": {**PATH,
                                   "indentation_reference": "lowest"}}))  # fmt: skip


def test_fibrillar_run_sends_a_pad_to_fibrillar_pad(tmp_path):
    out = subprocess.run([sys.executable, "-m", "fibrillar.cli", "run", str(ROOT / "examples" / "pad-self-affine.toml"),
                          "-o", str(tmp_path / "x")], capture_output=True, text=True, check=False)  # fmt: skip
    assert out.returncode == 2 and "fibrillar pad" in out.stderr


def test_the_pad_example_runs(tmp_path):
    """examples/pad-self-affine.toml through the CLI (20 rows of 50 fibres, local processes)."""
    from fibrillar.cli import main

    assert main(["pad", str(ROOT / "examples" / "pad-self-affine.toml"), "-o", str(tmp_path / "pad"), "-q"]) == 0
    summary = json.loads((tmp_path / "pad" / "summary.json").read_text())
    assert summary["complete"] and summary["fibres"] == 1000 and summary["max_adhesion"] > 0


def _rows_table(path):
    """rows.csv without the columns that differ from run to run (wall time) or folder to folder (the run's
    key: a hash of the row's scene, which names its line's file by its path)."""
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in ("wall_time_s", "run")} for r in csv.DictReader(f)]


def test_a_pads_results_are_the_same_on_every_executor_and_number_of_workers(tmp_path):
    """The seed fixes a pad's result on any executor: summary, trace and rows bit for bit (wall times aside)."""
    pytest.importorskip("distributed")
    scene = _pad(rows=4, count=3)
    runs = {}
    for executor, workers in (("serial", 1), ("local", 2), ("dask", 1), ("dask", 2)):
        folder = tmp_path / f"{executor}-{workers}"
        summary = run_pad(scene, folder, executor=executor, workers=workers)
        assert summary["complete"], summary
        summary = {k: v for k, v in summary.items() if not k.endswith("wall_time_s")}
        runs[executor, workers] = (summary, (folder / "trace.csv").read_bytes(), _rows_table(folder / "rows.csv"))
    reference = runs["serial", 1]
    for where, run in runs.items():
        assert run[0] == reference[0], where
        assert run[1] == reference[1], where
        assert run[2] == reference[2], where


def test_a_row_runs_where_its_line_is_not_on_disk(tmp_path):
    """On a cluster that does not see this disk a row's line goes with it (runner.run_shipped): the same
    record as where the file is read, though the file is gone from the path its scene names."""
    from fibrillar.scene.files import dump_scene
    from fibrillar.studies.runner import run_one, run_shipped, scene_files

    scene = _pad(rows=2, count=3)
    sweep = pad_sweep(scene, tmp_path / "pad", surface_table=table_for(scene, tmp_path))
    point = sweep.points[1]
    toml = dump_scene(point.scene)
    (path,) = scene_files(point.scene)
    here = run_one(toml, True)
    data = Path(path).read_bytes()
    Path(path).rename(tmp_path / "elsewhere.npy")
    assert "cannot read the file" in run_one(toml, True)["error"]
    there = run_shipped(toml, True, {path: data})
    here["summary"].pop("wall_time_s"), there["summary"].pop("wall_time_s")
    assert there["summary"] == here["summary"] and there["trace"] == here["trace"]


def test_a_pad_on_a_dask_scheduler_ships_its_lines_and_gives_the_same_results(tmp_path):
    """--scheduler: a cluster that may not share this disk. The rows' lines are scattered to it; the pad's
    results are those of local processes."""
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    scene = _pad(rows=3, count=3)
    local = run_pad(scene, tmp_path / "local", executor="local", workers=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster:  # fmt: skip
        remote = run_pad(scene, tmp_path / "remote", executor="dask", scheduler=cluster.scheduler_address)
    assert remote["complete"]
    same = [k for k in local if not k.endswith("wall_time_s")]
    assert {k: remote[k] for k in same} == {k: local[k] for k in same}
    assert (tmp_path / "remote" / "trace.csv").read_bytes() == (tmp_path / "local" / "trace.csv").read_bytes()
    assert _rows_table(tmp_path / "remote" / "rows.csv") == _rows_table(tmp_path / "local" / "rows.csv")
