"""The plugin manager: built-ins, entry-point loading, lookup by name.

Tip laws (and further surfaces or load paths) come from packages that declare
an entry point in the group ``fibrillar``; the core never imports them by
name. Each entry point is loaded on its own with pluggy's
``load_setuptools_entrypoints`` so that one broken plugin is reported, by
name, while every other keeps working. A problem is kept in
:attr:`Registry.problems` and logged (this module's logger); the
command line reports each one itself, once.
"""

from __future__ import annotations

import functools
import importlib.metadata
import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import pluggy

from fibrillar.plugins import builtins as builtin_plugin
from fibrillar.plugins import hookspecs
from fibrillar.plugins.kinds import PLUGGABLE
from fibrillar.scene.models import EffectsConfig, KindParams

if TYPE_CHECKING:
    from pluggy._manager import DistFacade

    from fibrillar.physics.laws import TipContactLaw
    from fibrillar.physics.path import LoadPath
    from fibrillar.physics.surface import Surface

logger = logging.getLogger(__name__)

GROUP = hookspecs.PROJECT


class PluginError(RuntimeError):
    """A plugin could not be used. The message names the plugin."""


@dataclass(frozen=True)
class PluginProblem:
    """Why one plugin (entry point), or one of the kinds it provides (``names``), is not in use."""

    plugin: str
    distribution: str
    reason: str
    names: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"plugin {self.plugin!r} (from {self.distribution}): {self.reason}"


@dataclass(frozen=True)
class Entry:
    """One registered class and where it came from."""

    name: str
    cls: type[TipContactLaw] | type[Surface] | type[LoadPath[Any]]
    plugin: str
    distribution: str


@dataclass(eq=False)
class Registry:
    """Everything the installed plugins provide, by name."""

    manager: pluggy.PluginManager
    laws: dict[str, Entry] = field(default_factory=dict)
    surfaces: dict[str, Entry] = field(default_factory=dict)
    paths: dict[str, Entry] = field(default_factory=dict)
    #: the effects a scene may select by an [effects.<name>] table (fibrillar.physics.effect)
    effects: dict[str, Entry] = field(default_factory=dict)
    problems: list[PluginProblem] = field(default_factory=list)
    #: module name -> (plugin, distribution) of every loaded plugin's module and of its classes' modules
    modules: dict[str, tuple[str, str]] = field(default_factory=dict)

    def law(self, name: str) -> type[TipContactLaw]:
        return cast("type[TipContactLaw]", self.lookup("tip", name))

    def surface(self, name: str) -> type[Surface]:
        return cast("type[Surface]", self.lookup("surface", name))

    def path(self, name: str) -> type[LoadPath[Any]]:
        return cast("type[LoadPath[Any]]", self.lookup("path", name))

    def effect(self, name: str) -> type:
        """The effect class selected by ``[effects.<name>]``."""
        if name in self.effects:
            return self.effects[name].cls
        raise PluginError(self.unknown("effects", "effect", name))

    def lookup(self, table: str, name: str) -> type:
        """The class chosen by ``name`` for the scene table ``table`` ("tip", "surface", "path")."""
        spec = PLUGGABLE[table]
        entries: dict[str, Entry] = getattr(self, spec.kinds)
        if name in entries:
            return entries[name].cls
        raise PluginError(self.unknown(spec.kinds, spec.what, name))

    def unknown(self, table: str, what: str, name: str) -> str:
        """Explain why ``name`` is not registered: a broken plugin, a typo, or absent."""
        import difflib

        entries: dict[str, Entry] = getattr(self, table)
        for problem in self.problems:
            if problem.plugin == name or name in problem.names:
                return f"{what} {name!r} is not available: {problem}"
        message = f"unknown {what} {name!r} (registered: {', '.join(sorted(entries)) or 'none'})"
        close = difflib.get_close_matches(name, list(entries), n=1)
        return message + (f"; did you mean {close[0]!r}?" if close else "")

    def culprit(self, exc: BaseException | None) -> tuple[str, str, str] | None:
        """(plugin, distribution, function) of the innermost plugin code in ``exc``'s traceback (or in that of
        the exception it was raised from), or None if no plugin's code was running: then it is fibrillar's."""
        seen: set[int] = set()
        while exc is not None and id(exc) not in seen:
            seen.add(id(exc))
            found = None
            tb = exc.__traceback__
            while tb is not None:
                owner = self._owner(tb.tb_frame.f_globals.get("__name__", ""))
                if owner is not None:
                    found = (*owner, tb.tb_frame.f_code.co_qualname)
                tb = tb.tb_next
            if found is not None:
                return found
            exc = exc.__cause__ or exc.__context__
        return None

    def _owner(self, module: str) -> tuple[str, str] | None:
        if module == "fibrillar" or module.startswith("fibrillar."):  # the core's own code, built-ins included
            return None
        for name, owner in self.modules.items():
            if module == name or module.startswith(name + "."):
                return owner
        return None


