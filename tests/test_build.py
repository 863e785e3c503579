"""The compiled engine bound to a scene's kernels, and cached on disk for the next process."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from fibrillar.engine.compiled import build, indirect, thunks
from fibrillar.engine.compiled.driver import kernels_of
from fibrillar.physics.kernels import LawKernel
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import scene_from_dict
from fibrillar_jkr import JKR

RUN = textwrap.dedent(
    """
    from fibrillar.engine.compiled.build import is_cached
    from fibrillar.scene.assembly import assemble
    from fibrillar.scene.files import scene_from_dict
    from fibrillar import Simulator, simulate
    scene = scene_from_dict({"array": {"count": 2}, "tip": {"law": "jkr"}, "surface": {"kind": "flat"},
                             "path": {"indentation": 1e-6, "load_distance": 4e-6, "drag_distance": 1e-6,
                                      "unload_distance": 4e-6}, "numerics": {"step": 5e-8}})
    steps = Simulator(assemble(scene)).steps  # the engine the scene runs on
    print("cached before:", is_cached(steps))
    print("steps module:", steps.__name__)
    summary = simulate(scene).summary
    print("engine:", summary["engine"])
    print("transitions:", sorted(summary["transitions"].items()))
    # numba compiles a function once per distinct argument types, a literal int or bool included: each
    # rule should be compiled once (only a fresh compilation fills the callees' overloads)
    import sys
    bound = [m for n, m in sys.modules.items() if n.startswith(("fibrillar_rules_", "fibrillar_steps_"))]
    bound.append(sys.modules["fibrillar.engine.compiled.record"])
    twice = sorted(f"{name} x{len(f.overloads)}" for m in bound for name, f in vars(m).items()
                   if hasattr(f, "overloads") and getattr(f, "__module__", "") == m.__name__ and len(f.overloads) > 1)
    print("compiled more than once:", twice)
    """
)


def _run(env=None):
    return subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True, text=True, check=True)


def test_a_new_process_finds_the_compiled_engine_on_disk(tmp_path):
    """In the suite's own engine cache (the workers' warm-up, conftest.WARM, compiled this engine already, unless this
    test came first): whatever the first process found, the next one loads the engine from disk and compiles nothing.
    Then `fibrillar cache` on a copy of that engine's files (as numba laid them out) lists it with its kernels, and
    --clear removes it and nothing else. The engine compiled in an empty cache: the slow test below."""
    first = _run()
    assert "engine: compiled" in first.stdout
    second = _run()
    assert "cached before: True" in second.stdout and "engine: compiled" in second.stdout
    assert "compiling" not in second.stderr
    assert first.stdout.splitlines()[1:4] == second.stdout.splitlines()[1:4]  # the same module, the same transitions
    from fibrillar.engine.compiled import cache

    [module] = [line.split()[-1] for line in second.stdout.splitlines() if line.startswith("steps module:")]
    [engine] = [e for e in cache.cached_engines() if e.key == module.rsplit("_", 1)[-1]]
    source, target = build.cache_dir() / "engines", tmp_path / "engines"
    places = dict(zip(cache.machine_code_folders(source), cache.machine_code_folders(target), strict=True))
    places[source] = target
    for path in engine.files:  # each file to its place in the copy: beside the modules, or where numba keeps code
        folder = places[path.parent]
        folder.mkdir(parents=True, exist_ok=True)
        (folder / path.name).write_bytes(path.read_bytes())
    env = {**os.environ, "FIBRILLAR_CACHE_DIR": str(tmp_path)}
    (target / "notes.txt").write_text("mine")
    cli = [sys.executable, "-m", "fibrillar.cli", "cache"]
    shown = subprocess.run(cli, env=env, capture_output=True, text=True, check=True).stdout
    [line] = [line for line in shown.splitlines() if "MB  compiled" in line]
    assert "fibrillar_jkr.JKR.hold_margin" in line and "Flat.height" in line and "1 engine(s), 0 part(s)" in shown
    cleared = subprocess.run([*cli, "--clear"], env=env, capture_output=True, text=True, check=True).stdout
    assert cleared.startswith("removed 1 compiled module(s)")
    assert [p.name for p in tmp_path.rglob("*") if p.is_file()] == ["notes.txt"]
    assert "0 engine(s), 0 part(s)" in subprocess.run(cli, env=env, capture_output=True, text=True, check=True).stdout
    assert engine.files[0].exists(), "--clear on the copy removed the suite's own cache"


@pytest.mark.slow
def test_an_empty_cache_compiles_the_engine_once_and_each_rule_once(tmp_path):
    """The bundled engine compiled from nothing (about 40 s of CPU, so a slow test: the suite's warm-up compiles the
    same engine into the suite's cache): the first process compiles it, each rule once, and the next loads it."""
    env = {**os.environ, "FIBRILLAR_CACHE_DIR": str(tmp_path)}
    first = _run(env)
    assert "cached before: False" in first.stdout and "engine: compiled" in first.stdout
    assert "compiling the engine" in first.stderr
    assert "compiled more than once: []" in first.stdout
    second = _run(env)
    assert "cached before: True" in second.stdout and "engine: compiled" in second.stdout
    assert "compiling" not in second.stderr
    assert len(list((tmp_path / "engines").glob("fibrillar_steps_*.py"))) == 1


def test_the_cache_listing_finds_the_machine_code_where_numba_cache_dir_puts_it(tmp_path, monkeypatch):
    """With $NUMBA_CACHE_DIR set, numba keeps a copy's machine code there, not beside it: `fibrillar cache` said
    "not compiled yet" and --clear left it. A copy and its index and code laid out as numba lays them."""
    from numba.core import config

    from fibrillar.engine.compiled import cache

    key = "0123456789abcdef0123"
    engines = tmp_path / "fibrillar" / "engines"
    engines.mkdir(parents=True)
    (engines / f"fibrillar_rules_{key}.py").write_text(f"{build.KERNELS_LINE} law=any\n")
    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path / "numba"))
    [code] = [f for f in cache.machine_code_folders(engines) if f.name != "__pycache__"]
    code.mkdir(parents=True)
    for suffix in ("nbi", "1.nbc"):
        (code / f"fibrillar_rules_{key}.run-10.py311.{suffix}").write_bytes(b"x" * 100)
    (code / "someone_elses.run-1.py311.nbi").write_bytes(b"y")
    [engine] = cache.cached_engines(tmp_path / "fibrillar")
    size = 200 + len(f"{build.KERNELS_LINE} law=any\n")
    assert engine.compiled and engine.size == size
    assert cache.clear(tmp_path / "fibrillar") == (1, size)
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == ["someone_elses.run-1.py311.nbi"]


