"""Record the regression results: fixed scenes run once, their summaries kept in ``results.json``.

``tests/test_regression.py`` runs every scene of ``results.json`` again, on whatever engine ``simulate``
chooses, and compares its summary with the recorded one (the rule is :func:`differences`). The file was
first recorded (issue 14) from the two engines of that day: the continuous scheme on the compiled engine,
the paper's discrete scheme on the numpy engine (the only one that ran it), so that the port of the
paper's scheme onto the compiled rules and the retirement of the numpy engine can be checked run by run.
The continuous scenes still pass as first recorded; the paper's were re-recorded on the rules once they
were shown to match the numpy engine run with each fibre's swing-back sampled at its own count (the
port's one intended change, docs/model.md 9.13).

Usage (from the repository root, in the project's environment)::

    python tests/regression/record.py                  # re-run the scenes stored in results.json, rewrite it
    python tests/regression/record.py --only NAME ...  # re-run only these scenes (the others are kept)
    python tests/regression/record.py --draw           # rebuild the scene list (scene_list below) first
    python tests/regression/record.py --check          # re-run and list the differences; write nothing

Options: ``--workers N`` (2 by default: local processes, each engine compiled once, as a sweep does).
Every run prints what changed against the file it replaces, by the test's rule: paste that list into
the commit message (see "Re-recording" below).

What a record holds (small: summaries, not events): the scene's name, the scene as a dict of tables
(what :func:`fibrillar.scene.files.scene_from_dict` takes, with ``numerics.engine`` set to the engine
that recorded it), ``engine`` (from the summary), ``slow`` (the test runs it under ``pytest -m slow``
only), and from the run ``max_adhesion``, ``shear_at_max_adhesion``, ``max_shear``, ``mean_normal_drag``,
``mean_shear_drag``, ``transitions``, ``final_modes`` and ``diagnostics`` (the summary's), and a digest of
the event log: ``events_by_kind`` (count by ``"before->after cause"``) and ``events_per_fibre``.

The scenes (:func:`scene_list`):

- the three examples (``fig5-jkr``, ``fig5-kendall``, ``sinusoid-kendall``) at 40 fibres, Kendall at a
  20 nm step, as ``tests/test_engines.py`` ran them;
- every ``[effects]`` switch off (JKR and Kendall sphere, 10 fibres), and the steep JKR sinusoid with side
  contact of ``test_engines.py``;
- each law option away from its default, on the Kendall sinusoid (20 fibres): JKR
  ``adhesive_offset_ratio`` 1 and 2 and ``friction_coefficient`` 0.5; Kendall ``peel_angle = "shaft"``,
  ``compression_shear = "max"``, both, and ``compression_friction_coefficient = 0.3``;
- the flat surface and the drag against the grain, for both laws (20 fibres);
- 30 random scenes of 8 fibres over the ranges of ``tests/strategies/scenes.py`` (every law option,
  surface, effect switch, both directions, steps 5-80 nm), drawn by ``numpy.random.default_rng(SEED)``;
  the drawn dicts are what is stored, so the file fixes them;
- the paper's scheme (``[numerics] scheme = "paper"``) on the three examples at 40 fibres, on a flat
  (Kendall) and with every effect off (JKR), 40 fibres each (``slow``), and the same five at 8 fibres on
  a short path (:data:`SHORT_PATH`) at a 20 nm step and 10 nm surface spacing (a few seconds each), so
  that the default test run checks the paper's scheme too.

Re-recording
------------

Re-record only after an intended change of the physics or of a default, never to make a test pass:
``python tests/regression/record.py`` (the stored scenes, new results) or ``--only NAME`` for the runs
the change is meant to move. The script prints, by the test's rule, every run whose result changed and
how; the commit that rewrites ``results.json`` must list those runs and say why each changed (the
physics change, with its ``docs/model.md`` section). A run that changed and is not explained is a bug,
not a re-record. ``--draw`` changes the scene list itself (new scenes, a new draw of the random
ones): do it in a commit of its own, with no change of the physics. Once the numpy engine is retired, set
``RECORD_ENGINE["paper"] = "auto"``: the paper's scheme is then recorded on the engine that runs it, and
no ``per_fibre_swing`` record is written (the patch it needs is the numpy engine's).

The whole recording takes about 70 s of CPU (2026-12-20), so under a minute on 2 idle cores with a warm
engine cache; each law and surface combination compiles once (15-20 s) on a cold one.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import re
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
EXAMPLES = ROOT / "examples"
RESULTS = HERE / "results.json"
if str(HERE.parent) not in sys.path:  # tests/, for the shared strategies
    sys.path.insert(0, str(HERE.parent))

#: the seed of the random scenes' generator
SEED = 14
#: the nominal rest length, m (the scene's default; tests/strategies/scenes.py)
NOMINAL_LENGTH = 18.5e-6
#: how many random scenes
RANDOM_SCENES = 30
#: the recorded values compared within a relative tolerance, and the summary's dicts compared exactly
PEAKS = ("max_adhesion", "shear_at_max_adhesion", "max_shear")
INTEGRALS = ("mean_normal_drag", "mean_shear_drag")
EXACT = ("final_modes", "diagnostics")
#: relative agreement of the peaks and of the drag means (the issue-8 engine agreement, tests/test_engines.py)
PEAK = 1e-6
INTEGRATED = 1e-6
#: absolute floor of the drag means' comparison, N (test_engines.py's: the event force tolerance times a
#: few fibres; on drag means of 3e-9 to 5e-7 N it is the looser bound, 2e-6 to 3e-4 relative)
FORCE_FLOOR = 1e-12
#: absolute floor of the peaks' comparison, N: only a recorded zero (no adhesion) needs one
PEAK_FLOOR = 1e-18
#: counts may differ in total (summed over kinds) by at most this fraction of the recorded total,
#: rounded down: exact below 10 000 events
COUNT_FRACTION = 1e-4

#: the engine each scheme is recorded on (``numerics.engine`` in the stored dict)
RECORD_ENGINE = {"continuous": "compiled", "paper": "auto"}
EFFECTS_OFF = {"sliding": False, "buckling": False, "side_contact": False, "reattachment": False}
KENDALL_STEP = {"step": 2e-8}
#: a shorter load-drag-pull path (18 um, the random scenes' legs): the short paper-scheme scenes
SHORT_PATH = {
    "load_distance": 8e-6,
    "approach_angle_deg": 60.0,
    "drag_distance": 4e-6,
    "unload_distance": 6e-6,
    "unload_angle_deg": 60.0,
}  # as test_engines.py: a spatula peels every ~2 nm, events are located anyway


def example(name: str, count: int, **tables) -> dict[str, Any]:
    """An example's tables with ``count`` fibres and ``tables`` merged in (as test_engines.example; a table
    that names another kind replaces the example's)."""
    data = tomllib.loads((EXAMPLES / name).read_text())
    data["array"]["count"] = count
    for table, values in tables.items():
        if "kind" in values and values["kind"] != data.get(table, {}).get("kind"):
            data[table] = {}
        data.setdefault(table, {}).update(values)
    return data


