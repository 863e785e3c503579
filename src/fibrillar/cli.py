"""The ``fibrillar`` command: ``run``, ``laws``, ``validate``, ``envelope``, ``sweep``, ``plot``,
``accuracy``, ``paper``, ``limit``, ``fit``, ``optimise``, ``snapshot``, ``animate`` and ``cache``.

Exit status: 0 on success, 2 for a scene or usage error (one line per fault on
stderr, never a traceback), 1 if a simulation had to stop (the message names
the step, the fibre and its mode), if a plugin's code failed (the message names
the plugin and its distribution; ``--debug`` shows the traceback), or, for
``laws``, if an installed plugin cannot be used.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import re
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from pydantic import ValidationError

from fibrillar import __version__
from fibrillar.console import started
from fibrillar.engine.numerics import SimulationError
from fibrillar.engine.select import simulate
from fibrillar.outdir import OutputError, RunFolder, cleanup_on_signals
from fibrillar.plotting import Plotter
from fibrillar.plugins.hookspecs import hookimpl
from fibrillar.plugins.registry import PluginError, get_registry
from fibrillar.plugins.registry import logger as plugin_logger
from fibrillar.scene.files import SceneError, dump_scene, load_scene
from fibrillar.studies.plot import PlotError
from fibrillar.studies.runner import SweepUsageError
from fibrillar.studies.sweep import SweepError

_problems_reported = False


def warn_problems(mentioned: str = "") -> None:
    """Each plugin problem not already in ``mentioned`` (an error just printed), once, as a warning."""
    global _problems_reported
    if _problems_reported:
        return
    _problems_reported = True
    for problem in get_registry().problems:
        if str(problem) not in mentioned:
            print(f"warning: {problem}", file=sys.stderr)


def cmd_laws(args: argparse.Namespace) -> int:
    global _problems_reported
    registry = get_registry()
    if not registry.laws:
        print("no tip laws are registered (install fibrillar-jkr, fibrillar-kendall or another plugin)")
    for name, entry in sorted(registry.laws.items()):
        cls = entry.cls
        print(f"{name}\n    distribution: {entry.distribution}\n    class: {cls.__module__}.{cls.__qualname__}")
        print("    parameters:")
        inherited = cls.Params.inherit({}, {})  # what an otherwise empty scene fills in
        for field_name, field in cls.Params.model_fields.items():
            if field_name in inherited:
                default = f"{inherited[field_name]!r} (inherited from the scene)"
            else:
                default = "(required)" if field.is_required() else repr(field.get_default(call_default_factory=True))
            print(f"      {field_name} = {default}    # {field.description or ''}")
    _problems_reported = True
    for problem in registry.problems:
        print(f"error: {problem}", file=sys.stderr)
    return 1 if registry.problems else 0


def cmd_validate(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    warn_problems()
    print(f"# {args.scene}: valid; every key resolved", file=sys.stderr)
    sys.stdout.write(dump_scene(scene))
    return 0


class UsageError(Exception):
    """A command-line mistake: printed as ``error: ...``, exit status 2."""


def positive_finite(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number above 0, got {text!r}")
    return value


def finite(text: str) -> float:
    """argparse type: a finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def cmd_envelope(args: argparse.Namespace) -> int:
    from fibrillar.figures import envelope_figure, save, supported_formats  # matplotlib: loaded when needed

    suffix = args.output.suffix.lower().lstrip(".")
    if suffix not in supported_formats():
        raise UsageError(
            f"cannot draw to {str(args.output)!r}: the file name must end in one of "
            + ", ".join(f".{f}" for f in sorted(supported_formats()))
        )
    if args.scene:
        scene = load_scene(args.scene)
        laws = [get_registry().law(scene.tip.law)(scene.tip, scene.fibre)]
        peel_deg = scene.array.angle_deg if args.peel_angle_deg is None else args.peel_angle_deg
        title = f"Tip adhesion envelope of {args.scene.name}"
    else:
        laws = []
        for name in args.law or ["jkr", "kendall"]:
            try:
                laws.append(get_registry().law(name).with_defaults())
            except ValidationError as exc:
                raise UsageError(
                    f"law {name!r} has no default for every parameter; draw it with --scene: {exc}"
                ) from None
        peel_deg = 51.0 if args.peel_angle_deg is None else args.peel_angle_deg
        title = None
    warn_problems()
    try:
        figure = envelope_figure(
            laws, max_compression=args.max_compression * 1e-9, peel_angle=math.radians(peel_deg), title=title
        )
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        path = save(figure, args.output)
    except OSError as exc:
        raise UsageError(f"cannot write {str(args.output)!r}: {exc.strerror or exc}") from None
    for law in laws:
        for label, force in law.describe().items():
            print(f"{law.name}: {label} = {force * 1e9:.4g} nN")
    print(f"wrote {path}")
    return 0


