"""The pluggable kinds of a scene, in one table: which scene table picks its kind by name, the key
that names it, the registry attribute and hook that provide the kinds, and the base class they extend.

The scene's models (:mod:`fibrillar.scene.models`) read it to build the tagged unions of a scene; the
registry (:mod:`fibrillar.plugins.registry`) reads it to collect each hook's classes. The base classes
are named, not imported, because they are defined on top of the scene's models."""

from __future__ import annotations

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Pluggable:
    """A scene table whose kind is chosen by name from the registry."""

    table: str  #: the scene table, e.g. "tip"
    tag: str  #: the key that names the kind, e.g. "law"
    kinds: str  #: the Registry attribute holding the kinds, e.g. "laws"
    what: str  #: what a kind is called in messages, e.g. "tip law"
    default: str  #: the kind when a scene names none (the paper's)
    hook: str  #: the hook whose implementations return the kinds' classes
    base: str  #: "module:Class" that every kind's class extends

    def base_class(self) -> type:
        module, name = self.base.split(":")
        return getattr(importlib.import_module(module), name)


#: scene table -> its pluggable kind
PLUGGABLE: dict[str, Pluggable] = {
    p.table: p
    for p in (
        Pluggable("tip", "law", "laws", "tip law", "jkr", "fibrillar_tip_laws", "fibrillar.physics.laws:TipContactLaw"),
        Pluggable(
            "surface",
            "kind",
            "surfaces",
            "surface kind",
            "sphere",
            "fibrillar_surfaces",
            "fibrillar.physics.surface:Surface",
        ),
        Pluggable(
            "path", "kind", "paths", "load path kind", "ldp", "fibrillar_load_paths", "fibrillar.physics.path:LoadPath"
        ),
    )
}
