"""Every claim of the paper's results (Gillies & Fearing 2014, sections 6 and 7), checked against the
studies of ``fibrillar paper``: ``DIR/claims.md`` and ``DIR/claims.csv``.

Each claim is the paper's statement, the test we read it as (the paper's words made into a
comparison of numbers; the thresholds are ours, stated in the test's text), our numbers (means over
the seeds, with the spread where it decides), and a verdict: ``reproduced``, ``not reproduced``, or
``not on this grid`` when the study lacks the points a claim needs (``--quick``). Runs that hit a
bound (``hit_bound``) are left out of every mean, as in the figures, and counted. Forces follow the
summaries' signs: max adhesion is the tension's magnitude, a mean normal force is compressive > 0.
``docs/validation.md`` gives the table for the full grid and the readings that could explain each
claim not reproduced.
"""

from __future__ import annotations

import csv
import functools
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fibrillar.studies.plot import read_results

NANO = 1e9
MICRO = 1e6
#: "barely changes", "not significant", "near zero", "levels off", "converges": at most this fraction
SMALL = 0.25
#: "an order of magnitude": a ratio of at least this
ORDER = 5.0
LAWS = ("jkr", "kendall")


@dataclass(frozen=True)
class Claim:
    number: str  #: "6.2": figure, then the claim's place among that figure's
    paper: str  #: what the paper says
    test: str  #: how we read it as numbers
    ours: str  #: what we find
    verdict: str  #: "reproduced", "not reproduced" or "not on this grid"


class Study:
    """One sweep's results: means and spreads over seeds at given values of its keys."""

    def __init__(self, directory: Path) -> None:
        _, _, self.rows = read_results(directory)
        self.bounded = sum(r["hit_bound"] == "true" for r in self.rows)

    def values(self, key: str) -> list[float]:
        return sorted({float(r[key]) for r in self.rows})

    def runs(self, metric: str, **where) -> list[float]:
        """The metric of every good run (finished, no bound hit) at these values (keys with ``.`` as ``__``)."""
        where = {k.replace("__", "."): v for k, v in where.items()}
        out = []
        for r in self.rows:
            if r["status"] != "ok" or r["hit_bound"] == "true" or r.get(metric) in ("", None):
                continue
            if all((r[k] == v) if isinstance(v, str) else math.isclose(float(r[k]), v) for k, v in where.items()):
                out.append(float(r[metric]))
        return out

    def mean(self, metric: str, **where) -> float:
        v = self.runs(metric, **where)
        return float(np.mean(v)) if v else math.nan

    def spread(self, metric: str, **where) -> float:
        v = self.runs(metric, **where)
        return float(np.std(v)) if v else math.nan


def _nn(v: float) -> str:
    return "n/a" if math.isnan(v) else f"{v * NANO:.0f}"


def _pm(study: Study, metric: str, **where) -> str:
    m, s = study.mean(metric, **where), study.spread(metric, **where)
    return "n/a" if math.isnan(m) else f"{m * NANO:.0f} ± {s * NANO:.0f}"


def _absent(number: str, paper: str) -> Claim:
    return Claim(number, paper, "", "the study lacks the points this needs", "not on this grid")


def _verdict(ok: bool) -> str:
    return "reproduced" if ok else "not reproduced"


def _range(values) -> str:
    values = [v for v in values if not math.isnan(v)]
    return f"{min(values):.2g}–{max(values):.2g}" if values else "n/a"


def _points(points: list[tuple[float, float]], most: int = 12) -> str:
    """(A, lambda) pairs in um, the first ``most`` of them."""
    text = ", ".join(f"({a * MICRO:g}, {w * MICRO:g})" for a, w in points[:most])
    return text + (" ..." if len(points) > most else "")


def _ratio(x: float, y: float) -> float:
    return x / y if y and not math.isnan(y) else math.nan


def _relative_range(values: list[float], scale: float) -> float:
    values = [v for v in values if not math.isnan(v)]
    return _ratio(max(values) - min(values), scale) if values else math.nan


# -- the sphere (figures 5 to 8) ------------------------------------------------------------------