def _progress_bar(stream: TextIO, label: str = "") -> Callable[[float], None] | None:
    """A one-line progress bar on a terminal; nothing when output is redirected."""
    if not stream.isatty():
        return None
    started = time.perf_counter()
    done = False

    def show(fraction: float) -> None:
        nonlocal done
        if done:
            return
        width = 40
        filled = int(round(width * fraction))
        elapsed = time.perf_counter() - started
        stream.write(f"\r  {label}[{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}%  {elapsed:6.1f} s")
        if fraction >= 1:
            stream.write("\n")
            done = True
        stream.flush()

    return show


#: the section of docs/model.md (its heading) that says what each of summary.json's diagnostics counts
DIAGNOSTIC_SECTIONS = {
    "event_budget_hits": "9.6 Detachment and swing-back",
    "slid_off": "9.5 Sliding",
    "paper_oscillations": "9.13 The paper's discrete scheme",
    "pressed_at_start": "9.3 First contact",
}


def format_summary(summary: dict, written: dict[str, Path] | None = None) -> str:
    """The one-screen summary ``fibrillar run`` prints."""
    scene = summary["scene"]
    nano = 1e9

    def force(key):
        v = summary[key]
        return "n/a (no drag)" if v is None else f"{v * nano:10.1f} nN"

    lines = [
        f"{scene['array']['count']} fibres, {scene['tip']['law']} tips, {scene['surface']['kind']} surface, "
        f"theta0 = {scene['array']['angle_deg']:g} deg, seed {scene['seed']}, "
        f"{scene['numerics']['scheme']} scheme on the {summary['engine']} engine, "
        f"step {scene['numerics']['step'] * nano:g} nm",
        f"  max adhesion            {force('max_adhesion')}  (tensile), at s = "
        f"{summary['path_position_at_max_adhesion'] * 1e6:.3f} um",
        f"  shear at max adhesion   {force('shear_at_max_adhesion')}",
        "  pull-off angle          "
        + ("n/a" if summary["pulloff_angle_deg"] is None else f"{summary['pulloff_angle_deg']:10.1f} deg"),
        f"  max shear               {force('max_shear')}",
        f"  mean normal, drag       {force('mean_normal_drag')}  (> 0 compressive)",
        f"  mean shear, drag        {force('mean_shear_drag')}  (> 0 resists the drag)",
        f"  steps {summary['steps']}, events {sum(summary['transitions'].values())}, "
        f"wall time {summary['wall_time_s']:.2f} s",
        "  transitions: " + ", ".join(f"{k} {v}" for k, v in summary["transitions"].items()),
    ]
    problems = {k: v for k, v in summary.get("diagnostics", {}).items() if v}
    if problems:
        where = {k: DIAGNOSTIC_SECTIONS.get(k, "9 The simulator") for k in problems}
        lines.append("  warning: " + ", ".join(f"{k} {v} (see docs/model.md, {where[k]})" for k, v in problems.items()))
    if written:
        lines.append("  wrote " + ", ".join(str(p) for p in written.values()))
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    with cleanup_on_signals():  # Ctrl-C, SIGTERM, SIGHUP: remove what the run made, exit 128 + signal
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    if (scene.array.rows or 1) > 1:
        raise UsageError(
            f"{args.scene}: a pad of {scene.array.rows} rows: run it with fibrillar pad {args.scene} -o DIR"
        )
    warn_problems()
    bar = None if args.quiet else _progress_bar
    # from the console script, ldp.png is drawn by a second process started now, which imports matplotlib while
    # this one simulates (fibrillar.plotting: a third of a warm run's time was the figure's); main() called in a
    # process that lives on (a test, a script) draws it itself, once matplotlib is imported, more cheaply
    separate = FIGURE_PROCESS and not args.no_plot
    plotter = Plotter() if separate else contextlib.nullcontext(None)
    try:
        # the folder is checked and claimed before simulating; leaving the block unpublished removes it
        with plotter, RunFolder(args.output, overwrite=args.overwrite, protect=[args.scene]) as folder:
            try:
                result = simulate(scene, observers=[_StartUpOver()], progress=bar and bar(sys.stderr))
            except SimulationError as exc:
                if args.debug:
                    traceback.print_exception(exc)
                print(f"error: {args.scene}: {exc}", file=sys.stderr)
                return 1
            if isinstance(plotter, Plotter):  # the child draws while this process writes the other files
                plotter.start(result, folder.path / "ldp.png")
            try:
                names = result.write_files(
                    folder.path,
                    plot=not (args.no_plot or separate),
                    progress=bar and (lambda name: bar(sys.stderr, f"writing {name} ")),
                )
            except BaseException:  # the child ended before the folder is removed: it may be writing into it
                if isinstance(plotter, Plotter):
                    plotter.close()
                raise
            if isinstance(plotter, Plotter):  # in the order write_files gives them: the figure before the manifest
                manifest = names.pop("manifest")
                names["plot"] = plotter.finish().name
                names["manifest"] = manifest
            folder.commit()
    except OutputError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot write results to {args.output!r}: {exc.strerror or exc}") from None
    except KeyboardInterrupt:  # raised by Python code itself; a signal is handled by cleanup_on_signals
        print(f"fibrillar: interrupted; {args.output!r} is as it was", file=sys.stderr)
        return 130
    print(format_summary(result.summary, {role: Path(args.output) / name for role, name in names.items()}))
    return 0