def _distribution_name(dist: importlib.metadata.Distribution | DistFacade | None) -> str:
    if dist is None:
        return "fibrillar (built in)"
    return f"{dist.metadata['Name']} {dist.version}"


def _entry_points() -> list[tuple[importlib.metadata.EntryPoint, importlib.metadata.Distribution]]:
    found, seen = [], set()
    for dist in importlib.metadata.distributions():
        for ep in dist.entry_points:
            # an editable install can expose the same distribution twice
            key = (ep.name, ep.value, dist.metadata["Name"])
            if ep.group == GROUP and key not in seen:
                seen.add(key)
                found.append((ep, dist))
    # one order on every machine: by plugin name, then distribution
    return sorted(found, key=lambda pair: (pair[0].name, pair[1].metadata["Name"] or ""))


def _unknown_hooks(manager: pluggy.PluginManager, plugin: object) -> list[str]:
    """Names of hooks ``plugin`` implements that no spec declares (typos)."""
    return sorted(
        name
        for name, caller in vars(manager.hook).items()
        if not caller.has_spec() and any(impl.plugin is plugin for impl in caller.get_hookimpls())
    )


def build_registry(builtins: bool = True) -> Registry:
    """Load every ``fibrillar`` entry point into a new registry.

    A plugin that fails to import, that implements a hook no spec declares, or
    whose contributions are not of the right kind is left out, and the reason
    is kept in :attr:`Registry.problems` (and logged).
    """
    manager = pluggy.PluginManager(GROUP)
    manager.add_hookspecs(hookspecs)
    registry = Registry(manager)
    problems = registry.problems
    origin: dict[object, tuple[str, str]] = {}

    if builtins:
        manager.register(builtin_plugin, name="fibrillar.plugins.builtins")
        origin[builtin_plugin] = ("fibrillar.plugins.builtins", _distribution_name(None))

    declared: dict[str, list[str]] = {}
    for ep, dist in _entry_points():
        declared.setdefault(ep.name, []).append(_distribution_name(dist))
    for name, dists in declared.items():
        where = " or ".join(dists)
        if manager.get_plugin(name) is not None:
            problems.append(PluginProblem(name, where, "a plugin of that name is already loaded"))
            continue
        try:
            # pluggy loads the first distribution on sys.path that declares `name`
            manager.load_setuptools_entrypoints(GROUP, name=name)
        except Exception as exc:  # any failure of a third-party import is reported, not raised
            problems.append(PluginProblem(name, where, f"failed to load: {type(exc).__name__}: {exc}"))
            continue
        plugin = manager.get_plugin(name)
        if plugin is None:  # blocked
            continue
        loaded = next(_distribution_name(d) for p, d in manager.list_plugin_distinfo() if p is plugin)
        for other in dists:
            if other != loaded:
                problems.append(PluginProblem(name, other, f"not loaded: the plugin name is taken by {loaded}"))
        typos = _unknown_hooks(manager, plugin)
        if typos:
            manager.unregister(plugin)
            problems.append(PluginProblem(name, loaded, f"implements unknown hook(s) {', '.join(typos)}"))
            continue
        origin[plugin] = (name, loaded)
        registry.modules[getattr(plugin, "__name__", type(plugin).__module__)] = (name, loaded)

    manager.check_pending()  # nothing unknown may remain
    _collect(registry, origin)
    for problem in problems:
        logger.warning("%s", problem)
    return registry