def _figure5(directory: Path) -> list[Claim]:
    """From the two traces figure 5 draws (the step-end forces of each row)."""
    out = []
    stats = {}
    for law in ("kendall", "jkr"):
        path = directory / f"fig5-{law}-trace.csv"
        if not path.exists():
            return [_absent("5.1", "Loading is compressive and the drag tensile."),
                    _absent("5.2", "Maximum tension: spatulas in the drag, hemispheres in the pull.")]  # fmt: skip
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
        normal = {ph: np.array([float(r["normal_force"]) for r in rows if r["phase"] == ph]) for ph in ("load", "drag")}
        load = normal["load"][normal["load"] != 0]
        tension = [-float(r["normal_force"]) for r in rows]
        k = int(np.argmax(tension))
        stats[law] = (float(np.mean(load)) if load.size else math.nan, float(np.mean(normal["drag"])), rows[k]["phase"])
    ok = all(s[0] > 0 and s[1] < 0 for s in stats.values())
    out.append(Claim(
        "5.1",
        "Loading is compressive and the drag tensile, for both tips (theta0 = 51 deg, Delta = 2 um).",
        "mean normal force while loading (over steps in contact) > 0, mean during the drag < 0",
        "; ".join(f"{law}: loading {_nn(s[0])} nN, drag {_nn(s[1])} nN" for law, s in stats.items()),
        _verdict(ok),
    ))  # fmt: skip
    ok = stats["kendall"][2] == "drag" and stats["jkr"][2] == "unload"
    out.append(Claim(
        "5.2",
        "The spatulas' maximum tension comes during the drag; the hemispheres' during the pull.",
        "phase of the largest tension in the trace",
        f"kendall: {stats['kendall'][2]}; jkr: {stats['jkr'][2]}",
        _verdict(ok),
    ))  # fmt: skip
    return out