class _StartUpOver:
    """Ends the console script's start-up as the run begins (fibrillar.console.started): the scene assembled and
    its parts bound; the step loop's machine code is loaded at the first chunk, with the collector on."""

    @hookimpl
    def fibrillar_run_started(self, scene: object, fibres: object) -> None:
        started()


def check_executor(args: argparse.Namespace) -> None:
    """The executor options of the commands that run on the sweep executors (sweep, pad, optimise, limit)."""
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if getattr(args, "scheduler", None) and args.executor != "dask":
        raise UsageError("--scheduler is for --executor dask")


def cmd_cache(args: argparse.Namespace) -> int:
    from fibrillar.engine.compiled import cache

    where = cache.cache_dir()
    if args.clear:
        count, size = cache.clear()
        print(f"removed {count} compiled module(s), {size / 1e6:.1f} MB, from {where}")
        return 0
    engines, parts = cache.cached_engines(), cache.cached_thunks()
    print(f"compiled engine cache: {where} (set $FIBRILLAR_CACHE_DIR to move it)")
    for title, found in (("the rules (engines/)", engines), ("the parts' functions (thunks/)", parts)):
        print(f" {title}:")
        for engine in found:
            state = "compiled" if engine.compiled else "not compiled yet"
            print(f"  {engine.key}  {engine.size / 1e6:6.1f} MB  {state}  {engine.kernels}")
    total = sum(e.size for e in engines + parts)
    print(
        f"{len(engines)} engine(s), {len(parts)} part(s), {total / 1e6:.1f} MB; `fibrillar cache --clear` removes them"
    )
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from fibrillar.studies.runner import RESULTS, progress_bar, run_sweep
    from fibrillar.studies.sweep import load_sweep

    sweep = load_sweep(args.sweep)  # every point validated before anything runs
    check_executor(args)
    counts = run_sweep(
        sweep,
        args.output,
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        retry_failed=args.retry_failed,
        progress=None if args.quiet else progress_bar(sys.stderr),
    )
    print(
        f"{len(sweep.points)} runs: {counts['ok']} ran, {counts['skipped']} already done, "
        f"{counts['failed_total']} failed; wrote {args.output / RESULTS}"
    )
    if args.plot:
        from fibrillar.studies.plot import plot_results

        x = args.plot_x or (sweep.axes[0] if sweep.axes else "seed")
        print(f"wrote {plot_results(args.output, x, args.plot_y, hue=args.plot_hue)}")
    return 1 if counts["failed_total"] else 0


def cmd_surface(args: argparse.Namespace) -> int:
    """fibrillar surface SCENE -o DIR: the scene's surface profile, spectrum and measures (docs/model.md 5.1)."""
    from fibrillar.surface_report import look_at_surface, summary_text, write_surface

    scene = load_scene(args.scene)
    look = look_at_surface(scene)
    try:
        with RunFolder(args.output, overwrite=args.overwrite, protect=[args.scene]) as folder:
            written = write_surface(look, folder.path)
            folder.commit()
    except OutputError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot write to {args.output!r}: {exc.strerror or exc}") from None
    print(summary_text(look))
    print("  wrote " + ", ".join(str(Path(args.output) / name.name) for name in written.values()))
    return 0


