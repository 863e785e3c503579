"""Plugins: every declared entry point loads; a broken one is named and the rest keep working."""

import importlib.metadata
import os
import re
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest

from fibrillar.plugins.registry import PluginError, build_registry
from fibrillar.scene.files import SceneError, parse_scene

ROOT = Path(__file__).resolve().parents[1]


def declared_entry_points():
    """Every entry point the project's own plugin packages declare in their pyproject.toml."""
    found = []
    for pyproject in sorted((ROOT / "plugins").glob("*/pyproject.toml")):
        meta = tomllib.loads(pyproject.read_text())
        for name, target in meta["project"].get("entry-points", {}).get("fibrillar", {}).items():
            found.append((meta["project"]["name"], name, target))
    return found


def test_bundled_plugins_declare_entry_points():
    assert {name for _, name, _ in declared_entry_points()} >= {"jkr", "kendall"}


@pytest.mark.parametrize(("dist", "name", "target"), declared_entry_points())
def test_every_declared_entry_point_is_installed_and_loads(registry, dist, name, target):
    installed = {(ep.name, ep.value) for ep in importlib.metadata.entry_points(group="fibrillar")}
    assert (name, target) in installed, f"{dist} is not installed: pip install the plugins/ packages"
    ep = next(ep for ep in importlib.metadata.entry_points(group="fibrillar") if ep.name == name)
    module = ep.load()
    assert registry.manager.get_plugin(name) is module
    provided = [e for e in registry.laws.values() if e.plugin == name]
    assert provided and all(e.distribution.startswith(dist) for e in provided)


def test_installed_environment_has_no_plugin_problems(registry):
    assert registry.problems == []


def test_missing_default_law_is_named():
    registry = build_registry()
    del registry.laws["jkr"]
    with pytest.raises(SceneError) as info:
        parse_scene("[tip]\ntip_radius = 1e-7", source="s.toml", registry=registry)
    assert info.value.lines == [
        "s.toml: tip.law: unknown tip law 'jkr' (registered: "
        + ", ".join(sorted(registry.laws))
        + "), the default when a scene names none"
    ]


def test_core_never_imports_the_bundled_laws_by_name():
    for path in (ROOT / "src" / "fibrillar").glob("*.py"):
        text = path.read_text()
        assert "fibrillar_jkr" not in text and "fibrillar_kendall" not in text, path.name


# -- plugins that go wrong ----------------------------------------------------


def fake_plugin(where: Path, dist: str, name: str, module: str, source: str | None) -> None:
    """A distribution on sys.path with one fibrillar entry point (and its module, if given)."""
    info = where / f"{dist.replace('-', '_')}-0.0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text(f"[fibrillar]\n{name} = {module}\n")
    if source is not None:
        (where / f"{module}.py").write_text(textwrap.dedent(source))


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for mod in [m for m in sys.modules if m.startswith("fibrillar_fake")]:
        del sys.modules[mod]


def problems_of(registry, name):
    return [str(p) for p in registry.problems if p.plugin == name]


def test_plugin_that_fails_to_import(plugin_dir):
    fake_plugin(
        plugin_dir, "fibrillar-fake-broken", "broken", "fibrillar_fake_broken", "import not_a_module_anywhere\n"
    )
    registry = build_registry()
    [message] = problems_of(registry, "broken")
    assert "plugin 'broken' (from fibrillar-fake-broken 0.0.1): failed to load: ModuleNotFoundError" in message
    assert {"jkr", "kendall"} <= set(registry.laws)
    with pytest.raises(PluginError, match="tip law 'broken' is not available: plugin 'broken'"):
        registry.law("broken")
    with pytest.raises(SceneError, match="tip.law: tip law 'broken' is not available"):
        parse_scene('[tip]\nlaw = "broken"', registry=registry)
    assert parse_scene('[tip]\nlaw = "kendall"', registry=registry).tip.law == "kendall"


def test_plugin_whose_module_is_missing(plugin_dir):
    fake_plugin(plugin_dir, "fibrillar-fake-ghost", "ghost", "fibrillar_fake_ghost_module", None)
    registry = build_registry()
    [message] = problems_of(registry, "ghost")
    assert "failed to load" in message and "fibrillar-fake-ghost" in message


def test_plugin_implementing_an_unknown_hook(plugin_dir):
    fake_plugin(
        plugin_dir,
        "fibrillar-fake-typo",
        "typo",
        "fibrillar_fake_typo",
        """
        from fibrillar import hookimpl

        @hookimpl
        def fibrillar_tip_law():  # misspelt: the spec is fibrillar_tip_laws
            return []
        """,
    )
    registry = build_registry()
    [message] = problems_of(registry, "typo")
    assert "plugin 'typo'" in message and "unknown hook(s) fibrillar_tip_law" in message
    assert registry.manager.get_plugin("typo") is None
    assert {"jkr", "kendall"} <= set(registry.laws)


