"""The compiled engine bound to a scene's kernels, and cached on disk for the next process."""

import os
import subprocess
import sys
import textwrap

import pytest

from fibrillar.engine.compiled import build
from fibrillar.engine.compiled.driver import kernels_of
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import scene_from_dict

RUN = textwrap.dedent(
    """
    from fibrillar.engine.compiled.build import engine_steps, is_cached
    from fibrillar.engine.compiled.driver import kernels_of
    from fibrillar.scene.assembly import assemble
    from fibrillar.scene.files import scene_from_dict
    from fibrillar import simulate
    scene = scene_from_dict({"array": {"count": 2}, "tip": {"law": "jkr"}, "surface": {"kind": "flat"},
                             "path": {"indentation": 1e-6, "load_distance": 4e-6, "drag_distance": 1e-6,
                                      "unload_distance": 4e-6}, "numerics": {"step": 5e-8}})
    steps = engine_steps(*kernels_of(assemble(scene)))
    print("cached before:", is_cached(steps))
    print("engine:", simulate(scene).summary["engine"])
    """
)


def test_a_new_process_finds_the_compiled_engine_on_disk(tmp_path):
    env = {**os.environ, "FIBRILLAR_CACHE_DIR": str(tmp_path)}
    first = subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True, text=True, check=True)
    assert "cached before: False" in first.stdout and "engine: compiled" in first.stdout
    assert "compiling the engine" in first.stderr
    second = subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True, text=True, check=True)
    assert "cached before: True" in second.stdout and "engine: compiled" in second.stdout
    assert "compiling" not in second.stderr
    assert len(list((tmp_path / "engines").glob("fibrillar_steps_*.py"))) == 1


def test_one_bound_engine_per_combination_of_kernels():
    def kernels(law, surface):
        return kernels_of(assemble(scene_from_dict({"tip": {"law": law}, "surface": {"kind": surface}})))

    a = build.engine_steps(*kernels("jkr", "flat"))
    assert build.engine_steps(*kernels("jkr", "flat")) is a
    b = build.engine_steps(*kernels("kendall", "flat"))
    assert b is not a and b.__name__ != a.__name__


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
