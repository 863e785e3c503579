"""fibrillar sweep: the grid, validation before running, resume after a kill, executors, failures."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fibrillar.cli import main
from fibrillar.studies.runner import RESULTS, run_sweep
from fibrillar.studies.sweep import SweepError, load_sweep

BASE = """
[array]
count = 4
[tip]
law = "jkr"
[surface]
kind = "sinusoid"
amplitude = 1e-6
wavelength = 8e-6
[path]
load_distance = 3e-6
drag_distance = 3e-6
unload_distance = 3e-6
[numerics]
step = 2e-7
"""


def write_sweep(tmp_path: Path, body: str, base: str = BASE) -> Path:
    (tmp_path / "base.toml").write_text(base)
    path = tmp_path / "sweep.toml"
    path.write_text('scene = "base.toml"\n' + body)
    return path


def table(directory: Path, drop=("wall_time_s",)) -> list[dict[str, str]]:
    with (directory / RESULTS).open(newline="") as f:
        return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(f)]


def test_points_are_the_grid_in_file_order_then_zip_then_seeds(tmp_path):
    path = write_sweep(
        tmp_path,
        """seeds = [3, 4]
[grid]
array.angle_deg = [40.0, 60.0]
"path.indentation" = [1e-6, 1.5e-6]
[zip]
"surface.amplitude" = [1e-6, 2e-6]
"surface.wavelength" = [5e-6, 10e-6]
""",
    )
    sweep = load_sweep(path)
    assert sweep.axes == ["array.angle_deg", "path.indentation", "surface.amplitude", "surface.wavelength"]
    assert len(sweep.points) == 2 * 2 * 2 * 2
    first, second, third = sweep.points[:3]
    assert (first.values["array.angle_deg"], first.values["path.indentation"], first.seed) == (40.0, 1e-6, 3)
    assert second.seed == 4 and second.values["surface.amplitude"] == 1e-6
    assert third.values["surface.amplitude"] == 2e-6 and third.values["surface.wavelength"] == 10e-6
    last = sweep.points[-1]
    assert (last.values["array.angle_deg"], last.values["path.indentation"], last.seed) == (60.0, 1.5e-6, 4)
    assert last.scene.array.angle_deg == 60.0 and last.scene.surface.wavelength == 10e-6 and last.scene.seed == 4
    assert len({p.key for p in sweep.points}) == len(sweep.points)  # every point its own scene


def test_a_table_value_replaces_the_table(tmp_path):
    base = BASE.replace('law = "jkr"', 'law = "jkr"\nfriction_coefficient = 0.3')
    path = write_sweep(tmp_path, '[grid]\ntip = [{law = "jkr"}, {law = "kendall", width = 2e-7}]\n', base)
    jkr, kendall = load_sweep(path).points
    assert jkr.scene.tip.friction_coefficient != 0.3  # the base's tip table is replaced, not merged
    assert kendall.scene.tip.law == "kendall" and kendall.scene.tip.width == 2e-7


def test_a_bad_point_is_reported_with_its_values_and_nothing_runs(tmp_path, capsys):
    path = write_sweep(tmp_path, "[grid]\narray.angle_deg = [40.0, 200.0]\n")
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert "array.angle_deg = 200.0" in info.value.lines[0] and "array.angle_deg" in info.value.lines[0]
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "array.angle_deg = 200.0" in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    "body, message",
    [
        ("[grid]\narray.angle_deg = 40.0\n", "must be a list"),
        ("[zip]\na.b = [1, 2]\nc.d = [1]\n", "as many values"),
        ("seeds = []\n", "seeds"),
        ("[grid]\nseed = [1, 2]\n", "seeds = [...]"),
        ("colour = 1\n", "unknown key"),
    ],
)
def test_malformed_sweeps_fail_clearly(tmp_path, body, message):
    with pytest.raises(SweepError, match=message.replace("[", r"\[").replace(".", r"\.")):
        load_sweep(write_sweep(tmp_path, body))


def test_a_rerun_skips_every_finished_run_and_gives_the_same_table(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, "seeds = [1, 2]\n[grid]\narray.angle_deg = [40.0, 60.0]\n"))
    out = tmp_path / "out"
    first = run_sweep(sweep, out, executor="serial")
    assert (first["ok"], first["skipped"]) == (4, 0)
    before = table(out)
    assert [r["status"] for r in before] == ["ok"] * 4
    assert [(r["array.angle_deg"], r["seed"]) for r in before] == [
        ("40.0", "1"),
        ("40.0", "2"),
        ("60.0", "1"),
        ("60.0", "2"),
    ]
    assert float(before[0]["max_adhesion"]) > 0
    again = run_sweep(sweep, out, executor="serial")
    assert (again["ok"], again["skipped"]) == (0, 4)
    assert table(out, drop=()) == table(out, drop=()) and table(out) == before


def test_a_failed_run_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    import fibrillar.engine.select as select
    from fibrillar.engine.numerics import SimulationError

    real = select.simulate

    def flaky(scene, *args, **kwargs):
        if scene.seed == 2:
            raise SimulationError("step 7: fibre 1 in mode 2 (sliding) has a non-finite force")
        return real(scene, *args, **kwargs)

    monkeypatch.setattr(select, "simulate", flaky)
    path = write_sweep(tmp_path, "seeds = [1, 2, 3]\n")
    out = tmp_path / "out"
    counts = run_sweep(load_sweep(path), out, executor="serial")
    assert (counts["ok"], counts["failed"], counts["failed_total"]) == (2, 1, 1)
    rows = table(out)
    assert [r["status"].split(":")[0] for r in rows] == ["ok", "error", "ok"]
    assert "non-finite force" in rows[1]["status"]
    assert main(["sweep", str(path), "-o", str(out), "--executor", "serial", "-q"]) == 1  # still failed
    monkeypatch.setattr(select, "simulate", real)
    assert main(["sweep", str(path), "-o", str(out), "--executor", "serial", "-q", "--retry-failed"]) == 0
    assert [r["status"] for r in table(out)] == ["ok"] * 3


def test_a_run_that_hit_a_bound_is_marked_and_a_pressed_start_is_not(tmp_path, monkeypatch):
    import fibrillar.engine.select as select

    real = select.simulate
    extra = {1: {}, 2: {"pressed_at_start": 3}, 3: {"event_budget_hits": 1}, 4: {"slid_off": 2}}

    def counted(scene, *args, **kwargs):
        result = real(scene, *args, **kwargs)
        result.summary["diagnostics"].update(extra[scene.seed])
        return result

    monkeypatch.setattr(select, "simulate", counted)
    out = tmp_path / "out"
    run_sweep(load_sweep(write_sweep(tmp_path, "seeds = [1, 2, 3, 4]\n")), out, executor="serial")
    rows = table(out)
    assert [r["hit_bound"] for r in rows] == ["false", "false", "true", "true"]
    assert rows[1]["diagnostics.pressed_at_start"] == "3"


def test_every_executor_gives_the_same_values(tmp_path):
    """Serial, local processes and a local Dask cluster: identical tables, wall times aside. The default
    (compiled) engine, as users run it."""
    pytest.importorskip("distributed")
    path = write_sweep(
        tmp_path,
        'seeds = [1, 2]\n[grid]\ntip = [{law = "jkr"}, {law = "kendall"}]\n',
        BASE,
    )
    sweep = load_sweep(path)
    tables = {}
    for executor in ("serial", "local", "dask"):
        run_sweep(sweep, tmp_path / executor, executor=executor, workers=2)
        tables[executor] = table(tmp_path / executor)
    assert all(r["status"] == "ok" for r in tables["serial"])
    assert tables["local"] == tables["serial"]
    assert tables["dask"] == tables["serial"]


def _sweep_command(path: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "fibrillar.cli", "sweep", str(path), "-o", str(out), "--executor", "serial", "-q"]


@pytest.mark.parametrize("after_runs", [0, 1, 3])
def test_a_sweep_killed_at_any_moment_resumes_to_the_same_table(tmp_path, after_runs):
    """SIGKILL once ``after_runs`` runs are done (0: while the first is in flight), rerun, compare."""
    path = write_sweep(tmp_path, "seeds = [1, 2, 3]\n[grid]\narray.angle_deg = [40.0, 60.0]\n")
    reference = tmp_path / "reference"
    assert subprocess.run(_sweep_command(path, reference), capture_output=True).returncode == 0
    out = tmp_path / "out"
    process = subprocess.Popen(_sweep_command(path, out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        done = len(list((out / "runs").glob("*/summary.json"))) if (out / "runs").exists() else 0
        if done >= after_runs and (after_runs or (out / RESULTS).exists()):
            break
        time.sleep(0.005)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    if (out / RESULTS).exists():  # whatever it holds is a whole table: the finished runs, the rest pending
        rows = table(out)
        assert len(rows) == 6 and all(r["status"] in ("ok", "pending") for r in rows)
    rerun = subprocess.run(_sweep_command(path, out), capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert table(out) == table(reference)
    assert not list(out.rglob("*.tmp"))


def test_a_label_names_points_and_changes_no_scene_key(tmp_path):
    path = write_sweep(tmp_path, '[zip]\nlabel = ["soft", "stiff"]\n"fibre.youngs_modulus" = [5e8, 2e9]\n')
    soft, stiff = load_sweep(path).points
    assert soft.values["label"] == "soft" and soft.scene.fibre.youngs_modulus == 5e8
    assert "label" not in soft.scene.model_dump()


def test_files_a_sweep_writes_follow_the_umask(tmp_path):
    from fibrillar.studies.files import atomic_write

    old = os.umask(0o022)
    try:
        path = atomic_write(tmp_path / "a.csv", "x\n")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644


class _Engine:
    """A stand-in for a compiled engine in the gate's tests: built once ``done`` is set."""

    def __init__(self):
        import threading

        self.done = threading.Event()