def test_one_bound_engine_per_combination_of_kernels():
    """Kernels bound by name (as the rules run as Python bind them) give one copy per combination."""
    a = build.engine_steps(*kernels("jkr", "flat"), python=True)
    assert build.engine_steps(*kernels("jkr", "flat"), python=True) is a
    b = build.engine_steps(*kernels("kendall", "flat"), python=True)
    assert b is not a and b.__name__ != a.__name__


LAWS, ANALYTIC = ("jkr", "kendall"), ("sphere", "sinusoid", "flat")


def test_the_bundled_parts_share_one_engine_and_every_other_part_shares_another():
    """Compiled, a bundled law on a bundled analytic surface runs on the one engine of the bundled parts, the law
    and the surface chosen by the kind codes of their params (union.py: inlined, the fastest runs); every other
    scene (a sampled profile, a law of another package) on the one engine that calls the parts through their
    buffers (indirect.py); the paper's scheme (on its sampled grid) has its own."""
    from fibrillar import Simulator

    def engine(law, surface, **numerics):
        scene = {"tip": {"law": law}, "surface": {"kind": surface}, "numerics": numerics}
        return Simulator(assemble(scene_from_dict(scene)))

    by_surface = {surface: {engine(law, surface).steps for law in LAWS} for surface in ANALYTIC}
    assert len(set().union(*by_surface.values())) == 1
    # the surfaces' kind codes: which surface each scene's params select
    assert {engine("jkr", surface).rule_params[2][0] for surface in ANALYTIC} == set(range(len(ANALYTIC)))
    # the kind codes: which law each scene's params select
    assert {engine(law, "flat").rule_params[1][0] for law in LAWS} == set(range(len(LAWS)))
    sampled = [engine(law, "self_affine") for law in LAWS]
    assert len({s.steps for s in sampled}) == 1 and not {s.steps for s in sampled} & set().union(*by_surface.values())
    # each scene's buffers hold its own parts' thunks
    addresses = [tuple(s.rule_params[1][: len(indirect.ROLES["law"])]) for s in sampled]
    assert addresses[0] != addresses[1] and all(all(a) for a in addresses)
    paper = {engine(law, surface, scheme="paper").steps for law, surface in [("jkr", "sphere"), ("kendall", "flat")]}
    assert len(paper) == 1 and not paper & {sampled[0].steps}


