"""The one engine: what it hands over, how it runs a part that does not compile, and the surface bounds
that let it skip shafts that provably clear (docs/model.md 9.3). Its physics is checked by the analytic
tests (tests/test_simulator.py and others) and against recorded results (tests/test_regression.py)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from fibrillar import simulate
from fibrillar.engine.compiled.scratch import memo
from fibrillar.scene.files import scene_from_dict
from fibrillar.scene.models import Scene

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def on(scene: Scene, engine: str) -> Scene:
    data = scene.model_dump(mode="json")
    data["numerics"]["engine"] = engine
    return scene_from_dict(data)


def example(name: str, count: int = 40, **tables) -> Scene:
    data = tomllib.loads((EXAMPLES / name).read_text())
    data.setdefault("array", {})["count"] = count
    for table, values in tables.items():
        data.setdefault(table, {}).update(values)
    return scene_from_dict(data)


def test_a_run_returns_the_events_it_kept():
    """Simulator(parts).run() once returned no events (only simulate() attached its log)."""
    from fibrillar import Simulator
    from fibrillar.scene.assembly import assemble

    parts = assemble(example("fig5-jkr.toml", count=5))
    result = Simulator(parts).run()
    assert result.events.size == sum(result.summary["transitions"].values())


def test_a_law_without_a_kernel_runs_as_python_and_compiled_refuses_it(tmp_path, monkeypatch, caplog):
    """engine = "auto" runs the rules as Python for a plugin law without a kernel, saying so once; "compiled"
    is a validation error naming the law and the key; "numpy" (the retired engine) says what to use."""
    import logging
    import sys
    import textwrap

    from fibrillar.plugins.registry import build_registry
    from fibrillar.scene.files import SceneError, parse_scene

    info = tmp_path / "fibrillar_fake_nokernel-0.0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fibrillar-fake-nokernel\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text("[fibrillar]\nnokernel = fibrillar_fake_nokernel\n")
    (tmp_path / "fibrillar_fake_nokernel.py").write_text(
        textwrap.dedent(
            """
            from fibrillar import hookimpl
            from fibrillar_jkr import JKR

            class NoKernel(JKR):
                name = "nokernel"

                def kernel(self):
                    return None

            @hookimpl
            def fibrillar_tip_laws():
                return [NoKernel]
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        registry = build_registry()
        text = '[array]\ncount = 2\n[tip]\nlaw = "nokernel"\n[path]\ndrag_distance = 1e-6\n'
        auto = parse_scene(text, registry=registry)
        from fibrillar import Simulator
        from fibrillar.scene.assembly import assemble

        with caplog.at_level(logging.WARNING, logger="fibrillar"):
            engine = Simulator(assemble(auto, registry))
        assert engine.python and engine.name == "python"
        [warning] = [r.getMessage() for r in caplog.records if "nokernel" in r.getMessage()]
        assert "rules run as Python" in warning and "docs/extending.md" in warning
        with pytest.raises(SceneError, match=r"numerics\.engine: the tip law 'nokernel' does not compile"):
            parse_scene(text + '[numerics]\nengine = "compiled"\n', source="s.toml", registry=registry)
        with pytest.raises(SceneError, match=r"numerics\.engine: the numpy engine was retired"):
            parse_scene(text + '[numerics]\nengine = "numpy"\n', source="s.toml", registry=registry)
    finally:
        sys.modules.pop("fibrillar_fake_nokernel", None)


STEEP_JKR_SINUSOID = {"tip": {"law": "jkr"}, "surface": {"amplitude": 3e-6, "wavelength": 5e-6}}