def test_each_engine_is_compiled_by_one_run_while_other_engines_go_on():
    """gated: the first run needing an uncompiled engine goes first; the others needing it are held until
    it is compiled (here: when that run ends), and runs of other engines are not held."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from fibrillar.studies.runner import gated

    a, b = _Engine(), _Engine()
    needs = {"a1": a, "a2": a, "a3": a, "b1": b, "b2": b, "x": None}
    log, lock = [], threading.Lock()

    def run(name):
        with lock:
            log.append(("start", name))
        needs[name] and needs[name].done.set()  # the run compiles its engine
        with lock:
            log.append(("end", name))
        return name

    with ThreadPoolExecutor(max_workers=4) as pool:
        tasks = [(name, (name,)) for name in needs]
        out = dict(gated(tasks, lambda payload: pool.submit(run, *payload), needs.get, lambda e: False, poll=0.01))
    assert out == {n: n for n in needs}  # every run once, its outcome with its point
    starts = [n for what, n in log if what == "start"]
    ends = [n for what, n in log if what == "end"]
    for late, first in (("a2", "a1"), ("a3", "a1"), ("b2", "b1")):
        assert ends.index(first) < starts.index(late), log


def test_held_runs_start_as_soon_as_their_engine_is_built():
    """... and no later: the held runs of an engine start once it is in the cache, while the run that
    compiled it is still going."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from fibrillar.studies.runner import gated

    engine = _Engine()
    others_started = threading.Event()

    def run(name):
        if name == "first":
            engine.done.set()
            assert others_started.wait(5), "the held runs waited for the first run to end"
        else:
            others_started.set()
        return name

    with ThreadPoolExecutor(max_workers=3) as pool:
        tasks = [(n, (n,)) for n in ("first", "second", "third")]
        out = list(gated(tasks, lambda payload: pool.submit(run, *payload), lambda _: engine,
                         lambda e: e.done.is_set(), poll=0.01))  # fmt: skip
    assert sorted(p for p, _ in out) == ["first", "second", "third"]


@pytest.mark.parametrize(
    "path", sorted((Path(__file__).parents[1] / "docs" / "studies").glob("*.toml")), ids=lambda p: p.name
)
def test_every_committed_study_validates(path):
    """The studies docs/validation.md cites still load, and every point validates (nothing is run)."""
    sweep = load_sweep(path)
    assert len(sweep.points) >= 6
