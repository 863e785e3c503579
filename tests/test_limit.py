"""fibrillar limit: the array's limit surface (docs/model.md 9.17): identical fibres scale it by N, it lies
inside N times one tip's hold region (docs/model.md 9.15), the example runs from the command line."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fibrillar.engine.numerics import FORCE_TOL
from fibrillar.engine.select import simulate
from fibrillar.physics import protocol
from fibrillar.plugins.registry import get_registry
from fibrillar.scene.files import load_scene, scene_from_dict
from fibrillar.studies.limit import COLUMNS, LimitUsageError, ldp_as_protocol, parse_angles, run_limit
from strategies.command import fibrillar as command

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "protocols" / "limit-jkr.toml"


def fibrillar(*args):
    return command(*args, timeout=600)


def write(tmp_path: Path, data: dict, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(tomli_w.dumps(data))
    return path


def preload(law: str, count: int, angle_deg: float, seed: int = 1, spreads: bool = False) -> dict:
    """Pressed by a prescribed distance (so that each fibre's share does not depend on N), then dragged."""
    array = {"count": count, "angle_deg": angle_deg}
    if not spreads:
        array.update(angle_spread_deg=0.0, length_spread=0.0)
    return {
        "seed": seed,
        "array": array,
        "tip": {"law": law},
        "surface": {"kind": "flat"},
        "path": {
            "kind": "protocol",
            "gap": 0.3e-6,
            "steps": [{"move": "approach", "distance": 0.6e-6}, {"move": "drag", "distance": 1e-6}],
        },
    }


@pytest.mark.parametrize(("loading", "dragged"), [("guided", True), ("dead", False), ("dead", True)])
@pytest.mark.parametrize("law", ["jkr", "kendall"])
def test_the_limit_surface_of_identical_fibres_is_n_times_one_fibres(tmp_path, law, loading, dragged):
    """N times one fibre's: after the press and drag, to the root finder's tolerance, under a guided load.
    Under a dead load after the press and drag (the release across the pull, then the ramp along it,
    docs/model.md 9.16) to 1e-6 (measured: 1.9e-8 at most); after the press alone to 1e-3: its fold is located to
    FOLD_RTOL force_rtol of the force, but a pull whose tips peel and touch again reaches it by increments that
    rounding makes differ between the two arrays (measured: Kendall tips at 20 deg, 4.6e-4; the other directions
    to 3e-6). Under a dead load the shear of a pull at 90 deg is nought to the solve's tolerance across the pull."""
    angles = [20.0, 60.0, 90.0, 130.0]
    rel = 1e-6 if dragged else 1e-3
    data = {n: preload(law, n, 60.0) for n in (1, 7)}
    if not dragged:
        for d in data.values():
            d["path"]["steps"] = d["path"]["steps"][:1]
    one = run_limit(write(tmp_path, data[1], "one.toml"), tmp_path / "one", angles, executor="serial",
                    loading=loading)  # fmt: skip
    many = run_limit(write(tmp_path, data[7], "many.toml"), tmp_path / "many", angles, executor="serial",
                     loading=loading)  # fmt: skip
    for a, b in zip(one["directions"], many["directions"], strict=True):
        assert a["status"] == b["status"] == "ok"
        floor = 1e-15 if loading == "guided" else 1e-5 * 7 * a["magnitude"]
        for key in ("normal_force", "shear_force", "magnitude"):
            assert b[key] == pytest.approx(7 * a[key], rel=rel, abs=floor)
        assert (a["fibres_attached_at_failure"], b["fibres_attached_at_failure"]) == (1, 7)
    assert many["largest_tensile_force"] == pytest.approx(7 * one["largest_tensile_force"], rel=rel)
    assert many["critical_angle_deg"] == pytest.approx(one["critical_angle_deg"], abs=1e-4 if rel < 1e-5 else 1e-1)


def hold_region_check(scene, row) -> None:
    """The array's force lies inside N times one tip's hold region, on a flat (world axes are the tip's):
    JKR: F_n >= -N F_JKR and |F_t| <= mu (N F_o + F_n) (the region is convex, so N tips sum inside N times it);
    Kendall (mu_c = 0): the tension is at most N F_max (docs/model.md 9.15)."""
    n = scene.array.count
    law = get_registry().law(scene.tip.law)(scene.tip, scene.fibre)
    normal, shear = row["normal_force"], row["shear_force"]
    assert math.isfinite(normal) and math.isfinite(shear)
    # each tip's boundary is located to FORCE_TOL (docs/model.md 9.2): N tips sum to within N of it (a fold
    # drawn at JKR, 3 fibres, 45 deg, seed 1959 lay 4.8e-14 N outside, where the old 1.3e-15 N slack failed it)
    slack = n * FORCE_TOL + 1e-15
    if scene.tip.law == "jkr":
        assert normal >= -n * law.pull_off - slack
        assert abs(shear) <= law.mu * (n * law.adhesive_offset + normal) + slack
    else:
        assert -normal <= n * law.f_max + slack


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    law=st.sampled_from(["jkr", "kendall"]),
    count=st.integers(2, 6),
    angle=st.floats(45.0, 135.0),
    seed=st.integers(1, 10_000),
)
def test_the_limit_surface_lies_inside_n_tips_hold_region_and_is_a_closed_finite_curve(
    tmp_path, law, count, angle, seed
):
    name = f"{law}-{count}-{angle:.3f}-{seed}"
    data = preload(law, count, angle, seed, spreads=True)
    angles = [0.0, 45.0, 90.0, 135.0, 180.0]
    summary = run_limit(write(tmp_path, data, f"{name}.toml"), tmp_path / name, angles, executor="serial")
    scene = load_scene(tmp_path / f"{name}.toml")
    rows = summary["directions"]
    assert [r["status"] for r in rows] == ["ok"] * len(angles)
    for row in rows:
        hold_region_check(scene, row)
    # closed: from the origin through every direction's limit and back, each a finite point
    assert all(math.isfinite(r["magnitude"]) and r["magnitude"] >= 0 for r in rows)
    assert summary["largest_tensile_force"] >= 0


