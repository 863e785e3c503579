"""The output folder of ``fibrillar run`` (checked first, one whole run, a manifest, no leftovers) and
the event log's file formats (issue 8, sections 1 and 2)."""

from __future__ import annotations

import fcntl
import io
import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fibrillar.cli import main

#: two fibres, a short load-drag-pull on a flat (compiled once per machine): a run takes well under a second
SMALL = """\
[array]
count = 2
[tip]
law = "jkr"
[surface]
kind = "flat"
[path]
indentation = 2e-6
load_distance = 10e-6
approach_angle_deg = 60.0
drag_distance = 3e-6
unload_distance = 6e-6
[numerics]
step = 1e-7
"""


def scene_file(tmp_path: Path, extra: str = "", name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(SMALL + extra)
    return path


def leftovers(out: Path) -> list[str]:
    """Hidden siblings of ``out`` a run made (its temporary folders), and hidden files inside it."""
    names = [p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]
    if out.is_dir():
        names += [f"{out.name}/{p.name}" for p in out.iterdir() if p.name.startswith(".")]
    return sorted(names)


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if a run gets as far as simulating."""
    import fibrillar.cli as cli

    def refuse(*args, **kwargs):
        raise AssertionError("simulated before checking the output folder")

    monkeypatch.setattr(cli, "simulate", refuse)


# -- 1. the output folder: checked before simulating ---------------------------------------------


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("{tmp}/file/sub", "'{tmp}/file/sub': '{tmp}/file' is a file, not a folder"),
        ("{tmp}/file", "'{tmp}/file': it is a file, not a folder"),
        ("", "'': an empty folder name"),
        ("/proc/x", "'/proc/x': cannot create a folder in '/proc'"),
        ("/proc/self", "'/proc/self': it exists and is not a fibrillar run"),
        (".", "'.': it is the current folder"),
    ],
)
def test_an_unusable_output_folder_is_refused_before_simulating(
    tmp_path, monkeypatch, capsys, no_simulation, target, message
):
    (tmp_path / "file").write_text("")
    monkeypatch.chdir(tmp_path)
    target, message = target.format(tmp=tmp_path), message.format(tmp=tmp_path)
    assert main(["run", str(scene_file(tmp_path)), "-o", target, "-q"]) == 2
    err = capsys.readouterr().err
    assert f"error: cannot write results to {message}" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "scene.toml"]  # nothing written, not even ./


def test_an_unusable_output_folder_with_overwrite_is_still_refused_cleanly(tmp_path, capsys, no_simulation):
    assert main(["run", str(scene_file(tmp_path)), "-o", "/proc/self", "--overwrite", "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: cannot write results to '/proc/self': ") and "Traceback" not in err
    assert "cannot create a folder in '/proc'" in err or "its contents cannot be deleted" in err


def test_a_failed_run_removes_the_folders_it_created(tmp_path, monkeypatch, capsys):
    import fibrillar.cli as cli
    from fibrillar import SimulationError

    def fail(*args, **kwargs):
        raise SimulationError("step 3: fibre 0 in mode 1 (stable) has a non-finite force")

    monkeypatch.setattr(cli, "simulate", fail)
    assert main(["run", str(scene_file(tmp_path)), "-o", str(tmp_path / "a" / "b" / "out"), "-q"]) == 1
    assert "non-finite force" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.toml"]


# -- 1. the output folder: one whole run ------------------------------------------------------------


def test_a_rerun_replaces_the_whole_folder(tmp_path):
    from fibrillar.result import read_run

    out = tmp_path / "out"
    jsonl = scene_file(tmp_path, '[output]\nformat = "jsonl"\n', name="jsonl.toml")
    assert main(["run", str(jsonl), "-o", str(out), "-q"]) == 0
    assert {"events.jsonl", "ldp.png"} <= {p.name for p in out.iterdir()}
    assert main(["run", str(scene_file(tmp_path)), "-o", str(out), "-q", "--no-plot"]) == 0
    run = read_run(out)
    assert sorted(p.name for p in out.iterdir()) == sorted([*run.manifest["files"], "run.json"])
    assert sorted(run.manifest["files"]) == ["events.npz", "summary.json", "trace.csv"]  # nothing of the first run
    assert leftovers(out) == []


def test_a_folder_that_is_not_a_run_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    sc = scene_file(tmp_path)
    assert main(["run", str(sc), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "exists and is not a fibrillar run" in err and "notes.txt" in err and "--overwrite" in err
    assert (out / "notes.txt").read_text() == "my notes"
    assert main(["run", str(sc), "-o", str(out), "-q", "--overwrite"]) == 0
    assert not (out / "notes.txt").exists() and (out / "run.json").exists()
    assert leftovers(out) == []


def test_overwrite_never_deletes_the_scene_it_runs(tmp_path, capsys):
    out = tmp_path / "work"
    out.mkdir()
    sc = scene_file(out)
    assert main(["run", str(sc), "-o", str(out), "-q", "--overwrite"]) == 2
    assert "holds the scene file" in capsys.readouterr().err
    assert sc.read_text() == SMALL


def test_an_empty_folder_and_an_earlier_fibrillar_run_are_replaced(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    sc = scene_file(tmp_path)
    assert main(["run", str(sc), "-o", str(out), "-q", "--no-plot"]) == 0
    earlier = tmp_path / "earlier"  # what fibrillar wrote before it had run.json, and a killed write's temporary
    earlier.mkdir()
    for name in ("summary.json", "trace.csv", "events.jsonl", "ldp.png", ".events.jsonl.a1b2c3.tmp"):
        (earlier / name).write_text("x")
    assert main(["run", str(sc), "-o", str(earlier), "-q", "--no-plot"]) == 0
    assert sorted(p.name for p in earlier.iterdir()) == ["events.npz", "run.json", "summary.json", "trace.csv"]


def test_the_manifest_tells_a_complete_run_from_a_damaged_one(tmp_path):
    from fibrillar import __version__
    from fibrillar.result import IncompleteRun, read_run

    out = tmp_path / "out"
    assert main(["run", str(scene_file(tmp_path)), "-o", str(out), "-q", "--no-plot"]) == 0
    run = read_run(out)
    manifest = json.loads((out / "run.json").read_text())
    assert manifest == run.manifest and manifest["fibrillar"] == __version__
    for name, entry in manifest["files"].items():
        assert entry["size"] == (out / name).stat().st_size and len(entry["sha256"]) == 64
    assert run.summary == json.loads((out / "summary.json").read_text())
    trace = out / "trace.csv"
    text = trace.read_text()
    trace.write_text(text[:-10])  # truncated
    with pytest.raises(IncompleteRun, match="trace.csv"):
        read_run(out)
    trace.write_text(text[:-2] + ("0" if text[-2] != "0" else "1") + "\n")  # same size, one digit changed
    with pytest.raises(IncompleteRun, match="trace.csv.*sha256"):
        read_run(out)
    trace.write_text(text)
    read_run(out)
    (out / "run.json").unlink()
    with pytest.raises(IncompleteRun, match="no run.json"):
        read_run(out)


def test_results_files_take_the_umask_and_the_umask_is_never_changed(tmp_path, monkeypatch):
    status = Path("/proc/self/status").read_text()
    umask = int(next(line.split()[1] for line in status.splitlines() if line.startswith("Umask:")), 8)

    def forbidden(mask):
        raise AssertionError("os.umask called: it changes the whole process's umask")

    monkeypatch.setattr(os, "umask", forbidden)
    out = tmp_path / "out"
    assert main(["run", str(scene_file(tmp_path)), "-o", str(out), "-q"]) == 0
    assert out.stat().st_mode & 0o777 == 0o777 & ~umask
    for path in out.iterdir():
        assert path.stat().st_mode & 0o777 == 0o666 & ~umask, path.name


def test_every_file_and_the_folder_are_fsynced_before_the_swap(tmp_path, monkeypatch):
    import fibrillar.outdir as outdir

    calls = []
    real_fsync, real_swap = os.fsync, outdir._swap

    def fsync(fd):
        calls.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        real_fsync(fd)

    def swap(staging, target):
        calls.append(("swap", str(staging)))
        return real_swap(staging, target)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(outdir, "_swap", swap)
    out = tmp_path / "out"
    assert main(["run", str(scene_file(tmp_path)), "-o", str(out), "-q"]) == 0
    at = next(i for i, c in enumerate(calls) if c[0] == "swap")
    staging = calls[at][1]
    before = {c[1] for c in calls[:at]}
    assert staging in before  # the folder itself
    assert {f"{staging}/{p.name}" for p in out.iterdir()} <= before  # every file, run.json included
    assert ("fsync", str(tmp_path)) in calls[at:]  # and the parent, once the new name is in it


def test_an_exception_while_writing_keeps_the_old_run_and_leaves_nothing(tmp_path, monkeypatch, capsys):
    from fibrillar.result import read_run

    out = tmp_path / "out"
    sc = scene_file(tmp_path)
    assert main(["run", str(sc), "-o", str(out), "-q", "--no-plot"]) == 0
    old = read_run(out).manifest
    import fibrillar.figures as figures
    import fibrillar.plotting as plotting

    for error, status in ((OSError(28, "No space left on device"), 2), (KeyboardInterrupt(), 130)):

        def broken(*args, error=error, **kwargs):
            raise error

        monkeypatch.setattr(figures, "save", broken)  # the figure drawn in this process (the API's write_files)
        monkeypatch.setattr(plotting.Plotter, "draw", broken)  # and by fibrillar run's figure process
        assert main(["run", str(sc), "-o", str(out), "-q"]) == status
        err = capsys.readouterr().err
        assert "Traceback" not in err
        assert read_run(out).manifest == old
        assert leftovers(out) == []


def test_a_killed_runs_leftovers_are_removed_by_the_next_run_but_a_live_runs_are_not(tmp_path):
    out = tmp_path / "out"
    stale = tmp_path / ".out.fibrillar-dead1234.tmp"  # what a SIGKILLed run leaves
    stale.mkdir()
    (stale / "trace.csv").write_text("x")
    live = tmp_path / ".out.fibrillar-live5678.tmp"  # another run's, in progress: it holds the lock
    live.mkdir()
    fd = os.open(live, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main(["run", str(scene_file(tmp_path)), "-o", str(out), "-q", "--no-plot"]) == 0
        assert not stale.exists() and live.exists()
    finally:
        os.close(fd)
    assert leftovers(out) == [live.name]


def test_the_python_api_writes_the_same_whole_folder(tmp_path):
    from fibrillar import simulate
    from fibrillar.result import read_run
    from fibrillar.scene.files import parse_scene

    result = simulate(parse_scene(SMALL))
    written = result.write(tmp_path / "out", plot=False)
    run = read_run(tmp_path / "out")
    assert set(run.manifest["files"]) == {p.name for p in written.values()} - {"run.json"}
    assert run.manifest["files"].keys() >= {"summary.json", "trace.csv", "events.npz"}
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "a.txt").write_text("")
    from fibrillar.outdir import OutputError

    with pytest.raises(OutputError, match="not a fibrillar run"):
        result.write(tmp_path / "other")


# -- 1. the output folder: killed at random moments ----------------------------------------------------


def _command(scene: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "fibrillar.cli", "run", str(scene), "-o", str(out), "-q", *extra]


def _state(out: Path, old: dict | None) -> str:
    """'absent', 'old' or 'new'; raises if the folder holds anything else (a partial or mixed run)."""
    from fibrillar.result import read_run

    if not os.path.lexists(out):
        return "absent"
    manifest = read_run(out).manifest
    return "old" if manifest == old else "new"


def _writing(out: Path) -> bool:
    """True once the run's temporary folder holds a file: it is writing its results."""
    for p in out.parent.iterdir():
        if p.name.startswith(f".{out.name}.fibrillar-"):
            try:
                if any(p.iterdir()):
                    return True
            except FileNotFoundError:
                pass
    return False


#: run ``fibrillar run`` in a fresh interpreter, with the signal sent by the process to itself at one place
_SIGNAL_AT = """
import os, signal, sys
import fibrillar.cli as cli, fibrillar.eventlog as eventlog, fibrillar.outdir as outdir
where, sig = sys.argv[1], int(sys.argv[2])
def kill_first(f):
    def wrapped(*args, **kwargs):
        os.kill(os.getpid(), sig)
        return f(*args, **kwargs)
    return wrapped
if where == "load_scene":
    cli.load_scene = kill_first(cli.load_scene)
elif where == "simulate":
    cli.simulate = kill_first(cli.simulate)
elif where == "writing":  # halfway through the event log
    write = eventlog.WRITERS["npz"]
    eventlog.WRITERS["npz"] = lambda path, rows, progress=None: write(
        path, rows, lambda f: os.kill(os.getpid(), sig) if f > 0.5 else None
    )
elif where == "manifest":
    outdir.write_manifest = kill_first(outdir.write_manifest)
sys.exit(cli.main(sys.argv[3:]))
"""


@pytest.mark.parametrize(
    ("where", "sig"),
    [
        ("load_scene", signal.SIGINT),
        ("simulate", signal.SIGTERM),
        ("writing", signal.SIGINT),
        ("manifest", signal.SIGTERM),
    ],
)
def test_a_signal_anywhere_in_a_run_exits_cleanly_and_keeps_the_old_run(tmp_path, where, sig):
    from fibrillar.result import read_run

    sc = scene_file(tmp_path)
    out = tmp_path / "out"
    assert main(["run", str(sc), "-o", str(out), "-q", "--no-plot"]) == 0
    old = read_run(out).manifest
    args = [sys.executable, "-c", _SIGNAL_AT, where, str(int(sig)), "run", str(sc), "-o", str(out), "-q"]
    done = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert done.returncode == 128 + sig, done.stderr
    assert "interrupted" in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert read_run(out).manifest == old and leftovers(out) == []


def _interrupt(command: list[str], out: Path, delay: float, when: str, sig: int) -> tuple[int, bool]:
    """Run ``command``; ``delay`` s after it starts (``when == "start"``) or after it starts writing
    (``"writing"``), send ``sig``. Returns the exit status, and whether it was cut short while
    Python was still importing (a traceback, but none from fibrillar's commands)."""
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        if when == "writing":
            deadline = time.monotonic() + 120
            while proc.poll() is None and not _writing(out) and time.monotonic() < deadline:
                time.sleep(0.0005)
        time.sleep(delay)
        if proc.poll() is None:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    if "Traceback" in err:  # a Ctrl-C while Python is still importing; never one from fibrillar's commands
        assert not re.search(r", in (main|cmd_run|_run)\n", err), err
    return proc.returncode, "Traceback" in err


def _kill_study(tmp_path: Path, seed: int, n: int, sig: int) -> None:
    """A complete run, then ``n`` runs each interrupted by ``sig``, at a random moment of the whole run
    (one in three) or of its writing, then an undisturbed run: after each, the folder is the last
    complete run or a complete new one (never absent, where folders can be exchanged atomically)."""
    from fibrillar.outdir import exchange_supported
    from fibrillar.result import read_run

    sc = scene_file(tmp_path)
    out = tmp_path / "out"
    started = time.monotonic()
    assert subprocess.run(_command(sc, out), capture_output=True, timeout=120).returncode == 0
    whole = time.monotonic() - started  # to spread the moments over a run on this machine, now
    old = read_run(out).manifest
    atomic = exchange_supported(tmp_path)
    rng = random.Random(seed)
    for k in range(n):
        when = "start" if k % 3 == 0 else "writing"
        delay = rng.uniform(0, 1.2 * whole) if when == "start" else rng.uniform(0, 0.05)
        status, importing = _interrupt(_command(sc, out, *(("--no-plot",) if k % 2 else ())), out, delay, when, sig)
        state = _state(out, old)
        where = f"{signal.Signals(sig).name} {delay:.3f} s after it {'started' if when == 'start' else 'began writing'}"
        assert state in (("old", "new") if atomic else ("old", "new", "absent")), where
        if sig != signal.SIGKILL:
            assert importing or status in (0, 128 + sig, -sig), f"{where}: status {status}"
            assert leftovers(out) == [], f"{where}: left {leftovers(out)}"
        if status == 0:
            assert state == "new", where
        if state == "new":
            old = read_run(out).manifest
    # a final, undisturbed run completes and removes whatever the killed ones left
    assert subprocess.run(_command(sc, out), capture_output=True, timeout=120).returncode == 0
    assert _state(out, old) == "new" and leftovers(out) == []


def test_sigkill_at_random_moments_leaves_the_old_run_or_the_new_one(tmp_path):
    _kill_study(tmp_path, seed=8, n=6, sig=signal.SIGKILL)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_sigint_clean_up_before_exiting(tmp_path, sig):
    _kill_study(tmp_path, seed=int(sig), n=3, sig=sig)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_interrupted_at_many_moments_the_folder_is_always_whole(tmp_path, sig):
    _kill_study(tmp_path, seed=100 + int(sig), n=40, sig=sig)


# -- 2. the event log --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_run():
    from fibrillar import simulate
    from fibrillar.scene.files import parse_scene

    return simulate(parse_scene(SMALL))


def test_the_default_event_log_is_a_compressed_npz_with_the_names(tmp_path, small_run):
    from fibrillar import Cause, Mode

    out = tmp_path / "out"
    assert main(["run", str(scene_file(tmp_path)), "-o", str(out), "-q", "--no-plot"]) == 0
    assert not (out / "events.jsonl").exists()
    log = np.load(out / "events.npz")  # one line, no pickle
    assert list(log["cause_names"]) == [str(c) for c in Cause]
    assert list(log["mode_names"]) == [m.name.lower() for m in Mode]
    ev = small_run.events
    assert len(log["fibre"]) == ev.size > 0
    for name in ev.dtype.names:
        np.testing.assert_array_equal(log[name], ev[name].astype(log[name].dtype), err_msg=name)
    # exact where exactness matters: positions located inside their step, tip positions, the counters
    for name in ("step", "order", "fibre", "path_position", "tip_x", "tip_y"):
        np.testing.assert_array_equal(log[name], ev[name], err_msg=name)
    np.testing.assert_allclose(log["force_y"], ev["force_y"], rtol=2**-23, atol=0)
    assert log["force_x"].dtype == np.float32 and log["path_position"].dtype == np.float64
    assert list(log["cause_names"][log["cause"]]) == [str(Cause(c)) for c in ev["cause"]]
    with open(out / "events.npz", "rb") as fh:
        assert fh.read(4) == b"PK\x03\x04"
    import zipfile

    with zipfile.ZipFile(out / "events.npz") as zf:
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_DEFLATED}