def _figures67(sphere: Study) -> list[Claim]:
    angles, deltas = sphere.values("array.angle_deg"), sphere.values("path.indentation")
    out = []

    def at(metric: str, law: str, angle: float, delta: float) -> float:
        return sphere.mean(metric, tip__law=law, array__angle_deg=angle, path__indentation=delta)

    def span(metric, law, a):
        """How much ``metric`` varies over Delta at theta0 = a, as a fraction of the max adhesion at the
        smallest Delta."""
        return _relative_range([at(metric, law, a, d) for d in deltas], at("max_adhesion", law, a, deltas[0]))

    # 6.1 near-vertical fibres: the lowest tension
    lowest = {d: min(angles, key=functools.partial(at, "max_adhesion", "jkr", delta=d)) for d in deltas}
    out.append(Claim(
        "6.1",
        "Hemispheres: nearly vertical fibres give the lowest tension.",
        "at every Delta, the largest theta0 has the lowest max adhesion",
        "lowest max adhesion at theta0 = " + ", ".join(f"{lowest[d]:g}" for d in deltas)
        + " deg for Delta = " + ", ".join(f"{d * MICRO:g}" for d in deltas) + " um",
        _verdict(all(a == max(angles) for a in lowest.values())),
    ))  # fmt: skip
    # 6.2 Delta barely changes the max tension, but changes the mean
    spans = [span("max_adhesion", "jkr", a) for a in angles]
    means = [span("mean_normal_drag", "jkr", a) for a in angles]
    ok = len(deltas) > 1 and max(spans) <= SMALL and min(means) > max(spans)
    out.append(Claim(
        "6.2",
        "Hemispheres: indentation has little effect on the maximum tension, but changes the mean during the drag.",
        f"at every theta0, max adhesion over Delta spans at most {SMALL:g} of its value at the smallest Delta, "
        "and the drag mean spans more (on the same scale)",
        f"max adhesion spans {_range(spans)}; drag mean spans {_range(means)}",
        _verdict(ok) if len(deltas) > 1 else "not on this grid",
    ))  # fmt: skip
    # 6.3 only Delta = 2 um is tensile during the drag
    tensile = {d: [a for a in angles if at("mean_normal_drag", "jkr", a, d) < 0] for d in deltas}
    has2 = any(math.isclose(d, 2e-6) for d in deltas)
    ok = all((len(tensile[d]) == len(angles)) if math.isclose(d, 2e-6) else not tensile[d] for d in deltas)
    out.append(Claim(
        "6.3",
        "Hemispheres: only Delta = 2 um gives a tensile mean during the drag.",
        "drag mean < 0 at every theta0 for Delta = 2 um, >= 0 at every theta0 for deeper",
        "; ".join(f"Delta {d * MICRO:g} um: tensile at {len(tensile[d])} of {len(angles)} angles"
                  + (f" ({', '.join(f'{a:g}' for a in tensile[d])})" if 0 < len(tensile[d]) < len(angles) else "")
                  for d in deltas),
        _verdict(ok) if has2 and len(deltas) > 1 else "not on this grid",
    ))  # fmt: skip

    # 6.4 deeper: more compressive, more friction
    def rising(metric, law, a):
        v = [at(metric, law, a, d) for d in deltas]
        return all(y > x for x, y in zip(v, v[1:], strict=False))

    comp = [a for a in angles if rising("mean_normal_drag", "jkr", a)]
    fric = [a for a in angles if rising("mean_shear_drag", "jkr", a)]
    out.append(Claim(
        "6.4",
        "Hemispheres: deeper indentation is monotonically more compressive during the drag, with more friction.",
        "drag mean normal and drag mean shear both rise with Delta at every theta0",
        f"normal rises at {len(comp)} of {len(angles)} angles, shear at {len(fric)} of {len(angles)}",
        _verdict(len(comp) == len(fric) == len(angles)) if len(deltas) > 1 else "not on this grid",
    ))  # fmt: skip
    # 7.1 Kendall: Delta not significant for normal forces
    spans = [span("max_adhesion", "kendall", a) for a in angles]
    means = [span("mean_normal_drag", "kendall", a) for a in angles]
    out.append(Claim(
        "7.1",
        "Spatulas: indentation is not a significant factor for the maximum or the mean normal force.",
        f"at every theta0, max adhesion and drag mean normal over Delta span at most {SMALL:g} of the max adhesion",
        f"max adhesion spans {_range(spans)}; drag mean spans {_range(means)}",
        _verdict(max(spans + means) <= SMALL) if len(deltas) > 1 else "not on this grid",
    ))  # fmt: skip
    fric = [a for a in angles if rising("mean_shear_drag", "kendall", a)]
    peak = [a for a in angles if rising("shear_at_max_adhesion", "kendall", a)]
    out.append(Claim(
        "7.2",
        "Spatulas: the shear load increases with indentation.",
        "drag mean shear rises with Delta at every theta0 (and the shear at max adhesion, reported)",
        f"drag shear rises at {len(fric)} of {len(angles)} angles; "
        f"shear at max adhesion at {len(peak)} of {len(angles)}",
        _verdict(len(fric) == len(angles)) if len(deltas) > 1 else "not on this grid",
    ))  # fmt: skip
    compressive = {d: [a for a in angles if at("mean_normal_drag", "kendall", a, d) > 0] for d in deltas}
    ok = all(all((a > 60) == (a in compressive[d]) for a in angles) for d in deltas)
    out.append(Claim(
        "7.3",
        "Spatulas: the mean during the drag turns from tensile to compressive above about 60 deg.",
        "drag mean normal < 0 below 60 deg and > 0 above, at every Delta",
        "; ".join(f"Delta {d * MICRO:g} um: compressive at "
                  + (", ".join(f"{a:g}" for a in compressive[d]) if compressive[d] else "no angle") for d in deltas),
        _verdict(ok),
    ))  # fmt: skip
    return out


