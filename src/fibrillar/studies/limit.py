"""The array's limit surface: for each pull direction, the largest force it holds (``docs/model.md`` 9.17).

``fibrillar limit SCENE -o DIR --angles 0:180:10`` takes a protocol scene (``[path] kind = "protocol"``)
whose steps are the preload and drag (a last ``pull`` step, if any, is dropped), and for each pull angle
beta adds a force-controlled pull at beta until the array lets go. Each direction is one run of the sweep
machinery (:mod:`fibrillar.studies.runner`: in parallel, resumable, ``DIR/runs/<key>/``); then

- ``limit.csv``: ``pull_angle_deg, normal_force, shear_force, magnitude, fibres_attached_at_failure`` (the
  largest force held in that direction, N, with the trace's signs, and the tips still touching when it let go);
- ``limit.png``: the curve in (F_t, F_n) space (Fig. 3's axes) beside N times one tip's envelope;
- ``summary.json``: the critical angle and the largest tensile force, with every direction's row.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from fibrillar.plugins.registry import get_registry
from fibrillar.scene.files import SceneError, load_scene_data, scene_from_dict
from fibrillar.studies.files import atomic_write
from fibrillar.studies.sweep import RUN_OUTPUT, Point, Sweep, scene_key

COLUMNS = ("pull_angle_deg", "normal_force", "shear_force", "magnitude", "fibres_attached_at_failure")
#: how far a direction's pull goes before an array that still holds on is taken to slide (m): a pull along
#: the backing on a flat slides for ever (docs/model.md 9.17)
SLIDE = 5e-6
#: a tension below this fraction of the largest one is "no tension" (the critical angle's threshold)
NO_TENSION = 0.01
#: how each direction's pull loads the array (docs/model.md 9.16, 9.17): the first is the default
LOADINGS = ("guided", "dead")


class LimitUsageError(ValueError):
    """The command cannot run as asked (exit status 2)."""


def parse_angles(text: str) -> list[float]:
    """``start:stop:step`` (stop included when the steps reach it) or a comma list, deg, each in [0, 180]."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not step > 0 or stop < start:
                raise ValueError
            count = math.floor((stop - start) / step * (1 + 1e-12)) + 1
            angles = [start + k * step for k in range(count)]
        else:
            angles = [float(v) for v in text.split(",")]
    except ValueError:
        raise LimitUsageError(f"--angles must be start:stop:step (step > 0) or a comma list, got {text!r}") from None
    if not angles or not all(math.isfinite(a) and 0 <= a <= 180 for a in angles):
        raise LimitUsageError(f"--angles: every pull angle must lie in [0, 180] deg, got {text!r}")
    return sorted(set(angles))


def ldp_as_protocol(params, pull: bool = False) -> dict[str, Any]:
    """The ``[path]`` table of a protocol that moves the surface as an ldp path (docs/model.md 6) does, from its
    validated parameters: the same start, the approach at its angle and length, the drag (if any), and with
    ``pull`` its unloading at its angle and length, each under displacement control (docs/model.md 9.17)."""
    a = math.radians(params.approach_angle_deg)
    before = {"drag_start": 0.0, "drag_middle": 0.5, "drag_end": 1.0}[params.apex_at] * params.drag_distance
    steps: list[dict[str, Any]] = [
        {"move": "approach", "angle_deg": params.approach_angle_deg, "distance": params.load_distance}
    ]
    if params.drag_distance > 0:
        steps.append({"move": "drag", "distance": params.drag_distance})
    if pull:
        steps.append({"move": "pull", "angle_deg": params.unload_angle_deg, "distance":
                      params.unload_distance})  # fmt: skip
    return {
        "kind": "protocol",
        # the ldp path is loaded (indentation past the reference tip) at the approach's end
        "gap": params.load_distance * math.sin(a) - params.indentation,
        "gap_reference": params.indentation_reference,
        "start_x": -(before + params.load_distance * math.cos(a)),
        "direction": params.direction,
        "steps": steps,
    }


