"""fibrillar paper: every figure and its CSV from the three studies, resumable (on a tiny grid; the
quick grid itself runs with -m slow)."""

from __future__ import annotations

import csv
import json

import pytest

from fibrillar.cli import main
from fibrillar.studies import paper

TINY = {
    "count": 4,
    "seeds": [1],
    "angles": [40.0, 70.0],
    "deltas": [3e-6],
    "amplitudes": [2e-6],
    "wavelengths": [5e-6, 20e-6],
}
FIGURES = ["fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10"]


def test_every_figure_is_drawn_with_its_table_and_a_rerun_resumes(tmp_path, monkeypatch):
    monkeypatch.setitem(paper.GRIDS, "quick", TINY)
    out = tmp_path / "paper"
    assert main(["paper", "-o", str(out), "--quick", "--executor", "serial", "-q"]) == 0
    for name in FIGURES:
        assert (out / f"{name}.png").stat().st_size > 10_000, name
    for name in ["fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10"]:
        with (out / f"{name}.csv").open() as f:
            assert len(list(csv.DictReader(f))) > 0, name
    with (out / "fig8.csv").open() as f:  # Delta = 3 um, both laws, both angles
        rows = list(csv.DictReader(f))
    assert {(r["tip.law"], r["array.angle_deg"]) for r in rows} == {
        (law, a) for law in ("jkr", "kendall") for a in ("40.0", "70.0")
    }
    assert all(float(r["max_adhesion_mean"]) > 0 for r in rows)
    with (out / "fig10.csv").open() as f:
        assert {r["surface.wavelength"] for r in csv.DictReader(f)} == {"5e-06", "2e-05", "flat"}
    claims = (out / "claims.md").read_text()  # every claim judged, or said to need points the grid lacks
    assert (
        claims.count("**reproduced**") + claims.count("**not reproduced**") + claims.count("**not on this grid**") == 24
    )
    assert "| 8.1 |" in claims and "not on this grid** |" in claims.split("| 9.1 |")[1].splitlines()[0]
    report = json.loads((out / "paper.json").read_text())
    assert report["timing"]["sphere"]["runs"] == 2 * 2 * 1 * 1
    assert main(["paper", "-o", str(out), "--quick", "--executor", "serial", "-q"]) == 0
    again = json.loads((out / "paper.json").read_text())
    assert all(again["timing"][k]["skipped"] == again["timing"][k]["runs"] for k in ("sphere", "sinusoid", "flat"))


@pytest.mark.slow
def test_the_quick_grid_runs(tmp_path):
    assert main(["paper", "-o", str(tmp_path / "paper"), "--quick", "-q"]) == 0


def test_a_run_that_hit_a_bound_is_counted_once_in_a_figure_title(tmp_path, monkeypatch):
    from test_claims import make_study

    folder = make_study(tmp_path)
    path = folder / "sinusoid" / "results.csv"
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for r in rows[:3]:
        r["hit_bound"] = "true"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    counts = []
    title = paper._title
    monkeypatch.setattr(
        paper, "_title", lambda text, grid, bounded: counts.append(bounded) or title(text, grid, bounded)
    )
    paper.figure9_10(tmp_path, {"count": 250, "seeds": [1, 2, 3]}, folder / "sinusoid", folder / "flat")
    assert counts == [3, 3]  # figure 9 (JKR: the three are JKR runs) and figure 10
