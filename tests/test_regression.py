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

The paper's scheme is compared by the same rule. The scenes in :data:`BATCH_DEPENDENT` are marked
``xfail(strict=False)``: on the numpy engine their results change when each fibre's swing-back is sampled
at its own count rather than at the longest sweep of the fibres that detached in the same step (as a
scheme written per fibre does), by the figures given there (``python tests/regression/batch_dependence.py``
measures them), so a per-fibre port is expected to move them; it must still pass every other scene. For
those scenes the file also holds ``per_fibre_swing``, the numpy engine's run with each swing at its own
count, and a run that matches either record passes (an XPASS then says the port matches one of them).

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

#: paper-scheme scenes whose results on the numpy engine depend on which fibres share a swing-back batch:
#: name -> what changed when each fibre's swing was sampled at its own count, nothing else changed
#: (``python tests/regression/batch_dependence.py``, 2026-12-20; splitting a batch into one-fibre calls that
#: keep the batch's count reproduces the recorded run exactly, so the count alone moves these). The two
#: paper-effects-off scenes do not depend on it: without reattachment no swing-back is sampled.
BATCH_DEPENDENT: dict[str, str] = {
    "paper-fig5-jkr-40": "11 272 of 124 972 transitions differ, max adhesion -6.8 %, mean shear drag -24 %",
    "paper-fig5-kendall-40": "160 027 counts differ on 23 563 (re-engagements 7 948 -> 56 923), max adhesion +114 %",
    "paper-sinusoid-kendall-40": "71 965 counts differ on 94 323 (re-engagements 30 907 -> 51 754), "
    "max adhesion -0.22 %, mean normal drag -48 %",
    "paper-flat-kendall-40": "170 560 counts differ on 31 113 (re-engagements 9 432 -> 58 554), max adhesion +89 %",
    "paper-fig5-jkr-short": "5 493 counts differ on 1 938 (re-engagements 615 -> 2 429), paper_oscillations 135 -> 360",
    "paper-fig5-kendall-short": "6 581 counts differ on 2 214 (re-engagements 697 -> 2 676), max adhesion +14 %",
    "paper-sinusoid-kendall-short": "4 041 counts differ on 1 824 (re-engagements 507 -> 1 655), max adhesion +136 %",
    "paper-flat-kendall-short": "6 894 counts differ on 3 378 (re-engagements 986 -> 3 351), max adhesion -39 %",
}


def _cases():
    for run in RUNS:
        marks = [pytest.mark.slow] if run["slow"] else []
        if run["name"] in BATCH_DEPENDENT:
            reason = "the numpy engine samples a batch's swing-backs at one count: " + BATCH_DEPENDENT[run["name"]]
            marks.append(pytest.mark.xfail(strict=False, reason=reason))
        yield pytest.param(run, id=run["name"], marks=marks)


@pytest.mark.parametrize("recorded", list(_cases()))
def test_a_recorded_scene_gives_its_recorded_results(recorded):
    result = simulate(scene_from_dict(record.runnable(recorded["scene"])))
    now = record.summarise(result)
    problems = record.differences(recorded, now)
    if problems and "per_fibre_swing" in recorded:  # a paper scheme that samples each fibre's swing alone
        alone = record.differences(recorded["per_fibre_swing"], now)
        problems = [] if not alone else ["against the batched swing-backs:", *problems, "per fibre:", *alone]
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
    assert set(BATCH_DEPENDENT) <= {r["name"] for r in RUNS}
    # something happens in every named scene: a recording of nothing checks nothing
    for r in RUNS:
        if not r["name"].startswith("random-"):
            assert sum(r["transitions"].values()) > 0, r["name"]