def test_plugin_with_wrong_hook_arguments(plugin_dir):
    fake_plugin(
        plugin_dir,
        "fibrillar-fake-args",
        "args",
        "fibrillar_fake_args",
        """
        from fibrillar import hookimpl

        @hookimpl
        def fibrillar_tip_laws(nonsense):
            return []
        """,
    )
    registry = build_registry()
    [message] = problems_of(registry, "args")
    assert "plugin 'args'" in message and "nonsense" in message


def test_plugin_returning_something_that_is_not_a_law(plugin_dir):
    fake_plugin(
        plugin_dir,
        "fibrillar-fake-wrong",
        "wrong",
        "fibrillar_fake_wrong",
        """
        from fibrillar import hookimpl

        class NotALaw:
            name = "notalaw"

        @hookimpl
        def fibrillar_tip_laws():
            return [NotALaw]
        """,
    )
    registry = build_registry()
    [message] = problems_of(registry, "wrong")
    assert "is not a subclass of fibrillar.physics.laws.TipContactLaw" in message
    assert "notalaw" not in registry.laws


def test_two_plugins_claiming_one_name(plugin_dir):
    fake_plugin(
        plugin_dir,
        "fibrillar-fake-dup",
        "dup",
        "fibrillar_fake_dup",
        """
        from fibrillar import hookimpl
        from fibrillar_jkr import JKR

        class Impostor(JKR):
            pass

        @hookimpl
        def fibrillar_tip_laws():
            return [Impostor]
        """,
    )
    registry = build_registry()
    [message] = problems_of(registry, "dup")
    assert "'jkr' is already provided by plugin 'jkr'" in message
    assert registry.laws["jkr"].plugin == "jkr"


def test_two_distributions_declaring_one_plugin_name(plugin_dir, monkeypatch):
    law = """
        from fibrillar import hookimpl
        from fibrillar_jkr import JKR

        class Twin(JKR):
            name = "twin_{tag}"

        @hookimpl
        def fibrillar_tip_laws():
            return [Twin]
        """
    for tag in ("a", "b"):
        fake_plugin(plugin_dir / tag, f"fibrillar-fake-{tag}", "twin", f"fibrillar_fake_{tag}", law.format(tag=tag))
        monkeypatch.syspath_prepend(str(plugin_dir / tag))
    registry = build_registry()
    loaded = [e for e in registry.laws.values() if e.plugin == "twin"]
    [message] = problems_of(registry, "twin")
    assert len(loaded) == 1
    skipped = "b" if loaded[0].name == "twin_a" else "a"
    # the law is credited to the distribution that was really loaded, the other one is named as skipped
    assert loaded[0].distribution == f"fibrillar-fake-{loaded[0].name[-1]} 0.0.1"
    assert (
        message
        == f"plugin 'twin' (from fibrillar-fake-{skipped} 0.0.1): not loaded: the plugin name is taken by {loaded[0].distribution}"
    )


# -- broken plugins, as a user meets them: installed by entry point, through the command line ---------------
#
# Each is a distribution in a temporary directory put on the subprocess's PYTHONPATH (a .dist-info with its
# entry_points.txt beside the module), so nothing is installed into the environment. Every failure must name
# the plugin and its distribution once, exit non-zero, and show no traceback unless --debug asks for one.