def _sinusoid(law: str, count: int = 20, tip: dict | None = None, **tables) -> dict[str, Any]:
    numerics = {**KENDALL_STEP, **tables.pop("numerics", {})}
    return example("sinusoid-kendall.toml", count, tip={"law": law, **(tip or {})}, numerics=numerics, **tables)


def _jkr_tip(**options) -> dict:
    return {"law": "jkr", **options}


def fixed_scenes() -> list[tuple[str, dict, bool]]:
    """(name, tables, slow) of the scenes chosen by hand; ``numerics.scheme`` says which scheme."""
    scenes = [
        ("example-fig5-jkr", example("fig5-jkr.toml", 40), False),
        ("example-fig5-kendall", example("fig5-kendall.toml", 40, numerics=KENDALL_STEP), False),
        ("example-sinusoid-kendall", example("sinusoid-kendall.toml", 40, numerics=KENDALL_STEP), False),
        ("effects-off-jkr", example("fig5-jkr.toml", 10, effects=EFFECTS_OFF), False),
        ("effects-off-kendall", example("fig5-kendall.toml", 10, effects=EFFECTS_OFF, numerics=KENDALL_STEP), False),
        (
            "steep-jkr-sinusoid-side-contact",
            _sinusoid("jkr", 10, surface={"amplitude": 3e-6, "wavelength": 5e-6}),
            False,
        ),
        ("jkr-offset-ratio-1", _sinusoid("jkr", tip={"adhesive_offset_ratio": 1.0}), False),
        ("jkr-offset-ratio-2", _sinusoid("jkr", tip={"adhesive_offset_ratio": 2.0}), False),
        ("jkr-friction-0.5", _sinusoid("jkr", tip={"friction_coefficient": 0.5}), False),
        ("kendall-peel-angle-shaft", _sinusoid("kendall", tip={"peel_angle": "shaft"}), False),
        ("kendall-compression-shear-max", _sinusoid("kendall", tip={"compression_shear": "max"}), False),
        (
            "kendall-shaft-and-max",
            _sinusoid("kendall", tip={"peel_angle": "shaft", "compression_shear": "max"}),
            False,
        ),
        (
            "kendall-compression-friction-0.3",
            _sinusoid("kendall", tip={"compression_friction_coefficient": 0.3}),
            False,
        ),
        ("flat-jkr", example("fig5-jkr.toml", 20, surface={"kind": "flat"}), False),
        ("flat-kendall", example("fig5-kendall.toml", 20, surface={"kind": "flat"}, numerics=KENDALL_STEP), False),
        ("against-grain-jkr", _sinusoid("jkr", path={"direction": "against_grain"}), False),
        ("against-grain-kendall", _sinusoid("kendall", path={"direction": "against_grain"}), False),
    ]
    # the paper's scheme: the examples at 40 fibres as they are (slow), and 8 fibres on a short path at a
    # 20 nm step and 10 nm spacing (a few seconds each), so that the default test run checks it too
    short = {"path": SHORT_PATH, "numerics": {"scheme": "paper", "step": 2e-8, "surface_spacing": 1e-8}}
    for suffix, count, slow, tables in (
        ("40", 40, True, {"numerics": {"scheme": "paper"}}),
        ("short", 8, False, short),
    ):
        scenes += [
            (f"paper-fig5-jkr-{suffix}", example("fig5-jkr.toml", count, **tables), slow),
            (f"paper-fig5-kendall-{suffix}", example("fig5-kendall.toml", count, **tables), slow),
            (f"paper-sinusoid-kendall-{suffix}", example("sinusoid-kendall.toml", count, **tables), slow),
            (
                f"paper-flat-kendall-{suffix}",
                example("fig5-kendall.toml", count, surface={"kind": "flat"}, **tables),
                slow,
            ),
            (f"paper-effects-off-jkr-{suffix}", example("fig5-jkr.toml", count, effects=EFFECTS_OFF, **tables), slow),
        ]
    return scenes


