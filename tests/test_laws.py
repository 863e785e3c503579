"""Every tip law keeps the contract of fibrillar.physics.laws (fibrillar.testing.check_law), and the local-frame convention.

check_law draws each law's parameters from its own ranges with hypothesis (every reading of the Kendall law
is among them), so these are property tests of the bundled laws and of the example plugin's, not only at
their Table 1 values.
"""

import importlib
import math
import sys
from pathlib import Path

import pytest
from hypothesis import given

from fibrillar.physics.laws import local_components
from fibrillar.plugins.registry import get_registry
from fibrillar.testing import check_law
from strategies import angles, forces
from strategies.approx import approx

FLATPUNCH = Path(__file__).resolve().parents[1] / "examples" / "plugins" / "fibrillar-flatpunch" / "src"


def test_bundled_laws_are_registered(registry):
    assert {"jkr", "kendall"} <= set(registry.laws)


@pytest.mark.parametrize("name", sorted(get_registry().laws))
def test_every_registered_law_keeps_the_contract(name):
    check_law(get_registry().law(name))


@pytest.mark.parametrize("name", sorted(get_registry().laws))
def test_every_registered_law_keeps_the_contract_at_its_defaults(name, laws):
    check_law(laws[name], max_examples=20)


def test_the_example_plugin_keeps_the_contract(monkeypatch):
    """From its source folder, 20 examples: tests/test_example_plugin.py runs the whole contract on it as installed."""
    monkeypatch.syspath_prepend(str(FLATPUNCH))
    imported = "fibrillar_flatpunch" not in sys.modules
    try:
        check_law(importlib.import_module("fibrillar_flatpunch").FlatPunch, max_examples=20)
    finally:
        if imported:  # leave no copy behind for test_example_plugin, which installs its own
            del sys.modules["fibrillar_flatpunch"]


class TestLocalFrame:
    def test_flat_surface(self):
        normal, tangential = local_components(2.0, -3.0, 0.0)
        assert (normal, tangential) == (3.0, 2.0)  # pushing down is compressive

    @given(forces, forces, angles)
    def test_rotation_preserves_magnitude(self, fx, fy, angle):
        normal, tangential = local_components(fx, fy, angle)
        assert math.hypot(normal, tangential) == approx(math.hypot(fx, fy), rel=1e-12, abs=1e-30)

    def test_force_along_surface_normal(self):
        angle = 0.3
        outward = (-math.sin(angle), math.cos(angle))
        normal, tangential = local_components(outward[0], outward[1], angle)
        assert normal == approx(-1.0) and tangential == approx(0.0, abs=1e-15)