def _shafts_near_the_surface(tables, seed, n=4000, name="sinusoid-kendall.toml", kernel=False):
    """The bound copy of the rules for a 5-fibre scene (the sinusoid example's, else ``name``'s), its
    parameter arrays, and ``n`` random shafts (fibre, angle, length from 0.7 to 1.3 of its own, the tip
    within a few microns of the surface's mean line, tip sampled or not) as ``clearance``'s trailing arguments."""
    import sys

    from fibrillar import Simulator
    from fibrillar.physics.kernels import REST_LENGTH, ROOT_Y
    from fibrillar.scene.assembly import assemble

    engine = Simulator(assemble(example(name, count=5, **tables)))
    rules = sys.modules[engine.steps.r.__name__]  # the copy bound to the scene's kernels
    (FP, _, SP), C, frac = engine.rule_params, engine.constants, engine.frac  # as the engine passes them
    rng = np.random.default_rng(seed)
    shafts = []
    for _ in range(n):
        i = int(rng.integers(FP.shape[0]))
        theta = rng.uniform(0.05, np.pi - 0.05)
        length = FP[i, REST_LENGTH] * rng.uniform(0.7, 1.3)
        oy = FP[i, ROOT_Y] - length * np.sin(theta) + rng.uniform(-4e-6, 4e-6)
        seg = (0.0, rng.uniform(-1e-5, 1e-5), oy, 0.0, 0.0)
        tip = rules.WITH_TIP if rng.random() < 0.5 else rules.SHAFT_ONLY
        shafts.append((seg, frac, i, theta, length, 0.0, tip))
    if kernel:  # and the surface's kernel, whose params SP holds
        return rules, FP, SP, C, shafts, engine.surface_kernel
    return rules, FP, SP, C, shafts


@pytest.mark.parametrize("tables", [{}, STEEP_JKR_SINUSOID], ids=["kendall-sinusoid", "steep-jkr-sinusoid"])
def test_a_shaft_the_surface_bounds_call_clear_is_clear(tables):
    """rules.surely_clear, which lets the compiled engine skip sampling a shaft, says so only where the
    sampled clearance is > 0 (docs/model.md 9.3), for shafts at any angle and length near the surface."""
    rules, FP, SP, C, shafts = _shafts_near_the_surface(tables, seed=7)
    sure = 0
    for shaft in shafts:
        if rules.surely_clear(FP, SP, C, *shaft):
            sure += 1
            assert rules.clearance(FP, SP, C, *shaft, memo())[0] > 0
    assert 200 < sure < 3800  # both answers are tested


def test_the_local_bounds_of_a_rough_profile_call_clear_only_what_is_clear():
    """On a self-affine profile, rules.surely_clear with the surface's bounds over the stretch under the shaft
    (SurfaceKernel.bounds, docs/model.md 9.3, "Local bounds") says clear only where the sampled clearance is
    > 0, and proves far more shafts clear than the profile's global bounds do (its highest crest and steepest
    segment; the same rules with every block of the table holding those)."""
    from fibrillar.engine.compiled import thunks

    rules, FP, SP, C, shafts, kernel = _shafts_near_the_surface({}, seed=5, name="self-affine-jkr.toml", kernel=True)
    # the block table with the global bounds in every block (the periodic profile's constants; its line's data
    # holds the heights, the positions, then the table's lows, highs and steepest segments, SampledConstants)
    line = kernel.params.line
    data = line.data.copy()
    for k, value in enumerate((C[rules.HEIGHT_MIN], C[rules.HEIGHT_MAX], C[rules.SLOPE_MAX])):
        data[2 * line.n + k * line.blocks : 2 * line.n + (k + 1) * line.blocks] = value
    # the surface's buffer, as the rules take it (SP is the scene's)
    flat = thunks.buffer(kernel._replace(params=kernel.params._replace(line=line._replace(data=data))), "surface")
    sure = sure_globally = 0
    for shaft in shafts:
        if rules.surely_clear(FP, SP, C, *shaft):
            sure += 1
            assert rules.clearance(FP, SP, C, *shaft, memo())[0] > 0
        if rules.surely_clear(FP, flat, C, *shaft):
            sure_globally += 1
            assert rules.surely_clear(FP, SP, C, *shaft)  # the local bounds are never looser
    # measured: 1,545 against 1,176, of the 1,579 shafts whose clearance is > 0 (1,537 and 960 before the slope
    # bound was taken piece by piece from the sample nearest the tip)
    assert sure > 1.3 * sure_globally and sure < 3800, (sure, sure_globally)


