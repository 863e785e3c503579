"""What accuracy costs in time, for any scene: ``fibrillar accuracy SCENE -o DIR``.

The scene is run on a ladder of steps i (for the paper's scheme, with its surface spacing e = i / 2,
the paper's own ratio of 10 to 5 nm), by each scheme, and every run is
compared with a reference: the continuous scheme at a step finer than any
on the ladder (the scene's step / ``REFINE``). The error of a value v is ``|v - v_ref| / s``,
relative to the scale ``s = max(|v_ref|, FLOOR * max adhesion_ref)``, so that a drag mean near zero
is not divided by nothing. Runs are one at a time, in this process, so that their wall times are
comparable (runs in parallel on a shared machine would measure each other). The reference and every
run use the same fibres (``--fibres N`` runs every one of them with an array of N, drawn from the same seed).
"""

from __future__ import annotations

import csv
import io
import math
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from fibrillar.engine.numerics import hit_bound
from fibrillar.engine.select import simulate
from fibrillar.scene.files import dump_scene, scene_from_dict
from fibrillar.scene.models import Scene
from fibrillar.studies.files import atomic_write

#: the values compared
METRICS = ("max_adhesion", "mean_normal_drag", "mean_shear_drag")
#: the ladder, as multiples of the scene's step
LADDER = (8.0, 4.0, 2.0, 1.0, 0.5, 0.25)
QUICK_LADDER = (8.0, 4.0, 2.0, 1.0)
#: the reference's step is the scene's divided by this
REFINE = 16.0
#: the paper's scheme is run only at steps no finer than this multiple (its grid of e = i/2 grows as 1/i^2)
PAPER_FINEST = 1.0
#: error scale floor, as a fraction of the reference's max adhesion
FLOOR = 1e-3


@dataclass(frozen=True)
class Config:
    scheme: str  #: "continuous" or "paper"
    engine: str  #: "compiled" (or "python": the same rules, uncompiled)
    step: float  #: i, m
    spacing: float | None  #: e, m (the paper's scheme)

    @property
    def curve(self) -> str:
        return f"{self.scheme}, {self.engine}"


def ladder(scene: Scene, quick: bool = False) -> list[Config]:
    """Every configuration to run, coarse to fine within each curve."""
    base = scene.numerics.step
    steps = [base * f for f in (QUICK_LADDER if quick else LADDER)]
    out = [Config("continuous", "compiled", i, None) for i in steps]
    out += [Config("paper", "compiled", i, i / 2) for i in steps if i >= base * PAPER_FINEST * (1 - 1e-9)]
    return out


def variant(scene: Scene, config: Config, fibres: int | None) -> Scene:
    data = tomllib.loads(dump_scene(scene))
    numerics = data.setdefault("numerics", {})
    numerics.update({"scheme": config.scheme, "engine": config.engine, "step": config.step})
    if config.spacing is not None:
        numerics["surface_spacing"] = config.spacing
    if fibres is not None:
        data["array"]["count"] = fibres
    data["output"] = {"events": "none"}
    return scene_from_dict(data, source="accuracy variant")


def _errors(summary: dict, reference: dict) -> dict[str, float | None]:
    scale_floor = FLOOR * abs(reference["max_adhesion"] or 0.0)
    out: dict[str, float | None] = {}
    for key in METRICS:
        v, ref = summary.get(key), reference.get(key)
        if v is None or ref is None:
            out[key] = None
            continue
        scale = max(abs(ref), scale_floor)
        out[key] = abs(v - ref) / scale if scale > 0 else 0.0
    return out


COLUMNS = (
    "scheme",
    "engine",
    "step",
    "surface_spacing",
    "default",
    "reference",
    "wall_time_s",
    "hit_bound",
    *METRICS,
    *(f"error_{m}" for m in METRICS),
)