def _float(rng, lo: float, hi: float, steps: int = 1000) -> float:
    """One of ``steps + 1`` evenly spaced values from lo to hi, to 4 significant figures (as the strategy)."""
    return float(f"{lo + (hi - lo) * int(rng.integers(0, steps + 1)) / steps:.4g}")


def _choice(rng, options):
    return options[int(rng.integers(len(options)))]


def random_tables(rng) -> dict[str, Any]:
    """One scene's tables over the ranges of ``tests/strategies/scenes.py`` (``scene_tables``: 8 fibres, every
    law option, surface, effect switch, both directions, steps 5-80 nm; the continuous scheme), drawn uniformly
    from ``rng`` (hypothesis's draws lean to the ranges' ends and repeat themselves: docs of random_scenes)."""
    angle = _float(rng, 25.0, 155.0)
    spread = _float(rng, 0.0, 8.0) if rng.random() < 0.5 else 0.0
    length_spread = _float(rng, 0.0, 2e-6) if rng.random() < 0.5 else 0.0
    room = NOMINAL_LENGTH * math.sin(math.radians(angle)) - 1e-6  # crests 1 um below the nominal root
    kind = _choice(rng, ["flat", "sphere", "sinusoid"])
    surface: dict[str, Any] = {"kind": kind}
    half = 0.0
    if kind == "sinusoid":
        amplitude = _float(rng, 0.2e-6, min(5e-6, room))
        surface.update(amplitude=amplitude, wavelength=_float(rng, 1e-6, 35e-6), phase_deg=_float(rng, 0.0, 360.0))
        half = amplitude / 2
    indentation = _float(rng, 0.2e-6, max(0.2e-6, min(4e-6, room - half)))
    law = _choice(rng, ["jkr", "kendall"])
    tip: dict[str, Any] = {"law": law}
    if rng.random() < 0.5:  # half the scenes with the law's options away from their defaults
        tip["work_of_adhesion"] = _float(rng, 0.01, 0.1)
        if law == "jkr":
            tip["friction_coefficient"] = _float(rng, 0.05, 0.5)
            ratio = _choice(rng, [1.0, 2.0, 3.0]) if rng.random() < 0.5 else _float(rng, 1.0, 6.0)
            tip["adhesive_offset_ratio"] = ratio
        else:
            tip["peel_angle"] = _choice(rng, ["force", "shaft"])
            tip["compression_shear"] = _choice(rng, ["peel", "max"])
            tip["compression_friction_coefficient"] = 0.0 if rng.random() < 0.5 else _float(rng, 0.0, 0.5)
    step = _choice(rng, [5e-9, 20e-9, 80e-9]) if rng.random() < 0.5 else _float(rng, 5e-9, 80e-9)
    return {
        "seed": int(rng.integers(0, 10_001)),
        "array": {
            "count": 8,
            "angle_deg": angle,
            "angle_spread_deg": min(spread, angle - 1.0, 179.0 - angle),
            "length_spread": length_spread,
        },
        "tip": tip,
        "surface": surface,
        "path": {
            "indentation": indentation,
            "load_distance": 8e-6,
            "approach_angle_deg": 60.0,
            "drag_distance": 0.0 if rng.random() < 0.5 else _float(rng, 0.0, 5e-6),
            "unload_distance": 6e-6,
            "direction": _choice(rng, ["with_grain", "against_grain"]),
        },
        "effects": {name: bool(rng.random() < 0.5) for name in ("sliding", "buckling", "side_contact", "reattachment")},
        "numerics": {"step": step, "scheme": "continuous"},
    }