def test_a_law_of_another_package_runs_through_thunks_of_its_own():
    """A law of another package (here: JKR's margin halved) shares the compiled engine, through thunks of its
    own that compute what its functions compute; where the rules run as Python, each part's own functions are
    bound."""
    import ctypes

    import numba

    fibre, law, surface = kernels("jkr", "flat")
    other = LawKernel(numba.njit(_halved_hold_margin), law.slide_floor, law.shear_limits, law.params)
    bound = thunks.bind(other, surface, python=False)
    assert bound.law == indirect.Through("law") and bound.surface == indirect.Through("surface")
    own = thunks.buffer(law, "law")
    assert tuple(bound.law_params[:3]) != tuple(own[:3])  # a module of thunks per kernel
    # the thunk, called as the rules call it (a C function of the params' address, its floats and an out array)
    hold = ctypes.CFUNCTYPE(None, ctypes.c_void_p, *[ctypes.c_double] * 3, ctypes.POINTER(ctypes.c_double))
    out = (ctypes.c_double * 1)()
    params = bound.law_params.ctypes.data + 8 * indirect.HEADER
    for n, t, peel in [(1e-8, 2e-9, 0.0), (-3e-9, 1e-9, 0.2), (0.0, -5e-8, 1.0)]:
        hold(int(bound.law_params[0]))(params, n, t, peel, out)
        assert out[0] == 0.5 * law.hold_margin(law.params, n, t, peel)
    assert thunks.bind(law, surface, python=True).law is law


_JKR_MARGIN = JKR.hold_margin  # the scalar function (on the class: fibrillar.physics.scalar.ScalarMethod)


def test_a_parts_buffer_keeps_the_params_it_points_into_alive():
    """A buffer holds the addresses of its part's arrays (a sampled profile's samples): it keeps them alive, so
    that the rules' params outlive the Simulator and the kernel that made them."""
    import gc
    import weakref

    from fibrillar.physics.surface import Sphere, SphereParams

    kernel = Sphere(SphereParams()).sampled(-2e-5, 2e-5, 5e-8).kernel()
    xs = np.linspace(-1.9e-5, 1.9e-5, 7)
    expected = [kernel.height(kernel.params, x) for x in xs]
    samples = weakref.ref(kernel.params.data)  # the array the buffer points into
    buffer = thunks.buffer(kernel, "surface")
    del kernel
    gc.collect()
    assert samples() is not None
    assert [thunks.call(buffer, "surface", "height", x)[0] for x in xs] == expected
    del buffer
    gc.collect()
    assert samples() is None  # and nothing else holds it


def _halved_hold_margin(c, normal, tangential, peel):
    return 0.5 * _JKR_MARGIN(c, normal, tangential, peel)


def kernels(law, surface):
    return kernels_of(assemble(scene_from_dict({"tip": {"law": law}, "surface": {"kind": surface}})))


@pytest.mark.parametrize(
    "template, starts",
    [
        ("rules.py", "from fibrillar.engine.compiled.unbound import"),
        ("steps.py", "from fibrillar.engine.compiled import rules as r"),
    ],
)
def test_the_templates_bind_one_import(template, starts):
    text = (build._TEMPLATES / template).read_text()
    bound = build._bind(text, starts, "import bound_here as r")
    assert bound.count("bound by fibrillar.engine.compiled.build") == 1
    assert starts not in bound
    # the rest of the template is unchanged
    assert len(bound.splitlines()) <= len(text.splitlines())
    compile(bound, template, "exec")


def test_the_engine_runs_as_python_under_numba_disable_jit():
    """NUMBA_DISABLE_JIT=1 runs the bound rules as Python (to profile them), with the same transitions. Both
    runs use the suite's engine cache (the compiled run's engine is JKR on the flat, which other tests compile
    too; a fresh cache is test_a_new_process_finds_the_compiled_engine_on_disk's)."""
    run = [sys.executable, "-c", RUN]
    env = dict(os.environ)
    python = subprocess.run(run, env={**env, "NUMBA_DISABLE_JIT": "1"}, capture_output=True, text=True, check=True)
    compiled = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
    line = next(s for s in compiled.stdout.splitlines() if s.startswith("transitions:"))
    assert line != "transitions: []" and line in python.stdout.splitlines()


