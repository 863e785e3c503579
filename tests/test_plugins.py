"""Plugins: every declared entry point loads; a broken one is named and the rest keep working."""

import importlib.metadata
import sys
import textwrap
import tomllib
from pathlib import Path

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
