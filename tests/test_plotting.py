"""fibrillar run's figure process (fibrillar.plotting.Plotter): it draws ldp.png, and the run draws it itself
when the process cannot."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from fibrillar import plotting, scene_from_dict, simulate

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def result():
    data = tomllib.loads((ROOT / "examples" / "fig5-jkr.toml").read_text())
    data["array"]["count"] = 3
    return simulate(scene_from_dict(data))


def _png_size(path: Path) -> tuple[int, int]:
    from PIL import Image

    with Image.open(path) as image:
        return image.size


def test_the_figure_process_draws_the_runs_figure(result, tmp_path, monkeypatch):
    import fibrillar.figures as figures

    def not_here(*args, **kwargs):
        raise AssertionError("drawn in the parent, not by the figure's process")

    monkeypatch.setattr(figures, "save", not_here)  # the parent's own drawing is broken: the child's is not
    with plotting.Plotter() as plotter:
        path = plotter.draw(result, tmp_path / "ldp.png")
    assert path == tmp_path / "ldp.png"
    assert _png_size(path) == (1650, 690)  # figures.ldp_figure's 11 x 4.6 in at 150 dpi
    assert [p.name for p in tmp_path.iterdir()] == ["ldp.png"]  # written atomically: no temporary file left


def test_a_figure_process_that_fails_leaves_the_figure_to_the_run(result, tmp_path, monkeypatch):
    monkeypatch.setattr(plotting, "_CHILD", "import sys; sys.exit(3)")
    with plotting.Plotter() as plotter:
        path = plotter.draw(result, tmp_path / "ldp.png")
    assert _png_size(path) == (1650, 690)


def test_a_figure_process_that_cannot_start_leaves_the_figure_to_the_run(result, tmp_path, monkeypatch):
    monkeypatch.setattr(plotting.sys, "executable", str(tmp_path / "no-such-python"))
    with plotting.Plotter() as plotter:
        path = plotter.draw(result, tmp_path / "ldp.png")
    assert _png_size(path) == (1650, 690)


def test_a_run_that_stops_before_its_figure_ends_the_figure_process():
    plotter = plotting.Plotter()
    child = plotter._child
    assert child is not None
    plotter.close()
    assert child.returncode is not None  # reaped, not left running


def test_start_hands_the_figure_over_without_waiting_and_finish_waits_for_it(result, tmp_path, monkeypatch):
    # a child that reads its figure a second late: start() must return while it has not (the payload, a
    # 6,000-step trace, is larger than a pipe holds, so a write from this thread would wait for it)
    monkeypatch.setattr(plotting, "_CHILD", "import time; time.sleep(1); from fibrillar.plotting import serve; serve()")
    with plotting.Plotter() as plotter:
        plotter.start(result, tmp_path / "ldp.png")
        child = plotter._child
        assert child is not None and child.poll() is None and not (tmp_path / "ldp.png").exists()
        path = plotter.finish()
    assert child.returncode == 0 and _png_size(path) == (1650, 690)


def test_a_run_stopped_while_its_figure_is_drawn_ends_the_figure_process(result, tmp_path, monkeypatch):
    monkeypatch.setattr(plotting, "_CHILD", "import time; time.sleep(30)")
    plotter = plotting.Plotter()
    plotter.start(result, tmp_path / "ldp.png")
    child, talk = plotter._child, plotter._talk
    plotter.close()
    assert child.returncode is not None and not talk.is_alive()
    assert not (tmp_path / "ldp.png").exists()


def test_a_plotter_takes_the_child_started_early(result, tmp_path):
    plotting.start_early()
    early = plotting._early
    assert early is not None
    with plotting.Plotter() as plotter:
        assert plotter._child is early and plotting._early is None
        path = plotter.draw(result, tmp_path / "ldp.png")
    assert early.returncode == 0 and _png_size(path) == (1650, 690)


def test_a_run_whose_files_fail_ends_the_figure_process_before_its_folder_is_removed(tmp_path, monkeypatch):
    # the child draws while the run writes its other files: where writing fails (a full disk), it must be ended
    # before the unpublished folder is removed, or it may write into the folder as it goes (a review found the
    # folder removed first)
    import tomllib

    import tomli_w

    from fibrillar import cli, outdir
    from fibrillar.result import Result

    data = tomllib.loads((ROOT / "examples" / "fig5-jkr.toml").read_text())
    data["array"]["count"] = 3
    scene = tmp_path / "three.toml"
    scene.write_text(tomli_w.dumps(data))
    order: list[str] = []
    close, leave = plotting.Plotter.close, outdir.RunFolder.__exit__

    def closed(self):
        order.append("figure's process ended")
        close(self)

    def left(self, *exc):
        order.append("folder left")
        return leave(self, *exc)

    def full(self, *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plotting.Plotter, "close", closed)
    monkeypatch.setattr(outdir.RunFolder, "__exit__", left)
    monkeypatch.setattr(Result, "write_files", full)
    monkeypatch.setattr(cli, "FIGURE_PROCESS", True)
    assert cli.main(["run", str(scene), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert order[:2] == ["figure's process ended", "folder left"]
    assert not (tmp_path / "out").exists()