def test_the_local_bounds_change_no_event():
    """The compiled engine gives the same events, bit for bit, on a self-affine profile with the surface's
    bounds (global and local: docs/model.md 9.3) as with none (every shaft sampled), side contact included."""
    from fibrillar.scene.rough import PeriodicSampled

    scene = example("self-affine-jkr.toml", count=12)
    bounded = simulate(on(scene, "compiled"))
    kernel = PeriodicSampled.kernel
    none = {"height_min": -np.inf, "height_max": np.inf, "slope_max": np.inf}
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(PeriodicSampled, "kernel", lambda self: kernel(self)._replace(**none))
        unbounded = simulate(on(scene, "compiled"))
    assert sum(v for k, v in bounded.summary["transitions"].items() if "4" in k) > 0  # side contact happened
    assert bounded.summary["transitions"] == unbounded.summary["transitions"]
    assert bounded.events.tobytes() == unbounded.events.tobytes()
    assert np.array_equal(bounded.trace.normal_force, unbounded.trace.normal_force)


def _sample_gaps(rules, FP, SP, seg, frac, i, theta, length, s, tip):
    """Every sample's clearance of a shaft, as clearance computes each (no skipping, no refinement)."""
    top = frac.size - 1 if tip != rules.SHAFT_ONLY else frac.size - 2
    c, sn = np.cos(theta), np.sin(theta)
    return np.array([rules._shaft_gap(FP, SP, seg, i, c, sn, length * frac[j], s) for j in range(top + 1)])


@pytest.mark.parametrize("name", ["self-affine-jkr.toml", "sinusoid-kendall.toml"])
def test_the_clearance_bound_is_below_every_sample(name):
    """rules.clear_bound's bound (height, slope from the sample nearest the tip, piece by piece: docs/model.md
    9.3) lies below every sample's clearance, for shafts at any angle near the surface and for shafts whose tip
    rests on the profile (a held tip's), where the slope from the tip is what proves them clear."""
    from fibrillar.physics.kernels import ROOT_X, ROOT_Y

    rules, FP, SP, C, shafts = _shafts_near_the_surface({}, seed=3, n=1500, name=name)
    rng = np.random.default_rng(4)
    held = []
    for seg, frac, i, _, length, s, _ in shafts[:750]:  # the tip put on the surface: a held tip's shaft
        theta = rng.uniform(0.3, 2.8)
        tip_x = FP[i, ROOT_X] - length * np.cos(theta)
        oy = FP[i, ROOT_Y] - length * np.sin(theta) - rules.k_height(SP, tip_x - seg[1])
        held.append(((seg[0], seg[1], oy, 0.0, 0.0), frac, i, theta, length, s, rules.SHAFT_ONLY))
    proven = {"near": 0, "held": 0}
    for kind, group in (("near", shafts), ("held", held)):
        for shaft in group:
            bound, margin = rules.clear_bound(FP, SP, C, *shaft)
            gaps = _sample_gaps(rules, FP, SP, *shaft)
            assert not bound > gaps.min(), (kind, bound, gaps.min())
            if bound > margin:
                proven[kind] += 1
                assert rules.clearance(FP, SP, C, *shaft, memo())[0] > 0
    assert proven["near"] > 100 and proven["held"] > 50, proven  # both kinds are proven clear, some of them


