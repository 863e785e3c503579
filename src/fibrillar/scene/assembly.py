"""From a validated scene to the objects a simulation uses: fibres, tip law, surface, path.

One place builds them, so every caller (the CLI, the simulator, a user's
script) gets the same array for the same seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fibrillar.physics.array import build_fibres
from fibrillar.physics.effect import Effect
from fibrillar.physics.fibre import Fibre
from fibrillar.physics.laws import TipContactLaw
from fibrillar.physics.path import LoadPath
from fibrillar.physics.surface import Surface
from fibrillar.plugins.registry import Registry, get_registry
from fibrillar.scene.models import Scene


@dataclass(frozen=True)
class SceneParts:
    """The physical objects of one scene."""

    scene: Scene
    fibres: Fibre
    law: TipContactLaw
    surface: Surface
    path: LoadPath
    #: the effects written as parts the scene selects ([effects.<name>]), in the order they act
    effects: tuple[Effect, ...] = ()

    def surface_height(self, x, s):
        """World height of the surface under world x at path position s, m."""
        ox, oy = self.path.offset(s)
        return oy + self.surface.height(np.asarray(x, dtype=float) - ox)

    def surface_angle(self, x, s):
        """Local surface angle theta_local under world x at path position s, rad (the path only translates)."""
        ox, _ = self.path.offset(s)
        return self.surface.local_angle(np.asarray(x, dtype=float) - ox)


def assemble(scene: Scene, registry: Registry | None = None) -> SceneParts:
    """Build the scene's fibres (seeded), tip law, surface and load path."""
    registry = registry or get_registry()
    fibres = build_fibres(scene.array, scene.fibre, np.random.default_rng(scene.seed), buckling=scene.effects.buckling)
    path = registry.path(scene.path.kind)
    mount = getattr(path, "mount", None)  # a path that sets the backing's pose (protocol's tilt_deg) moves the roots
    if mount is not None:
        fibres = mount(scene.path, fibres)
    return SceneParts(
        scene=scene,
        fibres=fibres,
        law=registry.law(scene.tip.law)(scene.tip, scene.fibre),
        surface=registry.surface(scene.surface.kind)(scene.surface),
        path=path.for_array(scene.path, fibres, scene.array),
        effects=tuple(registry.effect(name)(params) for name, params in scene.effects.selected().items()),
    )