def cmd_pad(args: argparse.Namespace) -> int:
    """fibrillar pad SCENE -o DIR: K rows over a 2-D topography, as a resumable sweep of rows (docs/model.md 9.18)."""
    from fibrillar.studies.pad import run_pad
    from fibrillar.studies.runner import progress_bar

    scene = load_scene(args.scene)
    check_executor(args)
    summary = run_pad(
        scene,
        args.output,
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        source=str(args.scene),
        progress=None if args.quiet else progress_bar(sys.stderr),
    )
    counts = summary["counts"]
    print(
        f"{summary['rows']} rows ({summary['fibres']:,} fibres): {counts['ok']} ran, {counts['skipped']} already "
        f"done, {counts['failed_total']} failed; {summary['wall_time_s']:.1f} s"
    )
    if not summary["complete"]:
        print(f"error: rows failed: see {args.output / 'rows' / 'results.csv'}", file=sys.stderr)
        return 1
    mean_n, mean_t = summary["mean_normal_drag"], summary["mean_shear_drag"]
    print(f"  max adhesion       {summary['max_adhesion'] * 1e6:12.5g} uN (sampled; at most "
          f"{summary['max_adhesion_bound'] * 1e6:.5g} uN between samples)")  # fmt: skip
    if mean_n is not None:
        print(f"  mean normal, drag  {mean_n * 1e6:12.5g} uN (> 0 compressive)")
        print(f"  mean shear, drag   {mean_t * 1e6:12.5g} uN (> 0 resists the drag)")
    print(f"  rows that hit a bound: {summary['rows_hit_bound']}")
    print(f"  wrote {args.output / 'summary.json'}, trace.csv, rows.csv, pad.png")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from fibrillar.studies.plot import plot_results

    print(f"wrote {plot_results(args.directory, args.x, args.y, hue=args.hue, output=args.output)}")
    return 0


def cmd_accuracy(args: argparse.Namespace) -> int:
    from fibrillar.studies.accuracy import run_accuracy

    scene = load_scene(args.scene)
    if args.fibres is not None and not 1 <= args.fibres:
        raise UsageError(f"--fibres must be at least 1, got {args.fibres}")
    bar = None if args.quiet else _counter(sys.stderr, "runs")
    folder = run_accuracy(scene, args.output, fibres=args.fibres, quick=args.quick, progress=bar)
    print(f"wrote {folder / 'accuracy.csv'}, {folder / 'accuracy.png'}")
    return 0


def _counter(stream, unit: str):
    """A tqdm bar of (done, total) on a terminal; None when output is redirected."""
    if not stream.isatty():
        return None
    from tqdm import tqdm

    bar = None

    def show(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, unit=unit, file=stream, dynamic_ncols=True)
        bar.n = done
        bar.refresh()
        if done >= total:
            bar.close()

    return show


def cmd_paper(args: argparse.Namespace) -> int:
    from fibrillar.studies.paper import run_paper
    from fibrillar.studies.runner import progress_bar

    def bar(name: str):
        if args.quiet or not sys.stderr.isatty():
            return None
        print(f"{name}:", file=sys.stderr)
        return progress_bar(sys.stderr)

    report = run_paper(args.output, quick=args.quick, executor=args.executor, workers=args.workers, progress=bar)
    for name, part in report["timing"].items():
        runs = f"{part['runs']} runs ({part['skipped']} already done), " if "runs" in part else ""
        print(f"  {name}: {runs}{part['wall_time_s']:.0f} s")
    print(f"wrote {len(report['files'])} files to {args.output} in {report['wall_time_s']:.0f} s")
    failed = sum(part.get("failed_total", 0) for part in report["timing"].values())
    return 1 if failed else 0


def cmd_fit(args: argparse.Namespace) -> int:
    from fibrillar.studies.fit import FitError, fit_trace, read_trace

    if args.position is not None and args.time is not None:
        raise UsageError("give a position column (--position) or a time column (--time), not both")
    if args.max_runs < 1:
        raise UsageError(f"--max-runs must be at least 1, got {args.max_runs}")
    measured = read_trace(
        args.trace,
        position=args.position or "path_position",
        normal=args.normal,
        shear=args.shear,
        time=args.time,
        speed=args.speed,
        length_unit=args.length_unit,
        force_unit=args.force_unit,
        time_unit=args.time_unit,
        flip_normal=args.flip_normal,
        flip_shear=args.flip_shear,
    )
    if not args.vary:
        raise FitError(["nothing to fit: give at least one --vary KEY[=LO:HI]"])
    bar = None if args.quiet else _counter(sys.stderr, "runs")
    noise = None if args.noise is None else args.noise * {"N": 1, "mN": 1e-3, "uN": 1e-6, "nN": 1e-9}[args.force_unit]
    report = fit_trace(
        args.scene,
        measured,
        args.vary,
        args.output,
        seeds=args.seeds,
        noise=noise,
        fd_step=args.fd_step,
        max_runs=args.max_runs,
        points=args.points,
        progress=bar and (lambda runs: bar(min(runs, args.max_runs), args.max_runs)),
    )
    if bar:
        bar(args.max_runs, args.max_runs)
    for key, value in report["best"].items():
        print(f"  {key} = {value:.6g} +- {report['stderr'][key]:.2g}")
    res = report["residual"]
    print(
        f"  residual: rms {res['rms_over_noise']:.3g} noise sd ({res['verdict']}: {res['criterion']}); "
        f"{report['runs']} runs"
    )
    if report["budget_spent"]:
        print(f"warning: the fit stopped at --max-runs {args.max_runs} before converging", file=sys.stderr)
    out = Path(args.output)
    print(f"wrote {out / 'fit.json'}, {out / 'fit.csv'}, {out / 'fit.png'}, {out / 'fitted.toml'}")
    return 0


