"""A sweep's results drawn as the paper draws its maps: a metric against one varied key, one line per
value of another, the mean over seeds with their spread (one standard deviation) as error bars.

Runs that hit a bound of the simulation (``hit_bound``: one of ``engine.numerics.BOUND_DIAGNOSTICS``
counted) are drawn on their own, as red crosses, and left out of the means; runs that failed are left
out and counted in the title.
Keys that vary but are neither on the x axis nor the hue give one panel per combination.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from fibrillar.studies.runner import RESULTS

#: columns drawn in nN
FORCES = {
    "max_adhesion",
    "shear_at_max_adhesion",
    "max_shear",
    "mean_normal_drag",
    "mean_shear_drag",
}
MAX_PANELS = 12


class PlotError(Exception):
    """A plot that cannot be drawn as asked (exit status 2)."""


def read_results(directory: str | Path) -> tuple[list[str], list[str], list[dict[str, str]]]:
    """(axes, columns, rows) of a sweep's results.csv; the axes are the columns before ``seed``."""
    path = Path(directory) / RESULTS
    try:
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            columns = list(reader.fieldnames or [])
    except OSError as exc:
        raise PlotError(f"cannot read {path}: {exc.strerror or exc}") from None
    if "seed" not in columns:
        raise PlotError(f"{path} is not a sweep's results table (no seed column)")
    return columns[: columns.index("seed")], columns, rows


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def plot_results(directory: str | Path, x: str, y: str, hue: str | None = None, output: str | Path | None = None):
    """Draw ``y`` against ``x`` (and ``hue``) from ``directory``'s results.csv; returns the image's path."""
    from matplotlib.figure import Figure

    from fibrillar.figures import save

    axes, columns, rows = read_results(directory)
    for name, what in ((x, "--x"), (y, "--y"), (hue, "--hue")):
        if name is not None and name not in columns:
            raise PlotError(f"{what} {name!r} is not a column of results.csv (columns: {', '.join(columns)})")
    others = [a for a in axes if a not in (x, hue) and len({r[a] for r in rows}) > 1]
    facets = list(dict.fromkeys(tuple(r[a] for a in others) for r in rows))
    if len(facets) > MAX_PANELS:
        raise PlotError(f"{len(facets)} panels: {', '.join(others)} also vary; put one on --hue, or sweep fewer values")
    scale, unit = (1e9, " (nN)") if y in FORCES else (1.0, "")
    numeric_x = all(_number(r[x]) is not None for r in rows)
    x_order = (
        sorted({r[x] for r in rows}, key=lambda v: float(v)) if numeric_x else list(dict.fromkeys(r[x] for r in rows))
    )
    position = {v: (float(v) if numeric_x else i) for i, v in enumerate(x_order)}
    hues = list(dict.fromkeys(r[hue] for r in rows)) if hue else [None]
    ncols = min(3, len(facets))
    nrows = math.ceil(len(facets) / ncols)
    fig = Figure(figsize=(4.8 * ncols, 3.6 * nrows), layout="constrained")
    panels = fig.subplots(nrows, ncols, squeeze=False).ravel()
    failed = sum(1 for r in rows if r["status"].startswith("error"))
    bounded = 0
    for panel, facet in zip(panels, facets, strict=False):
        mine = [r for r in rows if tuple(r[a] for a in others) == facet]
        for h in hues:
            series = [r for r in mine if hue is None or r[hue] == h]
            xs, means, spreads = [], [], []
            for v in x_order:
                numbers = [
                    _number(r[y]) for r in series if r[x] == v and r["status"] == "ok" and r["hit_bound"] != "true"
                ]
                good = [g for g in numbers if g is not None]
                if good:
                    xs.append(position[v])
                    means.append(np.mean(good) * scale)
                    spreads.append(np.std(good) * scale)
            label = None if h is None else f"{hue} = {h}"
            if xs:
                panel.errorbar(xs, means, yerr=spreads, marker="o", ms=4, capsize=3, label=label)
            hit = [(position[r[x]], _number(r[y])) for r in series if r["status"] == "ok" and r["hit_bound"] == "true"]
            hit = [(a, b * scale) for a, b in hit if b is not None]
            bounded += len(hit)
            if hit:
                panel.plot(
                    *zip(*hit, strict=True), "x", color="red", ms=7, label="hit a bound" if h == hues[0] else None
                )
        panel.set_xlabel(x)
        panel.set_ylabel(y + unit)
        if not numeric_x:
            panel.set_xticks(range(len(x_order)), x_order, rotation=20)
        if others:
            panel.set_title(", ".join(f"{a} = {v}" for a, v in zip(others, facet, strict=True)), fontsize=9)
        if hue or bounded:
            panel.legend(fontsize=8)
        panel.axhline(0.0, color="0.7", lw=0.6)
    for panel in panels[len(facets) :]:
        panel.set_visible(False)
    seeds = len({r["seed"] for r in rows})
    note = f"mean ± s.d. over {seeds} seed{'s' if seeds != 1 else ''}"
    if failed:
        note += f"; {failed} failed runs left out"
    if bounded:
        note += f"; {bounded} runs that hit a bound drawn as crosses, not averaged"
    fig.suptitle(note, fontsize=9)
    if output is None:
        output = Path(directory) / f"{y}-vs-{x}{'-by-' + hue if hue else ''}.png"
    return save(fig, Path(output))
