"""A run's steps on several threads (engine/compiled/driver.threads, steps.advance_steps): the same results as on
one, bit for bit. The suite itself runs on one thread a run (conftest); these tests set the count."""

import numpy as np
import pytest

from fibrillar import scene_from_dict, simulate
from fibrillar.engine.compiled import driver
from test_plugins import broken_site, fibrillar  # noqa: F401  (broken_site: a fixture)

SCENES = {
    "kendall on the sphere": {
        "array": {"count": 48},
        "tip": {"law": "kendall"},
        "numerics": {"step": 2e-8},
    },
    "jkr on a steep sinusoid, side contact": {
        "array": {"count": 48, "angle_deg": 80.0},
        "surface": {"kind": "sinusoid", "amplitude": 4e-6, "wavelength": 5e-6},
        "effects": {"side_contact": True},
    },
    "the paper's scheme": {"array": {"count": 48}, "numerics": {"scheme": "paper"}},
}


def _run(scene, monkeypatch, threads):
    monkeypatch.setenv("FIBRILLAR_THREADS", str(threads))
    return simulate(scene_from_dict(scene))


@pytest.mark.parametrize("name", SCENES)
def test_a_run_on_several_threads_is_the_run_on_one_bit_for_bit(name, monkeypatch):
    chunks = []
    launch = driver.Simulator._launch

    def counted(self, ranges, *args):
        chunks.append(len(ranges))
        return launch(self, ranges, *args)

    monkeypatch.setattr(driver.Simulator, "_launch", counted)
    one = _run(SCENES[name], monkeypatch, 1)
    assert chunks == []  # one thread: the step loop alone
    for threads in (2, 3):
        many = _run(SCENES[name], monkeypatch, threads)
        assert chunks and set(chunks) == {threads}  # 48 fibres: a range of at least MIN_PER_THREAD (16) a thread
        chunks.clear()
        a, b = dict(one.summary), dict(many.summary)
        a.pop("wall_time_s", None), b.pop("wall_time_s", None)
        assert a == b
        for column in one.trace.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(one.trace, column), getattr(many.trace, column), err_msg=column)
        assert one.events.dtype == many.events.dtype
        for field in one.events.dtype.names:
            np.testing.assert_array_equal(one.events[field], many.events[field], err_msg=field)


def test_the_fibres_are_shared_out_in_contiguous_ranges_of_at_least_min_per_thread(monkeypatch):
    from fibrillar.scene.assembly import assemble

    monkeypatch.setenv("FIBRILLAR_THREADS", "3")
    sim = driver.Simulator(assemble(scene_from_dict({"array": {"count": 40}})))
    assert sim._fibre_ranges() == [(0, 20), (20, 40)]  # 40 fibres: two ranges of at least 16
    monkeypatch.setenv("FIBRILLAR_THREADS", "1")
    assert sim._fibre_ranges() == [(0, 40)]


def test_a_kernel_fault_on_a_thread_is_named_as_on_one(broken_site, tmp_path, monkeypatch):  # noqa: F811
    """test_plugins' law whose compiled kernel returns NaN, on 40 fibres: the error names the same step, fibre
    and mode on two threads as on one (the chunk is replayed from its start on one thread to find them)."""
    scene = tmp_path / "nan.toml"
    scene.write_text('[array]\ncount = 40\n[tip]\nlaw = "broken_nan_kernel"\n[numerics]\nengine = "compiled"\n')
    lines = []
    for threads in ("1", "2"):
        monkeypatch.setenv("FIBRILLAR_THREADS", threads)
        result = fibrillar(broken_site, "run", str(scene), "-o", str(tmp_path / f"out{threads}"), "-q")
        assert result.returncode == 1, result.stderr
        lines.append([line for line in result.stderr.splitlines() if line.startswith("error:")])
    assert lines[0] == lines[1] and len(lines[0]) == 1


def test_one_simulator_run_again_on_another_number_of_threads_gives_the_same_run(monkeypatch):
    """A Simulator keeps its ranges' event buffers between runs: a second run with more threads (more ranges) must
    not take the first run's (it failed with an IndexError)."""
    from fibrillar.scene.assembly import assemble

    scene = scene_from_dict(SCENES["kendall on the sphere"])
    sim = driver.Simulator(assemble(scene))
    runs = []
    for threads in ("2", "3", "1"):
        monkeypatch.setenv("FIBRILLAR_THREADS", threads)
        runs.append(sim.run())
    for other in runs[:2]:  # (a Simulator's event log keeps every run's events: the traces and summaries compared)
        a, b = dict(other.summary), dict(runs[2].summary)
        a.pop("wall_time_s", None), b.pop("wall_time_s", None)
        assert a == b
        for column in other.trace.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(other.trace, column), getattr(runs[2].trace, column))


def test_a_thread_count_that_is_not_a_whole_number_is_refused_with_its_name(monkeypatch):
    from fibrillar import SimulationError

    monkeypatch.setenv("FIBRILLAR_THREADS", "auto")
    with pytest.raises(SimulationError, match=r"\$FIBRILLAR_THREADS must be a whole number of threads.*'auto'"):
        driver.threads()