def _seed_list(text: str) -> list[int]:
    """argparse type: seeds as 1,2,3."""
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds must be integers separated by commas, got {text!r}") from None
    if not seeds or any(s < 0 for s in seeds):
        raise argparse.ArgumentTypeError(f"seeds must be integers >= 0 separated by commas, got {text!r}")
    return seeds


def cmd_optimise(args: argparse.Namespace) -> int:
    from fibrillar.studies.optimise import TRIALS, load_study, run_optimise
    from fibrillar.studies.runner import progress_bar

    study = load_study(args.study)  # every key's bounds and choices validated before anything runs
    check_executor(args)
    report = run_optimise(
        study,
        args.output,
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=None if args.quiet else progress_bar(sys.stderr),
        plot=not args.no_plot,
    )
    print(
        f"{report['trials']} designs ({study.sampler}, seed {study.seed}): {report['complete']} ran, "
        f"{report['failed']} failed, {report['runs']} runs made now; wrote {args.output / TRIALS}"
    )
    for best in report["best"]:
        design = ", ".join(f"{k} = {v}" for k, v in best["design"].items())
        values = ", ".join(f"{k} = {v:.6g}" for k, v in best["values"].items())
        print(f"  trial {best['trial']}: {design}: {values}")
    if len(study.objectives) == 1 and report["best"]:
        print(f"  wrote {args.output / 'best.toml'}")
    elif report["best"]:
        print(f"  wrote {len(report['best'])} designs of the Pareto front to {args.output / 'pareto'}/")
    return 1 if report["failed"] else 0


def cmd_snapshot(args: argparse.Namespace) -> int:
    from fibrillar.animate import AnimateError, snapshot
    from fibrillar.figures import save, supported_formats

    if args.output.suffix.lower().lstrip(".") not in supported_formats():
        raise UsageError(
            f"cannot draw to {str(args.output)!r}: the file name must end in one of "
            + ", ".join(f".{f}" for f in sorted(supported_formats()))
        )
    scene = load_scene(args.scene)
    warn_problems()
    bar = None if args.quiet else _progress_bar(sys.stderr)
    try:
        figure = snapshot(scene, at=args.at, fibres=args.fibres, progress=bar)
    except AnimateError as exc:
        raise UsageError(str(exc)) from None
    try:
        print(f"wrote {save(figure, args.output)}")
    except OSError as exc:
        raise UsageError(f"cannot write {str(args.output)!r}: {exc.strerror or exc}") from None
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    from fibrillar.animate import AnimateError, animate

    scene = load_scene(args.scene)
    warn_problems()
    bars: dict[str, Any] = {}

    def progress(stage: str, done: int, total: int) -> None:
        if stage == "simulating":
            bars.setdefault(stage, _progress_bar(sys.stderr, "simulating "))(done / total)
        else:
            bars.setdefault(stage, _counter(sys.stderr, "frame"))(done, total)

    show = not args.quiet and sys.stderr.isatty()
    try:
        path = animate(scene, args.output, frames=args.frames, fibres=args.fibres, fps=args.fps,
                       progress=progress if show else None)  # fmt: skip
    except AnimateError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise UsageError(f"cannot write {str(args.output)!r}: {exc.strerror or exc}") from None
    print(f"wrote {path}")
    return 0


# -- fibrillar limit (issue 16): the array's limit surface ------------------------------------------------


def cmd_limit(args: argparse.Namespace) -> int:
    from fibrillar.studies.limit import LimitUsageError, parse_angles, run_limit
    from fibrillar.studies.runner import progress_bar

    try:
        angles = parse_angles(args.angles)
    except LimitUsageError as exc:
        raise UsageError(str(exc)) from None
    check_executor(args)
    summary = run_limit(args.scene, args.output, angles, executor=args.executor, workers=args.workers,
                        progress=None if args.quiet else progress_bar(sys.stderr),
                        retry_failed=args.retry_failed, loading=args.load)  # fmt: skip
    warn_problems()
    micro = 1e6
    critical = summary["critical_angle_deg"]
    print(
        f"{summary['fibres']} fibres, {len(angles)} pull directions ({summary['loading']} load): largest tensile force "
        f"{summary['largest_tensile_force'] * micro:.4g} uN (pulled at "
        f"{summary['pull_angle_at_largest_tensile_force_deg']} deg), critical angle "
        + ("n/a (no tension held)" if critical is None else f"{critical:.1f} deg")
        + f"; wrote {args.output / 'limit.csv'}, {args.output / 'limit.png'}, {args.output / 'summary.json'}"
    )
    return 1 if summary["failed"] else 0