BROKEN = {
    # Params.inherit raises (it must not): left out of the registry, reported by every command
    "inherit": """
        from fibrillar import KindParams, hookimpl
        from fibrillar_jkr import JKR, JKRParams

        class Params(JKRParams):
            @classmethod
            def inherit(cls, table, scene):
                return {**table, "tip_radius": scene["fibre"]["radius"]}  # KeyError on a scene without [fibre]

        class Law(JKR):
            name = "broken_inherit"
            Params = Params

        @hookimpl
        def fibrillar_tip_laws():
            return [Law]
        """,
    # a default outside the field's own range: left out, and not blamed on the user's file
    "default": """
        from pydantic import Field
        from fibrillar import hookimpl
        from fibrillar_jkr import JKR, JKRParams

        class Params(JKRParams):
            tip_radius: float = Field(1e-12, ge=1e-9, le=1e-3, description="m")

        class Law(JKR):
            name = "broken_default"
            Params = Params

        @hookimpl
        def fibrillar_tip_laws():
            return [Law]
        """,
    # hold_margin raises during a run (no kernel: the rules run as Python with it)
    "margin": """
        from fibrillar import hookimpl
        from fibrillar_jkr import JKR

        class Law(JKR):
            name = "broken_margin"

            def hold_margin(self, normal, tangential, peel_angle):
                raise ZeroDivisionError("no margin today")

            def kernel(self):
                return None

        @hookimpl
        def fibrillar_tip_laws():
            return [Law]
        """,
    # returns NaN for every margin (no kernel: the rules run as Python with it)
    "nan": """
        import numpy as np
        from fibrillar import hookimpl
        from fibrillar_jkr import JKR

        class Law(JKR):
            name = "broken_nan"

            def hold_margin(self, normal, tangential, peel_angle):
                return np.full(np.broadcast_shapes(np.shape(normal), np.shape(tangential)), np.nan)

            def kernel(self):
                return None

        @hookimpl
        def fibrillar_tip_laws():
            return [Law]
        """,
    # the compiled engine: JKR's own scalar functions (compiled already), with constants that make them NaN
    "nan_kernel": """
        import math
        from fibrillar import hookimpl
        from fibrillar_jkr import JKR

        class Law(JKR):
            name = "broken_nan_kernel"

            def constants(self):
                return self.Constants(*[math.nan] * len(self.Constants._fields))

        @hookimpl
        def fibrillar_tip_laws():
            return [Law]
        """,
}


@pytest.fixture
def broken_site(tmp_path):
    """A directory holding every broken plugin of BROKEN, each its own distribution."""
    for tag, source in BROKEN.items():
        fake_plugin(
            tmp_path, f"fibrillar-broken-{tag.replace('_', '-')}", f"broken_{tag}", f"fibrillar_broken_{tag}", source
        )
    return tmp_path