def _figure8(sphere: Study) -> list[Claim]:
    angles = sphere.values("array.angle_deg")
    deltas = sphere.values("path.indentation")
    delta = min(deltas, key=lambda d: abs(d - 3e-6))
    if not math.isclose(delta, 3e-6):
        return [_absent("8", "Figure 8 compares the tips at Delta = 3 um.")]
    out = []

    def ratios(metric):
        """Kendall / JKR per angle: (mean, spread) over seeds paired by seed."""
        res = []
        for a in angles:
            k = sphere.runs(metric, tip__law="kendall", array__angle_deg=a, path__indentation=delta)
            j = sphere.runs(metric, tip__law="jkr", array__angle_deg=a, path__indentation=delta)
            r = [x / y for x, y in zip(k, j, strict=False) if y != 0]
            res.append((float(np.mean(r)), float(np.std(r))) if r else (math.nan, math.nan))
        return res

    def listing(rs):
        return ", ".join(f"{a:g}: {m:.2f}±{s:.2f}" for a, (m, s) in zip(angles, rs, strict=True))

    adh = ratios("max_adhesion")
    out.append(Claim(
        "8.1",
        "At Delta = 3 um spatulas give more than 2.5 times the maximum adhesion of hemispheres, at every angle.",
        "Kendall / JKR max adhesion > 2.5 at every theta0 (ratio per seed, mean ± s.d.)",
        "ratio by theta0 (deg): " + listing(adh),
        _verdict(all(m > 2.5 for m, _ in adh)),
    ))  # fmt: skip
    shear = ratios("shear_at_max_adhesion")
    out.append(Claim(
        "8.2",
        "... and about five times the shear, the largest difference for nearly vertical fibres.",
        "Kendall / JKR shear at max adhesion between 2.5 and 10, largest at the largest theta0",
        "ratio by theta0 (deg): " + listing(shear),
        _verdict(all(2.5 <= m <= 10 for m, _ in shear) and max(shear)[0] == shear[-1][0]),
    ))  # fmt: skip

    def mean(law, a):
        return sphere.mean("mean_normal_drag", tip__law=law, array__angle_deg=a, path__indentation=delta)

    k_t = [a for a in angles if mean("kendall", a) < 0]
    j_c = [a for a in angles if mean("jkr", a) > 0]
    top = max(angles)
    ok = set(j_c) == set(angles) and {a for a in angles if a < 60} <= set(k_t) and mean("kendall", top) > 0
    out.append(Claim(
        "8.3",
        "During the drag spatulas pull (tensile mean) and hemispheres push (compressive); near vertical both push.",
        "Kendall drag mean < 0 at every theta0 below 60 deg (7.3) and > 0 at the largest; JKR > 0 at every theta0",
        f"Kendall tensile at {', '.join(f'{a:g}' for a in k_t) or 'no angle'}; "
        f"JKR compressive at {', '.join(f'{a:g}' for a in j_c) or 'no angle'} deg "
        f"(JKR drag means {', '.join(_nn(mean('jkr', a)) for a in angles)} nN)",
        _verdict(ok),
    ))  # fmt: skip
    low = min(angles)
    k_s = sphere.mean("mean_shear_drag", tip__law="kendall", array__angle_deg=low, path__indentation=delta)
    j_s = sphere.mean("mean_shear_drag", tip__law="jkr", array__angle_deg=low, path__indentation=delta)
    out.append(Claim(
        "8.4",
        "Spatulas carry much larger shear during the drag at low angles.",
        f"Kendall / JKR drag mean shear at theta0 = {low:g} deg > 2",
        f"{_nn(k_s)} / {_nn(j_s)} nN = {_ratio(k_s, j_s):.2f}",
        _verdict(_ratio(k_s, j_s) > 2),
    ))  # fmt: skip
    pulls = {
        law: [
            sphere.mean("pulloff_angle_deg", tip__law=law, array__angle_deg=a, path__indentation=delta) for a in angles
        ]
        for law in LAWS
    }
    bands = {"jkr": (25, 37), "kendall": (15, 25)}
    for n, law in ((5, "jkr"), (6, "kendall")):
        lo, hi = bands[law]
        out.append(Claim(
            f"8.{n}",
            f"The force angle at maximum pull-off is {lo}-{hi} deg for {law}.",
            f"pull-off angle (atan of shear over normal at max adhesion) within {lo}-{hi} deg at every theta0 (±1 deg)",
            f"{_range(pulls[law])} deg",
            _verdict(all(lo - 1 <= v <= hi + 1 for v in pulls[law])),
        ))  # fmt: skip
    return out


# -- sinusoids (figures 9 and 10) -----------------------------------------------------------------


