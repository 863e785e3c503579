"""The example plugin ``examples/plugins/fibrillar-flatpunch``, really installed.

pip builds a wheel of it (non-editable, no build isolation: setuptools comes
from this environment, nothing from the network) into a temporary target
directory, which is put at the front of ``sys.path``; a *fresh* registry then
finds it through its entry point, exactly as it would find any third-party
plugin. The source is copied first so that the build's ``build/`` and
``*.egg-info`` never land in the work tree (nor a stale ``build/lib`` in the
wheel).
"""

from __future__ import annotations

import importlib.util
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

if importlib.util.find_spec("pip") is None:  # the one reason to skip: nothing can install
    pytest.skip("pip is not available to this interpreter", allow_module_level=True)

from fibrillar import Contact
from fibrillar.plugins.registry import build_registry
from fibrillar.scene.files import SceneError, parse_scene
from fibrillar.testing import check_law
from strategies.approx import approx

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "examples" / "plugins" / "fibrillar-flatpunch"
MODULE = "fibrillar_flatpunch"
EPS = 1e-6


def _ours(name: str) -> bool:
    return name == MODULE or name.startswith(MODULE + ".")


@pytest.fixture(scope="module")
def site_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    source = tmp_path_factory.mktemp("source") / PACKAGE.name
    shutil.copytree(PACKAGE, source, ignore=shutil.ignore_patterns("build", "dist", "*.egg-info", "__pycache__"))
    target = tmp_path_factory.mktemp("site")
    command = [
        sys.executable, "-m", "pip", "install",
        "--no-deps", "--no-build-isolation", "--no-cache-dir", "--no-input", "--disable-pip-version-check",
        "--target", str(target), str(source),
    ]  # fmt: skip
    env = {k: v for k, v in os.environ.items() if not k.startswith("PIP_")}  # no user config leaking in
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, env=env, check=False)
    assert result.returncode == 0, f"pip install failed:\n{result.stdout}\n{result.stderr}"
    # a real (non-editable) install: the module's files and the metadata, no .pth/finder
    assert (target / MODULE / "__init__.py").is_file()
    assert len(list(target.glob("fibrillar_flatpunch-*.dist-info"))) == 1
    assert not list(target.glob("*.pth"))
    return target


