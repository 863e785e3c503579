"""The observers of one run: a pluggy manager of its own, so one run's log never sees another's events."""

from __future__ import annotations

from collections.abc import Iterable

import pluggy

from fibrillar.engine.observers import EventLog
from fibrillar.plugins import hookspecs, registry

#: the observer hooks (every one fibrillar.plugins.hookspecs declares)
OBSERVER_HOOKS = hookspecs.OBSERVER_HOOKS


def installed_observers() -> list[object]:
    """Installed plugins that implement an observer hook (found through the registry's entry points)."""
    manager = registry.get_registry().manager  # looked up here: one registry per process, or a test's
    return [p for p in manager.get_plugins() if any(getattr(p, name, None) is not None for name in OBSERVER_HOOKS)]


def make_hooks(observers: Iterable[object] = ()) -> pluggy.PluginManager:
    """A manager with the observer hookspecs, the installed observers and ``observers`` registered."""
    hooks = pluggy.PluginManager(hookspecs.PROJECT)
    hooks.add_hookspecs(hookspecs)
    for plugin in installed_observers():
        hooks.register(plugin)
    for observer in observers:
        hooks.register(observer)
    return hooks


def release_observers(hooks: pluggy.PluginManager) -> None:
    """Unregister every plugin of ``hooks``: a plugin manager is a reference cycle, so the observers it holds
    live on until the cyclic collector runs unless the manager lets them go (the Simulator's end does)."""
    for plugin in list(hooks.get_plugins()):
        hooks.unregister(plugin)


def with_event_log(scene, observers: Iterable[object]):
    """(observers, log): the run's event log is the first ``EventLog`` among ``observers``, else a new
    one for ``scene`` added to them, so that every engine's ``run()`` returns the events it kept."""
    observers = list(observers)
    log = next((o for o in observers if isinstance(o, EventLog)), None)
    if log is None:
        log = EventLog(scene)
        observers.insert(0, log)
    return observers, log