def random_scenes(n: int = RANDOM_SCENES, seed: int = SEED) -> list[dict[str, Any]]:
    """``n`` valid scenes of :func:`random_tables` from ``numpy.random.default_rng(seed)`` (a scene validation
    refuses is skipped). Not hypothesis: its ``derandomize``d draws start from the ranges' ends and mutate
    one example into the next, so 30 of them are few distinct scenes; and the stored dicts fix the scenes."""
    import numpy as np

    from fibrillar.scene.files import SceneError, scene_from_dict

    rng = np.random.default_rng(seed)
    drawn: list[dict[str, Any]] = []
    while len(drawn) < n:
        data = random_tables(rng)
        try:
            scene_from_dict(copy.deepcopy(data))
        except SceneError:  # crests that reach the backing and the like: rare
            continue
        drawn.append(data)
    return drawn


def scene_list() -> list[dict[str, Any]]:
    """Every scene to record: name, tables (``numerics.engine`` set: compiled, or numpy for the paper's
    scheme, the only engine that ran it when this was recorded) and slow."""
    from fibrillar.scene.files import scene_from_dict

    entries = fixed_scenes() + [(f"random-{k:02d}", d, False) for k, d in enumerate(random_scenes())]
    out = []
    for name, tables, slow in entries:
        tables = copy.deepcopy(tables)
        numerics = tables.setdefault("numerics", {})
        numerics["engine"] = RECORD_ENGINE[numerics.get("scheme", "continuous")]
        scene_from_dict(runnable(tables))  # a scene validation refuses fails here, by name
        out.append({"name": name, "scene": tables, "slow": slow})
    return out