def test_a_proof_carried_over_calls_clear_only_what_is_clear():
    """rules.kept_clear (docs/model.md 9.3, "A proof carried over"): a proof kept for one shaft (its clearance,
    or the bound) calls another shaft clear only where that shaft's sampled clearance is > 0, for shafts moved
    by up to a micron and turned, as a free shaft moves with the backing and a held one turns about its tip."""
    rules, FP, SP, C, shafts = _shafts_near_the_surface({}, seed=9, n=3000, name="self-affine-jkr.toml")
    S = np.zeros((FP.shape[0], len(rules.STATE_COLUMNS)))
    rng = np.random.default_rng(10)
    carried = 0
    for seg, frac, i, theta, length, s, _ in shafts:
        first = (seg, frac, i, theta, length, s, rules.SHAFT_ONLY)
        gap = rules.clearance(FP, SP, C, *first, memo())[0]
        S[i] = 0.0
        rules.keep_clear(FP, S, seg, frac, i, theta, length, s, gap)
        assert (S[i, rules.CLEAR_LOW] > 0) == (gap > 0)
        move = 10.0 ** rng.uniform(-9, -6) * rng.choice([-1.0, 1.0], size=2)
        moved = ((seg[0], seg[1] + move[0], seg[2] + move[1], 0.0, 0.0), frac, i)
        turned = (theta + rng.normal(0, 1e-3), length * (1 + rng.normal(0, 1e-3)), s)
        if rules.kept_clear(FP, S, C, *moved, *turned):
            carried += 1
            assert rules.clearance(FP, SP, C, *moved, *turned, rules.SHAFT_ONLY, memo())[0] > 0
    assert carried > 300, carried


@pytest.mark.parametrize(
    ("tables", "name"),
    [({}, "sinusoid-kendall.toml"), (STEEP_JKR_SINUSOID, "sinusoid-kendall.toml"), ({}, "self-affine-jkr.toml")],
    ids=["kendall-sinusoid", "steep-jkr-sinusoid", "jkr-self-affine"],
)
def test_skipping_the_samples_that_cannot_be_lowest_changes_no_clearance(tables, name):
    """rules.clearance, which skips the samples the slope bound proves higher than the lowest, returns what
    the full scan (no slope bound) returns, bit for bit (docs/model.md 9.3), for shafts above, touching and
    inside the surface; on a self-affine profile with the slope bound over the shaft's stretch ("Local bounds")."""
    from fibrillar.engine.compiled import rules as template

    rules, FP, SP, C, shafts = _shafts_near_the_surface(tables, seed=11, name=name)
    full = C.copy()
    full[template.SLOPE_MAX] = np.inf
    assert np.isfinite(C[template.SLOPE_MAX])
    touching = 0
    for shaft in shafts:
        skipped = rules.clearance(FP, SP, C, *shaft, memo())
        scanned = rules.clearance(FP, SP, full, *shaft, memo())
        assert np.array(skipped).tobytes() == np.array(scanned).tobytes()
        touching += skipped[0] <= 0
    assert 200 < touching < 3800  # shafts in contact and clear both tested


