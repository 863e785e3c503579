"""The paper's figures 3 to 10 (Gillies & Fearing 2014), regenerated: ``fibrillar paper -o DIR``.

The studies behind them are three sweeps (:mod:`fibrillar.studies.sweep`), written to
``DIR/sweeps/*.toml`` and run into ``DIR/sphere``, ``DIR/sinusoid`` and ``DIR/flat``, so the command
resumes after a crash like any sweep:

- the 2 cm sphere: both laws, theta0 = 35-85 deg, Delta = 2-5 um (figures 6, 7 and 8);
- sinusoids at theta0 = 60 deg: both laws, A = 1-5 um, lambda = 1-35 um (figures 9 and 10);
- the flat surface at theta0 = 60 deg, both laws: the smooth limit figure 10 marks on its right.

The paper gives no Delta for its sinusoid runs; we take 2 um, as ``examples/sinusoid-kendall.toml``
does (``docs/model.md`` section 6, "Δ on sinusoids"). Figure 5 is two runs at theta0 = 51 deg,
Delta = 2 um; figure 4 a snapshot of one sinusoid run at mid-drag (a fibre in contact red, the others
blue); figure 3 the two envelopes. Every figure comes with the CSV of what it draws, and
``claims.md`` checks each of the paper's claims against the studies (:mod:`fibrillar.studies.claims`).
Each point is the mean over the seeds with one standard deviation as its bar; a run that hit a bound
of the simulation (``hit_bound``) is drawn as a red cross and never averaged in.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import tomli_w
from numpy.typing import NDArray

from fibrillar.studies.claims import check_claims, claims_csv, claims_markdown
from fibrillar.studies.files import atomic_write
from fibrillar.studies.plot import read_results
from fibrillar.studies.runner import run_sweep
from fibrillar.studies.sweep import load_sweep

MICRO = 1e6
NANO = 1e9
LAWS = ("jkr", "kendall")
LAW_STYLE = {"jkr": dict(color="tab:blue", marker="s"), "kendall": dict(color="tab:red", marker="o")}

#: the paper's grids, and a coarse one for a first look
GRIDS = {
    "full": {
        "count": 250,
        "seeds": [1, 2, 3],
        "angles": [35.0, 45.0, 55.0, 65.0, 75.0, 85.0],
        "deltas": [2e-6, 3e-6, 4e-6, 5e-6],
        "amplitudes": [1e-6, 2e-6, 3e-6, 4e-6, 5e-6],
        "wavelengths": [1e-6, 2e-6, 5e-6, 10e-6, 15e-6, 20e-6, 25e-6, 30e-6, 35e-6],
    },
    "quick": {
        "count": 60,
        "seeds": [1, 2],
        "angles": [35.0, 60.0, 85.0],
        "deltas": [2e-6, 3e-6],
        "amplitudes": [1e-6, 5e-6],
        "wavelengths": [1e-6, 5e-6, 20e-6],
    },
}
SINUSOID_ANGLE = 60.0  # figures 9 and 10
SINUSOID_DELTA = 2e-6  # not given by the paper: our choice (docs/model.md §6, "Δ on sinusoids")
COMPARE_DELTA = 3e-6  # figure 8


def sweeps(grid: dict) -> dict[str, dict]:
    """The three sweep files, as tables."""
    array = {"count": grid["count"]}
    laws = list(LAWS)
    return {
        "sphere": {
            "scene": {"array": array, "surface": {"kind": "sphere", "radius": 0.02}},
            "seeds": grid["seeds"],
            "grid": {"tip.law": laws, "array.angle_deg": grid["angles"], "path.indentation": grid["deltas"]},
        },
        "sinusoid": {
            "scene": {
                "array": {**array, "angle_deg": SINUSOID_ANGLE},
                "surface": {"kind": "sinusoid"},
                "path": {"indentation": SINUSOID_DELTA},
            },
            "seeds": grid["seeds"],
            "grid": {
                "tip.law": laws,
                "surface.amplitude": grid["amplitudes"],
                "surface.wavelength": grid["wavelengths"],
            },
        },
        "flat": {
            "scene": {
                "array": {**array, "angle_deg": SINUSOID_ANGLE},
                "surface": {"kind": "flat"},
                "path": {"indentation": SINUSOID_DELTA},
            },
            "seeds": grid["seeds"],
            "grid": {"tip.law": laws},
        },
    }


# -- aggregation ------------------------------------------------------------------------------


def _f(text: str) -> float | None:
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def aggregate(rows: list[dict], keys: list[str], metrics: list[str]) -> list[dict]:
    """Mean and standard deviation over seeds of each metric, per combination of ``keys`` (in first-seen
    order); runs that hit a bound or failed are counted, not averaged."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    out = []
    for values, members in groups.items():
        good = [r for r in members if r["status"] == "ok" and r["hit_bound"] != "true"]
        row = dict(zip(keys, values, strict=True))
        row["runs"] = len(members)
        row["hit_bound"] = sum(r["hit_bound"] == "true" for r in members)
        row["failed"] = sum(r["status"].startswith("error") for r in members)
        for m in metrics:
            vals = [v for v in (_f(r[m]) for r in good) if v is not None]
            row[f"{m}_mean"] = float(np.mean(vals)) if vals else None
            row[f"{m}_std"] = float(np.std(vals)) if vals else None
        out.append(row)
    return out


