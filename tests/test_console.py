"""The console script's process (fibrillar.console): OpenBLAS's idle threads told to sleep, and the cyclic
collector off during start-up and on again, its objects frozen, once the command begins or the run starts."""

from __future__ import annotations

import gc
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from fibrillar import cli, console
from fibrillar.engine.compiled import driver

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "fig5-jkr.toml"

# what the console script runs, with fibrillar.cli.entry replaced by a probe that prints what entry() set up
_PROBE = """
import gc, os, fibrillar.cli as cli
from fibrillar import console
cli.entry = lambda: print(os.environ.get("OPENBLAS_THREAD_TIMEOUT"), gc.isenabled(), console._held)
console.entry()
"""


def _probe(env: dict[str, str]) -> str:
    done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    return done.stdout.strip()


def test_the_console_script_sets_openblas_to_sleep_and_holds_the_collector_until_the_command_starts():
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_THREAD_TIMEOUT"}
    assert _probe(env) == f"{console.BLAS_THREAD_TIMEOUT} False True"


def test_the_console_script_keeps_a_users_own_openblas_setting():
    assert _probe({**os.environ, "OPENBLAS_THREAD_TIMEOUT": "9"}).split()[0] == "9"


@pytest.fixture
def held():
    """The collector as console.entry leaves it; restored (and unfrozen) afterwards."""
    was = gc.isenabled()
    gc.disable()
    console._held = True
    yield
    console._held = False
    gc.unfreeze()
    if was:
        gc.enable()


def test_started_turns_the_collector_on_once_with_the_start_ups_objects_frozen(held):
    console.started()
    assert gc.isenabled() and gc.get_freeze_count() > 0
    gc.disable()  # a caller's own setting, later: started() leaves it alone
    console.started()
    assert not gc.isenabled()
    gc.enable()


def test_started_leaves_a_collector_it_did_not_turn_off_as_it_is():
    assert not console._held
    gc.disable()
    try:
        console.started()
        assert not gc.isenabled() and gc.get_freeze_count() == 0
    finally:
        gc.enable()


def test_a_command_other_than_run_turns_the_collector_on_before_it_begins(held, capsys):
    assert cli.main(["validate", str(SCENE)]) == 0
    assert gc.isenabled()


def test_fibrillar_run_turns_the_collector_on_as_the_run_starts(held, tmp_path, monkeypatch):
    data = tomllib.loads(SCENE.read_text())
    data["array"]["count"] = 3
    scene = tmp_path / "three.toml"
    import tomli_w

    scene.write_text(tomli_w.dumps(data))
    seen: list[bool] = []
    deliver = driver.Simulator._deliver

    def spy(self, *args, **kwargs):  # a chunk's events handed over: the run has started
        seen.append(gc.isenabled())
        return deliver(self, *args, **kwargs)

    monkeypatch.setattr(driver.Simulator, "_deliver", spy)
    assert cli.main(["run", str(scene), "-o", str(tmp_path / "out"), "--no-plot", "--quiet"]) == 0
    assert seen and all(seen)


@pytest.mark.parametrize(
    ("args", "draws"),
    [
        (["run", "a.toml"], True),
        (["-v", "--debug", "run", "a.toml", "-o", "out"], True),
        (["run", "a.toml", "--no-plot"], False),
        (["run", "--help"], False),
        (["validate", "a.toml"], False),
        (["sweep", "run.toml"], False),  # "run" as a value, not the command
        ([], False),
    ],
)
def test_the_figures_process_is_started_early_only_for_a_run_that_draws_one(args, draws):
    assert console._draws_a_figure(args) is draws