@pytest.mark.parametrize(
    ("tables", "name"),
    [(STEEP_JKR_SINUSOID, "sinusoid-kendall.toml"), ({}, "sinusoid-kendall.toml"), ({}, "self-affine-jkr.toml")],
    ids=["steep-jkr-sinusoid", "kendall-sinusoid", "jkr-self-affine"],
)
def test_samples_carried_from_angle_to_angle_change_no_clearance(tables, name):
    """rules.clearance with a memo carried from the same shaft at earlier angles (docs/model.md 9.7, "Samples
    carried from angle to angle"), as solve_angle carries it through its walk and its bracket, returns what a
    fresh scan returns, bit for bit; and the memo spares most of the samples the fresh scan evaluates (so this
    tests it)."""
    rules, FP, SP, C, shafts = _shafts_near_the_surface(tables, seed=13, n=600, name=name)
    full = C.copy()
    full[rules.SLOPE_MAX] = np.inf  # every sample evaluated: the memo then holds every sample's clearance
    rng = np.random.default_rng(14)
    evaluated_carried = evaluated_fresh = 0
    for seg, frac, i, theta, length, s, tip in shafts:
        M = memo()
        top = frac.size - 1 if tip else frac.size - 2
        # the angles a clearing-angle search visits: a start, turns doubling from 1e-3 rad, then a bracket
        # closing on a root (here a random point), and now and then a jump back to a far angle
        angles = [theta, theta + 1e-3, theta + 3e-3, theta + 7e-3]
        root = theta + rng.uniform(0.0, 7e-3)
        lo, hi = theta, theta + 7e-3
        for _ in range(12):
            mid = lo + rng.uniform(0.2, 0.8) * (hi - lo)
            lo, hi = (mid, hi) if mid < root else (lo, mid)
            angles.append(mid)
        angles.insert(8, theta + rng.uniform(-0.5, 0.5))
        for angle in angles:
            carried = rules.clearance(FP, SP, C, seg, frac, i, angle, length, s, tip, M)
            F = memo()
            alone = rules.clearance(FP, SP, C, seg, frac, i, angle, length, s, tip, F)
            assert np.array(carried).tobytes() == np.array(alone).tobytes(), (i, angle)
            E = memo()
            rules.clearance(FP, SP, full, seg, frac, i, angle, length, s, tip, E)
            exact = E[1 : top + 2]
            if np.isfinite(exact).all():
                evaluated_carried += int(np.sum(M[1 : top + 2] == exact))  # a skipped sample holds a bound
                evaluated_fresh += int(np.sum(F[1 : top + 2] == exact))
    # measured: 0.39 (steep JKR sinusoid), 0.51 (Kendall sinusoid), 0.44 (self-affine) of the fresh scans' samples
    assert evaluated_carried < 0.6 * evaluated_fresh, (evaluated_carried, evaluated_fresh)


@pytest.mark.parametrize(
    ("tables", "name"),
    [(STEEP_JKR_SINUSOID, "sinusoid-kendall.toml"), ({}, "self-affine-jkr.toml")],
    ids=["steep-jkr-sinusoid", "jkr-self-affine"],
)
def test_samples_carried_from_step_to_step_change_no_clearance(tables, name):
    """rules.carry_memo (docs/model.md 9.7, "... and from step to step"): a fibre's memo of its clearing-angle
    scans, kept from one step to the next while the surface moves under the root by up to 0.2 um a step and the
    shaft turns, lets clearance return what a fresh scan returns, bit for bit, and spares it samples (so this
    tests it); where the surface states no slope bound it carries nothing."""
    rules, FP, SP, C, shafts = _shafts_near_the_surface(tables, seed=15, n=200, name=name)
    rng = np.random.default_rng(16)
    evaluated_carried = evaluated_fresh = 0
    full = C.copy()
    full[rules.SLOPE_MAX] = np.inf
    for seg, frac, i, theta, length, s, _ in shafts:
        M = rules.fresh(memo())  # the fibre's memo, kept from step to step (a row of S in the engine)
        top = frac.size - 1
        for _ in range(8):  # steps: the surface moved under the root, the shaft turned a little
            seg = (seg[0], seg[1] + rng.uniform(-2e-7, 2e-7), seg[2] + rng.uniform(-2e-8, 2e-8), 0.0, 0.0)
            theta += rng.normal(0.0, 2e-3)
            rules.carry_memo(FP, C, seg, frac, i, s, M)
            # the step's first scan, from the memo the steps before left, against a fresh one: which samples each
            # evaluates (an evaluated sample holds its clearance; a skipped one a bound below it)
            first, F, E = M.copy(), memo(), memo()
            rules.clearance(FP, SP, C, seg, frac, i, theta, length, s, rules.WITH_TIP, first)
            rules.clearance(FP, SP, C, seg, frac, i, theta, length, s, rules.WITH_TIP, rules.fresh(F))
            rules.clearance(FP, SP, full, seg, frac, i, theta, length, s, rules.WITH_TIP, rules.fresh(E))
            exact = E[1 : top + 2]
            if np.isfinite(exact).all():
                evaluated_fresh += int(np.sum(F[1 : top + 2] == exact))
                evaluated_carried += int(np.sum(first[1 : top + 2] == exact))
            for angle in (theta, theta + 1e-3, theta + 4e-4, theta + 6e-4):  # a walk and a bracket, as solve_angle's
                carried = rules.clearance(FP, SP, C, seg, frac, i, angle, length, s, rules.WITH_TIP, M)
                F = memo()
                alone = rules.clearance(FP, SP, C, seg, frac, i, angle, length, s, rules.WITH_TIP, rules.fresh(F))
                assert np.array(carried).tobytes() == np.array(alone).tobytes(), (i, angle)
    # measured: 0.57 (steep JKR sinusoid) and 0.66 (self-affine) of the fresh first scans' samples
    assert evaluated_carried < 0.8 * evaluated_fresh, (evaluated_carried, evaluated_fresh)
    # no slope bound: the memo is emptied, not carried
    M = memo()
    seg, frac, i, theta, length, s, _ = shafts[0]
    rules.clearance(FP, SP, C, seg, frac, i, theta, length, s, rules.WITH_TIP, rules.fresh(M))
    rules.carry_memo(FP, C, seg, frac, i, s, M)
    assert M[0] == M[0]  # the root has not moved: kept
    rules.carry_memo(FP, full, (seg[0], seg[1] + 1e-9, *seg[2:]), frac, i, s, M)
    assert M[0] != M[0]


