"""Regression against recorded results: every scene of ``tests/regression/results.json`` gives its results again.

The file was recorded (issue 14) from the engines of that day by ``tests/regression/record.py``: the
continuous scheme on the compiled engine, the paper's discrete scheme on the numpy engine, the only one
that ran it then. Each test runs one recorded scene on whatever engine :func:`fibrillar.simulate` chooses
(the recorded ``numerics.engine`` is dropped, not forced) and compares by ``record.differences``:

- transitions by kind, and the event log's digest (counts by before, after and cause, and per fibre), may
  differ in total by at most ``floor(total / 10 000)`` of the recorded total: exactly, below 10 000 events;
- the final modes and the diagnostics (bounds hit, slid off, the paper's oscillations) are equal;
- the drag means agree within 1e-6 relative or 1e-12 N, whichever is larger (``tests/test_engines.py``'s
  rule; the floor is the looser bound on every recorded drag mean, 2e-6 to 3e-4 of it), and the peaks (the
  maximum adhesion, the shear there, the largest shear) within 1e-6 relative (1e-18 N absolute, for a
  recorded zero), tighter than test_engines.py's, which floored them at 1e-12 N too; a drag mean that was
  None (no drag) stays None.

The paper's scheme is compared by the same rule. Its scenes were first recorded on the retired numpy
engine, which sampled the swing-backs of the fibres detaching in one step at the count of the longest
sweep among them; re-recorded (2026-12-20) on the rules, which sample each fibre's at its own count
(docs/model.md 9.13), after checking that the rules reproduce the numpy engine's per-fibre-count runs
within this rule on all ten scenes. The count moved those results a lot (max adhesion -39 % to +136 %):
the scheme's answer depends on how it samples a swing-back, one more way in which it is set by its
discretisation rather than by the physics.

Three continuous runs were re-recorded (2026-12-20) for docs/model.md 9.6's rule on a re-engagement that would
peel at once: ``kendall-peel-angle-shaft``, ``kendall-shaft-and-max`` and ``random-04``. Each had hit the event
budget, with a spatula peeling at the jump of its hold region and re-engaging at once thousands of times. The
commit that re-recorded them gives the old and new values.

Scenes recorded as ``slow`` (the paper's scheme at 40 fibres, 3-19 s of CPU each) run under ``pytest -m slow``;
the others take 24-27 s of CPU in all with a warm engine cache (``pytest tests/test_regression.py -n 0``,
measured with ``/usr/bin/time`` on 2026-12-20), so about 15 s on 2 cores; a cold cache first compiles the
six law and surface combinations, as the rest of the suite does.

Re-recording after an intended change of the physics or of a default: ``python tests/regression/record.py``
(every stored scene) or ``--only NAME ...``; it prints every run that changed and how, and the commit that
rewrites ``results.json`` must list those runs and why each changed. Never re-record to make this pass
without that explanation (the script's docstring says more).
"""

from __future__ import annotations

import pytest

from fibrillar import simulate
from fibrillar.scene.files import scene_from_dict
from regression import record

RUNS = record.load()


def _cases():
    for run in RUNS:
        marks = [pytest.mark.slow] if run["slow"] else []
        yield pytest.param(run, id=run["name"], marks=marks)


@pytest.mark.parametrize("recorded", list(_cases()))
def test_a_recorded_scene_gives_its_recorded_results(recorded):
    result = simulate(scene_from_dict(record.runnable(recorded["scene"])))
    now = record.summarise(result)
    problems = record.differences(recorded, now)
    assert not problems, f"{recorded['name']} (recorded on {recorded['engine']}, now {result.summary['engine']}):\n" + (
        "\n".join(problems)
    )


def test_the_recorded_scenes_are_the_ones_the_script_lists():
    """results.json holds the scenes record.py lists, in its order: a scene added to, changed in or removed
    from the list is recorded (``record.py --draw``) before it is tested."""
    listed = [(e["name"], record.runnable(e["scene"]), e["slow"]) for e in record.scene_list()]
    stored = [(r["name"], record.runnable(r["scene"]), r["slow"]) for r in RUNS]
    assert [n for n, *_ in stored] == [n for n, *_ in listed]
    assert stored == listed


def test_the_recording_covers_what_it_says():
    """Both schemes, both laws with their options, every surface kind, both directions, every effect off."""
    scenes = [r["scene"] for r in RUNS]
    assert len(RUNS) >= 50 and sum(r["name"].startswith("random-") for r in RUNS) == record.RANDOM_SCENES
    assert {s.get("numerics", {}).get("scheme", "continuous") for s in scenes} == {"continuous", "paper"}
    assert {s["tip"]["law"] for s in scenes} == {"jkr", "kendall"}
    assert {s["surface"]["kind"] for s in scenes} == {"flat", "sphere", "sinusoid"}
    assert {s["path"].get("direction", "with_grain") for s in scenes} == {"with_grain", "against_grain"}
    options = {(k, str(v)) for s in scenes for k, v in s["tip"].items() if k != "law"}
    for option in ("adhesive_offset_ratio", "friction_coefficient", "compression_friction_coefficient"):
        assert any(k == option for k, _ in options), option
    assert {("peel_angle", "shaft"), ("compression_shear", "max")} <= options
    assert any(s.get("effects") == record.EFFECTS_OFF for s in scenes)
    # something happens in every named scene: a recording of nothing checks nothing
    for r in RUNS:
        if not r["name"].startswith("random-"):
            assert sum(r["transitions"].values()) > 0, r["name"]
