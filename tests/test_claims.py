"""The paper's claims checked against study tables (fibrillar.studies.claims): a made-up set of results
written to agree with every claim of the paper is judged reproduced throughout, and breaking one
claim's numbers changes that claim's verdict (and no other)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from fibrillar.studies.claims import check_claims, claims_csv, claims_markdown

ANGLES = [35.0, 45.0, 55.0, 65.0, 75.0, 85.0]
DELTAS = [2e-6, 3e-6, 4e-6, 5e-6]
AMPS = [1e-6, 2e-6, 3e-6, 4e-6, 5e-6]
WAVES = [1e-6, 2e-6, 5e-6, 10e-6, 15e-6, 20e-6, 25e-6, 30e-6, 35e-6]
SEEDS = [1, 2, 3]
N = 1e-9
FLAT = {"jkr": 400 * N, "kendall": 4000 * N}
#: the wavelength of Kendall's adhesion peak at each amplitude (claim 10.3: it moves out as A grows)
PEAK = {1e-6: 2e-6, 2e-6: 5e-6, 3e-6: 10e-6, 4e-6: 10e-6, 5e-6: 15e-6}


def sphere_row(law, a, d, seed):
    k = DELTAS.index(d)
    jitter = 1 + 0.002 * seed
    j_max = 400 * N * (1 - (a - 35) / 100) * (1 + 0.01 * k)
    if law == "jkr":
        return {
            "max_adhesion": j_max * jitter,
            "shear_at_max_adhesion": 100 * N,
            "mean_normal_drag": (-50 * N if k == 0 else 100 * N * k) * jitter,
            "mean_shear_drag": 100 * N * (1 + k),
            "pulloff_angle_deg": 30.0,
        }
    return {
        "max_adhesion": 3 * j_max * jitter,
        "shear_at_max_adhesion": 100 * N * (6 if a == 85 else 4),
        "mean_normal_drag": (-100 * N if a < 60 else 50 * N) * jitter,
        "mean_shear_drag": 300 * N * (1 + k),
        "pulloff_angle_deg": 20.0,
    }


def sine_row(law, a, w):
    rough = a == 5e-6 and w < 5e-6
    if law == "jkr":
        high = a == 3e-6 and w == 5e-6
        return {
            "max_adhesion": 10 * N if rough else (500 * N if high else FLAT["jkr"]),
            "mean_normal_drag": 5 * N if rough else 50 * N,
            "mean_shear_drag": 5 * N if rough else 80 * N,
        }
    peak = w == PEAK[a]
    return {
        "max_adhesion": 10 * N if rough else FLAT["kendall"] * (1.5 if peak else 1),
        "mean_normal_drag": -5 * N if rough else (-600 * N if peak else -400 * N),
        "mean_shear_drag": 5 * N if rough else 800 * N,
    }


def write(folder: Path, rows: list[dict]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / "results.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


def base(**values):
    return {**values, "status": "ok", "hit_bound": "false"}


def make_study(tmp_path: Path, sphere=sphere_row, sine=sine_row, amps=AMPS, waves=WAVES) -> Path:
    write(tmp_path / "sphere", [
        {**base(**{"tip.law": law, "array.angle_deg": a, "path.indentation": d}, seed=s), **sphere(law, a, d, s)}
        for law in ("jkr", "kendall") for a in ANGLES for d in DELTAS for s in SEEDS
    ])  # fmt: skip
    write(tmp_path / "sinusoid", [
        {**base(**{"tip.law": law, "surface.amplitude": a, "surface.wavelength": w}, seed=s), **sine(law, a, w)}
        for law in ("jkr", "kendall") for a in amps for w in waves for s in SEEDS
    ])  # fmt: skip
    write(tmp_path / "flat", [
        {**base(**{"tip.law": law}, seed=s), "max_adhesion": FLAT[law],
         "mean_normal_drag": -500 * N if law == "kendall" else 50 * N, "mean_shear_drag": 100 * N}
        for law in ("jkr", "kendall") for s in SEEDS
    ])  # fmt: skip
    for law, peak_phase in (("kendall", "drag"), ("jkr", "unload")):
        rows = [("load", 0.0), ("load", 300 * N), ("drag", -200 * N), ("unload", -100 * N)]
        rows.append((peak_phase, -900 * N))
        with (tmp_path / f"fig5-{law}-trace.csv").open("w") as f:
            f.write("phase,normal_force\n" + "".join(f"{p},{v!r}\n" for p, v in rows))
    return tmp_path


def verdicts(folder: Path) -> dict[str, str]:
    return {c.number: c.verdict for c in check_claims(folder)}


def test_results_agreeing_with_the_paper_reproduce_every_claim(tmp_path):
    claims = check_claims(make_study(tmp_path))
    assert len(claims) == 24
    assert {c.number: c.verdict for c in claims if c.verdict != "reproduced"} == {}
    table = claims_markdown(claims, "note")
    assert table.startswith("note\n\n| # |") and table.count("\n| ") == 26
    assert len(claims_csv(claims).splitlines()) == 25


def test_spatulas_no_stronger_than_hemispheres_fail_figure_8_alone(tmp_path):
    def equal(law, a, d, seed):
        row = sphere_row(law, a, d, seed)
        if law == "kendall" and d == 3e-6:
            row["max_adhesion"] = sphere_row("jkr", a, d, seed)["max_adhesion"] * 1.1
        return row

    changed = {k for k, v in verdicts(make_study(tmp_path, sphere=equal)).items() if v != "reproduced"}
    assert changed == {"8.1", "7.1"}  # Kendall's max adhesion now also varies with Delta


def test_a_tensile_hemisphere_drag_on_one_sinusoid_fails_9_3(tmp_path):
    def one_tensile(law, a, w):
        row = sine_row(law, a, w)
        if law == "jkr" and (a, w) == (1e-6, 30e-6):
            row["mean_normal_drag"] = -20 * N
        return row

    claims = {c.number: c for c in check_claims(make_study(tmp_path, sine=one_tensile))}
    assert claims["9.3"].verdict == "not reproduced"
    assert "1 of 45" in claims["9.3"].ours and "(1, 30)" in claims["9.3"].ours
    assert [k for k, c in claims.items() if c.verdict != "reproduced"] == ["9.3"]


def test_runs_that_hit_a_bound_are_left_out(tmp_path):
    folder = make_study(tmp_path)
    path = folder / "sphere" / "results.csv"
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for r in rows:  # one seed of one point, wildly off, but marked: it must not count
        if (r["tip.law"], r["array.angle_deg"], r["path.indentation"], r["seed"]) == ("jkr", "85.0", "3e-06", "1"):
            r["hit_bound"], r["max_adhesion"] = "true", "1e-3"
    write(folder / "sphere", rows)
    assert set(verdicts(folder).values()) == {"reproduced"}
    for r in rows:
        r["hit_bound"] = "false"
    write(folder / "sphere", rows)
    assert verdicts(folder)["6.1"] == "not reproduced"


@pytest.mark.parametrize("missing", ["9.1", "9.2", "10.4"])
def test_a_grid_without_the_points_a_claim_needs_says_so(tmp_path, missing):
    claims = verdicts(make_study(tmp_path, amps=[1e-6, 2e-6], waves=[1e-6, 5e-6, 20e-6]))
    assert claims[missing] == "not on this grid"
