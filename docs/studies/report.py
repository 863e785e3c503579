"""The tables of docs/validation.md ("Readings", "The paper's scheme") from the studies' results.

    python docs/studies/report.py readings READINGS_DIR        # readings-sphere.toml or readings-sinusoid.toml
    python docs/studies/report.py scheme PAPER_DIR SCHEME_DIR  # paper-scheme-*.toml against fibrillar paper's

Means over the seeds, ± one standard deviation. Runs that hit a bound (hit_bound: in the paper's
scheme, a slide stopped oscillating between two grid points, which is that scheme's own behaviour) are
averaged in here, marked † and counted in the last column: the readings ask what a reading gives,
bounds and all. Forces in nN, a mean normal force compressive > 0.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from fibrillar.studies.plot import read_results

NANO = 1e9


def _pm(values: list[float], scale: float = NANO, digits: int = 0) -> str:
    if not values:
        return "n/a"
    m, s = float(np.mean(values)) * scale, float(np.std(values)) * scale
    return f"{m:.{digits}f} ± {s:.{digits}f}"


def _law(row: dict) -> str:
    tip = json.loads(row["tip"])
    extra = ", ".join(f"{k} {v}" for k, v in sorted(tip.items()) if k != "law")
    return tip["law"] + (f" ({extra})" if extra else "")


def readings(directory: Path) -> str:
    axes, _, rows = read_results(directory)
    where = [a for a in axes if a not in ("label", "tip", "path", "numerics", "effects")]
    key = where[0]  # the one varied scene key: array.angle_deg or surface
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["label"], _law(r), r[key])].append(r)
    points = list(dict.fromkeys(r[key] for r in rows))
    lines = []
    for metric, digits, scale in (
        ("max_adhesion", 0, NANO),
        ("mean_normal_drag", 0, NANO),
        ("mean_shear_drag", 0, NANO),
        ("pulloff_angle_deg", 1, 1.0),
    ):
        lines += [f"\n**{metric}** ({'deg' if scale == 1.0 else 'nN'}) by {key}\n"]
        lines += ["| reading | tip | " + " | ".join(_point(p) for p in points) + " | bound hit |"]
        lines += ["| --- | --- |" + " ---: |" * len(points) + " ---: |"]
        for label, law in dict.fromkeys((g[0], g[1]) for g in groups):
            cells, bounded = [], 0
            for p in points:
                members = groups[(label, law, p)]
                good = [r for r in members if r["status"] == "ok"]
                hit = sum(r["hit_bound"] == "true" for r in members)
                bounded += hit
                vals = [float(r[metric]) for r in good if r[metric] not in ("", None)]
                cells.append(_pm(vals, scale, digits) + (" †" if hit else ""))
            lines.append(f"| {label} | {law} | " + " | ".join(cells) + f" | {bounded} |")
    # Kendall over JKR max adhesion, seed by seed: within a reading that has both tips, else the
    # reading's one tip against our other
    lines += [f"\n**Kendall / JKR max adhesion** by {key} (seed by seed; a reading of one tip against our other)\n"]
    lines += ["| reading | " + " | ".join(_point(p) for p in points) + " |", "| --- |" + " ---: |" * len(points)]
    for label in dict.fromkeys(g[0] for g in groups):
        laws = list(dict.fromkeys(g[1] for g in groups if g[0] == label))
        kendall = next((law for law in laws if law.startswith("kendall")), None)
        jkr = next((law for law in laws if law.startswith("jkr")), None)
        for k_law, j_law in ([(kendall, jkr)] if kendall and jkr else [(kendall, "jkr")] if kendall else
                             [("kendall", j) for j in laws]):  # fmt: skip
            k_label = label if k_law in laws else "ours"
            j_label = label if j_law in laws else "ours"
            cells = []
            for p in points:
                ks = _by_seed(groups.get((k_label, k_law, p), []))
                js = _by_seed(groups.get((j_label, j_law, p), []))
                cells.append(_pm([ks[s] / js[s] for s in ks if s in js and js[s] > 0], 1.0, 2))
            name = label if k_label == j_label else f"{label} ({k_law if k_label == label else j_law})"
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _by_seed(members: list[dict]) -> dict[str, float]:
    """Max adhesion by seed, of the runs that finished (those that hit a bound included: see readings)."""
    return {r["seed"]: float(r["max_adhesion"]) for r in members if r["status"] == "ok"}


def _point(p: str) -> str:
    if p.startswith("{"):
        d = json.loads(p)
        return f"A {d['amplitude'] * 1e6:g}, λ {d['wavelength'] * 1e6:g} µm"
    return f"{float(p):g}"


def scheme(paper_dir: Path, scheme_dir: Path) -> str:
    """The paper's scheme against the continuous one, point by point (seed 1 of both)."""
    axes, _, ours = read_results(paper_dir)
    _, _, theirs = read_results(scheme_dir)
    index = {tuple(r[a] for a in axes): r for r in ours if r["seed"] == "1"}
    lines = []
    pairs = []
    for r in theirs:
        o = index.get(tuple(r[a] for a in axes))
        if o is None or r["status"] != "ok" or o["status"] != "ok":
            continue
        pairs.append((r, o))
    for law in ("jkr", "kendall"):
        mine = [(r, o) for r, o in pairs if r["tip.law"] == law]
        if not mine:
            continue
        ratio = [float(r["max_adhesion"]) / float(o["max_adhesion"]) for r, o in mine if float(o["max_adhesion"]) > 0]
        sign = sum((float(r["mean_normal_drag"]) > 0) != (float(o["mean_normal_drag"]) > 0) for r, o in mine)
        osc = [int(r.get("diagnostics.paper_oscillations") or 0) for r, _ in mine]
        lines.append(
            f"| {law} | {len(mine)} | {np.median(ratio):.3f} | {min(ratio):.3f}–{max(ratio):.3f} | "
            f"{sign} of {len(mine)} | {int(np.median(osc))} |"
        )
    # the comparison between the laws, point by point, in each scheme
    k_over_j = []
    rest = [a for a in axes if a != "tip.law"]
    for scheme_rows, name in ((ours, "continuous"), (theirs, "paper's")):
        table = {
            (r["tip.law"], *(r[a] for a in rest)): r for r in scheme_rows if r["seed"] == "1" and r["status"] == "ok"
        }
        ratios = []
        for key, r in table.items():
            if key[0] != "kendall":
                continue
            j = table.get(("jkr", *key[1:]))
            if j and float(j["max_adhesion"]) > 0:
                ratios.append(float(r["max_adhesion"]) / float(j["max_adhesion"]))
        if ratios:
            k_over_j.append(
                f"| {name} | {len(ratios)} | {np.median(ratios):.2f} | {min(ratios):.2f}–{max(ratios):.2f} | "
                f"{sum(x > 2.5 for x in ratios)} |"
            )
    head = [
        "| tip | points | median max adhesion, paper's / continuous | range | drag mean of the other sign "
        "| median oscillations stopped |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    head2 = ["", "| scheme | points | median Kendall / JKR max adhesion | range | points above 2.5 |",
             "| --- | ---: | ---: | ---: | ---: |"]  # fmt: skip
    # point by point: the ratio and the drag means in both schemes
    index_theirs = {tuple(r[a] for a in axes): r for r in theirs if r["status"] == "ok"}
    points = list(dict.fromkeys(tuple(r[a] for a in rest) for r in theirs))
    detail = [
        "",
        "| " + " | ".join(rest) + " | K/J continuous | K/J paper's | JKR drag mean, continuous / paper's "
        "| Kendall drag mean, continuous / paper's |",
        "| " + " --- |" * len(rest) + " ---: | ---: | ---: | ---: |",
    ]
    for pt in points:
        cells = []
        for source in (index, index_theirs):
            k, j = source.get(("kendall", *pt)), source.get(("jkr", *pt))
            ok = k and j and float(j["max_adhesion"]) > 0
            cells.append(f"{float(k['max_adhesion']) / float(j['max_adhesion']):.2f}" if ok else "n/a")
        for law in ("jkr", "kendall"):
            a, b = index.get((law, *pt)), index_theirs.get((law, *pt))
            cells.append(" / ".join(f"{float(r['mean_normal_drag']) * NANO:+.0f}" if r else "n/a" for r in (a, b)))
        detail.append("| " + " | ".join(_point(v) for v in pt) + " | " + " | ".join(cells) + " |")
    return "\n".join(head + lines + head2 + k_over_j + detail) + "\n"


if __name__ == "__main__":
    what = sys.argv[1]
    if what == "readings":
        print(readings(Path(sys.argv[2])))
    elif what == "scheme":
        print(scheme(Path(sys.argv[2]), Path(sys.argv[3])))
    else:
        raise SystemExit(__doc__)