def runnable(tables: dict[str, Any]) -> dict[str, Any]:
    """The tables without ``numerics.engine``: what the test runs, on whatever engine ``simulate`` chooses."""
    tables = copy.deepcopy(tables)
    tables.get("numerics", {}).pop("engine", None)
    return tables


def summarise(result) -> dict[str, Any]:
    """What is recorded of a run: summary values and a digest of its event log."""
    from fibrillar.engine.events import CAUSE_NAMES

    s = result.summary
    events = result.events
    by_kind: dict[str, int] = {}
    if events.size:
        import numpy as np

        keys, counts = np.unique(events[["before", "after", "cause"]], return_counts=True)
        for (before, after, cause), n in zip(keys.tolist(), counts.tolist(), strict=True):
            by_kind[f"{before}->{after} {CAUSE_NAMES[cause]}"] = int(n)
        per_fibre = np.bincount(events["fibre"], minlength=s["scene"]["array"]["count"]).tolist()
    else:
        per_fibre = [0] * s["scene"]["array"]["count"]
    record = {"engine": s["engine"]}
    record.update({key: s[key] for key in PEAKS + INTEGRALS})
    record.update(transitions=dict(sorted(s["transitions"].items())), final_modes=s["final_modes"])
    record.update(diagnostics=dict(sorted(s["diagnostics"].items())))
    record.update(events_by_kind=dict(sorted(by_kind.items())), events_per_fibre=per_fibre)
    return record


def run(tables: dict[str, Any]) -> tuple[dict[str, Any], float]:
    """Run one scene: its record and the CPU time it took, s (the machine may be shared)."""
    from fibrillar import simulate
    from fibrillar.scene.files import scene_from_dict

    start = time.process_time()
    result = simulate(scene_from_dict(tables))
    if result.events.size != sum(result.summary["transitions"].values()):
        raise RuntimeError("the event log was filtered: the digest needs every event ([output] events, kinds)")
    return summarise(result), time.process_time() - start


def run_recorded(tables: dict[str, Any]) -> tuple[dict[str, Any], float]:
    """Run one scene (in a worker) as recorded."""
    return run(tables)


def _counts_differ(name: str, old: dict | list, new: dict | list) -> str | None:
    if isinstance(old, list):
        old, new = dict(enumerate(old)), dict(enumerate(new))
    total = sum(old.values())
    allowed = math.floor(total * COUNT_FRACTION)
    differ = sum(abs(old.get(k, 0) - new.get(k, 0)) for k in set(old) | set(new))
    if differ > allowed:
        changed = {k: (old.get(k, 0), new.get(k, 0)) for k in sorted(set(old) | set(new), key=str)}
        changed = {k: v for k, v in changed.items() if v[0] != v[1]}
        return f"{name}: {differ} counts differ (allowed {allowed} of {total}): {changed}"
    return None


def _close(old: float | None, new: float | None, rel: float, floor: float) -> bool:
    if old is None or new is None:
        return old is new
    return abs(new - old) <= max(rel * abs(old), floor)