def fibrillar(site: Path, *args: str, cwd: Path | None = None):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run(
        [sys.executable, "-m", "fibrillar.cli", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=600
    )


def scene_file(where: Path, law: str, engine: str = "auto") -> Path:
    path = where / f"{law}.toml"
    path.write_text(f'[array]\ncount = 3\n[tip]\nlaw = "{law}"\n[numerics]\nengine = "{engine}"\n')
    return path


def named_once(stream: str, plugin: str, dist: str) -> None:
    assert "Traceback" not in stream, stream
    who = f"plugin {plugin!r} (from {dist} 0.0.1)"
    assert stream.count(who) == 1, stream  # once: not as a warning and again as an error


@pytest.mark.parametrize(
    ("tag", "reason"),
    [
        ("inherit", "broken_inherit.Params.inherit raised KeyError: 'fibre' on an empty scene"),
        ("default", "the default of tip_radius breaks its own field: must be at least 1e-09 (got 1e-12)"),
    ],
)
def test_a_plugin_that_breaks_its_own_parameter_model_is_named_by_every_command(broken_site, tmp_path, tag, reason):
    plugin, dist = f"broken_{tag}", f"fibrillar-broken-{tag}"
    laws = fibrillar(broken_site, "laws")
    assert laws.returncode == 1  # an installed plugin cannot be used
    named_once(laws.stderr, plugin, dist)
    assert reason in laws.stderr and "jkr\n" in laws.stdout  # the others are still listed
    scene = scene_file(tmp_path, f"broken_{tag}")
    for command in (["validate", str(scene)], ["run", str(scene), "-o", str(tmp_path / "out"), "-q"]):
        result = fibrillar(broken_site, *command)
        assert result.returncode == 2, result.stderr
        named_once(result.stderr, plugin, dist)
        assert f"{scene}: tip.law: tip law 'broken_{tag}' is not available: plugin '{plugin}'" in result.stderr
        assert reason in result.stderr
        assert "tip.tip_radius" not in result.stderr  # not blamed on a key the file does not contain
    assert not (tmp_path / "out").exists()


def test_a_working_scene_warns_once_about_a_broken_plugin(broken_site, tmp_path):
    scene = tmp_path / "jkr.toml"
    scene.write_text("[array]\ncount = 3\n")
    result = fibrillar(broken_site, "validate", str(scene))
    assert result.returncode == 0
    for tag in ("inherit", "default"):
        named_once(result.stderr, f"broken_{tag}", f"fibrillar-broken-{tag}")
    assert result.stderr.count("warning: plugin 'broken_inherit'") == 1


@pytest.mark.parametrize(
    ("tag", "engine", "what"),
    [
        ("margin", "auto", "raised ZeroDivisionError: no margin today in hold_margin"),
        ("nan", "auto", "returned nan from hold_margin(normal="),
        ("nan_kernel", "compiled", "returned nan from its compiled hold_margin(normal="),
    ],
)
def test_a_law_that_fails_during_a_run_stops_it_naming_step_fibre_mode_and_plugin(
    broken_site, tmp_path, tag, engine, what
):
    plugin, dist = f"broken_{tag}", f"fibrillar-broken-{tag.replace('_', '-')}"
    scene = scene_file(tmp_path, plugin, engine)
    out = tmp_path / "out"
    result = fibrillar(broken_site, "run", str(scene), "-o", str(out), "-q")
    assert result.returncode == 1, result.stderr
    [line] = [line for line in result.stderr.splitlines() if line.startswith("error:")]  # the rest: warnings
    assert re.search(r"step \d+ \(path position [^)]+ m\): fibre \d+ in mode 1 \(stable\): ", line), line
    assert f"tip law '{plugin}' of plugin '{plugin}' (from {dist} 0.0.1) {what}" in line
    named_once(result.stderr, plugin, dist)
    assert not (out / "summary.json").exists()  # no result from a law that broke
    debug = fibrillar(broken_site, "--debug", "run", str(scene), "-o", str(out), "-q")
    assert debug.returncode == 1 and "Traceback" in debug.stderr
    if tag == "margin":
        assert "fibrillar_broken_margin.py" in debug.stderr  # down to the plugin's own line


def test_the_fault_names_the_fibre_that_met_it():
    """A law that is NaN only above 20 nN of compression: the run stops in the step in which the first tip
    passes 20 nN, naming that tip's fibre (checked against the healthy law's forces at each step's end)."""
    import dataclasses

    from fibrillar import SimulationError, Simulator, hookimpl
    from fibrillar.scene.assembly import assemble
    from fibrillar.scene.files import scene_from_dict
    from fibrillar_jkr import JKR

    limit = 20e-9

    class Picky(JKR):
        def hold_margin(self, normal, tangential, peel_angle):
            m = super().hold_margin(normal, tangential, peel_angle)
            return np.where(np.asarray(normal) > limit, np.nan, m)

    scene = scene_from_dict({"array": {"count": 8}, "numerics": {"engine": "python"}})
    parts = assemble(scene)
    with pytest.raises(SimulationError) as info:
        Simulator(dataclasses.replace(parts, law=Picky(scene.tip, scene.fibre))).run()
    found = re.search(
        r"step (\d+) .*: fibre (\d+) in mode 1 \(stable\): .* returned nan from hold_margin", str(info.value)
    )
    assert found, str(info.value)
    step, fibre = int(found.group(1)), int(found.group(2))

    class Pressing:  # every fibre's compression at each step's end, under the healthy law
        def __init__(self):
            self.by_step = {}

        @hookimpl
        def fibrillar_array(self, step, path_position, array):
            self.by_step[step] = -array["force_y"]  # ~ the law's normal force near the apex of a 2 cm sphere

    pressing = Pressing()
    Simulator(parts, observers=[pressing]).run()
    assert np.all(pressing.by_step[step - 1] < limit * (1 + 1e-3))  # nobody past it before the step
    assert pressing.by_step[step][fibre] > limit * (1 - 1e-3)  # the named fibre is past it by its end


@pytest.mark.parametrize(
    "hook", ["fibrillar_run_started", "fibrillar_events", "fibrillar_array", "fibrillar_run_finished"]
)
def test_an_installed_observer_implementing_only_one_hook_is_registered(plugin_dir, monkeypatch, hook):
    """Every observer hook counts: an installed plugin that implements only ``fibrillar_array`` was once
    left out, because the list of observer hooks was written by hand."""
    from fibrillar.engine import hooks
    from fibrillar.plugins import hookspecs, registry

    params = {
        "fibrillar_run_started": "scene, fibres",
        "fibrillar_events": "step, events",
        "fibrillar_array": "step, path_position, array",
        "fibrillar_run_finished": "result",
    }[hook]
    fake_plugin(
        plugin_dir,
        "fibrillar-fake-watcher",
        "watcher",
        "fibrillar_fake_watcher",
        f"""
        from fibrillar import hookimpl
        CALLS = []

        @hookimpl
        def {hook}({params}):
            CALLS.append(1)
        """,
    )
    built = build_registry()
    monkeypatch.setattr(registry, "get_registry", lambda: built)
    assert hook in hookspecs.OBSERVER_HOOKS
    watcher = built.manager.get_plugin("watcher")
    assert watcher in hooks.installed_observers()
    from fibrillar import scene_from_dict, simulate

    simulate(scene_from_dict({"array": {"count": 2}, "path": {"drag_distance": 1e-7}}, registry=built))
    assert watcher.CALLS