def test_the_rules_are_compiled_without_reference_counting():
    """The rules and the per-fibre loops allocate nothing, so numba's reference counting (an atomic
    increment and decrement of every array argument at every call) is off in them."""
    from numba.core.registry import CPUDispatcher

    from fibrillar.engine.compiled import rules, steps

    rules_jitted = [f for f in vars(rules).values() if isinstance(f, CPUDispatcher) and f.__module__ == rules.__name__]
    assert len(rules_jitted) > 20
    loops = [steps.advance_fibres, steps.forces, steps.array_view, steps._quiet]
    for f in rules_jitted + loops:
        assert f.targetoptions.get("_nrt") is False, f.__name__


@pytest.mark.parametrize("changed", ["illinois.py", "record.py", "kernels.py", "modes.py"])
def test_a_changed_shared_module_gives_a_new_bound_engine(monkeypatch, changed):
    """The bound copies' disk cache holds the machine code of the modules they call (illinois, record) and
    the constants they import (the fibre columns of physics/kernels.py, the mode and cause codes of
    physics/modes.py): a change to any must give a fresh copy, not the stale cache."""
    kernels = kernels_of(assemble(scene_from_dict({"tip": {"law": "jkr"}, "surface": {"kind": "flat"}})))
    before = build.engine_steps(*kernels).__name__
    real = build.Path.read_bytes

    def edited(path):
        data = real(path)
        return data + b"\n# edited\n" if path.name == changed else data

    monkeypatch.setattr(build.Path, "read_bytes", edited)
    assert build.engine_steps(*kernels).__name__ != before


def test_the_cache_key_covers_every_module_the_templates_import():
    """Every fibrillar module the rules and the step loop import, directly or not, is in the key."""
    text = "".join((build._TEMPLATES / name).read_text() for name in ("rules.py", "steps.py"))
    found = {"/".join(path.parts[-2:]) for path in build.imported_sources(text)}
    assert {"compiled/illinois.py", "compiled/record.py", "physics/kernels.py", "physics/modes.py"} <= found


def _ast_imports(text):
    """What the cache key's walk found before (ast): every absolute import's module, and module.name."""
    import ast

    names = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names += [a.name for a in node.names]
    return names


def test_the_import_scan_finds_what_ast_finds():
    """build.imported_names (a scan of import lines, for speed) finds every import ast finds, in every source file
    of the package; where it finds more, those are the docstrings' examples, which only add files to the key."""
    import fibrillar

    root = Path(fibrillar.__file__).parent
    for path in sorted(root.rglob("*.py")):
        text = path.read_text()
        assert set(_ast_imports(text)) <= set(build.imported_names(text)), path
    text = "".join((build._TEMPLATES / name).read_text() for name in ("rules.py", "steps.py"))
    fibrillar_only = {n for n in _ast_imports(text) if n.startswith("fibrillar.")}
    assert fibrillar_only == {n for n in build.imported_names(text) if n.startswith("fibrillar.")}


def test_a_kernels_fingerprint_is_of_its_source_not_of_where_it_is_installed(tmp_path):
    """The bound engines' cache key (build._fingerprint) is the same for the same kernel module installed at two
    paths and at any time (so an engine compiled in one install serves another: docs/performance.md, "A portable
    cache"), and changes with the module's contents."""
    import importlib.util

    source = "import numba\n\n\n@numba.njit\ndef k(x):\n    return (lambda y: 2.0 * y)(x)\n"

    def written(folder, text):
        folder.mkdir()
        path = folder / "fibrillar_fingerprint_probe.py"
        path.write_text(text)
        return path

    def fingerprint(path):
        spec = importlib.util.spec_from_file_location("fibrillar_fingerprint_probe", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        try:
            spec.loader.exec_module(module)
            return build._fingerprint(module.k)
        finally:
            del sys.modules[spec.name]

    one = written(tmp_path / "one", source)
    here = fingerprint(one)
    assert fingerprint(written(tmp_path / "two", source)) == here  # another path (the nested lambda's code too)
    os.utime(one, ns=(0, 0))
    assert fingerprint(one) == here  # another time: the same file read again
    assert fingerprint(written(tmp_path / "three", source.replace("2.0", "3.0"))) != here