def _collect(registry: Registry, origin: dict[object, tuple[str, str]]) -> None:
    """Gather every plugin's classes. A name claimed twice stays with the plugin
    of that very name (the ``jkr`` plugin keeps ``jkr``), else with the first
    plugin in name order; the other claim is reported."""
    from fibrillar.physics.effect import Effect

    hooks = [(spec.hook, spec.base_class(), spec.kinds) for spec in PLUGGABLE.values()]
    for hook_name, base, kinds in [*hooks, ("fibrillar_effects", Effect, "effects")]:
        claims: dict[str, list[Entry]] = {}
        for impl in getattr(registry.manager.hook, hook_name).get_hookimpls():
            plugin_name, dist_name = origin.get(impl.plugin, ("?", "?"))
            try:
                classes = list(impl.function() or [])
            except Exception as exc:
                registry.problems.append(
                    PluginProblem(plugin_name, dist_name, f"{hook_name}() raised {type(exc).__name__}: {exc}")
                )
                continue
            for cls in classes:
                reason = _check_class(cls, base)
                if reason is None and kinds == "effects" and cls.name in EffectsConfig.model_fields:
                    reason = f"effect name {cls.name!r} is one of the core switches of [effects]"
                if reason is not None:
                    names = (cls.name,) if isinstance(getattr(cls, "name", None), str) else ()
                    registry.problems.append(PluginProblem(plugin_name, dist_name, reason, names))
                    continue
                registry.modules.setdefault(cls.__module__, (plugin_name, dist_name))
                claims.setdefault(cls.name, []).append(Entry(cls.name, cls, plugin_name, dist_name))
        entries: dict[str, Entry] = getattr(registry, kinds)
        for name in sorted(claims):
            ranked = sorted(claims[name], key=lambda e: (e.plugin != name, e.plugin))
            entries[name] = ranked[0]
            for other in ranked[1:]:
                registry.problems.append(
                    PluginProblem(
                        other.plugin,
                        other.distribution,
                        f"{name!r} is already provided by plugin {ranked[0].plugin!r} ({ranked[0].distribution})",
                    )
                )


def _check_class(cls: object, base: type) -> str | None:
    if not (isinstance(cls, type) and issubclass(cls, base)):
        return f"{cls!r} is not a subclass of {base.__module__}.{base.__name__}"
    abstract = getattr(cls, "__abstractmethods__", None)
    if abstract:
        return f"{cls.__name__} leaves abstract methods {sorted(abstract)}"
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name.isidentifier():
        return f"{cls.__name__}.name must be an identifier string, got {name!r}"
    params = getattr(cls, "Params", None)
    if not (isinstance(params, type) and issubclass(params, KindParams)):
        return f"{cls.__name__}.Params must be a subclass of fibrillar.scene.models.KindParams"
    contract = getattr(cls, "contract_problem", None)  # an effect's own contract (fibrillar.physics.effect)
    if contract is not None and (problem := contract()) is not None:
        return problem
    return _check_defaults(cls, params)


def _check_defaults(cls: type, params: type[KindParams]) -> str | None:
    """The parameter model's own contract: ``inherit`` does not raise on an empty scene, and every default it
    ends up with (its own, or one filled in from the default scene) satisfies the field's own type and range."""
    from pydantic import ValidationError

    from fibrillar.scene.files import error_message

    where = f"{getattr(cls, 'name', cls.__qualname__)}.Params"
    try:
        filled = params.inherit({}, {})
    except Exception as exc:  # the plugin's code: reported, never raised
        return f"{where}.inherit raised {type(exc).__name__}: {exc} on an empty scene (it must not raise)"
    if not isinstance(filled, dict):
        return f"{where}.inherit returned {type(filled).__name__}, not the table (a dict)"
    try:
        params.model_validate(filled)
    except ValidationError as exc:
        broken = [e for e in exc.errors(include_url=False) if e["type"] != "missing"]
        if broken:
            key = ".".join(str(part) for part in broken[0]["loc"]) or "(the model)"
            shown = repr(broken[0].get("input"))
            return f"{where}: the default of {key} breaks its own field: {error_message(broken[0])} (got {shown})"
    except Exception as exc:
        return f"{where}: validating its defaults raised {type(exc).__name__}: {exc}"
    return None


@functools.cache
def get_registry() -> Registry:
    """The registry of this environment, built once per process."""
    return build_registry()