def _figures910(sine: Study, flat: Study) -> list[Claim]:
    amps, waves = sine.values("surface.amplitude"), sine.values("surface.wavelength")
    out = []

    def at(metric, law, a, w):
        return sine.mean(metric, tip__law=law, surface__amplitude=a, surface__wavelength=w)

    def flat_of(metric, law):
        return flat.mean(metric, tip__law=law)

    have = lambda a, w: any(math.isclose(a, x) for x in amps) and any(math.isclose(w, x) for x in waves)  # noqa: E731
    if have(5e-6, 1e-6):
        metrics = ("max_adhesion", "mean_normal_drag", "mean_shear_drag")
        vals = {law: [at(m, law, 5e-6, 1e-6) for m in metrics] + [flat_of("max_adhesion", law)] for law in LAWS}
        ok = all(max(abs(v[0]), abs(v[1]), abs(v[2])) <= SMALL * v[3] for v in vals.values())
        out.append(Claim(
            "9.1",
            "On the roughest surface (A = 5 um, lambda = 1 um) forces drop to near zero.",
            f"max adhesion and both drag means at most {SMALL:g} of the flat surface's max adhesion, both tips",
            "; ".join(f"{law}: max adhesion {_nn(v[0])}, drag normal {_nn(v[1])}, drag shear {_nn(v[2])} nN "
                      f"(flat max adhesion {_nn(v[3])})" for law, v in vals.items()),
            _verdict(ok),
        ))  # fmt: skip
    else:
        out.append(_absent("9.1", "On the roughest surface (A = 5 um, lambda = 1 um) forces drop to near zero."))
    long = [w for w in waves if w >= 20e-6]
    if len(long) > 1:
        spans = {law: [_relative_range([at("max_adhesion", law, a, w) for w in long], flat_of("max_adhesion", law))
                       for a in amps] for law in LAWS}  # fmt: skip
        out.append(Claim(
            "9.2",
            "Above wavelengths of 20 um forces level off.",
            f"max adhesion over lambda >= 20 um spans at most {SMALL:g} of the flat's, at every A, both tips",
            "; ".join(f"{law}: spans {_range(v)}" for law, v in spans.items()),
            _verdict(max(spans["jkr"] + spans["kendall"]) <= SMALL),
        ))  # fmt: skip
    else:
        out.append(_absent("9.2", "Above wavelengths of 20 um forces level off."))
    tensile = [(a, w) for a in amps for w in waves if at("mean_normal_drag", "jkr", a, w) < 0]
    out.append(Claim(
        "9.3",
        "Hemispheres: the mean during the drag is compressive on every sinusoid (no frictional adhesion).",
        "JKR drag mean normal > 0 at every (A, lambda)",
        f"tensile at {len(tensile)} of {len(amps) * len(waves)} points"
        + (": " + _points(tensile) if tensile else ""),
        _verdict(not tensile),
    ))  # fmt: skip
    rough = [(at("max_adhesion", "jkr", a, w), a, w) for a in amps for w in waves if w <= 5e-6]
    rough = [r for r in rough if not math.isnan(r[0])]
    if rough:
        best = max(rough)
        f = flat_of("max_adhesion", "jkr")
        out.append(Claim(
            "9.4",
            "Hemispheres: maximum adhesion peaks higher on rougher surfaces (high amplitude, short wavelength).",
            "the largest JKR max adhesion at lambda <= 5 um exceeds the flat surface's",
            f"largest {_nn(best[0])} nN at A = {best[1] * MICRO:g}, lambda = {best[2] * MICRO:g} um; flat {_nn(f)} nN",
            _verdict(best[0] > f),
        ))  # fmt: skip
    else:
        out.append(_absent("9.4", "Hemispheres: maximum adhesion peaks higher on rougher surfaces."))
    ratios = [_ratio(at("max_adhesion", "kendall", a, w), at("max_adhesion", "jkr", a, w)) for a in amps for w in waves]
    ratios = [r for r in ratios if np.isfinite(r)]
    med = float(np.median(ratios)) if ratios else math.nan
    out.append(Claim(
        "10.1",
        "Spatulas give an order of magnitude larger forces than hemispheres on sinusoids.",
        f"median over (A, lambda) of Kendall / JKR max adhesion >= {ORDER:g}",
        f"median {med:.2f}, range {_range(ratios)}",
        _verdict(med >= ORDER),
    ))  # fmt: skip
    k_t = [(a, w) for a in amps for w in waves if at("mean_normal_drag", "kendall", a, w) < 0]
    f_k = flat_of("mean_normal_drag", "kendall")
    beyond = [(a, w) for a in amps for w in waves if at("mean_normal_drag", "kendall", a, w) < f_k]
    out.append(Claim(
        "10.2",
        "Spatulas: the mean during the drag is tensile on sinusoids, for some amplitudes more so than on a flat.",
        "Kendall drag mean normal < 0 at most points, and below the flat's at some",
        f"tensile at {len(k_t)} of {len(amps) * len(waves)}; "
        f"more tensile than the flat ({_nn(f_k)} nN) at {len(beyond)}",
        _verdict(len(k_t) > len(amps) * len(waves) / 2 and bool(beyond)),
    ))  # fmt: skip
    peaks = []
    for a in amps:
        v = [at("max_adhesion", "kendall", a, w) for w in waves]
        k = int(np.nanargmax(v)) if not all(math.isnan(x) for x in v) else -1
        peaks.append(waves[k] if 0 <= k < len(waves) - 1 else math.nan)  # a peak, not the long-wavelength end
    ok = all(not math.isnan(p) for p in peaks) and all(y >= x for x, y in zip(peaks, peaks[1:], strict=False))
    out.append(Claim(
        "10.3",
        "Spatulas: each amplitude shows a peak in adhesion at short wavelengths, moving to longer ones as A grows.",
        "for every A the largest Kendall max adhesion is at a lambda short of the longest, and that lambda does not "
        "fall as A grows",
        "peak lambda by A: " + ", ".join(f"{a * MICRO:g}: " + ("none" if math.isnan(p) else f"{p * MICRO:g}")
                                         for a, p in zip(amps, peaks, strict=True)) + " um",
        _verdict(ok),
    ))  # fmt: skip
    if have(5e-6, 1e-6):
        short = [w for w in waves if w < 5e-6]
        f = flat_of("max_adhesion", "kendall")
        v = [at("max_adhesion", "kendall", 5e-6, w) for w in short]
        out.append(Claim(
            "10.4",
            "Spatulas: adhesion drops to nearly zero for wavelengths under 5 um at A = 5 um.",
            f"Kendall max adhesion at A = 5 um, lambda < 5 um at most {SMALL:g} of the flat's",
            ", ".join(f"lambda {w * MICRO:g} um: {_nn(x)} nN" for w, x in zip(short, v, strict=True))
            + f" (flat {_nn(f)} nN)",
            _verdict(max(v) <= SMALL * f),
        ))  # fmt: skip
    else:
        out.append(_absent("10.4", "Spatulas: adhesion drops to nearly zero under 5 um wavelengths at A = 5 um."))
    longest = max(waves)
    gaps = {
        law: [_ratio(abs(at("max_adhesion", law, a, longest) - flat_of("max_adhesion", law)),
                     flat_of("max_adhesion", law)) for a in amps]
        for law in LAWS
    }  # fmt: skip
    out.append(Claim(
        "10.5",
        "As the wavelength grows, forces converge to the flat surface's.",
        f"max adhesion at the longest lambda ({longest * MICRO:g} um) within {SMALL:g} of the flat's, "
        "every A, both tips",
        "; ".join(f"{law}: off by {_range(v)}" for law, v in gaps.items()),
        _verdict(max(gaps["jkr"] + gaps["kendall"]) <= SMALL),
    ))  # fmt: skip
    return out


def check_claims(directory: str | Path) -> list[Claim]:
    """Every claim, from ``DIR/sphere``, ``DIR/sinusoid``, ``DIR/flat`` and figure 5's traces."""
    directory = Path(directory)
    sphere, sine, flat = (Study(directory / n) for n in ("sphere", "sinusoid", "flat"))
    return [*_figure5(directory), *_figures67(sphere), *_figure8(sphere), *_figures910(sine, flat)]


def claims_markdown(claims: list[Claim], note: str = "") -> str:
    lines = ["| # | the paper | our test | ours | verdict |", "| --- | --- | --- | --- | --- |"]
    for c in claims:
        lines.append(f"| {c.number} | {c.paper} | {c.test} | {c.ours} | **{c.verdict}** |")
    head = f"{note}\n\n" if note else ""
    return head + "\n".join(lines) + "\n"


def claims_csv(claims: list[Claim]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["number", "paper", "test", "ours", "verdict"])
    for c in claims:
        writer.writerow([c.number, c.paper, c.test, c.ours, c.verdict])
    return out.getvalue()


__all__ = ["Claim", "check_claims", "claims_markdown", "claims_csv"]