def run_accuracy(
    scene: Scene,
    directory: str | Path,
    fibres: int | None = None,
    quick: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Run the ladder and the reference; write accuracy.csv and accuracy.png; returns the folder."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    configs = ladder(scene, quick)
    ref_config = Config("continuous", "compiled", scene.numerics.step / REFINE, None)
    total = len(configs) + 1
    if progress:
        progress(0, total)
    rows = []
    for n, config in enumerate([ref_config, *configs]):
        started = time.perf_counter()
        summary = simulate(variant(scene, config, fibres)).summary
        wall = time.perf_counter() - started
        if n == 0:
            reference = summary
        errors = _errors(summary, reference)
        rows.append(
            {
                "scheme": config.scheme,
                "engine": config.engine,
                "step": config.step,
                "surface_spacing": config.spacing,
                "default": math.isclose(config.step, scene.numerics.step) and n > 0,
                "reference": n == 0,
                "wall_time_s": wall,
                "hit_bound": hit_bound(summary["diagnostics"]),
                **{m: summary[m] for m in METRICS},
                **{f"error_{m}": errors[m] for m in METRICS},
            }
        )
        atomic_write(directory / "accuracy.csv", _csv(rows))  # as it goes
        if progress:
            progress(n + 1, total)
    draw(rows, directory / "accuracy.png", title=_title(scene, fibres, reference))
    return directory


def _title(scene: Scene, fibres: int | None, reference: dict) -> str:
    count = fibres or scene.array.count
    return (
        f"{count} fibres, {scene.tip.law} tips, {scene.surface.kind}; reference: continuous, compiled, "
        f"i = {scene.numerics.step / REFINE * 1e9:g} nm (max adhesion {reference['max_adhesion'] * 1e9:.4g} nN)"
    )


def _cell(value) -> str:
    if value is None:
        return ""
    return repr(value) if isinstance(value, float) else str(value)


def _csv(rows: list[dict]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow(
            ["" if row[c] is None else (repr(row[c]) if isinstance(row[c], float) else row[c]) for c in COLUMNS]
        )
    return out.getvalue()


def draw(rows: list[dict], path: Path, title: str = "") -> Path:
    """Error against wall time, log axes, one panel per value, one curve per scheme and engine; the
    scene's own step ringed; runs that hit a bound crossed."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    from fibrillar.figures import save

    fig = Figure(figsize=(13, 4.2), layout="constrained")
    panels = fig.subplots(1, len(METRICS))
    curves = list(dict.fromkeys((r["scheme"], r["engine"]) for r in rows if not r["reference"]))
    for panel, metric in zip(panels, METRICS, strict=True):
        for scheme, engine in curves:
            mine = [r for r in rows if (r["scheme"], r["engine"]) == (scheme, engine) and not r["reference"]]
            pts = [(r["wall_time_s"], r[f"error_{metric}"], r) for r in mine if r[f"error_{metric}"] is not None]
            if not pts:
                continue
            # an exact match (error 0) is drawn at the bottom of the axis, not lost off a log scale
            shown = [(w, max(e, 1e-12), r) for w, e, r in pts]
            (line,) = panel.loglog(
                [w for w, _, _ in shown], [e for _, e, _ in shown], "o-", ms=4, label=f"{scheme}, {engine}"
            )
            for w, e, r in shown:
                panel.annotate(f"{r['step'] * 1e9:g}", (w, e), fontsize=6, xytext=(3, 3), textcoords="offset points")
                if r["default"]:
                    panel.plot([w], [e], "o", ms=11, mfc="none", color=line.get_color())
                if r["hit_bound"]:
                    panel.plot([w], [e], "x", ms=9, color="red")
        panel.xaxis.set_minor_formatter(NullFormatter())  # a run's times span less than a decade: labels overlap
        panel.set_xlabel("wall time (s)")
        panel.set_ylabel(f"relative error, {metric}")
        panel.grid(True, which="both", lw=0.3, alpha=0.5)
    panels[0].legend(fontsize=8, title="labels: step i (nm); ringed: the scene's step", title_fontsize=7)
    fig.suptitle(title, fontsize=9)
    return save(fig, path)