def limit_sweep(scene_path: str | Path, angles: list[float], loading: str = "guided") -> Sweep:
    """One point per pull angle: the scene's protocol up to its pull (or an ldp scene's load and drag, as a
    protocol), then a force-controlled pull at it, a dead load or a guided one (``loading``, docs/model.md
    9.16)."""
    if loading not in LOADINGS:
        raise LimitUsageError(f"loading must be one of {', '.join(LOADINGS)}, got {loading!r}")
    data = load_scene_data(scene_path)
    path = data.get("path")
    kind = path.get("kind", "ldp") if isinstance(path, dict) else "ldp" if path is None else None
    if kind == "ldp":
        path = ldp_as_protocol(scene_from_dict(data, source=str(scene_path)).path)
        data = {**data, "path": path}
    elif kind != "protocol":
        raise SceneError(
            [
                f'{scene_path}: path.kind: fibrillar limit needs a protocol scene ([path] kind = "protocol", its '
                "steps the preload and drag) or an ldp one (its load and drag), after which each direction is pulled"
            ]  # fmt: skip
        )
    steps = list(path.get("steps") or [])
    if steps and isinstance(steps[-1], dict) and steps[-1].get("move") == "pull":
        steps = steps[:-1]
    if int(path.get("repeat", 1)) != 1:
        raise SceneError([f"{scene_path}: path.repeat: the limit surface is of one stroke: repeat must be 1"])
    points, faults = [], []
    for index, beta in enumerate(angles):
        pull = {"move": "pull", "angle_deg": float(beta), "control": "force", "until": "detached",
                "max_travel": SLIDE}  # fmt: skip
        if loading != "guided":  # (a guided pull as before: the same scene, the same run folder)
            pull["loading"] = loading
        raw = {**data, "path": {**path, "steps": [*steps, pull]}, "output": {**data.get("output", {}), **RUN_OUTPUT}}
        try:
            scene = scene_from_dict(raw, source=f"{scene_path} (pulled at {beta:g} deg)")
        except SceneError as exc:
            faults.extend(exc.lines)
            continue
        points.append(Point(index, {"pull_angle_deg": float(beta)}, scene.seed, scene, scene_key(scene)))
    if faults:
        raise SceneError(faults)
    return Sweep(str(scene_path), ["pull_angle_deg"], points, False)


def limit_rows(sweep: Sweep, directory: Path) -> list[dict[str, Any]]:
    """Each direction's largest force held (from its run's summary.json), or its error."""
    rows = []
    for p in sweep.points:
        folder = directory / "runs" / p.key
        row: dict[str, Any] = {"pull_angle_deg": p.values["pull_angle_deg"]}
        if (folder / "summary.json").exists():
            summary = json.loads((folder / "summary.json").read_text())
            limit = summary["protocol"]["cycles"][0]["limit"]
            if limit is None:
                row["status"] = "error: the pull ended without a failure"
            elif limit["largest"] is None:
                row["status"] = (
                    "error: the dead load held no force along the pull before the array "
                    + ("slid" if limit.get("how") == "slid" else "let go")
                    + f" (its last equilibrium at path position {limit['path_position']:.6g} m: normal force "
                    f"{limit['normal_force']:.6g} N, shear force {limit['shear_force']:.6g} N, load along the pull "
                    f"{limit['load']:.6g} N, {limit['fibres_attached_at_failure']} tips touching)"
                )
            else:
                largest = limit["largest"]
                row.update({k: largest[k] for k in ("normal_force", "shear_force", "magnitude")})
                row["fibres_attached_at_failure"] = limit["fibres_attached_at_failure"]
                row["status"] = "ok"
        elif (folder / "error.json").exists():
            row["status"] = "error: " + json.loads((folder / "error.json").read_text())["error"].splitlines()[0]
        else:
            row["status"] = "pending"
        rows.append(row)
    return rows


def critical_angle(rows: list[dict]) -> dict[str, Any]:
    """The largest tensile force held, and the critical angle: the steepest angle to the backing,
    atan2(tension, shear), of a force the array holds in tension (Autumn et al. 2006's alpha*: at force
    angles steeper than it the array holds no tension; "no tension" is here below 1 % of the largest). Above
    90 deg the array holds tension with its shear along the drag, against the grain's side."""
    ok = [r for r in rows if r.get("status") == "ok"]
    largest = max(ok, key=lambda r: -r["normal_force"], default=None)
    top = -largest["normal_force"] if largest else 0.0
    out: dict[str, Any] = {
        "largest_tensile_force": max(top, 0.0),
        "pull_angle_at_largest_tensile_force_deg": largest["pull_angle_deg"] if largest and top > 0 else None,
        "critical_angle_deg": None,
        "pull_angle_at_critical_angle_deg": None,
    }
    held = [r for r in ok if top > 0 and -r["normal_force"] >= NO_TENSION * top]
    if held:
        steepest = max(held, key=lambda r: math.atan2(-r["normal_force"], r["shear_force"]))
        out["critical_angle_deg"] = math.degrees(math.atan2(-steepest["normal_force"], steepest["shear_force"]))
        out["pull_angle_at_critical_angle_deg"] = steepest["pull_angle_deg"]
    return out