def add_limit_parser(sub) -> None:
    p = sub.add_parser("limit", help="the array's limit surface: the largest force held in each pull direction")
    p.add_argument(
        "scene", type=Path, help="a protocol scene (its steps: the preload and drag) or an ldp one (its load and drag)"
    )
    p.add_argument("-o", "--output", type=Path, default=Path("limit"), help="results folder (default limit)")
    p.add_argument(
        "--angles", default="0:180:10", help="pull angles, deg: start:stop:step or a list (default 0:180:10)"
    )
    p.add_argument(
        "--load",
        choices=("guided", "dead"),
        default="guided",
        help="guided (default): the backing moved along each pull only, the force across it what the array "
        "carries; dead: the force prescribed along the pull, the backing free across it (a hanging load; "
        "docs/model.md 9.16 says where its 2-D solve holds)",
    )
    p.add_argument("--executor", choices=("local", "serial", "dask"), default="local", help="as for sweep")
    p.add_argument("--workers", type=int, help="worker processes (default: every core)")
    p.add_argument("--retry-failed", action="store_true", help="run again the directions that failed before")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_limit)


# -- end of fibrillar limit ---------------------------------------------------------------------------------


def plain(text: str) -> str:
    """reStructuredText as plain text, for --help: ``code`` and :role:`target` lose their markup."""
    text = re.sub(r":[a-z:]+:`~?([^`]+)`", r"\1", text)
    return " ".join(text.replace("``", "").split())


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fibrillar",
        description=plain(__doc__.split("\n\n")[0]),
        epilog=plain(__doc__.split("\n\n")[1]),
    )
    parser.add_argument("--version", action="version", version=f"fibrillar {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    parser.add_argument("--debug", action="store_true", help="show the traceback of a plugin's failure")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="simulate a scene along its load path and write the results")
    p.add_argument("scene", type=Path, help="scene TOML file")
    p.add_argument(
        "-o", "--output", default="results", help="results folder, replaced whole by each run (default results)"
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace the -o folder even if it holds more than a fibrillar run"
    )
    p.add_argument("--no-plot", action="store_true", help="skip ldp.png")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("laws", help="list every registered tip law with its parameters")
    p.set_defaults(func=cmd_laws)

    p = sub.add_parser("validate", help="check a scene file and print it resolved")
    p.add_argument("scene", type=Path, help="scene TOML file")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("envelope", help="draw the adhesion envelopes (Fig. 3)")
    p.add_argument("-o", "--output", type=Path, default=Path("envelope.png"), help="image file (default envelope.png)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--law", action="append", help="law to draw (repeatable; default jkr and kendall)")
    which.add_argument("--scene", type=Path, help="draw the tip law of this scene, with its parameters")
    p.add_argument(
        "--peel-angle-deg",
        type=finite,
        help="shaft peel angle for laws that use it (default: the scene's angle_deg, else 51)",
    )
    p.add_argument(
        "--max-compression",
        type=positive_finite,
        default=60.0,
        help="where to cut the compressive side, nN (default 60)",
    )
    p.set_defaults(func=cmd_envelope)

    p = sub.add_parser("sweep", help="run a scene over a grid of keys and seeds; resumable, in parallel")
    p.add_argument("sweep", type=Path, help="sweep TOML file (a base scene, [grid], [zip], seeds)")
    p.add_argument("-o", "--output", type=Path, default=Path("sweep"), help="results folder (default sweep)")
    p.add_argument("--executor", choices=("local", "serial", "dask"), default="local",
                   help="local processes (default), this process, or a Dask cluster")  # fmt: skip
    p.add_argument("--workers", type=int, help="worker processes (default: every core)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (with --executor dask)")
    p.add_argument("--retry-failed", action="store_true", help="run again the points that failed before")
    p.add_argument("--plot", action="store_true", help="draw the results when done (see fibrillar plot)")
    p.add_argument("--plot-x", help="key on the x axis (default: the first varied key)")
    p.add_argument("--plot-y", default="max_adhesion", help="metric to draw (default max_adhesion)")
    p.add_argument("--plot-hue", help="key drawn as one line per value")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("accuracy", help="what accuracy costs in time: a ladder of steps, each scheme and engine")
    p.add_argument("scene", type=Path, help="scene TOML file")
    p.add_argument("-o", "--output", type=Path, default=Path("accuracy"), help="results folder (default accuracy)")
    p.add_argument("--fibres", type=int, help="an array of N fibres, from the same seed (default: the scene's count)")
    p.add_argument("--quick", action="store_true", help="a shorter ladder (coarse steps only)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_accuracy)

    p = sub.add_parser("paper", help="the paper's figures 3 to 10, with the CSV behind each; resumable")
    p.add_argument("-o", "--output", type=Path, default=Path("paper"), help="results folder (default paper)")
    p.add_argument("--quick", action="store_true", help="a coarse grid, 60 fibres, 2 seeds: a first look")
    p.add_argument("--executor", choices=("local", "serial", "dask"), default="local", help="as for sweep")
    p.add_argument("--workers", type=int, help="worker processes (default: every core)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=cmd_paper)

    p = sub.add_parser("cache", help="show the compiled engines kept on disk, or clear them")
    p.add_argument("--clear", action="store_true", help="remove them (the next run compiles what it needs)")
    p.set_defaults(func=cmd_cache)

    p = sub.add_parser("fit", help="fit scene keys to a measured load-drag-pull trace (least squares)")
    p.add_argument("scene", type=Path, help="scene TOML file: the start and every key not varied")
    p.add_argument("trace", type=Path, help="the measured trace, a CSV with a header row")
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="KEY[=LO:HI]",
        help="a numeric scene key to fit, within LO:HI (default: the key's own range); repeatable",
    )
    p.add_argument("-o", "--output", type=Path, default=Path("fit"), help="results folder (default fit)")
    p.add_argument("--position", help="column of the path position (default path_position)")
    p.add_argument("--time", help="column of time instead, with --speed")
    p.add_argument("--speed", type=positive_finite, help="path speed, length unit per time unit (with --time)")
    p.add_argument("--normal", default="normal_force", help="column of the normal force (default normal_force)")
    p.add_argument("--shear", default="shear_force", help="column of the shear force (default shear_force)")
    p.add_argument("--length-unit", choices=("m", "mm", "um", "nm"), default="m", help="of positions (default m)")
    p.add_argument("--time-unit", choices=("s", "ms"), default="s", help="of times (default s)")
    p.add_argument("--force-unit", choices=("N", "mN", "uN", "nN"), default="N", help="of forces (default N)")
    p.add_argument(
        "--flip-normal",
        action="store_true",
        help="the trace's normal force is > 0 tensile (fibrillar's is > 0 compressive)",
    )
    p.add_argument(
        "--flip-shear",
        action="store_true",
        help="the trace's shear force is > 0 along the drag (fibrillar's resists it)",
    )
    p.add_argument(
        "--seeds", type=_seed_list, help="seeds each evaluation averages over, e.g. 1,2,3 (default the scene's)"
    )
    p.add_argument("--noise", type=positive_finite, help="the measurement's noise sd, force unit (default: estimated)")
    p.add_argument(
        "--fd-step",
        type=positive_finite,
        default=0.05,
        help="finite-difference step in the scaled parameters (default 0.05; docs/model.md 11.3)",
    )
    p.add_argument("--max-runs", type=int, default=200, help="simulations allowed (default 200)")
    p.add_argument("--points", type=int, default=400, help="common path positions compared (default 400)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_fit)  # fmt: skip

    p = sub.add_parser("optimise", help="search for the best design (Optuna: TPE, or NSGA-II); resumable")
    p.add_argument("study", type=Path, help="study TOML file (a base scene, [space], [objectives], budget)")
    p.add_argument("-o", "--output", type=Path, default=Path("optimise"), help="results folder (default optimise)")
    p.add_argument("--executor", choices=("local", "serial", "dask"), default="local", help="as for sweep")
    p.add_argument("--workers", type=int, help="worker processes (default: every core)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (with --executor dask)")
    p.add_argument("--no-plot", action="store_true", help="skip optimise.png")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_optimise)

    p = sub.add_parser("snapshot", help="draw the fibres on the surface at one point of the path (cf. Fig. 4)")
    p.add_argument("scene", type=Path, help="scene TOML file")
    p.add_argument(
        "--at", default="0.5", help="where: a fraction of the path (default 0.5), or of a phase, e.g. drag:0.5"
    )
    p.add_argument("-o", "--output", type=Path, default=Path("snapshot.png"), help="image file (default snapshot.png)")
    p.add_argument("--fibres", help="draw only these: N (the first N) or A:B (indices A to B-1); all are simulated")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_snapshot)

    p = sub.add_parser("animate", help="an animation of a run: fibres on the surface, the force trace beneath")
    p.add_argument("scene", type=Path, help="scene TOML file")
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        default=Path("run.gif"),
        help="animation file, .gif (default run.gif) or .mp4 (needs ffmpeg)",
    )
    p.add_argument("--frames", type=int, default=100, help="frames, evenly spread along the path (default 100)")
    p.add_argument("--fps", type=int, default=12, help="frames per second (default 12)")
    p.add_argument("--fibres", help="draw only these: N (the first N) or A:B (indices A to B-1); all are simulated")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_animate)
    p = sub.add_parser("surface", help="a scene's surface: profile.csv, surface.png, rms height and slope, fitted H")
    p.add_argument("scene", type=Path, help="scene TOML file")
    p.add_argument("-o", "--output", default="surface", help="folder, replaced whole (default surface)")
    p.add_argument("--overwrite", action="store_true", help="replace the -o folder even if it holds other files")
    p.set_defaults(func=cmd_surface)

    p = sub.add_parser("pad", help="a pad: [array] rows over a 2-D topography, rows in parallel; resumable")
    p.add_argument("scene", type=Path, help="scene TOML file with [array] rows")
    p.add_argument("-o", "--output", type=Path, required=True, help="the pad's folder (run again to resume)")
    p.add_argument("--executor", choices=("local", "serial", "dask"), default="local", help="how rows run")
    p.add_argument("--workers", type=int, help="worker processes (default: every core)")
    p.add_argument("--scheduler", help="a Dask scheduler's address (--executor dask)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_pad)

    p = sub.add_parser("plot", help="draw a sweep's results.csv: a metric against a key, spread over seeds")
    p.add_argument("directory", type=Path, help="a sweep's results folder")
    p.add_argument("--x", required=True, help="key on the x axis (a column of results.csv)")
    p.add_argument("--y", default="max_adhesion", help="metric (default max_adhesion)")
    p.add_argument("--hue", help="key drawn as one line per value")
    p.add_argument("-o", "--output", type=Path, help="image file (default DIR/Y-vs-X.png)")
    p.set_defaults(func=cmd_plot)

    add_limit_parser(sub)  # issue 16
    return parser


def main(argv: list[str] | None = None) -> int:
    global _problems_reported
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2), format="%(levelname)s: %(message)s")
    # the command reports every plugin problem itself, once (warn_problems, or as the error it causes)
    plugin_logger.propagate = False
    if not plugin_logger.handlers:
        plugin_logger.addHandler(logging.NullHandler())
    _problems_reported = False
    if args.func is not cmd_run:  # fibrillar run ends its start-up as it simulates (_StartUpOver)
        started()
    try:
        return args.func(args)
    except (SceneError, SweepError) as exc:
        if args.debug:
            for cause in getattr(exc, "causes", ()):
                traceback.print_exception(cause)
        for line in exc.lines:
            print(line, file=sys.stderr)
        warn_problems("\n".join(exc.lines))
        return 2
    except (SweepUsageError, PlotError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (PluginError, UsageError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        warn_problems(str(exc))
        return 2
    except Exception as exc:  # a plugin's code that failed: named, its traceback only with --debug
        culprit = get_registry().culprit(exc)
        if culprit is None:
            raise  # fibrillar's own: a bug, with its traceback
        plugin, dist, function = culprit
        if args.debug:
            traceback.print_exception(exc)
        hint = "" if args.debug else " (--debug shows the traceback)"
        message = f"plugin {plugin!r} (from {dist}) failed: {function} raised {type(exc).__name__}: {exc}{hint}"
        print(f"error: {message}", file=sys.stderr)
        warn_problems(message)
        return 1


#: fibrillar run draws ldp.png in a second process (fibrillar.plotting.Plotter): set by the console script (entry)
FIGURE_PROCESS = False


def entry() -> None:
    """The ``fibrillar`` console script: :func:`main`, then the process ends at once (``os._exit``) once its
    output is flushed and the ``atexit`` functions have run (temporary folders, worker pools, logging). What it
    skips is the interpreter's teardown of every module and object, numba's and LLVM's included, which took
    0.4 s of CPU after a warm ``fibrillar run`` (a quarter of the process; docs/performance.md, "Start-up").
    Every file a command writes is closed and synced before main returns. ``fibrillar run`` started so draws
    its ldp.png in a second process (:data:`FIGURE_PROCESS`)."""
    import atexit
    import os

    global FIGURE_PROCESS
    FIGURE_PROCESS = True
    try:
        status = main()
    except BrokenPipeError:  # the reader went away (`fibrillar cache | head`): stop quietly, as Python's docs say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so that the flush below cannot fail
        status = 1
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):  # a closed pipe: nothing more can be said
        pass
    atexit._run_exitfuncs()
    os._exit(status)


if __name__ == "__main__":
    entry()