def _csv(rows: list[dict]) -> str:
    if not rows:
        return ""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return out.getvalue()


def _series(
    agg: list[dict], where: dict, x: str, metric: str, scale: float = NANO, sign: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(x, mean, std) arrays of one line, sorted by x."""
    pts = [
        (float(r[x]), r[f"{metric}_mean"], r[f"{metric}_std"])
        for r in agg
        if all(r[k] == v for k, v in where.items()) and r[f"{metric}_mean"] is not None
    ]
    pts.sort()
    if not pts:
        return np.array([]), np.array([]), np.array([])
    xs, ms, ss = (np.array(v) for v in zip(*pts, strict=True))
    return xs, sign * ms * scale, ss * scale


def _crosses(ax, rows, where: dict, x: str, metric: str, xscale: float = 1.0, sign: float = 1.0) -> int:
    """Runs that hit a bound, drawn one by one; returns how many."""
    hit = [
        (float(r[x]) * xscale, sign * float(r[metric]) * NANO)
        for r in rows
        if all(r[k] == v for k, v in where.items()) and r["hit_bound"] == "true" and _f(r[metric]) is not None
    ]
    if hit:
        ax.plot(*zip(*hit, strict=True), "x", color="red", ms=8, mew=1.5, zorder=5)
    return len(hit)


def _line(ax, xs, ms, ss, label, xscale=1.0, **style):
    if xs.size:
        ax.errorbar(xs * xscale, ms, yerr=ss, capsize=3, ms=4, lw=1.2, label=label, **style)


def _finish(ax, xlabel, ylabel, legend=True):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=7)


# -- figures ----------------------------------------------------------------------------------


def _save(fig, directory: Path, name: str, table: str) -> list[Path]:
    from fibrillar.figures import save

    paths = [save(fig, directory / f"{name}.png")]
    if table:
        paths.append(atomic_write(directory / f"{name}.csv", table))
    return paths


def figure3(directory: Path) -> list[Path]:
    from fibrillar.figures import envelope_figure
    from fibrillar.plugins.registry import get_registry

    laws = [get_registry().law(name).with_defaults() for name in LAWS]
    fig = envelope_figure(laws, peel_angle=math.radians(51.0))
    rows = []
    for law in laws:
        b = law.boundary(peel_angle=math.radians(51.0), max_compression=60e-9, points=400)
        rows += [
            {"law": law.name, "tangential_N": float(t), "normal_N": float(n)}
            for t, n in zip(b.tangential, b.normal, strict=True)
        ]
    return _save(fig, directory, "fig3", _csv(rows))


def figure4(directory: Path, grid: dict) -> list[Path]:
    """A snapshot of a sinusoid run at mid-drag: fibres in contact red, the others blue."""
    from matplotlib.figure import Figure

    from fibrillar.engine.select import simulate
    from fibrillar.plugins.hookspecs import hookimpl
    from fibrillar.scene.assembly import assemble
    from fibrillar.scene.files import scene_from_dict

    scene = scene_from_dict(
        {
            "array": {"count": min(grid["count"], 60), "angle_deg": SINUSOID_ANGLE},
            "tip": {"law": "kendall"},
            "surface": {"kind": "sinusoid", "amplitude": 2e-6, "wavelength": 10e-6},
            "path": {"indentation": SINUSOID_DELTA},
            "output": {"events": "none"},
        }
    )
    parts = assemble(scene)
    path = parts.path
    positions = path.positions(scene.numerics.step)
    drag = np.flatnonzero(np.asarray(path.phase(positions)) == 1)
    target = int(drag[len(drag) // 2])

    class Snapshot:
        view: tuple[float, NDArray[np.void]] | None = None

        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            if step == target:
                Snapshot.view = (path_position, array.copy())

    simulate(scene, observers=[Snapshot()])
    if Snapshot.view is None:
        raise RuntimeError(f"the run did not reach step {target}, the figure's snapshot")
    s, view = Snapshot.view
    fibres = parts.fibres
    ox, oy = (float(v) for v in path.offset(s))
    fig = Figure(figsize=(11, 3.4), layout="constrained")
    ax = fig.add_subplot()
    lo, hi = float(np.min(fibres.root_x)) - 20e-6, float(np.max(fibres.root_x)) + 5e-6
    xs = np.linspace(lo, hi, 2000)
    ax.fill_between(xs * MICRO, (oy + parts.surface.height(xs - ox)) * MICRO, (oy - 8e-6) * MICRO, color="0.85")
    ax.plot(xs * MICRO, (oy + parts.surface.height(xs - ox)) * MICRO, color="0.3", lw=1)
    rows = []
    for i in range(fibres.count):
        contact = int(view["mode"][i]) in (1, 2, 4)
        rx, ry, tx, ty = (
            float(fibres.root_x[i]),
            float(fibres.root_y[i]),
            float(view["tip_x"][i]),
            float(view["tip_y"][i]),
        )
        ax.plot([rx * MICRO, tx * MICRO], [ry * MICRO, ty * MICRO], color="red" if contact else "tab:blue", lw=1.2)
        rows.append({"fibre": i, "mode": int(view["mode"][i]), "root_x": rx, "root_y": ry, "tip_x": tx, "tip_y": ty})
    ax.axhline(float(np.max(fibres.root_y)) * MICRO, color="k", lw=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (um)")
    ax.set_ylabel("y (um), towards the backing")
    n_contact = sum(r["mode"] in (1, 2, 4) for r in rows)
    ax.set_title(
        f"Fig. 4: {fibres.count} spatula fibres on a sinusoid (A = 2 um, lambda = 10 um) at mid-drag, "
        f"s = {s * MICRO:.1f} um: {n_contact} in contact (red), the others (blue) not",
        fontsize=9,
    )
    return _save(fig, directory, "fig4", _csv(rows))


def figure5(directory: Path, grid: dict) -> list[Path]:
    from matplotlib.figure import Figure

    from fibrillar.engine.select import simulate
    from fibrillar.figures import draw_ldp
    from fibrillar.scene.files import scene_from_dict

    fig = Figure(figsize=(12, 9), layout="constrained")
    axes = fig.subplots(2, 2, width_ratios=(1, 1.4))
    paths = []
    for row, law in enumerate(("kendall", "jkr")):
        scene = scene_from_dict(
            {
                "array": {"count": grid["count"], "angle_deg": 51.0},
                "tip": {"law": law},
                "path": {"indentation": 2e-6},
                "output": {"events": "none"},
            }
        )
        result = simulate(scene)
        draw_ldp(axes[row, 0], axes[row, 1], result)
        axes[row, 0].set_title(f"({'ac'[row]}) {law}: force space")
        axes[row, 1].set_title(f"({'bd'[row]}) {law}: time space")
        paths.append(atomic_write(directory / f"fig5-{law}-trace.csv", result.trace_csv()))
    fig.suptitle(f"Fig. 5: {grid['count']} fibres, theta0 = 51 deg, Delta = 2 um, 2 cm sphere")
    return _save(fig, directory, "fig5", "") + paths


def _by_angle(ax_max, ax_mean, rows, agg, where: dict, hue: str, hues: list, label, styles):
    """Max adhesion and shear at it (left); mean normal and shear during drag (right), against theta0."""
    bounded = 0
    for h, style in zip(hues, styles, strict=True):
        w = {**where, hue: h}
        _line(ax_max, *_series(agg, w, "array.angle_deg", "max_adhesion"), f"{label(h)}: adhesion", **style)
        _line(
            ax_max, *_series(agg, w, "array.angle_deg", "shear_at_max_adhesion"), f"{label(h)}: shear", ls="--", **style
        )
        _line(ax_mean, *_series(agg, w, "array.angle_deg", "mean_normal_drag"), f"{label(h)}: normal", **style)
        _line(ax_mean, *_series(agg, w, "array.angle_deg", "mean_shear_drag"), f"{label(h)}: shear", ls="--", **style)
        bounded += _crosses(ax_max, rows, w, "array.angle_deg", "max_adhesion")  # each run counted once
        _crosses(ax_mean, rows, w, "array.angle_deg", "mean_normal_drag")
    _finish(ax_max, "theta0 (deg)", "max adhesion, shear there (nN)")
    _finish(ax_mean, "theta0 (deg)", "mean force during drag (nN), compressive > 0")
    return bounded


SPHERE_METRICS = ["max_adhesion", "shear_at_max_adhesion", "mean_normal_drag", "mean_shear_drag", "pulloff_angle_deg"]


def figure67(directory: Path, grid: dict, sphere: Path) -> list[Path]:
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    _, _, rows = read_results(sphere)
    agg = aggregate(rows, ["tip.law", "array.angle_deg", "path.indentation"], SPHERE_METRICS)
    deltas = sorted({r["path.indentation"] for r in rows}, key=float)
    cmap = colormaps["viridis"]
    styles = [dict(color=cmap(k / max(1, len(deltas) - 1)), marker="o") for k in range(len(deltas))]
    paths = []
    for number, law in ((6, "jkr"), (7, "kendall")):
        fig = Figure(figsize=(12, 4.6), layout="constrained")
        ax_max, ax_mean = fig.subplots(1, 2)
        bounded = _by_angle(
            ax_max, ax_mean, rows, agg, {"tip.law": law}, "path.indentation", deltas,
            lambda d: f"Delta = {float(d) * MICRO:g} um", styles,
        )  # fmt: skip
        ax_max.set_title("(a) maximum adhesion")
        ax_mean.set_title("(b) mean forces during drag")
        fig.suptitle(_title(f"Fig. {number}: {law} tips, 2 cm sphere", grid, bounded))
        paths += _save(fig, directory, f"fig{number}", _csv([r for r in agg if r["tip.law"] == law]))
    return paths


def _title(text: str, grid: dict, bounded: int) -> str:
    note = f"{grid['count']} fibres; mean ± s.d. over {len(grid['seeds'])} seeds"
    if bounded:
        note += f"; red crosses: {bounded} runs that hit a bound, not averaged"
    return f"{text} ({note})"


def figure8(directory: Path, grid: dict, sphere: Path) -> list[Path]:
    from matplotlib.figure import Figure

    _, _, rows = read_results(sphere)
    delta = min({r["path.indentation"] for r in rows}, key=lambda d: abs(float(d) - COMPARE_DELTA))
    rows = [r for r in rows if r["path.indentation"] == delta]
    agg = aggregate(rows, ["tip.law", "array.angle_deg"], SPHERE_METRICS)
    fig = Figure(figsize=(15, 4.6), layout="constrained")
    ax_max, ax_mean, ax_pull = fig.subplots(1, 3)
    bounded = _by_angle(ax_max, ax_mean, rows, agg, {}, "tip.law", list(LAWS), str, [LAW_STYLE[law] for law in LAWS])
    for law in LAWS:
        pts = [r for r in agg if r["tip.law"] == law and r["max_adhesion_mean"] is not None]
        shear = [r["shear_at_max_adhesion_mean"] * NANO for r in pts]
        normal = [-r["max_adhesion_mean"] * NANO for r in pts]
        angles = [r["pulloff_angle_deg_mean"] for r in pts if r["pulloff_angle_deg_mean"] is not None]
        alpha = f", alpha {min(angles):.0f}-{max(angles):.0f} deg" if angles else ""
        ax_pull.plot(shear, normal, ls="none", ms=6, label=f"{law}{alpha}", **LAW_STYLE[law])
    _finish(ax_pull, "shear at max adhesion (nN)", "normal force at max adhesion (nN), tensile < 0")
    ax_max.set_title("(a) maximum adhesion")
    ax_mean.set_title("(b) mean forces during drag")
    ax_pull.set_title("(c) pull-off in force space")
    fig.suptitle(_title(f"Fig. 8: both tips, Delta = {float(delta) * MICRO:g} um, 2 cm sphere", grid, bounded))
    return _save(fig, directory, "fig8", _csv(agg))


SINE_METRICS = ["max_adhesion", "mean_normal_drag", "mean_shear_drag"]


def _by_wavelength(ax_mean, ax_max, rows, agg, laws, amplitudes, shear=True):
    from matplotlib import colormaps

    cmap = colormaps["plasma"]
    bounded = 0
    for k, a in enumerate(amplitudes):
        colour = cmap(0.85 * k / max(1, len(amplitudes) - 1))
        for law in laws:
            w = {"tip.law": law, "surface.amplitude": a}
            style = dict(color=colour, marker=LAW_STYLE[law]["marker"], ls="-" if law == "kendall" else ":")
            name = f"{law}, A = {float(a) * MICRO:g} um"
            _line(
                ax_mean, *_series(agg, w, "surface.wavelength", "mean_normal_drag"), f"{name}: normal", MICRO, **style
            )
            if shear:
                _line(ax_mean, *_series(agg, w, "surface.wavelength", "mean_shear_drag"), f"{name}: shear", MICRO,
                      **{**style, "ls": "--"})  # fmt: skip
            _line(ax_max, *_series(agg, w, "surface.wavelength", "max_adhesion"), name, MICRO, **style)
            _crosses(ax_mean, rows, w, "surface.wavelength", "mean_normal_drag", MICRO)
            bounded += _crosses(ax_max, rows, w, "surface.wavelength", "max_adhesion", MICRO)  # each run once
    _finish(ax_mean, "wavelength lambda (um)", "mean force during drag (nN), compressive > 0")
    _finish(ax_max, "wavelength lambda (um)", "max adhesion (nN)")
    ax_mean.set_title("(a) mean forces during drag")
    ax_max.set_title("(b) maximum adhesion")
    return bounded


def figure9_10(directory: Path, grid: dict, sinusoid: Path, flat: Path) -> list[Path]:
    from matplotlib.figure import Figure

    _, _, rows = read_results(sinusoid)
    agg = aggregate(rows, ["tip.law", "surface.amplitude", "surface.wavelength"], SINE_METRICS)
    amplitudes = sorted({r["surface.amplitude"] for r in rows}, key=float)
    paths = []
    fig = Figure(figsize=(13, 5), layout="constrained")
    ax_mean, ax_max = fig.subplots(1, 2)
    bounded = _by_wavelength(ax_mean, ax_max, rows, agg, ["jkr"], amplitudes)
    fig.suptitle(_title(f"Fig. 9: jkr tips on sinusoids, theta0 = {SINUSOID_ANGLE:g} deg", grid, bounded))
    paths += _save(fig, directory, "fig9", _csv([r for r in agg if r["tip.law"] == "jkr"]))

    _, _, flat_rows = read_results(flat)
    flat_agg = aggregate(flat_rows, ["tip.law"], SINE_METRICS)
    fig = Figure(figsize=(13, 5), layout="constrained")
    ax_mean, ax_max = fig.subplots(1, 2)
    bounded = _by_wavelength(ax_mean, ax_max, rows, agg, list(LAWS), amplitudes, shear=False)
    right = max(float(r["surface.wavelength"]) for r in rows) * MICRO * 1.08
    for r in flat_agg:
        marker = "*" if r["tip.law"] == "kendall" else "o"
        for ax, metric in ((ax_mean, "mean_normal_drag"), (ax_max, "max_adhesion")):
            if r[f"{metric}_mean"] is not None:
                ax.plot([right], [r[f"{metric}_mean"] * NANO], marker, color="k", ms=11, mfc="none",
                        label=f"flat, {r['tip.law']}")  # fmt: skip
    for ax in (ax_mean, ax_max):
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle(_title("Fig. 10: jkr and kendall on sinusoids; flat surface on the right", grid, bounded))
    table = _csv([*agg, *({**r, "surface.amplitude": "flat", "surface.wavelength": "flat"} for r in flat_agg)])
    paths += _save(fig, directory, "fig10", table)
    return paths


# -- the command ------------------------------------------------------------------------------


def run_paper(
    directory: str | Path,
    quick: bool = False,
    executor: str = "local",
    workers: int | None = None,
    progress: Callable[[str], Callable | None] | None = None,
) -> dict:
    """Run the studies (resuming what is done) and draw every figure; returns what was written, with
    the wall time of each part."""
    directory = Path(directory)
    grid = GRIDS["quick" if quick else "full"]
    (directory / "sweeps").mkdir(parents=True, exist_ok=True)
    timing, written = {}, []
    started = time.perf_counter()
    for name, table in sweeps(grid).items():
        path = directory / "sweeps" / f"{name}.toml"
        atomic_write(path, tomli_w.dumps(table))
        sweep = load_sweep(path)
        t0 = time.perf_counter()
        counts = run_sweep(sweep, directory / name, executor=executor, workers=workers,
                           progress=progress(name) if progress else None)  # fmt: skip
        timing[name] = {"runs": len(sweep.points), **counts, "wall_time_s": time.perf_counter() - t0}
    t0 = time.perf_counter()
    written += figure3(directory)
    written += figure4(directory, grid)
    written += figure5(directory, grid)
    written += figure67(directory, grid, directory / "sphere")
    written += figure8(directory, grid, directory / "sphere")
    written += figure9_10(directory, grid, directory / "sinusoid", directory / "flat")
    timing["figures"] = {"wall_time_s": time.perf_counter() - t0}
    claims = check_claims(directory)
    note = (
        f"The paper's claims on the {'quick' if quick else 'full'} grid: {grid['count']} fibres, seeds {grid['seeds']}."
    )
    written.append(atomic_write(directory / "claims.md", claims_markdown(claims, note)))
    written.append(atomic_write(directory / "claims.csv", claims_csv(claims)))
    report = {"grid": "quick" if quick else "full", "timing": timing, "wall_time_s": time.perf_counter() - started,
              "files": [str(p.relative_to(directory)) for p in written]}  # fmt: skip
    atomic_write(directory / "paper.json", json.dumps(report, indent=2) + "\n")
    return report