def _csv(rows: list[dict]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([*COLUMNS, "status"])
    for r in rows:
        writer.writerow([repr(r[c]) if isinstance(r.get(c), float) else r.get(c, "") for c in COLUMNS] + [r["status"]])
    return out.getvalue()


def tip_envelope(scene) -> tuple[np.ndarray, np.ndarray]:
    """One tip's hold region boundary on a flat at the rest peel angle, in the array's (shear, normal) signs."""
    law = get_registry().law(scene.tip.law)(scene.tip, scene.fibre)
    theta0 = math.radians(scene.array.angle_deg)
    peel = theta0 if math.cos(theta0) >= 0 else math.pi - theta0
    b = law.boundary(peel_angle=peel, max_compression=None, points=800)
    d = -1.0 if math.cos(theta0) >= 0 else 1.0  # with the grain
    d = d if scene.path.direction == "with_grain" else -d
    # shear_force = -d sum f_x; on a flat a tip's tangential force is its f_x (docs/model.md 1, 9.9)
    return -d * np.asarray(b.tangential), np.asarray(b.normal)


def draw(rows: list[dict], scene, path: Path) -> Path:
    from matplotlib.figure import Figure

    from fibrillar.figures import save

    micro = 1e6
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = fig.add_subplot()
    n = scene.array.count
    t, f = tip_envelope(scene)
    keep = np.ones(f.shape, dtype=bool)
    ax.plot(
        n * t[keep] * micro,
        n * f[keep] * micro,
        color="0.5",
        lw=1.5,
        label=f"{n} x one tip's envelope ({scene.tip.law})",
    )
    ok = [r for r in rows if r.get("status") == "ok"]
    if ok:
        x = [r["shear_force"] * micro for r in ok]
        y = [r["normal_force"] * micro for r in ok]
        ax.plot(
            [0.0, *x, 0.0], [0.0, *y, 0.0], "-o", color="tab:blue", ms=4, label="the array's limit (largest force held)"
        )
        for r, xi, yi in zip(ok, x, y, strict=True):
            ax.annotate(f"{r['pull_angle_deg']:g}", (xi, yi), textcoords="offset points", xytext=(4, 4), fontsize=7,
                        color="tab:blue")  # fmt: skip
    if ok:  # the limit fills the view; the envelope, N times a tip's best, runs on past it
        xs, ys = [0.0, *x], [0.0, *y]
        span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-3)
        ax.set_xlim(min(xs) - 0.25 * span, max(xs) + 0.25 * span)
        ax.set_ylim(min(ys) - 0.25 * span, max(ys) + 0.25 * span)
    ax.axhline(0, color="0.6", lw=0.8)
    ax.axvline(0, color="0.6", lw=0.8)
    ax.set_xlabel("shear force $F_t$ (uN), > 0 resists the drag")
    ax.set_ylabel("normal force $F_n$ (uN), compressive > 0, tensile < 0")
    loading = scene.path.steps[-1].loading or "guided"
    ax.set_title(f"Limit surface ({loading} load): {n} fibres, {scene.tip.law} tips, {scene.surface.kind}; labels: "
                 "pull angle, deg", fontsize=10)  # fmt: skip
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    return save(fig, path)


def run_limit(scene_path: str | Path, directory: str | Path, angles: list[float], executor: str = "local",
              workers: int | None = None, progress=None, retry_failed: bool = False,
              loading: str = "guided") -> dict[str, Any]:  # fmt: skip
    """Run (or resume) every direction, then write limit.csv, limit.png and summary.json; returns the summary."""
    from fibrillar.studies.runner import run_sweep

    directory = Path(directory)
    sweep = limit_sweep(scene_path, angles, loading)
    counts = run_sweep(
        sweep, directory, executor=executor, workers=workers, progress=progress, retry_failed=retry_failed
    )
    rows = limit_rows(sweep, directory)
    scene = sweep.points[0].scene
    atomic_write(directory / "limit.csv", _csv(rows))
    draw(rows, scene, directory / "limit.png")
    summary = {
        **critical_angle(rows),
        "loading": loading,
        "fibres": scene.array.count,
        "pull_angles_deg": angles,
        "failed": counts["failed_total"],
        "directions": rows,
        "scene": json.loads(json.dumps(scene.model_dump(mode="json"))),
    }
    atomic_write(directory / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