def test_the_example_limit_runs_from_the_command_line(tmp_path):
    out = tmp_path / "limit"
    result = fibrillar("limit", str(EXAMPLE), "-o", str(out), "--angles", "30:150:60", "--executor", "serial")
    assert result.returncode == 0, result.stderr
    assert "critical angle" in result.stdout
    with (out / "limit.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0])[: len(COLUMNS)] == COLUMNS
    assert [float(r["pull_angle_deg"]) for r in rows] == [30.0, 90.0, 150.0]
    assert all(r["status"] == "ok" for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert {"critical_angle_deg", "largest_tensile_force"} <= set(summary)
    assert (out / "limit.png").stat().st_size > 10_000
    # resumed: nothing runs again
    again = fibrillar("limit", str(EXAMPLE), "-o", str(out), "--angles", "30:150:60", "--executor", "serial")
    assert (
        again.returncode == 0 and json.loads((out / "summary.json").read_text())["directions"] == summary["directions"]
    )


def test_angles_parse_and_bad_ones_exit_2(tmp_path):
    assert parse_angles("0:180:10") == [10.0 * k for k in range(19)]
    assert parse_angles("90,30") == [30.0, 90.0]
    for bad in ("0:190:10", "a:b:c", "10:0:5", "0:180:0"):
        with pytest.raises(LimitUsageError):
            parse_angles(bad)
    result = fibrillar("limit", str(EXAMPLE), "-o", str(tmp_path / "x"), "--angles", "0:200:10")
    assert result.returncode == 2 and "Traceback" not in result.stderr and "--angles" in result.stderr


def test_a_protocol_of_cycles_exits_2(tmp_path):
    data = preload("jkr", 3, 60.0)
    data["path"]["repeat"] = 2
    scene = write(tmp_path, data)
    result = fibrillar("limit", str(scene), "-o", str(tmp_path / "x"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert f"{scene}: path.repeat: the limit surface is of one stroke" in result.stderr


def small_ldp(surface: str) -> dict:
    return {
        "seed": 3,
        "array": {"count": 12},
        "tip": {"law": "jkr"},
        "surface": {"kind": surface},
        "path": {"load_distance": 6e-6, "drag_distance": 3e-6, "unload_distance": 6e-6, "apex_at": "drag_start"},
        "output": {"events": "none"},
    }


@pytest.mark.parametrize("surface", ["flat", "sphere"])
def test_an_ldp_path_is_the_protocol_limit_runs_on_it(surface):
    """The protocol fibrillar limit makes of an ldp scene (with its pull) moves the surface as the ldp path
    does: the same positions and forces to rounding, the same transitions."""
    ldp = scene_from_dict(small_ldp(surface))
    protocol = scene_from_dict({**small_ldp(surface), "path": ldp_as_protocol(ldp.path, pull=True)})
    a, b = simulate(ldp), simulate(protocol)
    for column in ("surface_x", "surface_y", "normal_force", "shear_force"):
        x, y = getattr(a.trace, column), getattr(b.trace, column)
        assert x.shape == y.shape
        assert np.abs(x - y).max() <= 1e-10 * np.abs(x).max()
    assert a.summary["transitions"] == b.summary["transitions"]


def test_limit_runs_on_an_ldp_scene(tmp_path):
    scene = write(tmp_path, small_ldp("flat"))
    out = tmp_path / "limit"
    summary = run_limit(scene, out, [45.0, 135.0], executor="serial")
    assert summary["failed"] == 0
    with (out / "limit.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert all(float(r["magnitude"]) > 0 for r in rows)
    run = next((out / "runs").iterdir())
    assert 'kind = "protocol"' in (run / "scene.toml").read_text()  # each direction's scene says what ran


def test_directions_started_from_one_preload_are_those_run_from_scratch(tmp_path, monkeypatch):
    """The preload run once and each direction started from a copy of the committed state gives what running
    every direction's whole protocol gives: the same summaries and traces."""
    data = preload("kendall", 12, 60.0, spreads=True)
    angles = [30.0, 90.0, 150.0]
    scene = write(tmp_path, data)
    protocol._PRELOADS.clear()
    shared = run_limit(scene, tmp_path / "shared", angles, executor="serial")
    monkeypatch.setattr(protocol, "_keep_preload", lambda *args: None)
    protocol._PRELOADS.clear()
    alone = run_limit(scene, tmp_path / "alone", angles, executor="serial")
    assert shared["directions"] == alone["directions"]
    for run in (tmp_path / "alone" / "runs").iterdir():
        a = json.loads((run / "summary.json").read_text())
        b = json.loads((tmp_path / "shared" / "runs" / run.name / "summary.json").read_text())
        a.pop("wall_time_s"), b.pop("wall_time_s")
        assert a == b


def test_a_direction_with_no_dead_load_limit_says_where_it_let_go_and_its_force(tmp_path):
    """A dead-load pull that never held its force along the pull (docs/model.md 9.17) is an error row naming
    how it ended, its last equilibrium's path position and force, and the tips touching."""
    from types import SimpleNamespace

    from fibrillar.studies.limit import limit_rows

    limit = {"how": "detached", "path_position": 2.5e-5, "normal_force": 3e-7, "shear_force": 1.2e-6,
             "load": -4e-7, "fibres_attached_at_failure": 17, "largest": None}  # fmt: skip
    run = tmp_path / "runs" / "k"
    run.mkdir(parents=True)
    (run / "summary.json").write_text(json.dumps({"protocol": {"cycles": [{"limit": limit}]}}))
    sweep = SimpleNamespace(points=[SimpleNamespace(key="k", values={"pull_angle_deg": 30.0})])
    (row,) = limit_rows(sweep, tmp_path)
    assert row["status"] == (
        "error: the dead load held no force along the pull before the array let go (its last equilibrium at path "
        "position 2.5e-05 m: normal force 3e-07 N, shear force 1.2e-06 N, load along the pull -4e-07 N, 17 tips "
        "touching)"
    )
    assert "normal_force" not in row  # no limit: the row has no force of its own