def test_read_events_gives_back_the_log_from_either_format(tmp_path, small_run):
    from fibrillar.result import read_events

    for fmt in ("npz", "jsonl"):
        out = tmp_path / fmt
        assert (
            main(["run", str(scene_file(tmp_path, f'[output]\nformat = "{fmt}"\n')), "-o", str(out), "-q", "--no-plot"])
            == 0
        )
        back = read_events(out / f"events.{fmt}")
        assert back.dtype == small_run.events.dtype and back.size == small_run.events.size
        for name in back.dtype.names:
            tol = 2**-23 if name.startswith("force") and fmt == "npz" else 0
            np.testing.assert_allclose(back[name], small_run.events[name], rtol=tol, atol=0, err_msg=f"{fmt} {name}")
        assert list(back.cause_names) == list(small_run.events.cause_names)


def test_jsonl_format_keeps_json_lines(tmp_path, small_run):
    out = tmp_path / "out"
    assert main(["run", str(scene_file(tmp_path, '[output]\nformat = "jsonl"\n')), "-o", str(out), "-q"]) == 0
    assert not (out / "events.npz").exists()
    lines = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert [e["cause"] for e in lines] == list(small_run.events.cause_names)
    assert [e["path_position"] for e in lines] == small_run.events["path_position"].tolist()


