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