def differences(recorded: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """How ``now`` (a :func:`summarise` record) differs from ``recorded``, beyond the tolerances: an empty
    list if it agrees.

    The rule: transitions by kind (and the event digest by before, after and cause, and per fibre) may
    differ in total by at most ``floor(total / 10 000)`` of the recorded total (so exactly below 10 000
    events); final modes and diagnostics are equal; the drag means within 1e-6 relative or 1e-12 N, whichever
    is larger (test_engines.py's floor), and the peaks (max adhesion, the shear there, the largest shear)
    within 1e-6 relative (1e-18 N absolute, for a recorded zero); a drag mean that was None (no drag) stays
    None."""
    out = []
    for key in ("transitions", "events_by_kind", "events_per_fibre"):
        problem = _counts_differ(key, recorded[key], now[key])
        if problem:
            out.append(problem)
    for key in EXACT:
        if recorded[key] != now[key]:
            out.append(f"{key}: {recorded[key]} recorded, now {now[key]}")
    for key, rel, floor in [(k, INTEGRATED, FORCE_FLOOR) for k in INTEGRALS] + [(k, PEAK, PEAK_FLOOR) for k in PEAKS]:
        old, new = recorded[key], now[key]
        if not _close(old, new, rel, floor):
            ratio = "" if old is None or new is None or old == 0 else f" ({(new - old) / abs(old):+.2e} relative)"
            out.append(f"{key}: {old!r} recorded, now {new!r}{ratio}")
    return out


def load(path: Path = RESULTS) -> list[dict[str, Any]]:
    return json.loads(path.read_text())["runs"] if path.exists() else []


def record_all(entries: list[dict[str, Any]], workers: int) -> dict[str, tuple[dict, float]]:
    """Run every entry on ``workers`` local processes (each compiled engine built once, as a sweep does)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from tqdm import tqdm

    from fibrillar.scene.files import dump_scene, scene_from_dict
    from fibrillar.studies.runner import ONE_THREAD, _environment, engine_to_build, gated

    def to_build(tables):
        return engine_to_build(dump_scene(scene_from_dict(tables)))

    # the slow ones first, so the pool ends on short runs
    order = sorted(entries, key=lambda e: (not e["slow"], e["name"]))
    tasks = [(e["name"], (e["scene"],)) for e in order]
    out = {}
    context = multiprocessing.get_context("spawn")
    with _environment(ONE_THREAD), ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        bar = tqdm(total=len(tasks), unit="run")
        for name, outcome in gated(tasks, lambda payload: pool.submit(run_recorded, *payload), to_build=to_build):
            out[name] = outcome
            bar.set_postfix_str(name)
            bar.update()
        bar.close()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--draw", action="store_true", help="rebuild the scene list (fixed and random) first")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="re-record only these scenes")
    parser.add_argument("--check", action="store_true", help="list the differences, write nothing")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)

    old = {e["name"]: e for e in load()}
    if args.draw or not old:
        entries = scene_list()
    else:
        entries = [{k: e[k] for k in ("name", "scene", "slow")} for e in old.values()]
    names = [e["name"] for e in entries]
    if args.only:
        unknown = sorted(set(args.only) - set(names))
        if unknown:
            parser.error(f"no recorded scene named {', '.join(unknown)} (see {RESULTS.name})")
    # a scene not recorded yet, or recorded as another scene, is always run
    todo = [
        e
        for e in entries
        if not args.only or e["name"] in args.only or e["name"] not in old or old[e["name"]]["scene"] != e["scene"]
    ]

    start = time.perf_counter()
    done = record_all(todo, args.workers)
    wall = time.perf_counter() - start

    runs, changed = [], []
    for e in entries:
        if e["name"] in done:
            now, seconds = done[e["name"]]
            print(f"{seconds:7.1f} s CPU  {now['engine']:8s}  {e['name']}")
            if e["name"] in old:
                problems = differences(old[e["name"]], now)
                if old[e["name"]]["scene"] != e["scene"]:
                    problems.insert(0, "the scene itself changed")
                if problems:
                    changed.append((e["name"], problems))
            else:
                changed.append((e["name"], ["new scene"]))
            runs.append({**e, **now})
        else:
            runs.append(old[e["name"]])
    for name in sorted(set(old) - set(names)):
        changed.append((name, ["scene removed"]))
    print(f"{len(todo)} runs in {wall:.0f} s on {args.workers} workers")
    if changed:
        print(f"\n{len(changed)} runs changed against {RESULTS.relative_to(ROOT)} (list them, and why, in the commit):")
        for name, problems in changed:
            print(f"- {name}: " + "; ".join(problems))
    else:
        print("no run changed beyond the tolerances")
    if args.check:
        return 1 if changed else 0
    from fibrillar.studies.files import atomic_write

    text = json.dumps({"recorded_by": "tests/regression/record.py", "runs": runs}, indent=1) + "\n"
    text = re.sub(r"\[([-\d\s,]*)\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)  # lists on a line
    atomic_write(RESULTS, text)
    print(f"wrote {RESULTS.relative_to(ROOT)} ({len(runs)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
