"""A scene becomes fibres, a law, a surface and a path, and they fit together."""

from pathlib import Path

import numpy as np
import pytest

from fibrillar.physics.fibre import EulerCappedAxial, HookeanAxial
from fibrillar.physics.path import Phase
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import load_scene, parse_scene

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))


def test_builds_every_part_from_the_registry():
    parts = assemble(parse_scene('[tip]\nlaw = "kendall"\n[surface]\nkind = "sinusoid"'))
    assert type(parts.law).__name__ == "Kendall" and parts.law.name == "kendall"
    assert type(parts.surface).__name__ == "Sinusoid"
    assert type(parts.path).__name__ == "LoadDragPull"
    assert parts.fibres.count == 250


def test_same_seed_same_fibres():
    a, b = assemble(parse_scene("seed = 3")), assemble(parse_scene("seed = 3"))
    assert np.array_equal(a.fibres.rest_length, b.fibres.rest_length)
    assert not np.array_equal(a.fibres.rest_length, assemble(parse_scene("seed = 4")).fibres.rest_length)


def test_buckling_effect_fills_the_axial_slot():
    assert isinstance(assemble(parse_scene("")).fibres.axial, EulerCappedAxial)
    off = assemble(parse_scene("[effects]\nbuckling = false")).fibres.axial
    assert isinstance(off, HookeanAxial) and not isinstance(off, EulerCappedAxial)


def test_surface_angle_in_the_world():
    parts = assemble(parse_scene('[surface]\nkind = "sinusoid"\namplitude = 2e-6\nwavelength = 8e-6'))
    x, s = np.linspace(-50e-6, 50e-6, 11), 30e-6
    ox, _ = parts.path.offset(s)
    assert np.array_equal(parts.surface_angle(x, s), np.arctan(parts.surface.slope(x - ox)))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_paths_start_clear_and_indent_the_array(path):
    parts = assemble(load_scene(path))
    tip_x, tip_y = parts.fibres.rest_tips()
    assert np.all(parts.surface.contains(tip_x - parts.path.offset(0.0)[0]))
    # at the start every rest tip is above the surface ...
    assert np.all(tip_y > parts.surface_height(tip_x, 0.0))
    # ... and at the end of loading the surface has passed some of them
    end_of_load = parts.path.breakpoints[1]
    assert parts.path.phase(end_of_load) == Phase.LOAD
    assert np.any(tip_y < parts.surface_height(tip_x, end_of_load))
    # while the backing stays clear of the surface
    roots = parts.fibres.root_x
    for s in parts.path.positions(1e-6):
        assert np.all(parts.surface_height(roots, s) < 0)