def test_the_surface_bounds_change_no_event(monkeypatch):
    """The compiled engine gives the same events, bit for bit, with the surface's bounds as without them
    (they only let it skip sampling shafts that provably clear, samples that cannot be the lowest, and samples
    the memo of a clearing-angle search proves higher: docs/model.md 9.3, 9.7): a steep JKR sinusoid with side
    contact."""
    from fibrillar import Sinusoid

    scene = example("sinusoid-kendall.toml", count=10, numerics={"step": 2e-8}, **STEEP_JKR_SINUSOID)
    bounded = simulate(on(scene, "compiled"))
    kernel = Sinusoid.kernel
    monkeypatch.setattr(
        Sinusoid, "kernel", lambda self: kernel(self)._replace(height_min=-np.inf, height_max=np.inf, slope_max=np.inf)
    )
    unbounded = simulate(on(scene, "compiled"))
    assert sum(v for k, v in bounded.summary["transitions"].items() if "4" in k) > 0  # side contact happened
    assert bounded.summary["transitions"] == unbounded.summary["transitions"]
    assert bounded.events.tobytes() == unbounded.events.tobytes()
    assert np.array_equal(bounded.trace.normal_force, unbounded.trace.normal_force)


def test_the_compiled_engine_hands_over_its_event_rows_unchanged():
    """as_events (compiled) converts the engine's float rows to EVENT_DTYPE as numpy's casts do."""
    from fibrillar.engine.compiled import rules
    from fibrillar.engine.compiled.driver import as_events
    from fibrillar.engine.events import EVENT_DTYPE

    rng = np.random.default_rng(3)
    rows = rng.uniform(-1e-5, 1e-5, (500, len(rules.EVENT_COLUMNS)))
    for col, top in ((rules.E_STEP, 6000), (rules.E_ORDER, 2**40), (rules.E_FIBRE, 10_000)):
        rows[:, col] = rng.integers(0, top, 500)
    for col in (rules.E_BEFORE, rules.E_AFTER, rules.E_CAUSE):
        rows[:, col] = rng.integers(0, 11, 500)
    want = np.empty(500, dtype=EVENT_DTYPE)
    for j, name in enumerate(EVENT_DTYPE.names):
        want[name] = rows[:, j]
    got = np.empty(500, dtype=EVENT_DTYPE)
    as_events(rows, got)
    assert got.tobytes() == want.tobytes()