def test_the_old_columnar_key_points_at_format(tmp_path, capsys):
    sc = scene_file(tmp_path, "[output]\ncolumnar = true\n")
    assert main(["validate", str(sc)]) == 2
    err = capsys.readouterr().err
    assert f"{sc}: output.columnar: " in err and "format = " in err and "Traceback" not in err


def test_result_events_give_names_as_easily_as_codes(small_run):
    from fibrillar import Cause, Mode

    ev = small_run.events
    assert list(ev.cause_names) == [str(Cause(c)) for c in ev["cause"]]
    assert list(ev.before_names) == [Mode(m).name.lower() for m in ev["before"]]
    assert list(ev.after_names) == [Mode(m).name.lower() for m in ev["after"]]
    first = ev[:3]
    assert list(first.cause_names) == list(ev.cause_names[:3])
    peeled = ev[ev["cause"] == Cause.ADHESION_LIMIT]
    assert peeled.size and set(peeled.cause_names) == {"adhesion_limit"}
    assert type(ev["cause"]) is np.ndarray  # a column is a plain array
    assert "adhesion_limit" in repr(ev)


class Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("fmt", ["npz", "jsonl"])
def test_progress_is_shown_while_writing_on_a_terminal(tmp_path, monkeypatch, fmt):
    stderr = Terminal()
    monkeypatch.setattr(sys, "stderr", stderr)
    sc = scene_file(tmp_path, f'[output]\nformat = "{fmt}"\n')
    assert main(["run", str(sc), "-o", str(tmp_path / "out"), "--no-plot"]) == 0
    shown = stderr.getvalue()
    assert f"writing events.{fmt}" in shown and "100.0%" in shown.split(f"writing events.{fmt}")[-1]
    quiet = Terminal()
    monkeypatch.setattr(sys, "stderr", quiet)
    assert main(["run", str(sc), "-o", str(tmp_path / "out"), "--no-plot", "-q"]) == 0
    assert "writing" not in quiet.getvalue()


@pytest.mark.slow
def test_the_kendall_example_folder_stays_under_100_mb(tmp_path):
    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "k"
    assert main(["run", str(root / "examples" / "fig5-kendall.toml"), "-o", str(out), "-q"]) == 0
    from fibrillar.result import read_events, read_run

    run = read_run(out)
    assert sum(e["size"] for e in run.manifest["files"].values()) < 100e6
    events = read_events(out / "events.npz")
    assert events.size == sum(run.summary["transitions"].values()) > 1_000_000