@pytest.fixture(scope="module")
def installed(site_dir: Path):
    """A fresh registry built with the installed copy importable (not the conftest one)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(site_dir))
        for name in [m for m in sys.modules if _ours(m)]:  # a copy imported from elsewhere
            mp.delitem(sys.modules, name)
        yield build_registry()  # fresh, not the cached get_registry()
        for name in [m for m in sys.modules if _ours(m)]:  # forget the copy in site_dir
            del sys.modules[name]


def scene_text(tip: str = "", fibre: str = "") -> str:
    return f'[fibre]\n{fibre}\n[tip]\nlaw = "flatpunch"\n{tip}\n'


def test_registered_from_the_installed_distribution(installed, site_dir):
    entry = installed.laws["flatpunch"]
    assert entry.distribution.startswith("fibrillar-flatpunch")
    assert entry.plugin == "flatpunch"
    module_file = Path(sys.modules[entry.cls.__module__].__file__).resolve()
    assert module_file.is_relative_to(site_dir.resolve()), module_file
    assert not [p for p in installed.problems if "flatpunch" in str(p)], installed.problems


def test_example_scene_file_validates(installed):
    scene = parse_scene((PACKAGE / "scene.toml").read_text(encoding="utf-8"), registry=installed)
    assert scene.tip.law == "flatpunch"
    assert scene.tip.youngs_modulus == scene.fibre.youngs_modulus == 2e9


@pytest.mark.parametrize(
    ("fibre", "tip", "expected"),
    [
        ("", "", 1e9),  # the fibre's default modulus
        ("youngs_modulus = 2.5e9", "", 2.5e9),  # the scene's fibre modulus
        ("youngs_modulus = 2.5e9", "youngs_modulus = 4e8", 4e8),  # given explicitly: kept
    ],
)
def test_tip_modulus_resolves(installed, fibre, tip, expected):
    scene = parse_scene(scene_text(tip=tip, fibre=fibre), registry=installed)
    assert scene.tip.youngs_modulus == expected  # resolved in the scene itself, not only in the law


def test_pull_off_force(installed):
    w, a, nu, e = 0.05, 200e-9, 0.3, 2.5e9
    tip = f"work_of_adhesion = {w!r}\npunch_radius = {a!r}\npoisson_ratio = {nu!r}"
    scene = parse_scene(scene_text(tip=tip, fibre=f"youngs_modulus = {e!r}"), registry=installed)
    law = installed.law("flatpunch")(scene.tip, scene.fibre)
    expected = math.sqrt(8 * math.pi * (e / (1 - nu**2)) * w * a**3)  # Kendall (1971)
    assert law.pull_off == approx(expected, rel=1e-12)
    assert float(law.slide_floor(0.0)) == approx(-expected, rel=1e-12)
    assert law.describe()["pull-off F_c"] == approx(expected, rel=1e-12)


@pytest.mark.parametrize("max_compression", [None, 50e-9, -1e-7])
def test_classify_across_the_boundary(installed, max_compression):
    scene = parse_scene(scene_text(), registry=installed)
    law = installed.law("flatpunch")(scene.tip, scene.fibre)
    b = law.boundary(max_compression=max_compression)
    normal, tangential = b.normal[b.real], b.tangential[b.real]
    peel = np.linspace(-1.0, 2.5, normal.size)  # the law ignores it; any shape broadcasts
    # both sides: positive and negative shear, and (unless cut in tension) both signs of F_n
    assert (tangential > 0).any() and (tangential < 0).any()
    assert (normal < 0).any()
    if max_compression is None or max_compression > 0:
        assert (normal > 0).any()
    cut = law.pull_off if max_compression is None else max_compression
    assert np.all(b.normal[~b.real] == cut)

    scale = law.pull_off
    np.testing.assert_allclose(law.hold_margin(normal, tangential, peel), 0.0, atol=1e-12 * scale)

    inside = law.classify(normal * (1 - EPS), tangential * (1 - EPS), peel)
    assert np.all(inside == Contact.HOLD)
    out_n, out_t = normal * (1 + EPS), tangential * (1 + EPS)
    outside = law.classify(out_n, out_t, peel)
    expected = np.where(out_n >= law.slide_floor(peel), Contact.SLIDE, Contact.DETACH)
    np.testing.assert_array_equal(outside, expected)
    assert (outside == Contact.SLIDE).any() and (outside == Contact.DETACH).any()

    # a sliding tip's limit is the boundary it pushes against
    lower, upper = law.shear_limits(normal, peel)
    np.testing.assert_allclose(
        np.where(tangential >= 0, upper, -lower), np.abs(tangential), rtol=1e-12, atol=1e-12 * scale
    )


def test_boundary_refuses_a_cut_below_pull_off(installed):
    scene = parse_scene(scene_text(), registry=installed)
    law = installed.law("flatpunch")(scene.tip, scene.fibre)
    with pytest.raises(ValueError, match="pull-off floor"):
        law.boundary(max_compression=-2 * law.pull_off)


def test_the_law_keeps_the_contract(installed):
    """The whole tip-law contract, with parameters drawn from FlatPunchParams' own ranges: one line."""
    check_law(installed.law("flatpunch"))


def test_misspelt_parameter_suggests_the_right_one(installed):
    with pytest.raises(SceneError) as info:
        parse_scene(scene_text(tip="punch_radus = 1e-7"), registry=installed)
    lines = info.value.lines
    assert any("tip.punch_radus" in line and "did you mean 'punch_radius'" in line for line in lines), lines


def test_out_of_range_parameter_is_refused(installed):
    with pytest.raises(SceneError) as info:
        parse_scene(scene_text(tip="poisson_ratio = 0.5"), registry=installed)
    assert any(line.startswith("<scene>: tip.poisson_ratio:") for line in info.value.lines), info.value.lines
